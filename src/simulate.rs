//! `recon simulate`: fly a case as written — initial condition, scheduled
//! controls and failures — and record the flight F_k (seed 000: "the recorded
//! time history of one run") at the case's output rate.
//!
//! A diverging run ends with its reason and time; the samples up to then are
//! kept and the summary says what happened.

use crate::dynamics::model::{
    Controls, FORCE_OUTPUTS, GEAR_OUTPUTS, Model, Outputs, StateVec, ix, state_from,
};
use crate::dynamics::trim::{self, Trim, TrimError};
use crate::dynamics::{Simulation, StateObserver};
use crate::pilot::LAST_STEP_ACCELERATIONS;
use crate::scenario::case::{Case, InitialCondition};
use crate::scenario::executor::{Executor, Observation};
use crate::vars::Var;
use crate::vars::VarSet;
use nalgebra::Vector3;
use serde::Serialize;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// The recorded time history of one run, SI values.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    pub vars: Vec<Var>,
    /// One row per output sample, in `vars` order.
    pub rows: Vec<Vec<f64>>,
}

impl Flight {
    /// Appends one sample: the recorded variables of `o`.
    pub fn push_sample(&mut self, o: &Outputs) {
        self.rows
            .push(self.vars.iter().map(|v| o[*v as usize]).collect());
    }

    /// The column of one variable, if recorded.
    pub fn column(&self, var: Var) -> Option<Vec<f64>> {
        let j = self.vars.iter().position(|v| *v == var)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }

    /// Writes the flight as CSV: header `name [unit]`, values in display units.
    pub fn write_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        let header: Vec<String> = self
            .vars
            .iter()
            .map(|v| format!("{} [{}]", v.name(), v.spec().unit))
            .collect();
        writeln!(out, "{}", header.join(","))?;
        let mut line = String::new();
        for row in &self.rows {
            line.clear();
            for (j, (v, x)) in self.vars.iter().zip(row).enumerate() {
                if j > 0 {
                    line.push(',');
                }
                let shown = v.display(*x);
                line.push_str(&format!("{}", round_sig(shown)));
            }
            writeln!(out, "{line}")?;
        }
        Ok(())
    }

    /// The range and last value of each recorded variable, in display units: one pass
    /// over the samples in SI, the extremes converted at the end (a unit's conversion
    /// (x − offset) / scale keeps the order of values, rounded as it is, and reverses
    /// it were its scale negative: the same numbers as converting every sample).
    pub fn variable_ranges(&self) -> Vec<VarRange> {
        let flight = self;
        let n = flight.vars.len();
        let mut min_si = vec![f64::INFINITY; n];
        let mut max_si = vec![f64::NEG_INFINITY; n];
        for row in &flight.rows {
            for ((lo, hi), &x) in min_si.iter_mut().zip(&mut max_si).zip(row) {
                // (as f64::min and f64::max do: a NaN sample is passed over)
                if x < *lo {
                    *lo = x;
                }
                if x > *hi {
                    *hi = x;
                }
            }
        }
        let last_row = flight.rows.last();
        flight
            .vars
            .iter()
            .enumerate()
            .map(|(j, v)| {
                let unit = v.unit();
                let (a, b) = (unit.from_si(min_si[j]), unit.from_si(max_si[j]));
                let (min, max) = if unit.scale >= 0.0 { (a, b) } else { (b, a) };
                VarRange {
                    name: v.name(),
                    unit: v.spec().unit,
                    min,
                    max,
                    last: last_row.map_or(f64::NAN, |r| unit.from_si(r[j])),
                }
            })
            .collect()
    }
}

/// Rounds to 10 significant digits for output (keeps CSVs readable and stable).
fn round_sig(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let digits = 10 - (x.abs().log10().floor() as i32) - 1;
    let scale = 10f64.powi(digits.clamp(-300, 300));
    (x * scale).round() / scale
}

pub use crate::scenario::executor::{Ending as RunStatus, RunLog};

/// The executor's observation of a run after a step: a variable is computed when
/// the executor first asks for it (the recorded ones at a recorded sample); the time
/// and the other variables of the state need no model evaluation (the air data only
/// when asked for), the gear loads the struts only, and the other variables of the
/// forces a full one, whose derivative the next step reuses if the pilot moved no
/// control ([`Simulation::observe_into_and_keep`]).
/// A full evaluation gives every variable of the forces (they cost little more than
/// the evaluation itself), so that it is made at most once per step. The pilot's
/// observers perceive the angular accelerations as of the last step's start
/// ([`Observation::values_perceived`], [`crate::pilot::LAST_STEP_ACCELERATIONS`]):
/// the step's own first stage, no evaluation.
struct StepObservation<'a, 'm> {
    observer: StateObserver<'a, 'm>,
    values: &'a mut Outputs,
    /// The variables `values` holds exactly.
    computed: &'a mut VarSet,
}

const TIME: VarSet = VarSet::of(&[Var::Time]);

impl Observation for StepObservation<'_, '_> {
    fn values_of(&mut self, vars: VarSet) -> &Outputs {
        let missing = vars.difference(*self.computed);
        if missing.is_empty() {
            return self.values;
        }
        if missing == TIME {
            // the state part's time is the simulation's
            self.values[Var::Time as usize] = self.observer.time_s();
            *self.computed = self.computed.union(TIME);
            return self.values;
        }
        if !missing.difference(GEAR_OUTPUTS).intersects(FORCE_OUTPUTS) {
            // from the state (and the struts) without an evaluation of the model: those
            // computed already again, with the same bits; the other variables of the
            // forces left as they are
            let mut ask = self.computed.union(missing).difference(FORCE_OUTPUTS);
            if missing.intersects(GEAR_OUTPUTS) {
                ask = ask.union(GEAR_OUTPUTS);
            }
            self.observer.observe_state_into(ask, self.values);
            *self.computed = self.computed.union(ask);
            return self.values;
        }
        let ask = observation_of(self.computed.union(missing));
        self.observer.observe_into_and_keep(
            // the variables of the forces computed already stay as they are
            if missing.intersects(FORCE_OUTPUTS) {
                ask
            } else {
                ask.difference(FORCE_OUTPUTS)
            },
            self.values,
        );
        *self.computed = ask;
        self.values
    }

    fn values(&self) -> &Outputs {
        self.values
    }

    fn values_perceived(&mut self, vars: VarSet) -> &Outputs {
        let Some(k) = self.observer.last_step_derivative() else {
            return self.values_of(vars.union(LAST_STEP_ACCELERATIONS));
        };
        let (p_dot, q_dot, r_dot) = (k[ix::RATES], k[ix::RATES + 1], k[ix::RATES + 2]);
        self.values_of(vars);
        self.values[Var::PDot as usize] = p_dot;
        self.values[Var::QDot as usize] = q_dot;
        self.values[Var::RDot as usize] = r_dot;
        // (not this point's: computed anew when asked for)
        *self.computed = self.computed.difference(LAST_STEP_ACCELERATIONS);
        self.values
    }
}

/// What an observation of `vars` computes: those, and all the variables of the forces
/// if it needs the full evaluation for one of them, or all the gear loads' if those
/// are the only ones of the forces it needs ([`GEAR_OUTPUTS`], the struts alone).
fn observation_of(vars: VarSet) -> VarSet {
    if vars.difference(GEAR_OUTPUTS).intersects(FORCE_OUTPUTS) {
        vars.union(FORCE_OUTPUTS)
    } else if vars.intersects(GEAR_OUTPUTS) {
        vars.union(GEAR_OUTPUTS)
    } else {
        vars
    }
}

/// The recording of a flight at the case's output rate, the one way every run records
/// (the bare dynamics of `benches/scenario.rs` too): the variables a sample computes and
/// the steps it is taken at. A sample after a step is an observation of the state just
/// reached with the controls that flew the step ([`Simulation::observe_into_and_keep`]:
/// the next step's first stage reuses it when its controls are the same).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sampler {
    /// The recorded variables and those an `end` check reads, with what computing
    /// them computes anyway ([`observation_of`]).
    vars: VarSet,
    geodetic: bool,
    /// Integration steps between samples.
    every: u64,
}

impl Sampler {
    /// The sampling of `case`'s flight; `end_reads`: what an `end` check reads besides.
    pub fn new(case: &Case, end_reads: VarSet) -> Sampler {
        let vars = observation_of(
            case.outputs
                .iter()
                .copied()
                .collect::<VarSet>()
                .union(end_reads),
        );
        Sampler {
            vars,
            geodetic: vars.intersects(VarSet::of(&[Var::Latitude, Var::Longitude])),
            every: ((1.0 / (case.output_rate_hz * case.dt_s)).round() as u64).max(1),
        }
    }

    /// The variables a sample computes exactly.
    pub fn vars(&self) -> VarSet {
        self.vars
    }

    /// Whether a sample is taken after step `step` (the first sample is the initial
    /// state's, before step 1).
    pub fn due(&self, step: u64) -> bool {
        step.is_multiple_of(self.every)
    }

    /// An empty flight of `case`'s recorded variables, with room for `steps` steps' samples.
    pub fn flight(&self, case: &Case, steps: u64) -> Flight {
        Flight {
            vars: case.outputs.clone(),
            rows: Vec::with_capacity((steps / self.every + 1) as usize),
        }
    }

    /// Takes a sample of `sim` now into `flight`; `values` holds the variables of
    /// [`Sampler::vars`] afterwards.
    pub fn sample(&self, sim: &mut Simulation<'_>, values: &mut Outputs, flight: &mut Flight) {
        sim.observe_into_and_keep(self.vars, values);
        if self.geodetic {
            sim.model.add_geodetic(&sim.state, values);
        }
        flight.push_sample(values);
    }
}

/// The initial condition as solved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InitialSummary {
    pub mode: String,
    pub alpha_deg: f64,
    pub beta_deg: f64,
    pub theta_deg: f64,
    pub tas_kt: f64,
    pub elevator_deg: f64,
    pub aileron_deg: f64,
    pub rudder_deg: f64,
    pub throttle_pct: Vec<f64>,
    pub trim_residual: f64,
    pub trim_iterations: usize,
}

/// Range of one recorded variable (display units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VarRange {
    pub name: &'static str,
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub last: f64,
}

/// The JSON summary of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    pub tool: String,
    pub case: String,
    pub aircraft: String,
    pub mass_kg: f64,
    pub cg_x_m: f64,
    #[serde(flatten)]
    pub status: RunStatus,
    pub simulated_s: f64,
    pub steps: u64,
    pub dt_s: f64,
    pub integrator: crate::dynamics::Integrator,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    pub initial: InitialSummary,
    /// First recognition time of each scenario event (null: not recognised).
    pub event_times: Vec<(String, Option<f64>)>,
    pub variables: Vec<VarRange>,
}

/// Why a case could not be started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("initial condition: {0}")]
    Trim(#[from] TrimError),
}

/// The model a case flies (with its scenario's W processes as gated wind components).
pub fn model_of(case: &Case) -> Model {
    let mass = case.aircraft.mass_properties(case.fuel_fraction);
    let mut env = case.environment.clone();
    env.wind
        .components
        .extend(case.scenario.wind_components.iter().cloned());
    let mut model = Model::new(case.aircraft.clone(), mass, env);
    model.tuning = case.tuning;
    model
}

/// The state of an airborne aircraft at `pos_ned_m` with this air data (TAS,
/// α, β), attitude (φ, θ, ψ) and body rates, in the model's wind at t = 0.
#[allow(clippy::too_many_arguments)]
pub fn state_from_air_data(
    model: &Model,
    pos_ned_m: &Vector3<f64>,
    tas_m_s: f64,
    alpha_rad: f64,
    beta_rad: f64,
    euler_rad: (f64, f64, f64),
    rates_rad_s: &Vector3<f64>,
    spool: [f64; crate::aircraft::MAX_ENGINES],
) -> StateVec {
    let (phi, theta, psi) = euler_rad;
    let r_nb = crate::dynamics::model::ned_from_body(&crate::dynamics::model::quat_from_euler(
        phi, theta, psi,
    ));
    let wind = model.env.wind.sample(0.0, pos_ned_m).velocity_ned;
    let vel_air = Vector3::new(
        alpha_rad.cos() * beta_rad.cos(),
        beta_rad.sin(),
        alpha_rad.sin() * beta_rad.cos(),
    ) * tas_m_s;
    let mut x = state_from(
        *pos_ned_m,
        vel_air + r_nb.transpose() * wind,
        euler_rad,
        *rates_rad_s,
        spool,
    );
    // a state on the runway starts with the struts at rest on their tyres (gear down)
    model.settle_strokes(&mut x, 1.0);
    x
}

/// Solves the case's initial condition: state, controls, and a summary.
pub fn initial_state(
    case: &Case,
    model: &Model,
) -> Result<(StateVec, Controls, InitialSummary), SimError> {
    let (mode, t): (&str, Trim) = match &case.initial {
        InitialCondition::Trim(req) => ("trim", trim::trim_airborne(model, req)?),
        InitialCondition::Ground {
            heading_rad,
            controls,
        } => (
            "ground",
            trim::trim_on_ground(model, *heading_rad, controls)?,
        ),
        InitialCondition::State {
            request,
            pitch_rad,
            alpha_rad,
            beta_rad,
            rates_rad_s,
        } => {
            let air = model.env.atmosphere.at(request.altitude_msl_m);
            let tas = match request.airspeed {
                trim::Airspeed::Tas(v) => v,
                trim::Airspeed::Cas(v) => crate::dynamics::atmosphere::tas_from_cas(v, &air),
            };
            let pos = Vector3::new(
                request.north_m,
                request.east_m,
                model.env.plane.origin.elevation_m - request.altitude_msl_m,
            );
            let euler = (request.bank_rad, *pitch_rad, request.heading_rad);
            let c = request.config;
            let spool = crate::dynamics::model::steady_spool(&c, model.n_engines());
            let x = state_from_air_data(
                model,
                &pos,
                tas,
                *alpha_rad,
                *beta_rad,
                euler,
                rates_rad_s,
                spool,
            );
            let t = Trim {
                state: x,
                controls: c,
                alpha_rad: *alpha_rad,
                beta_rad: *beta_rad,
                theta_rad: *pitch_rad,
                phi_rad: request.bank_rad,
                gamma_rad: *pitch_rad - *alpha_rad,
                tas_m_s: tas,
                residual: f64::NAN,
                iterations: 0,
            };
            ("state", t)
        }
    };
    let c = &t.controls;
    let summary = InitialSummary {
        mode: mode.to_string(),
        alpha_deg: t.alpha_rad.to_degrees(),
        beta_deg: t.beta_rad.to_degrees(),
        theta_deg: t.theta_rad.to_degrees(),
        tas_kt: crate::units::to_kt(t.tas_m_s),
        elevator_deg: c.elevator.to_degrees(),
        aileron_deg: c.aileron.to_degrees(),
        rudder_deg: c.rudder.to_degrees(),
        throttle_pct: c.throttle[..model.n_engines()]
            .iter()
            .map(|x| x * 100.0)
            .collect(),
        trim_residual: if t.residual.is_finite() {
            t.residual
        } else {
            0.0
        },
        trim_iterations: t.iterations,
    };
    Ok((t.state, t.controls, summary))
}

/// Runs a case to its stop event, its duration, or divergence.
pub fn run(case: &Case) -> Result<(Flight, RunSummary, RunLog), SimError> {
    run_until(case, VarSet::EMPTY, |_| false)
}

/// [`run`], ending early after the first recorded sample for which `end`
/// returns true (e.g. a tree branch's terrain impact); the summary's status is
/// then what the scenario had reached at that time. `end` reads the variables
/// `end_reads` and the recorded ones (the others are NaN).
pub fn run_until(
    case: &Case,
    end_reads: VarSet,
    mut end: impl FnMut(&Outputs) -> bool,
) -> Result<(Flight, RunSummary, RunLog), SimError> {
    let model = model_of(case);
    let mut run = FlightRun::start(case, &model, end_reads, &mut |_| false)?;
    run.advance(u64::MAX, &mut end, &mut |_| false);
    Ok(run.finish(case))
}

/// Why [`FlightRun::advance`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Advance {
    /// The run has ended: its stop event, its duration, a divergence, or `end`.
    Ended,
    /// The steps asked for were taken; the run goes on.
    Paused,
    /// `watch` returned true after the executor's command of step `step`. That
    /// step was not taken, and the run is spent: it is not to be advanced again
    /// (a copy made before the step is).
    Watched { step: u64 },
}

/// A flight in progress: the simulation, the scenario executor, the flight
/// recorded so far, and the loop's own state, so that a run can be paused,
/// copied, and continued under another scenario of the same structure
/// ([`FlightRun::with_scenario`]: how a situational tree shares the prefix its
/// branches fly alike, `crate::tree::share`).
///
/// The order of work in one step: the schedule's command, the failures due, the
/// executor's command (events, processes, pilot), the integration step, virtual
/// freezing, and at each output sample the recording and the `end` check.
pub struct FlightRun<'m, 's> {
    model: &'m Model,
    sim: Simulation<'m>,
    executor: Executor<'s>,
    schedule: crate::scenario::schedule::ResolvedSchedule,
    failures: Vec<(usize, f64)>,
    u0: Controls,
    initial: InitialSummary,
    flight: Flight,
    /// Samples recorded before a checkpoint that it does not hold.
    samples_missing: usize,
    /// The command issued last and the one being made, in turn (written in place: the
    /// one being made starts from the one made two steps before, see `advance`).
    commands: [Controls; 2],
    last: usize,
    /// What `values` holds exactly: the recorded variables (and what `end` reads)
    /// at a recorded sample, and what the executor asked for.
    computed: VarSet,
    values: Outputs,
    sampler: Sampler,
    n_steps: u64,
    /// Steps taken.
    step: u64,
    diverged: Option<crate::dynamics::Divergence>,
    ended: bool,
    started: Instant,
}

impl<'m, 's> FlightRun<'m, 's> {
    /// Solves the initial condition of `case` (flown by `model`, [`model_of`]) and
    /// records the first sample. `end_reads`: the variables an `end` check passed
    /// to [`FlightRun::advance`] reads. With a given initial state the executor's
    /// command at t = 0 sets the controls; `watch` sees its executor afterwards
    /// (what it returns is for the caller to keep).
    pub fn start(
        case: &'s Case,
        model: &'m Model,
        end_reads: VarSet,
        watch: &mut impl FnMut(&Executor<'_>) -> bool,
    ) -> Result<FlightRun<'m, 's>, SimError> {
        let (x0, u0, initial) = initial_state(case, model)?;
        let started = Instant::now();
        let mut sim = Simulation::new(model, x0, u0, case.dt_s).with_integrator(case.integrator);
        let schedule = case.schedule.resolve(&u0);
        let executor = Executor::new(&case.scenario, case.dt_s);
        let sampler = Sampler::new(case, end_reads);
        let n_steps = (case.duration_s / case.dt_s).round() as u64;
        let mut flight = sampler.flight(case, n_steps);
        if matches!(case.initial, InitialCondition::State { .. }) {
            // a given state: the controls stand where the scenario commands them at
            // t = 0 (e.g. a reconstruction's recorded controls), engines spooled to them
            let mut probe = executor.clone();
            let mut first = schedule.command(0.0, &u0);
            probe.command(
                0.0,
                &mut sim.outputs(),
                &sim.state,
                &mut first,
                &sim.controls,
                model,
            );
            watch(&probe);
            let spool = crate::dynamics::model::steady_spool(&first, model.n_engines());
            for (k, s) in spool.iter().enumerate() {
                sim.state[crate::dynamics::model::ix::SPOOL + k] = *s;
            }
            sim = Simulation::new(model, sim.state, first, case.dt_s)
                .with_integrator(case.integrator);
        }
        let values = sim.outputs();
        flight.push_sample(&values);
        let commands = [sim.controls; 2];
        Ok(FlightRun {
            model,
            sim,
            executor,
            schedule,
            failures: case.failures.clone(),
            u0,
            initial,
            flight,
            samples_missing: 0,
            commands,
            last: 0,
            computed: VarSet::ALL,
            values,
            sampler,
            n_steps,
            step: 0,
            diverged: None,
            ended: false,
            started,
        })
    }

    /// This run, continued under `scenario`: the same state, and the executor's run
    /// state (events, processes, pilot) carried over. `scenario` must be the
    /// run's own with other attribute values only (a tree branch's factor values:
    /// the same events and processes, in the same order).
    pub fn with_scenario<'t>(
        &self,
        scenario: &'t crate::scenario::graph::Scenario,
    ) -> FlightRun<'m, 't> {
        self.copy_with(
            self.executor.with_scenario(scenario),
            self.flight.clone(),
            self.samples_missing,
        )
    }

    /// A copy without the samples recorded so far: a checkpoint, cheap to make
    /// often. Before it is advanced, [`FlightRun::restore_samples`] gives it back
    /// its samples from the run it was copied from.
    pub fn checkpoint(&self) -> FlightRun<'m, 's> {
        let flight = Flight {
            vars: self.flight.vars.clone(),
            rows: Vec::new(),
        };
        self.copy_with(self.executor.clone(), flight, self.flight.rows.len())
    }

    /// Gives a checkpoint of `later` back the samples it was made without
    /// (`later` is the run it was copied from, advanced since, and spent).
    pub fn restore_samples(&mut self, later: FlightRun<'_, '_>) {
        let mut rows = later.flight.rows;
        rows.truncate(self.samples_missing);
        self.flight.rows = rows;
        self.samples_missing = 0;
    }

    /// This run with `executor` and `flight` (its samples, `samples_missing` of
    /// them left out).
    fn copy_with<'t>(
        &self,
        executor: Executor<'t>,
        flight: Flight,
        samples_missing: usize,
    ) -> FlightRun<'m, 't> {
        FlightRun {
            model: self.model,
            sim: self.sim.clone(),
            executor,
            schedule: self.schedule.clone(),
            failures: self.failures.clone(),
            u0: self.u0,
            initial: self.initial.clone(),
            flight,
            samples_missing,
            commands: self.commands,
            last: self.last,
            computed: self.computed,
            values: self.values,
            sampler: self.sampler,
            n_steps: self.n_steps,
            step: self.step,
            diverged: self.diverged.clone(),
            ended: self.ended,
            started: Instant::now(),
        }
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// The simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.sim.time_s
    }

    /// Whether the run has ended.
    pub fn has_ended(&self) -> bool {
        self.ended
    }

    /// The scenario executor (its run state: which events have been recognised,
    /// which processes have started).
    pub fn executor(&self) -> &Executor<'s> {
        &self.executor
    }

    /// Takes up to `steps` more integration steps (`u64::MAX`: to the end).
    /// `end` is checked at each output sample (see [`run_until`]); `watch` sees the
    /// executor after each of its commands and, by returning true, stops the run
    /// before that step is taken ([`Advance::Watched`]).
    pub fn advance(
        &mut self,
        steps: u64,
        end: &mut impl FnMut(&Outputs) -> bool,
        watch: &mut impl FnMut(&Executor<'s>) -> bool,
    ) -> Advance {
        let until = self.step.saturating_add(steps).min(self.n_steps);
        let model = self.model;
        while !self.ended && self.step < until {
            let step = self.step + 1;
            let t = self.sim.time_s;
            let (first, second) = self.commands.split_at_mut(1);
            let (previous, command) = if self.last == 0 {
                (&first[0], &mut second[0])
            } else {
                (&second[0], &mut first[0])
            };
            self.last = 1 - self.last;
            if self.step < 2 {
                // each of the two commands starts from the initial controls once
                *command = self.u0;
            } else {
                // and then stands as it was made two steps before: what the schedule, the
                // failures and the executor write, they write at every step from their first
                // (the scheduled segments begun, the engines failed, the controls of the
                // processes that have opened only grow), the rest stays the initial
                // controls; the rudder, which the yaw damper adds to, starts again from its
                // initial value
                command.rudder = self.u0.rudder;
            }
            self.schedule.set_controls(t, command);
            for (engine, at) in &self.failures {
                if t >= *at {
                    command.engine_running[*engine] = false;
                }
            }
            let (state, observer) = self.sim.state_and_observer();
            let mut observation = StepObservation {
                observer,
                values: &mut self.values,
                computed: &mut self.computed,
            };
            self.executor
                .command(t, &mut observation, state, command, previous, model);
            if watch(&self.executor) {
                self.ended = true;
                return Advance::Watched { step };
            }
            if self.executor.stopped().is_some() {
                if step > 1 && !self.sampler.due(step - 1) {
                    self.flight.push_sample(&self.sim.outputs());
                }
                self.ended = true;
                break;
            }
            if let Err(e) = self.sim.step(command) {
                self.values = self.sim.outputs();
                self.flight.push_sample(&self.values);
                self.diverged = Some(e);
                self.ended = true;
                break;
            }
            self.step = step;
            self.executor.freeze_states(&mut self.sim);
            // (what is not computed is stale: the executor reads only what it asks for)
            if self.sampler.due(step) {
                self.sampler
                    .sample(&mut self.sim, &mut self.values, &mut self.flight);
                self.computed = self.sampler.vars();
                if end(&self.values) {
                    self.ended = true;
                    break;
                }
            } else {
                // between samples, what the executor asks for
                self.computed = VarSet::EMPTY;
            }
        }
        if self.step >= self.n_steps {
            self.ended = true;
        }
        if self.ended {
            Advance::Ended
        } else {
            Advance::Paused
        }
    }

    /// The flight, its summary and the scenario log (`case`: the run's own, for
    /// the summary's names).
    pub fn finish(self, case: &Case) -> (Flight, RunSummary, RunLog) {
        let wall = self.started.elapsed().as_secs_f64();
        let simulated = self.sim.time_s;
        let status = self.executor.ending(simulated, self.diverged.as_ref());
        let flight = self.flight;
        let variables = flight.variable_ranges();
        let summary = RunSummary {
            tool: format!("recon {}", env!("CARGO_PKG_VERSION")),
            case: case.name.clone(),
            aircraft: case.aircraft.name.clone(),
            mass_kg: self.model.mass.mass_kg,
            cg_x_m: self.model.mass.cg_m.x,
            status,
            simulated_s: simulated,
            steps: self.sim.steps(),
            dt_s: case.dt_s,
            integrator: case.integrator,
            wall_time_s: wall,
            real_time_factor: if wall > 0.0 {
                simulated / wall
            } else {
                f64::INFINITY
            },
            initial: self.initial,
            event_times: self.executor.event_times(),
            variables,
        };
        (flight, summary, self.executor.log)
    }
}

/// Writes `flight.csv`, `events.csv`, `processes.csv` and `summary.json` into `dir`.
pub fn write_outputs(
    dir: &Path,
    flight: &Flight,
    summary: &RunSummary,
    log: &RunLog,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut csv = std::io::BufWriter::new(std::fs::File::create(dir.join("flight.csv"))?);
    flight.write_csv(&mut csv)?;
    csv.flush()?;
    let mut ev = std::io::BufWriter::new(std::fs::File::create(dir.join("events.csv"))?);
    writeln!(ev, "time [s],event,name,memorized")?;
    for r in &log.events {
        let mem: Vec<String> = r
            .memorized
            .iter()
            .map(|(v, x)| {
                format!(
                    "{}={} {}",
                    v.name(),
                    round_sig(v.display(*x)),
                    v.spec().unit
                )
            })
            .collect();
        writeln!(
            ev,
            "{},{},\"{}\",\"{}\"",
            round_sig(r.time_s),
            r.event,
            r.name.replace('"', "'"),
            mem.join("; ")
        )?;
    }
    ev.flush()?;
    let mut pr = std::io::BufWriter::new(std::fs::File::create(dir.join("processes.csv"))?);
    writeln!(pr, "time [s],process,kind,from,to,reason")?;
    for p in &log.processes {
        writeln!(
            pr,
            "{},{},{},{:?},{:?},\"{}\"",
            round_sig(p.time_s),
            p.process,
            p.kind,
            p.from,
            p.to,
            p.reason.replace('"', "'")
        )?;
    }
    pr.flush()?;
    let json = serde_json::to_string_pretty(summary).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("summary.json"), json + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::integrator::Integrator;
    use crate::dynamics::model::N_VARS;
    use rand::{RngExt, SeedableRng};

    /// The ranges of the summary are those of every sample converted, bit for bit,
    /// NaN samples passed over (the conversion of each sample was the reference).
    #[test]
    fn variable_ranges_are_those_of_the_converted_samples() {
        let vars = vec![
            Var::Time,
            Var::AltMsl,
            Var::Ias,
            Var::Theta,
            Var::Temperature,
        ];
        let mut rng = rand::rngs::StdRng::seed_from_u64(12);
        let rows: Vec<Vec<f64>> = (0..500)
            .map(|_| {
                vars.iter()
                    .map(|_| {
                        if rng.random_bool(0.05) {
                            f64::NAN
                        } else {
                            rng.random_range(-1e4..1e4)
                        }
                    })
                    .collect()
            })
            .collect();
        let flight = Flight { vars, rows };
        let ranges = flight.variable_ranges();
        for (j, (v, r)) in flight.vars.iter().zip(&ranges).enumerate() {
            let unit = v.unit();
            let col = flight.rows.iter().map(|row| unit.from_si(row[j]));
            let min = col.clone().fold(f64::INFINITY, f64::min);
            let max = col.fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(
                (r.min.to_bits(), r.max.to_bits()),
                (min.to_bits(), max.to_bits()),
                "{}",
                v.name()
            );
            assert_eq!(
                r.last.to_bits(),
                unit.from_si(flight.rows[499][j]).to_bits()
            );
        }
    }

    /// The observers' angular accelerations are those of the last step's start: the
    /// model's derivative at the state and time the step started from, with the
    /// controls that flew it (the reference: that evaluation made here), not this
    /// point's; before any step, this point's; and an observation asked for after
    /// them gives this point's again.
    #[test]
    fn observers_perceive_the_angular_accelerations_of_the_last_step_start() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/commuter-doublet/case.toml");
        let case = Case::load(&path).expect("loads");
        let model = model_of(&case);
        let (x0, u0, _) = initial_state(&case, &model).expect("trims");
        let accelerations = |o: &Outputs| {
            [
                o[Var::PDot as usize],
                o[Var::QDot as usize],
                o[Var::RDot as usize],
            ]
        };
        let perceived = |sim: &mut Simulation<'_>, vars: VarSet| {
            let (mut values, mut computed) = ([f64::NAN; N_VARS], VarSet::EMPTY);
            let (_, observer) = sim.state_and_observer();
            let mut observation = StepObservation {
                observer,
                values: &mut values,
                computed: &mut computed,
            };
            let seen = accelerations(observation.values_perceived(vars));
            let after = accelerations(observation.values_of(LAST_STEP_ACCELERATIONS));
            (seen, after)
        };
        let here = |sim: &Simulation<'_>| accelerations(&sim.observe());
        for integrator in [Integrator::Ab2, Integrator::Heun, Integrator::Rk4] {
            let mut sim = Simulation::new(&model, x0, u0, case.dt_s).with_integrator(integrator);
            // before the first step
            let (seen, after) = perceived(&mut sim, VarSet::EMPTY);
            assert_eq!(seen, here(&sim));
            assert_eq!(after, here(&sim));
            // a step with the elevator moving: a pitch acceleration that changes over it
            for _ in 0..5 {
                sim.step(&u0).expect("steps");
            }
            let mut pull = u0;
            pull.elevator -= 0.05;
            let (t, x) = (sim.time_s, sim.state);
            sim.step(&pull).expect("steps");
            let reference = model.derivatives(t, &x, &sim.controls, None, None);
            let last_start = [
                reference[ix::RATES],
                reference[ix::RATES + 1],
                reference[ix::RATES + 2],
            ];
            let (seen, after) = perceived(&mut sim, VarSet::of(&[Var::Q]));
            assert_eq!(seen, last_start);
            assert_eq!(after, here(&sim));
            // (one step apart, with the elevator moving: not the same)
            assert!(
                (seen[1] - after[1]).abs() > 1e-4,
                "{integrator:?}: q dot {} rad/s2 at the step's start, {} at its end",
                seen[1],
                after[1]
            );
        }
    }
}
