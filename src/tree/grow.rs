//! Growing a situational tree 𝔗 = S·Γ (seed 000, formula (4), section
//! "Situational tree as knowledge base"): every branch is the baseline case
//! with one combination of factor values applied, flown and graded.
//!
//! Why it is built this way:
//! - a branch's record depends on its own factor values alone (no shared RNG,
//!   no state shared besides the read-only baseline), so branches run in
//!   parallel on a rayon pool and the stored result of a branch does not
//!   depend on the thread count or on which other branches ran before it
//!   (which is what makes `--resume` equivalent to an uninterrupted run);
//! - what branches fly alike, up to the first moment one of their factors can
//!   matter, is flown once ([`crate::tree::share`]); each branch goes on from a
//!   copy of that run, and its record is the one flying it alone gives
//!   ([`TreeRun::run_branch`], tested over the whole seed forest);
//! - results go through a channel to one writer on the calling thread (the
//!   SQLite connection is not shared), which commits each branch as it
//!   arrives; the order of arrival does not matter because everything is
//!   keyed and read back by branch id;
//! - a branch that diverges, or cannot even start (e.g. no trim), is a
//!   result, not an error: it is stored grey with its reason and the tree
//!   goes on;
//! - a branch whose airframe meets the terrain ends there, category V (an
//!   accident, seed 000 Table 1 "catastrophic"), whatever the constraints
//!   said until then: see [`is_terrain_impact`] for the criterion.

use super::factor::Target;
use super::forest::{Branch, TreePlan};
use crate::dynamics::model::GEAR_DOWN_LOCKED;
use crate::files::FileError;
use crate::safety::{
    CategoryConfig, ConstraintSet, Grader, PartialSpectrum, SafetyCategory, Series, Spectrum,
};
use crate::scenario::Case;
use crate::simulate::{self, RunStatus};
use crate::vars::Var;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

const G0_M_S2: f64 = 9.80665;

/// A factor value of a branch, in the unit the forest file used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FactorValue {
    pub factor: String,
    pub value: f64,
    pub unit: String,
}

/// Key metrics of one flight, display units in the names. `None` when the
/// variable was not recorded or the flight has no samples.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub min_height_agl_m: Option<f64>,
    pub max_alpha_deg: Option<f64>,
    pub max_abs_bank_deg: Option<f64>,
    pub min_ias_km_h: Option<f64>,
    pub min_nz_g: Option<f64>,
    pub max_nz_g: Option<f64>,
    /// max of h_agl + V_tas²/(2 g).
    pub max_energy_height_m: Option<f64>,
}

/// How a branch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchStatus {
    /// Ran to the case's duration.
    Completed,
    /// The stop event was recognised.
    Stopped,
    /// The stop event was not recognised before the time limit.
    TimeLimit,
    /// The simulation diverged (stored grey with its reason).
    Diverged,
    /// The airframe met the terrain (see [`is_terrain_impact`]): the flight
    /// ends at that instant and the branch is category V.
    TerrainImpact,
    /// The run could not start (e.g. no trim) or its flight could not be graded.
    Failed,
}

impl BranchStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            BranchStatus::Completed => "completed",
            BranchStatus::Stopped => "stopped",
            BranchStatus::TimeLimit => "time_limit",
            BranchStatus::Diverged => "diverged",
            BranchStatus::TerrainImpact => "terrain_impact",
            BranchStatus::Failed => "failed",
        }
    }
}

/// Everything stored for one branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchRecord {
    pub tree: String,
    pub branch: usize,
    pub factors: Vec<FactorValue>,
    pub values_si: Vec<f64>,
    pub status: BranchStatus,
    pub reason: Option<String>,
    /// `None`: grey (uncertain), e.g. a diverged branch.
    pub category: Option<SafetyCategory>,
    pub integral: Spectrum,
    pub partial: Vec<PartialSpectrum>,
    pub event_times: Vec<(String, Option<f64>)>,
    pub metrics: Metrics,
    pub simulated_s: f64,
    /// Wall time of the run, s: the only field that differs from run to run. In
    /// a grown tree, the branch's own part: from where it left the prefix it
    /// shares with others (a group flown as one flight: the whole of it).
    pub wall_s: f64,
    /// The flight as CSV, when asked for.
    #[serde(default)]
    pub flight_csv: Option<String>,
    /// The flight path every 0.5 s, for the report's tree drawings and the
    /// playback.
    #[serde(default)]
    pub track: crate::report::Track,
}

impl BranchRecord {
    /// The record without its wall time (what must be identical whatever the
    /// thread count, and after a resume).
    pub fn results(&self) -> BranchRecord {
        BranchRecord {
            wall_s: 0.0,
            ..self.clone()
        }
    }
}

/// A tree ready to grow: the plan bound to its baseline case.
#[derive(Debug, Clone)]
pub struct TreeRun {
    pub plan: TreePlan,
    pub baseline: Case,
    pub targets: Vec<Target>,
    pub constraints: ConstraintSet,
    pub config: CategoryConfig,
}

/// Variables the metrics and the track need.
const METRIC_VARS: [Var; 9] = [
    Var::Time,
    Var::North,
    Var::East,
    Var::HeightAgl,
    Var::Alpha,
    Var::Phi,
    Var::Ias,
    Var::Nz,
    Var::Tas,
];

impl TreeRun {
    /// Binds `plan` to `case` (factor elements and attributes checked) and
    /// makes sure the flight records what grading and metrics need.
    pub fn new(
        plan: &TreePlan,
        case: &Case,
        constraints: &ConstraintSet,
        config: &CategoryConfig,
    ) -> Result<TreeRun, FileError> {
        let targets = plan.bind(case)?;
        let mut baseline = case.clone();
        plan.apply_settings(&mut baseline)?;
        let needed = METRIC_VARS
            .iter()
            .copied()
            .chain(constraints.constraints.iter().map(|c| c.var))
            .chain(crate::report::track::TRACK_VARS);
        for v in needed {
            if !baseline.outputs.contains(&v) {
                baseline.outputs.push(v);
            }
        }
        if let Some(d) = plan.duration_s {
            baseline.duration_s = d;
        }
        if let Some(i) = plan.integrator {
            baseline.integrator = i;
        }
        Ok(TreeRun {
            plan: plan.clone(),
            baseline,
            targets,
            constraints: constraints.clone(),
            config: config.clone(),
        })
    }

    /// A grader with this tree's settings (one per worker thread).
    pub fn grader(&self) -> Grader {
        Grader::new(self.config.clone(), self.constraints.outside_validity)
    }

    /// The baseline case with one branch's factor values applied.
    pub fn case_of(&self, branch: &Branch) -> Case {
        let mut case = self.baseline.clone();
        for (t, v) in self.targets.iter().zip(&branch.values_si) {
            t.apply(&mut case, *v);
        }
        case
    }

    /// Flies and grades one branch on its own, from the start (what
    /// [`grow`] gives for it, flying the prefixes branches share once).
    pub fn run_branch(
        &self,
        branch: &Branch,
        grader: &mut Grader,
        keep_flight: bool,
    ) -> BranchRecord {
        let started = Instant::now();
        let case = self.case_of(branch);
        let mut impact = ImpactCheck::default();
        let flown = simulate::run_until(&case, IMPACT_READS, |o| impact.ends(o))
            .map(|(flight, summary, _log)| (flight, summary));
        self.record_of(branch, &case, flown, impact, grader, keep_flight, started)
    }

    /// The record of `branch` (flown under `case`, with the failure to start or
    /// the flight and its summary, and what the impact check saw), graded.
    /// `started`: when the work on this branch began (its wall time).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record_of(
        &self,
        branch: &Branch,
        case: &Case,
        flown: Result<(simulate::Flight, simulate::RunSummary), simulate::SimError>,
        impact: ImpactCheck,
        grader: &mut Grader,
        keep_flight: bool,
        started: Instant,
    ) -> BranchRecord {
        let factors = self
            .plan
            .factors
            .iter()
            .zip(&branch.values_si)
            .map(|(f, v)| FactorValue {
                factor: f.id.clone(),
                value: f.sweep.display(*v),
                unit: f.sweep.unit.clone(),
            })
            .collect();
        let mut record = BranchRecord {
            tree: self.plan.id.clone(),
            branch: branch.id,
            factors,
            values_si: branch.values_si.clone(),
            status: BranchStatus::Failed,
            reason: None,
            category: None,
            integral: Spectrum::default(),
            partial: Vec::new(),
            event_times: Vec::new(),
            metrics: Metrics::default(),
            simulated_s: 0.0,
            wall_s: 0.0,
            flight_csv: None,
            track: crate::report::Track::default(),
        };
        let (flight, summary) = match flown {
            Ok(r) => r,
            Err(e) => {
                record.reason = Some(e.to_string());
                record.wall_s = started.elapsed().as_secs_f64();
                return record;
            }
        };
        record.simulated_s = summary.simulated_s;
        record.event_times = summary
            .event_times
            .iter()
            .map(|(id, t)| (id.clone(), t.filter(|x| x.is_finite())))
            .collect();
        let (status, reason) = match &summary.status {
            RunStatus::Completed => (BranchStatus::Completed, None),
            RunStatus::Stopped { .. } => (BranchStatus::Stopped, None),
            RunStatus::TimeLimit { waiting_for, .. } => (
                BranchStatus::TimeLimit,
                Some(format!("time limit; waiting for {waiting_for}")),
            ),
            RunStatus::Diverged { reason, time_s } => (
                BranchStatus::Diverged,
                Some(format!("diverged at {time_s:.2} s: {reason}")),
            ),
        };
        record.status = status;
        record.reason = reason;
        if let Some(t_impact) = impact.at_s {
            record.status = BranchStatus::TerrainImpact;
            record.reason = Some(format!("terrain impact at t = {t_impact:.2} s"));
            record.simulated_s = t_impact;
            for (_, t) in &mut record.event_times {
                *t = t.filter(|x| *x <= t_impact);
            }
        }
        record.metrics = metrics(&flight);
        record.track =
            crate::report::Track::from_flight(&flight, case.environment.plane.origin.elevation_m);
        let timed = self.constraints.resolve(|id| {
            record
                .event_times
                .iter()
                .find(|(e, _)| e == id)
                .and_then(|(_, t)| *t)
        });
        let vars: Vec<Var> = timed.iter().map(|c| c.var).collect();
        match Series::from_flight(&flight, &vars).and_then(|s| grader.grade(&s, &timed)) {
            Ok(g) => {
                record.integral = g.integral;
                record.partial = g.partial;
                record.category = match record.status {
                    BranchStatus::Diverged => None,
                    BranchStatus::TerrainImpact => Some(SafetyCategory::V),
                    _ => g.category,
                };
            }
            Err(e) => {
                record.status = BranchStatus::Failed;
                record.reason = Some(format!("grading: {e}"));
            }
        }
        if keep_flight {
            let mut buf = Vec::new();
            if flight.write_csv(&mut buf).is_ok() {
                record.flight_csv = String::from_utf8(buf).ok();
            }
        }
        record.wall_s = started.elapsed().as_secs_f64();
        record
    }
}

/// The terrain-impact check of a branch at each output sample
/// ([`is_terrain_impact`]), and the time it first saw one.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ImpactCheck {
    pub at_s: Option<f64>,
}

impl ImpactCheck {
    /// Whether the sample `o` ends the branch (the airframe meets the terrain).
    pub fn ends(&mut self, o: &crate::dynamics::model::Outputs) -> bool {
        let hit = is_terrain_impact(
            o[Var::HeightAgl as usize],
            o[Var::RadioAlt as usize],
            o[Var::Gear as usize],
        );
        if hit {
            self.at_s = Some(o[Var::Time as usize]);
        }
        hit
    }
}

/// The variables the terrain-impact check of a branch reads at each sample.
pub(crate) const IMPACT_READS: crate::vars::VarSet =
    crate::vars::VarSet::of(&[Var::Time, Var::HeightAgl, Var::RadioAlt, Var::Gear]);

/// Whether the airframe meets the terrain at a sample with CG height above the
/// terrain `height_agl_m`, lowest gear contact point height `radio_altitude_m`
/// and gear position `gear` (0 up, 1 down); the tree ends a branch at the first
/// such output sample.
///
/// The criterion (seed 000 gives none; the trees need one because Table 12
/// monitors no height): either
/// - the gear is not down and locked (`gear` ≤ [`GEAR_DOWN_LOCKED`]: no strut
///   can carry the airplane, src/dynamics/model.rs) and the lowest gear contact
///   point, taken at its extended position and with the actual attitude
///   (`radio_altitude`), is at or below the terrain. The retracted gear, belly
///   and nacelles are all above that point, so this is the moment the airframe
///   reaches the terrain to within the strut length (at most ~0.5 s early at a
///   sink rate of 2 m/s); or
/// - the centre of gravity itself is at or below the terrain (`height_agl` ≤ 0),
///   whatever the gear: the struts could not hold it.
///
/// With the gear down a wheel touches (and its strut pushes back) long before
/// the CG can reach the terrain, so a landing on the gear, however hard, is not
/// an impact: it is graded by its variables (nz, ϑ, Ḣ, …) like any flight.
/// Wing-tip or propeller strikes in a steep bank are not detected (the aircraft
/// definition has no such contact points).
pub fn is_terrain_impact(height_agl_m: f64, radio_altitude_m: f64, gear: f64) -> bool {
    height_agl_m <= 0.0 || (gear <= GEAR_DOWN_LOCKED && radio_altitude_m <= 0.0)
}

fn metrics(flight: &crate::simulate::Flight) -> Metrics {
    let col = |v: Var| flight.column(v).filter(|c| !c.is_empty());
    let fold = |c: &Option<Vec<f64>>, f: fn(f64, f64) -> f64, init: f64| {
        c.as_ref()
            .map(|c| c.iter().copied().filter(|x| x.is_finite()).fold(init, f))
            .filter(|x| x.is_finite())
    };
    let h = col(Var::HeightAgl);
    let alpha = col(Var::Alpha);
    let phi = col(Var::Phi).map(|c| c.iter().map(|x| x.abs()).collect());
    let ias = col(Var::Ias);
    let nz = col(Var::Nz);
    let tas = col(Var::Tas);
    let energy = match (&h, &tas) {
        (Some(h), Some(v)) => Some(
            h.iter()
                .zip(v)
                .map(|(h, v)| h + v * v / (2.0 * G0_M_S2))
                .collect(),
        ),
        _ => None,
    };
    let deg = |x: f64| Var::Alpha.display(x);
    let g = |x: f64| Var::Nz.display(x);
    Metrics {
        min_height_agl_m: fold(&h, f64::min, f64::INFINITY),
        max_alpha_deg: fold(&alpha, f64::max, f64::NEG_INFINITY).map(deg),
        max_abs_bank_deg: fold(&phi, f64::max, f64::NEG_INFINITY).map(deg),
        min_ias_km_h: fold(&ias, f64::min, f64::INFINITY).map(|v| Var::Ias.display(v)),
        min_nz_g: fold(&nz, f64::min, f64::INFINITY).map(g),
        max_nz_g: fold(&nz, f64::max, f64::NEG_INFINITY).map(g),
        max_energy_height_m: fold(&energy, f64::max, f64::NEG_INFINITY),
    }
}

/// What growing a tree took.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Grown {
    /// Integration steps taken: a prefix branches share counts once
    /// ([`crate::tree::share`]).
    pub steps: u64,
}

/// Grows `branches` of `run` on `pool`, handing each record to `sink` on the
/// calling thread as it is finished. The prefixes branches fly alike are flown
/// once ([`crate::tree::share`]); each record is what flying its branch alone
/// gives ([`TreeRun::run_branch`]). `limit` stops after that many branches (an
/// interruption on purpose: tests and `--limit`). If `sink` fails, the workers
/// stop taking new work and the error is returned.
pub fn grow<E: Send>(
    run: &TreeRun,
    branches: &[Branch],
    pool: &rayon::ThreadPool,
    keep_flights: bool,
    limit: Option<usize>,
    mut sink: impl FnMut(BranchRecord) -> Result<(), E>,
) -> Result<Grown, E> {
    let todo: Vec<&Branch> = branches[..limit.map_or(branches.len(), |l| l.min(branches.len()))]
        .iter()
        .collect();
    let cancel = AtomicBool::new(false);
    let steps = AtomicU64::new(0);
    std::thread::scope(|s| {
        let (tx, rx) = std::sync::mpsc::sync_channel::<BranchRecord>(64);
        let (cancel, steps, todo) = (&cancel, &steps, &todo);
        s.spawn(move || {
            let emit = move |r: BranchRecord| {
                if tx.send(r).is_err() {
                    cancel.store(true, Ordering::Relaxed);
                }
            };
            let sharing = super::share::Sharing {
                run,
                keep_flights,
                cancel,
                steps,
                emit: &emit,
            };
            pool.install(|| sharing.fly(todo));
        });
        for record in rx {
            if let Err(e) = sink(record) {
                cancel.store(true, Ordering::Relaxed);
                return Err(e);
            }
        }
        Ok(())
    })?;
    Ok(Grown {
        steps: steps.load(Ordering::Relaxed),
    })
}
