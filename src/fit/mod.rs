//! Reconstruction (seed 001, analysis steps 3–8): `recon fit case.toml`
//! identifies the unknown wind (a W process of piecewise-linear nodes in time)
//! and tunes the model (coefficient increments, thrust factor, sensor biases)
//! so that the simulated traces match the recorded ones.
//!
//! The recorded controls drive the model (H processes of the recorded
//! elevator, ailerons, rudder, power levers, flaps, gear); the compared
//! channels give the residuals (recorded − simulated at the recorded sample
//! times, each divided by its channel's accuracy σ); wind smoothness (node to
//! node differences / σ_smooth) and weak priors on the tuning parameters
//! regularise the problem. The inverse problem is solved with argmin by a
//! bounded Levenberg–Marquardt step ([`lm`]) on a finite-difference Jacobian
//! whose columns run in parallel (rayon). Causality is exploited: a wind node
//! cannot change the flight before the node preceding it, so its column is
//! simulated from a checkpoint of the nominal run there.

pub mod actuator;
pub mod first_stage;
pub mod kinematic;
pub mod lm;

use crate::aircraft::{RateClass, Table};
use crate::dynamics::atmosphere;
use crate::dynamics::model::{Controls, Model, Outputs, StateVec, ix, ned_from_body, steady_spool};
use crate::dynamics::wind::{Microburst, ProfileArgument, WindComponent, WindField};
use crate::dynamics::{Simulation, StepHistory};
use crate::files::{FileError, nan_if_null, nan_rows_if_null, nans_if_null};
use crate::recording::{RecorderMap, Recording};
use crate::scenario::Case;
use crate::scenario::schedule::ControlId;
use crate::units::{self, Dimension};
use crate::vars::Var;
use argmin::core::{Error as ArgminError, Executor, Jacobian, Operator, State};
use nalgebra::{DMatrix, DVector, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `[recording]` of a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingDef {
    /// The recording, relative to the case file.
    pub file: String,
    /// The recorder map, relative to the case file.
    pub recorder: String,
    /// The window [t0, t1] in the recording's time base; case time 0 is t0.
    pub window_s: [f64; 2],
}

/// A compared channel and its accuracy.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareDef {
    pub channel: Var,
    /// σ with unit ("2 ft", "1 kt").
    pub sigma: String,
}

/// A recorded attitude as the goal of a perceptual-motor loop (the silicon
/// pilot's observer with an H-process goal, seed 001 frames (10) and (17)):
/// the control gets, on top of its recorded (or configured, trimmed) value,
/// Δu = gain·e + rate_gain·(ω − ẋ_rec) + integral_gain·∫e dt, with e = x − x_rec(t),
/// ω the body rate about the channel's axis (p for phi, q for theta, r for
/// psi) and ẋ_rec the recorded attitude's rate (zero with `track_rate = false`,
/// the default for a control the loop alone moves). Open-loop roll and heading integrate every small error of a recorded
/// surface position; the loop holds the flight on the recorded attitude as the
/// pilot did. The integral term is the seed pilot's rate command (control
/// moved at a rate proportional to the error): with no recorded elevator (a
/// legacy record), it finds the elevator that flies the recorded pitch.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalDef {
    /// phi, theta or psi.
    pub channel: Var,
    /// The control the loop moves (aileron, elevator, rudder).
    pub control: String,
    /// Control per unit error (rad/rad; sign as in the scenario observers).
    pub gain: f64,
    /// Control per unit body rate (rad per rad/s).
    #[serde(default)]
    pub rate_gain: f64,
    /// Control rate per unit error (rad/s per rad).
    #[serde(default)]
    pub integral_gain: f64,
    /// The rate term acts on ω − ẋ_rec (ẋ_rec the slope of the recorded attitude
    /// between its samples) instead of ω: the loop follows a manoeuvre without lag.
    /// Default: on when the control has a history (recorded in `drive`, or in
    /// `schedule`), off when the loop alone moves it. On top of a recorded surface
    /// the loop must vanish on the recorded flight; damping ω itself would oppose
    /// every roll the pilot made with that surface (the engine-out twin: ±1.5° of
    /// aileron in its first seconds, and an initial sideslip 6.6σ off the truth).
    #[serde(default)]
    pub track_rate: Option<bool>,
}

/// A validated goal loop.
#[derive(Debug, Clone)]
pub struct Goal {
    pub var: Var,
    pub control: ControlId,
    pub gain: f64,
    pub rate_gain: f64,
    pub integral_gain: f64,
    pub track_rate: bool,
    /// The recorded attitude (case time, SI).
    pub times: Vec<f64>,
    pub values: Vec<f64>,
}

/// A control history the record lacks, from other evidence (the CVR's call-outs,
/// the procedure, the type's actuation times): piecewise linear in case time,
/// held before the first and after the last point. It drives the model like a
/// recorded control.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleDef {
    /// The control (gear, flap, elevator, …, as in `drive`).
    pub control: String,
    /// Case time of each point, s.
    pub time_s: Vec<f64>,
    pub values: Vec<f64>,
    /// Unit of `values` ("1", "deg", "%").
    #[serde(default = "default_unit")]
    pub unit: String,
}

fn default_unit() -> String {
    "1".into()
}

/// The wind unknowns.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindDef {
    /// Which NED components are unknown ("north", "east", "down").
    pub axes: Vec<String>,
    pub node_spacing_s: f64,
    /// σ of the node-to-node change ("1 m/s"): the smoothness regularisation.
    #[serde(default = "default_smooth")]
    pub smoothness: String,
    /// First guess: "kinematic" (the wind triangle where observable) or "zero".
    #[serde(default = "default_guess")]
    pub initial: String,
    /// "frozen" (default: a steady field flown through, its along-path gradient
    /// rotates the air mass) or "time" (uniform in space, varying in time).
    #[serde(default = "default_field")]
    pub field: WindFieldKind,
    /// σ of the first node about its first guess ("1 m/s"), e.g. a reported wind
    /// or still air at the window start. Air data alone cannot see a steady
    /// wind (it moves the whole flight, not the air-relative one): without ground
    /// speed and track, the wind's level needs this anchor. Default: none.
    #[serde(default)]
    pub anchor: Option<String>,
    /// A downburst hypothesis (the Oseguera–Bowles field of the scenario's
    /// `microburst = {…}`), flown through on top of the wind nodes: its values
    /// are the first guess, and the `microburst_*` parameters of `tune` make them
    /// unknown. The nodes alone meet the wind the flight met, but only along the
    /// path; a whole field also gives the air-mass rotation across it (roll
    /// from ∂w/∂y, pitch from the outflow's vertical shear).
    #[serde(default)]
    pub microburst: Option<crate::scenario::case::MicroburstDef>,
}

fn default_smooth() -> String {
    "2 m/s".into()
}
fn default_guess() -> String {
    "kinematic".into()
}

/// A tuning parameter.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneDef {
    /// delta_cl, delta_cd, delta_cm, delta_c_roll, delta_c_yaw, thrust_factor, alpha_bias (deg),
    /// altitude_bias (ft), nz_bias, nx_bias (g); initial-state corrections initial_alpha, initial_beta (deg),
    /// initial_tas (kt), initial_altitude (ft), initial_theta, initial_phi, initial_psi (deg),
    /// initial_p, initial_q, initial_r (deg/s); microburst_north, microburst_east,
    /// microburst_radius, microburst_outflow_depth, microburst_boundary_layer (m),
    /// microburst_peak_outflow (m/s) with `[fit.wind] microburst`.
    pub parameter: String,
    pub bounds: [f64; 2],
    #[serde(default)]
    pub initial: Option<f64>,
}

/// `[fit]` of a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitDef {
    /// Recorded controls that drive the model (elevator, aileron, rudder, throttle_1, throttle_2, flap, gear).
    pub drive: Vec<String>,
    pub compare: Vec<CompareDef>,
    /// Controls the record lacks, scheduled from other evidence.
    #[serde(default)]
    pub schedule: Vec<ScheduleDef>,
    /// Recorded attitudes the silicon pilot tracks (seed 001: H processes as observer goals).
    #[serde(default)]
    pub goal: Vec<GoalDef>,
    pub wind: WindDef,
    #[serde(default)]
    pub tune: Vec<TuneDef>,
    #[serde(default = "default_iters")]
    pub max_iterations: u64,
    /// Integration step of the fit's simulations, s.
    #[serde(default = "default_dt")]
    pub dt_s: f64,
}

fn default_iters() -> u64 {
    12
}
fn default_dt() -> f64 {
    0.02
}

/// The case sections the fit reads.
#[derive(Debug, Clone, Deserialize)]
struct FitCaseFile {
    recording: Option<RecordingDef>,
    fit: Option<FitDef>,
}

/// A tuning parameter, validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TuneParam {
    DeltaCl,
    DeltaCd,
    DeltaCm,
    DeltaCRoll,
    DeltaCYaw,
    ThrustFactor,
    AlphaBias,
    AltitudeBias,
    /// Accelerometer biases (normal, longitudinal), g.
    NzBias,
    NxBias,
    /// Corrections to the initial state taken from the record at the window start.
    InitialAlpha,
    InitialBeta,
    InitialTas,
    /// Corrections to the recorded altitude (ft) and attitude (deg) at the window
    /// start: one noisy sample would otherwise offset the whole flight, and the
    /// model terms (drag, thrust) would absorb it.
    InitialAltitude,
    InitialTheta,
    InitialPhi,
    InitialPsi,
    InitialP,
    InitialQ,
    InitialR,
    /// The downburst hypothesis of `[fit.wind] microburst`: shaft axis north and
    /// east of the case origin, radius, outflow depth z*, boundary layer ε (m)
    /// and peak outflow (m/s).
    MicroburstNorth,
    MicroburstEast,
    MicroburstRadius,
    MicroburstOutflowDepth,
    MicroburstBoundaryLayer,
    MicroburstPeakOutflow,
}

/// How the identified wind varies: in time, uniform in space (`Time`), or as a
/// steady field the aircraft flies through (`Frozen`, Taylor's hypothesis: the
/// air-mass rotation of the along-path gradient acts on the aircraft).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WindFieldKind {
    Time,
    Frozen,
}

impl WindFieldKind {
    pub fn argument(self) -> ProfileArgument {
        match self {
            WindFieldKind::Time => ProfileArgument::Time,
            WindFieldKind::Frozen => ProfileArgument::PathTime,
        }
    }
}

fn default_field() -> WindFieldKind {
    WindFieldKind::Frozen
}

impl TuneParam {
    fn parse(s: &str) -> Option<(TuneParam, f64)> {
        Some(match s {
            "delta_cl" => (TuneParam::DeltaCl, 1.0),
            "delta_cd" => (TuneParam::DeltaCd, 1.0),
            "delta_cm" => (TuneParam::DeltaCm, 1.0),
            "delta_c_roll" => (TuneParam::DeltaCRoll, 1.0),
            "delta_c_yaw" => (TuneParam::DeltaCYaw, 1.0),
            "thrust_factor" => (TuneParam::ThrustFactor, 1.0),
            "alpha_bias" => (TuneParam::AlphaBias, std::f64::consts::PI / 180.0),
            "altitude_bias" => (TuneParam::AltitudeBias, 0.3048),
            "nz_bias" => (TuneParam::NzBias, units::G0_M_S2),
            "nx_bias" => (TuneParam::NxBias, units::G0_M_S2),
            "initial_alpha" => (TuneParam::InitialAlpha, std::f64::consts::PI / 180.0),
            "initial_beta" => (TuneParam::InitialBeta, std::f64::consts::PI / 180.0),
            "initial_tas" => (TuneParam::InitialTas, 0.514_444_444_444_444_5),
            "initial_altitude" => (TuneParam::InitialAltitude, 0.3048),
            "initial_theta" => (TuneParam::InitialTheta, std::f64::consts::PI / 180.0),
            "initial_phi" => (TuneParam::InitialPhi, std::f64::consts::PI / 180.0),
            "initial_psi" => (TuneParam::InitialPsi, std::f64::consts::PI / 180.0),
            "initial_p" => (TuneParam::InitialP, std::f64::consts::PI / 180.0),
            "initial_q" => (TuneParam::InitialQ, std::f64::consts::PI / 180.0),
            "initial_r" => (TuneParam::InitialR, std::f64::consts::PI / 180.0),
            "microburst_north" => (TuneParam::MicroburstNorth, 1.0),
            "microburst_east" => (TuneParam::MicroburstEast, 1.0),
            "microburst_radius" => (TuneParam::MicroburstRadius, 1.0),
            "microburst_outflow_depth" => (TuneParam::MicroburstOutflowDepth, 1.0),
            "microburst_boundary_layer" => (TuneParam::MicroburstBoundaryLayer, 1.0),
            "microburst_peak_outflow" => (TuneParam::MicroburstPeakOutflow, 1.0),
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            TuneParam::DeltaCl => "delta_cl",
            TuneParam::DeltaCd => "delta_cd",
            TuneParam::DeltaCm => "delta_cm",
            TuneParam::DeltaCRoll => "delta_c_roll",
            TuneParam::DeltaCYaw => "delta_c_yaw",
            TuneParam::ThrustFactor => "thrust_factor",
            TuneParam::AlphaBias => "alpha_bias",
            TuneParam::AltitudeBias => "altitude_bias",
            TuneParam::NzBias => "nz_bias",
            TuneParam::NxBias => "nx_bias",
            TuneParam::InitialAlpha => "initial_alpha",
            TuneParam::InitialBeta => "initial_beta",
            TuneParam::InitialTas => "initial_tas",
            TuneParam::InitialAltitude => "initial_altitude",
            TuneParam::InitialTheta => "initial_theta",
            TuneParam::InitialPhi => "initial_phi",
            TuneParam::InitialPsi => "initial_psi",
            TuneParam::InitialP => "initial_p",
            TuneParam::InitialQ => "initial_q",
            TuneParam::InitialR => "initial_r",
            TuneParam::MicroburstNorth => "microburst_north",
            TuneParam::MicroburstEast => "microburst_east",
            TuneParam::MicroburstRadius => "microburst_radius",
            TuneParam::MicroburstOutflowDepth => "microburst_outflow_depth",
            TuneParam::MicroburstBoundaryLayer => "microburst_boundary_layer",
            TuneParam::MicroburstPeakOutflow => "microburst_peak_outflow",
        }
    }
    /// Whether this is one of the downburst hypothesis's unknowns.
    pub fn is_microburst(self) -> bool {
        matches!(
            self,
            TuneParam::MicroburstNorth
                | TuneParam::MicroburstEast
                | TuneParam::MicroburstRadius
                | TuneParam::MicroburstOutflowDepth
                | TuneParam::MicroburstBoundaryLayer
                | TuneParam::MicroburstPeakOutflow
        )
    }
    /// Display unit of the parameter and its SI scale.
    pub fn unit(self) -> (&'static str, f64) {
        match self {
            TuneParam::AlphaBias
            | TuneParam::InitialAlpha
            | TuneParam::InitialBeta
            | TuneParam::InitialTheta
            | TuneParam::InitialPhi
            | TuneParam::InitialPsi => ("deg", std::f64::consts::PI / 180.0),
            TuneParam::AltitudeBias | TuneParam::InitialAltitude => ("ft", 0.3048),
            TuneParam::NzBias | TuneParam::NxBias => ("g", units::G0_M_S2),
            TuneParam::InitialTas => ("kt", 0.514_444_444_444_444_5),
            TuneParam::InitialP | TuneParam::InitialQ | TuneParam::InitialR => {
                ("deg/s", std::f64::consts::PI / 180.0)
            }
            TuneParam::MicroburstNorth
            | TuneParam::MicroburstEast
            | TuneParam::MicroburstRadius
            | TuneParam::MicroburstOutflowDepth
            | TuneParam::MicroburstBoundaryLayer => ("m", 1.0),
            TuneParam::MicroburstPeakOutflow => ("m/s", 1.0),
            _ => ("1", 1.0),
        }
    }
}

/// One compared channel's samples in the window (case time), SI.
#[derive(Debug, Clone)]
pub struct Reference {
    pub var: Var,
    pub sigma: f64,
    pub times: Vec<f64>,
    pub values: Vec<f64>,
}

/// The inverse problem.
pub struct Reconstruction {
    pub base: Model,
    pub dt_s: f64,
    pub duration_s: f64,
    /// Driving control histories: control, times (case time), SI values.
    pub drive: Vec<(ControlId, Vec<f64>, Vec<f64>)>,
    /// How the drives were read from the record (discretes rebuilt as actuator ramps).
    pub drive_notes: Vec<String>,
    /// Recorded attitudes tracked by the pilot loop.
    pub goals: Vec<Goal>,
    pub references: Vec<Reference>,
    /// Wind node times and which NED axes are unknown.
    pub node_times: Vec<f64>,
    pub axes: Vec<usize>,
    pub smooth_sigma: f64,
    /// σ of the first wind node about its first guess, and that guess per axis.
    pub anchor: Option<(f64, Vec<f64>)>,
    pub tune: Vec<(TuneParam, f64, f64)>,
    /// Initial state inputs from the record at t0.
    pub initial: InitialRecord,
    /// Initial controls (the configuration before driving).
    pub controls0: Controls,
    /// Solver iteration limit (from `[fit] max_iterations`).
    pub max_iterations: u64,
    /// How the identified wind varies in space.
    pub field: WindFieldKind,
    /// The downburst hypothesis (its first guess; the tuned parameters replace
    /// its values), flown through on top of the wind nodes.
    pub microburst: Option<Microburst>,
    /// What the derivative-free first stage did (if it ran).
    pub first_stage: Option<first_stage::FirstStage>,
}

/// What the record says at the window start.
#[derive(Debug, Clone, Copy)]
pub struct InitialRecord {
    pub altitude_m: f64,
    pub tas_m_s: f64,
    /// Recorded AoA, or θ − γ with γ from the altitude rate when there is no AoA channel.
    pub alpha_rad: f64,
    pub alpha_recorded: bool,
    pub theta_rad: f64,
    pub phi_rad: f64,
    pub psi_rad: f64,
    /// Position north and east of the case origin, m: from the recorded latitude
    /// and longitude, else zero (the window starts over the origin).
    pub north_m: f64,
    pub east_m: f64,
}

/// The initial state of the reconstruction (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    pub altitude_m: f64,
    pub tas_m_s: f64,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    /// (φ, θ, ψ).
    pub euler_rad: (f64, f64, f64),
    /// Body rates p, q, r.
    pub rates_rad_s: Vector3<f64>,
}

/// A saved point of the nominal run: time, state, actual controls, step count,
/// the pilot loops' integrators, the integration method's history.
type Checkpoint = (f64, StateVec, Controls, u64, Vec<f64>, Option<StepHistory>);

/// One compared channel: variable, times, recorded and simulated values (display units).
pub type Trace = (Var, Vec<f64>, Vec<f64>, Vec<f64>);

/// A simulation of the window with residuals and checkpoints.
struct Run {
    residuals: DVector<f64>,
    /// (time, state, controls, steps) at each node time.
    checkpoints: Vec<Checkpoint>,
    /// Simulated values at every reference sample (SI), and the divergence if any.
    simulated: Vec<Vec<f64>>,
    diverged: Option<String>,
}

impl Reconstruction {
    pub fn n_wind(&self) -> usize {
        self.node_times.len() * self.axes.len()
    }

    pub fn n_params(&self) -> usize {
        self.n_wind() + self.tune.len()
    }

    fn model_for(&self, p: &DVector<f64>) -> Model {
        let mut m = self.base.clone();
        let n = self.node_times.len();
        let mut comps = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for (a, &axis) in self.axes.iter().enumerate() {
            for k in 0..n {
                comps[axis][k] = p[a * n + k];
            }
        }
        let table = |v: &Vec<f64>| Table::new_1d(self.node_times.clone(), v.clone());
        if let (Ok(north), Ok(east), Ok(down)) =
            (table(&comps[0]), table(&comps[1]), table(&comps[2]))
        {
            m.env.wind.components.push(WindComponent::Profile {
                argument: self.field.argument(),
                north,
                east,
                down,
            });
        }
        if let Some(burst) = self.microburst_at(p) {
            m.env.wind.components.push(WindComponent::Microburst(burst));
        }
        // the case's own [tuning], with the unknowns in place of its values
        let mut tuning = self.base.tuning;
        for (i, (param, _, _)) in self.tune.iter().enumerate() {
            let v = p[self.n_wind() + i];
            match param {
                TuneParam::DeltaCl => tuning.delta_cl = v,
                TuneParam::DeltaCd => tuning.delta_cd = v,
                TuneParam::DeltaCm => tuning.delta_cm = v,
                TuneParam::DeltaCRoll => tuning.delta_c_roll = v,
                TuneParam::DeltaCYaw => tuning.delta_c_yaw = v,
                TuneParam::ThrustFactor => tuning.thrust_factor = [v; crate::aircraft::MAX_ENGINES],
                // sensor biases and initial-state corrections do not change the model
                _ => {}
            }
        }
        m.tuning = tuning;
        m
    }

    /// The identified bias of the sensor that records `var` (zero if none is tuned).
    fn sensor_bias(&self, p: &DVector<f64>, var: Var) -> f64 {
        match var {
            Var::Alpha => self.bias(p, TuneParam::AlphaBias),
            Var::PressureAlt | Var::AltMsl => self.bias(p, TuneParam::AltitudeBias),
            Var::Nz => self.bias(p, TuneParam::NzBias),
            Var::Nx => self.bias(p, TuneParam::NxBias),
            _ => 0.0,
        }
    }

    fn bias(&self, p: &DVector<f64>, which: TuneParam) -> f64 {
        self.tuned(p, which).unwrap_or(0.0)
    }

    /// The value of tuning parameter `which` in `p`, if it is an unknown.
    fn tuned(&self, p: &DVector<f64>, which: TuneParam) -> Option<f64> {
        self.tune
            .iter()
            .position(|(t, _, _)| *t == which)
            .map(|i| p[self.n_wind() + i])
    }

    /// The downburst hypothesis with the unknowns of `p` in place of its guess.
    pub fn microburst_at(&self, p: &DVector<f64>) -> Option<Microburst> {
        let guess = self.microburst.as_ref()?;
        let v = |which, base: f64| self.tuned(p, which).unwrap_or(base);
        Some(Microburst::with_peak_outflow(
            v(TuneParam::MicroburstNorth, guess.centre_north_m),
            v(TuneParam::MicroburstEast, guess.centre_east_m),
            v(TuneParam::MicroburstRadius, guess.radius_m),
            v(TuneParam::MicroburstOutflowDepth, guess.outflow_depth_m),
            v(TuneParam::MicroburstBoundaryLayer, guess.boundary_layer_m),
            v(TuneParam::MicroburstPeakOutflow, guess.peak_outflow_m_s()),
        ))
    }

    /// The wind (NED, m/s) the flight met at each node time: the nodes' plus
    /// the downburst's at the positions `path` (from [`Self::path_at_nodes`]).
    pub fn wind_met(&self, p: &DVector<f64>, path: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let n = self.node_times.len();
        let burst = self.microburst_at(p).map(|b| WindField {
            components: vec![WindComponent::Microburst(b)],
        });
        (0..n)
            .map(|k| {
                let mut w = Vector3::zeros();
                for (a, &axis) in self.axes.iter().enumerate() {
                    w[axis] = p[a * n + k];
                }
                if let (Some(f), Some(pos)) = (&burst, path.get(k)) {
                    w += f.sample(self.node_times[k], pos).velocity_ned;
                }
                w
            })
            .collect()
    }

    /// The NED position (m) of the flight with parameters `p` at each wind
    /// node time (the last reached if the flight diverges).
    pub fn path_at_nodes(&self, p: &DVector<f64>) -> Vec<Vector3<f64>> {
        let spacing = self
            .node_times
            .get(1)
            .map_or(1.0, |t| t - self.node_times[0]);
        let flight = self.flight(p, &[Var::North, Var::East, Var::AltMsl], 1.0 / spacing);
        let elevation = self.base.env.plane.origin.elevation_m;
        let pos = |r: &Vec<f64>| Vector3::new(r[0], r[1], elevation - r[2]);
        (0..self.node_times.len())
            .map(|k| {
                flight
                    .rows
                    .get(k)
                    .or(flight.rows.last())
                    .map_or(Vector3::zeros(), pos)
            })
            .collect()
    }

    pub fn command(&self, t: f64) -> Controls {
        let mut u = self.controls0;
        for (c, times, values) in &self.drive {
            let i = times.partition_point(|x| *x <= t);
            let v = if i == 0 {
                values[0]
            } else if i >= times.len() {
                values[times.len() - 1]
            } else {
                let f = (t - times[i - 1]) / (times[i] - times[i - 1]);
                values[i - 1] + (values[i] - values[i - 1]) * f
            };
            c.set(&mut u, v);
        }
        u
    }

    /// The command at `t` in state `x`: the recorded controls plus the pilot
    /// loops on the recorded attitudes, whose integrators (one per goal) then
    /// advance by one step of `dt_s` (explicit Euler).
    pub fn command_at(&self, t: f64, x: &StateVec, integrals: &mut [f64]) -> Controls {
        let mut u = self.command(t);
        if self.goals.is_empty() {
            return u;
        }
        let q = [
            x[ix::QUAT],
            x[ix::QUAT + 1],
            x[ix::QUAT + 2],
            x[ix::QUAT + 3],
        ];
        let (phi, theta, psi) = crate::dynamics::model::euler_from_dcm(&ned_from_body(&q));
        for (g, integral) in self.goals.iter().zip(integrals.iter_mut()) {
            let (value, rate) = match g.var {
                Var::Phi => (phi, x[ix::RATES]),
                Var::Theta => (theta, x[ix::RATES + 1]),
                _ => (psi, x[ix::RATES + 2]),
            };
            let i = g
                .times
                .partition_point(|s| *s <= t)
                .clamp(1, g.times.len().max(2) - 1);
            let (goal, goal_rate) = if g.times.len() < 2 {
                (g.values.first().copied().unwrap_or(value), 0.0)
            } else {
                let span = g.times[i] - g.times[i - 1];
                let f = ((t - g.times[i - 1]) / span).clamp(0.0, 1.0);
                let d = g.values[i] - g.values[i - 1];
                let d = if g.var == Var::Psi {
                    crate::pilot::wrap_angle(d)
                } else {
                    d
                };
                (g.values[i - 1] + d * f, d / span)
            };
            // the rate term damps the body rate, or with `track_rate` its difference
            // from the recorded attitude's rate (the slope between its samples)
            let rate = if g.track_rate { rate - goal_rate } else { rate };
            let mut err = value - goal;
            if g.var == Var::Psi {
                err = crate::pilot::wrap_angle(err);
            }
            let now = g.control.get(&u);
            g.control
                .set(&mut u, now + g.gain * err + g.rate_gain * rate + *integral);
            *integral += g.integral_gain * err * self.dt_s;
        }
        u
    }

    /// The state at the window start: the record's, with the sensor bias
    /// removed and the identified initial-state corrections added.
    pub fn initial_state_at(&self, p: &DVector<f64>) -> InitialState {
        let r = &self.initial;
        let c = |which| self.bias(p, which);
        InitialState {
            altitude_m: r.altitude_m + c(TuneParam::InitialAltitude),
            tas_m_s: r.tas_m_s + c(TuneParam::InitialTas),
            alpha_rad: r.alpha_rad
                - if r.alpha_recorded {
                    c(TuneParam::AlphaBias)
                } else {
                    0.0
                }
                + c(TuneParam::InitialAlpha),
            beta_rad: c(TuneParam::InitialBeta),
            euler_rad: (
                r.phi_rad + c(TuneParam::InitialPhi),
                r.theta_rad + c(TuneParam::InitialTheta),
                r.psi_rad + c(TuneParam::InitialPsi),
            ),
            rates_rad_s: Vector3::new(
                c(TuneParam::InitialP),
                c(TuneParam::InitialQ),
                c(TuneParam::InitialR),
            ),
        }
    }

    /// The α (rad) at which the base model, at TAS `tas_m_s`, altitude
    /// `altitude_m`, attitude `euler` and the commanded controls at case time
    /// `t`, gives the normal load factor `nz` (m/s²): bisection over −5…20°
    /// (nz rises with α there). None outside that range.
    pub fn alpha_for_load_factor(
        &self,
        t: f64,
        tas_m_s: f64,
        altitude_m: f64,
        euler: (f64, f64, f64),
        nz: f64,
    ) -> Option<f64> {
        let model = &self.base;
        let u = self.command(t);
        let pos = Vector3::new(0.0, 0.0, model.env.plane.origin.elevation_m - altitude_m);
        let spool = steady_spool(&u, model.n_engines());
        let nz_at = |alpha: f64| {
            let x = crate::simulate::state_from_air_data(
                model,
                &pos,
                tas_m_s,
                alpha,
                0.0,
                euler,
                &Vector3::zeros(),
                spool,
            );
            model.outputs(t, &x, &u)[Var::Nz as usize] - nz
        };
        let (mut lo, mut hi) = (-5.0_f64.to_radians(), 20.0_f64.to_radians());
        if !(nz_at(lo) < 0.0 && nz_at(hi) > 0.0) {
            return None;
        }
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if nz_at(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(0.5 * (lo + hi))
    }

    fn initial_state(&self, model: &Model, p: &DVector<f64>) -> StateVec {
        let i = self.initial_state_at(p);
        let pos = Vector3::new(
            self.initial.north_m,
            self.initial.east_m,
            model.env.plane.origin.elevation_m - i.altitude_m,
        );
        let u0 = self.command(0.0);
        crate::simulate::state_from_air_data(
            model,
            &pos,
            i.tas_m_s,
            i.alpha_rad,
            i.beta_rad,
            i.euler_rad,
            &i.rates_rad_s,
            steady_spool(&u0, model.n_engines()),
        )
    }

    /// The flight with parameters `p` over the window, recording `vars` every
    /// 1/`rate_hz` s (as `recon simulate` records a case); a diverging flight
    /// ends with its last state.
    pub fn flight(&self, p: &DVector<f64>, vars: &[Var], rate_hz: f64) -> crate::simulate::Flight {
        let model = self.model_for(p);
        let dt = self.dt_s;
        let mut sim = Simulation::new(&model, self.initial_state(&model, p), self.command(0.0), dt);
        let every = ((1.0 / (rate_hz * dt)).round() as u64).max(1);
        let row = |o: &Outputs| vars.iter().map(|v| o[*v as usize]).collect::<Vec<f64>>();
        let mut rows = vec![row(&sim.outputs())];
        let mut integrals = vec![0.0; self.goals.len()];
        while sim.time_s < self.duration_s - 1e-9 {
            let u = self.command_at(sim.time_s, &sim.state, &mut integrals);
            let failed = sim.step(&u).is_err();
            if failed || sim.steps().is_multiple_of(every) {
                rows.push(row(&sim.outputs()));
            }
            if failed {
                break;
            }
        }
        crate::simulate::Flight {
            vars: vars.to_vec(),
            rows,
        }
    }

    /// The command of every integration step of the flight with parameters `p`
    /// (the recorded controls with the pilot loops closed): times and controls.
    pub fn commands(&self, p: &DVector<f64>) -> (Vec<f64>, Vec<Controls>) {
        let model = self.model_for(p);
        let x0 = self.initial_state(&model, p);
        let mut sim = Simulation::new(&model, x0, self.command(0.0), self.dt_s);
        let (mut times, mut commands) = (Vec::new(), Vec::new());
        let mut integrals = vec![0.0; self.goals.len()];
        while sim.time_s < self.duration_s - 1e-9 {
            let u = self.command_at(sim.time_s, &sim.state, &mut integrals);
            times.push(sim.time_s);
            commands.push(u);
            if sim.step(&u).is_err() {
                break;
            }
        }
        (times, commands)
    }

    /// Simulates the window; from a checkpoint when given (residuals before it are `prefix`).
    fn simulate(&self, p: &DVector<f64>, from: Option<(&Checkpoint, &Run)>) -> Run {
        let model = self.model_for(p);
        let dt = self.dt_s;
        let (mut sim, start_t, mut integrals) = match from {
            Some((cp, _)) => {
                let mut s = Simulation::new(&model, cp.1, cp.2, dt);
                s.resume_with(cp.0, cp.3, cp.5);
                (s, cp.0, cp.4.clone())
            }
            None => (
                Simulation::new(&model, self.initial_state(&model, p), self.command(0.0), dt),
                0.0,
                vec![0.0; self.goals.len()],
            ),
        };
        let mut simulated: Vec<Vec<f64>> = match from {
            Some((_, nominal)) => nominal.simulated.clone(),
            None => self
                .references
                .iter()
                .map(|r| vec![f64::NAN; r.times.len()])
                .collect(),
        };
        // next sample index per reference at or after start_t
        let mut next: Vec<usize> = self
            .references
            .iter()
            .map(|r| r.times.partition_point(|t| *t < start_t - 1e-9))
            .collect();
        let mut checkpoints = Vec::new();
        let mut node = self.node_times.partition_point(|t| *t < start_t - 1e-9);
        let mut prev: Outputs = sim.observe();
        let mut prev_t = sim.time_s;
        let mut diverged = None;
        // samples exactly at the start
        for (j, r) in self.references.iter().enumerate() {
            while next[j] < r.times.len() && r.times[next[j]] <= prev_t + 1e-9 {
                simulated[j][next[j]] = prev[r.var as usize];
                next[j] += 1;
            }
        }
        while sim.time_s < self.duration_s - 1e-9 {
            while node < self.node_times.len() && self.node_times[node] <= sim.time_s + 1e-9 {
                checkpoints.push((
                    sim.time_s,
                    sim.state,
                    sim.controls,
                    sim.steps(),
                    integrals.clone(),
                    sim.history(),
                ));
                node += 1;
            }
            // a sample falls within this step: its value is interpolated between the
            // outputs at the two ends of the step, so observe the start unless the
            // previous step's end was observed (the same whether the run started at the
            // window start or at a checkpoint, which keeps the Jacobian's restarted
            // columns consistent with the nominal run)
            let step_end = sim.time_s + dt;
            let due_in_step = self
                .references
                .iter()
                .enumerate()
                .any(|(j, r)| next[j] < r.times.len() && r.times[next[j]] <= step_end + 1e-9);
            if due_in_step && prev_t != sim.time_s {
                prev = sim.observe();
                prev_t = sim.time_s;
            }
            let u = self.command_at(sim.time_s, &sim.state, &mut integrals);
            if let Err(e) = sim.step(&u) {
                diverged = Some(e.to_string());
                break;
            }
            let t = sim.time_s;
            let due = self
                .references
                .iter()
                .enumerate()
                .any(|(j, r)| next[j] < r.times.len() && r.times[next[j]] <= t + 1e-9);
            if !due {
                continue;
            }
            let o = sim.observe();
            for (j, r) in self.references.iter().enumerate() {
                while next[j] < r.times.len() && r.times[next[j]] <= t + 1e-9 {
                    let ts = r.times[next[j]];
                    let f = if t > prev_t {
                        ((ts - prev_t) / (t - prev_t)).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    let a = prev[r.var as usize];
                    let b = o[r.var as usize];
                    simulated[j][next[j]] = output_between(r.var, a, b, f);
                    next[j] += 1;
                }
            }
            prev = o;
            prev_t = t;
        }
        // a diverged run: what it did not reach counts as a large miss
        let residuals = self.residuals(p, &simulated);
        Run {
            residuals,
            checkpoints,
            simulated,
            diverged,
        }
    }

    fn residuals(&self, p: &DVector<f64>, simulated: &[Vec<f64>]) -> DVector<f64> {
        let mut r = Vec::new();
        for (j, rf) in self.references.iter().enumerate() {
            let bias = self.sensor_bias(p, rf.var);
            for (k, rec) in rf.values.iter().enumerate() {
                let sim = simulated[j][k] + bias;
                let mut d = rec - sim;
                if rf.var == Var::Psi || rf.var == Var::Track {
                    d = crate::pilot::wrap_angle(d);
                }
                r.push(if d.is_finite() { d / rf.sigma } else { 1e3 });
            }
        }
        let n = self.node_times.len();
        for a in 0..self.axes.len() {
            for k in 1..n {
                r.push((p[a * n + k] - p[a * n + k - 1]) / self.smooth_sigma);
            }
            if let Some((sigma, guess)) = &self.anchor {
                r.push((p[a * n] - guess[a]) / sigma);
            }
        }
        for (i, (_, lo, hi)) in self.tune.iter().enumerate() {
            // a weak prior: one half-range is 3 sigma
            let centre = 0.5 * (lo + hi);
            let sigma = (hi - lo) / 6.0;
            r.push((p[self.n_wind() + i] - centre) / sigma.max(1e-12) * 0.1);
        }
        DVector::from_vec(r)
    }

    /// The Jacobian by forward differences, columns in parallel; wind-node
    /// columns restart from the nominal run's checkpoint before their node.
    pub fn jacobian_at(&self, p: &DVector<f64>) -> DMatrix<f64> {
        let nominal = self.simulate(p, None);
        let n = self.n_params();
        let m = nominal.residuals.len();
        let nodes = self.node_times.len();
        let cols: Vec<DVector<f64>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let h = if j < self.n_wind() {
                    1e-3
                } else {
                    1e-6 * (1.0 + p[j].abs()) * 10.0
                };
                let mut q = p.clone();
                q[j] += h;
                let run = if j < self.n_wind() {
                    let k = j % nodes;
                    if k >= 2 && k - 1 < nominal.checkpoints.len() {
                        self.simulate(&q, Some((&nominal.checkpoints[k - 1], &nominal)))
                    } else {
                        self.simulate(&q, None)
                    }
                } else {
                    self.simulate(&q, None)
                };
                (run.residuals - &nominal.residuals) / h
            })
            .collect();
        let mut jac = DMatrix::zeros(m, n);
        for (j, c) in cols.iter().enumerate() {
            jac.set_column(j, c);
        }
        jac
    }
}

impl Operator for Reconstruction {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &DVector<f64>) -> Result<DVector<f64>, ArgminError> {
        Ok(self.simulate(p, None).residuals)
    }
}

impl Jacobian for Reconstruction {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &DVector<f64>) -> Result<DMatrix<f64>, ArgminError> {
        Ok(self.jacobian_at(p))
    }
}

/// Per-channel fit quality.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ChannelFit {
    pub channel: String,
    pub unit: String,
    pub samples: usize,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_before: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_after: f64,
}

/// One identified value.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Identified {
    pub name: String,
    pub unit: String,
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma: f64,
    pub at_bound: bool,
}

/// The fit report (`fit.json`; serde_json writes NaN as `null`, which reads
/// back as NaN, so `recon report` reads the file with this same type).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitReport {
    pub tool: String,
    pub case: String,
    pub recording: String,
    pub window_s: [f64; 2],
    pub solver: String,
    pub termination: String,
    pub iterations: u64,
    #[serde(deserialize_with = "nans_if_null")]
    pub cost_history: Vec<f64>,
    pub wall_time_s: f64,
    pub parameters: usize,
    pub residuals: usize,
    pub jacobian_rank: usize,
    pub diagnostics: Vec<String>,
    pub channels: Vec<ChannelFit>,
    pub tuning: Vec<Identified>,
    pub wind_nodes: Vec<WindNode>,
    pub kinematic_wind: kinematic::KinematicWind,
    /// Correlation matrix of the tuning parameters (rows and columns in `tuning` order).
    #[serde(deserialize_with = "nan_rows_if_null")]
    pub tuning_correlation: Vec<Vec<f64>>,
    /// The derivative-free first stage, when it ran (a downburst hypothesis).
    #[serde(default)]
    pub first_stage: Option<first_stage::FirstStage>,
}

/// The wind the flight met at a node time, with ±1σ: the identified node,
/// plus the downburst hypothesis (if any) at the fitted flight's position.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WindNode {
    pub time_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub north_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub east_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub down_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_north_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_east_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_down_m_s: f64,
}

/// The outcome of `recon fit`.
pub struct FitOutcome {
    pub report: FitReport,
    pub problem: Reconstruction,
    pub params: DVector<f64>,
    /// (channel, times, recorded, simulated) in display units.
    pub traces: Vec<Trace>,
    /// The recording the fit read (all its channels, whole span).
    pub recording: Recording,
}

type KeyErr = (String, String);

/// Sets up the reconstruction of a case with `[recording]` and `[fit]` sections.
pub fn setup(
    case_path: &Path,
    case: &Case,
) -> Result<
    (
        Reconstruction,
        Recording,
        RecordingDef,
        DVector<f64>,
        kinematic::KinematicWind,
    ),
    FileError,
> {
    let text = crate::files::read_text(case_path)?;
    let file: FitCaseFile = crate::files::parse_toml(case_path, &text)?;
    let at = |key: &str, msg: String| FileError::at_key(case_path, &text, key, msg);
    let rec_def = file
        .recording
        .ok_or_else(|| at("recording", "a [recording] section is needed to fit".into()))?;
    let fit = file.fit.ok_or_else(|| {
        at(
            "fit",
            "a [fit] section is needed (drive, compare, wind, tune)".into(),
        )
    })?;
    let dir = case_path.parent().unwrap_or(Path::new("."));
    let rec_path = dir.join(&rec_def.file);
    let map_path = dir.join(&rec_def.recorder);
    let map =
        RecorderMap::load(&map_path).map_err(|e| FileError::whole(&map_path, e.to_string()))?;
    let recording = crate::recording::import(&rec_path, &map)
        .map_err(|e| FileError::whole(&rec_path, e.to_string()))?;
    let [t0, t1] = rec_def.window_s;
    if t1.is_nan() || t1 <= t0 {
        return Err(at(
            "recording.window_s",
            "window must be [t0, t1] with t1 > t0".into(),
        ));
    }
    build(case, &recording, t0, t1, &fit)
        .map(|(prob, p0, kin)| (prob, recording, rec_def, p0, kin))
        .map_err(|(k, m)| at(&k, m))
}

fn build(
    case: &Case,
    rec: &Recording,
    t0: f64,
    t1: f64,
    fit: &FitDef,
) -> Result<(Reconstruction, DVector<f64>, kinematic::KinematicWind), KeyErr> {
    let n_engines = case.aircraft.engines.len();
    // the value at t0, or the first sample in the window (channels have their own slots)
    let value_at = |v: Var| {
        rec.by_var(v).and_then(|c| {
            c.value_at(t0)
                .or_else(|| c.window(t0, t1).values.into_iter().find(|x| x.is_finite()))
        })
    };
    let need = |v: Var| {
        value_at(v).ok_or_else(|| {
            (
                "recording".to_string(),
                format!("the recording has no {v} at the window start"),
            )
        })
    };
    let atm = &case.environment.atmosphere;
    let hp = need(Var::PressureAlt)?;
    let altitude_m =
        kinematic::geometric_altitude(atm, atmosphere::pressure_at_pressure_altitude(hp));
    let cas = need(Var::Cas)?;
    let tas_m_s = atmosphere::tas_from_cas(cas, &atm.at(altitude_m));
    let theta = need(Var::Theta)?;
    // without an AoA channel: α = θ − γ, γ from the climb rate over the first 4 s
    // (wings level, no vertical wind; the initial_alpha correction refines it)
    let recorded_alpha = value_at(Var::Alpha);
    let alpha_rad = match recorded_alpha {
        Some(a) => a,
        None => {
            let geometric = |t: f64| {
                rec.by_var(Var::PressureAlt)
                    .and_then(|c| c.value_at(t))
                    .map(|hp| {
                        kinematic::geometric_altitude(
                            atm,
                            atmosphere::pressure_at_pressure_altitude(hp),
                        )
                    })
            };
            let span = 4.0_f64.min(t1 - t0);
            let climb = match (geometric(t0), geometric(t0 + span)) {
                (Some(a), Some(b)) if span > 0.0 => (b - a) / span,
                _ => 0.0,
            };
            theta - (climb / tas_m_s.max(1.0)).clamp(-1.0, 1.0).asin()
        }
    };
    // the position over the case's plane: from the recorded latitude and longitude
    let (north_m, east_m) = match (value_at(Var::Latitude), value_at(Var::Longitude)) {
        (Some(lat), Some(lon)) => {
            let ned = case.environment.plane.ned_from_geodetic(
                lat.to_degrees(),
                lon.to_degrees(),
                altitude_m,
            );
            (ned.x, ned.y)
        }
        _ => (0.0, 0.0),
    };
    let initial = InitialRecord {
        altitude_m,
        tas_m_s,
        alpha_rad,
        alpha_recorded: recorded_alpha.is_some(),
        theta_rad: theta,
        phi_rad: need(Var::Phi)?,
        psi_rad: need(Var::Psi)?,
        north_m,
        east_m,
    };
    let mut drive = Vec::new();
    let mut drive_notes = Vec::new();
    for (k, name) in fit.drive.iter().enumerate() {
        let key = format!("fit.drive[{k}]");
        let c = ControlId::from_name(name, n_engines)
            .ok_or_else(|| (key.clone(), format!("unknown control '{name}'")))?;
        let var = match c {
            ControlId::Elevator => Var::Elevator,
            ControlId::Aileron => Var::Aileron,
            ControlId::Rudder => Var::Rudder,
            ControlId::Flap => Var::Flap,
            ControlId::Gear => Var::Gear,
            ControlId::ThrottleOf(0) => Var::Throttle1,
            // all levers from one recorded lever (a legacy record with one engine parameter)
            ControlId::Throttle => Var::Throttle1,
            ControlId::ThrottleOf(1) => Var::Throttle2,
            _ => {
                return Err((
                    key,
                    format!(
                        "'{name}' cannot be driven from a recording (expected elevator, aileron, rudder, flap, gear, throttle (all levers from throttle_1), throttle_1, throttle_2)"
                    ),
                ));
            }
        };
        let ch = rec
            .by_var(var)
            .ok_or_else(|| (key.clone(), format!("the recording has no {var} channel")))?;
        let (mut times, mut values) = window_samples(ch, t0, t1);
        if times.is_empty() {
            return Err((key, format!("{var} has no samples in the window")));
        }
        // a record whose step is a sizable part of the control's travel (the
        // gear's up / in transit / down) moves as the control's actuator does
        let limit = c.limit(&case.aircraft.controls);
        if let Some(step) = actuator::record_step(ch)
            && step >= actuator::COARSE_FRACTION_OF_TRAVEL * (limit.max - limit.min)
        {
            let rate = limit.rates[RateClass::Normal as usize];
            let motion = actuator::ramps_at_actuator_rate(&times, &values, 0.5 * step, rate);
            if values.windows(2).any(|w| w[0] != w[1]) {
                drive_notes.push(if motion.inconsistent_at_s.is_empty() {
                    format!(
                        "{var}: recorded in steps of {:.0} % of its travel; its transitions are flown as the actuator's ramps at its normal rate ({rate:.3} /s), each within half a step of every sample",
                        100.0 * step / (limit.max - limit.min)
                    )
                } else {
                    format!(
                        "{var}: no ramp at the actuator's normal rate ({rate:.3} /s) agrees with the record at {} s after the window start: flown as recorded there",
                        motion
                            .inconsistent_at_s
                            .iter()
                            .map(|t| format!("{t:.2}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                });
            }
            (times, values) = (motion.times_s, motion.values);
        }
        drive.push((c, times, values));
    }
    for (k, sd) in fit.schedule.iter().enumerate() {
        let key = format!("fit.schedule[{k}]");
        let c = ControlId::from_name(&sd.control, n_engines).ok_or_else(|| {
            (
                format!("{key}.control"),
                format!("unknown control '{}'", sd.control),
            )
        })?;
        if drive.iter().any(|(d, _, _)| *d == c) {
            return Err((
                format!("{key}.control"),
                format!("'{}' is already driven by the record", sd.control),
            ));
        }
        let scale = units::parse_quantity_of(&format!("1 {}", sd.unit), c.dimension())
            .map_err(|e| (format!("{key}.unit"), e.to_string()))?;
        let increasing = sd.time_s.windows(2).all(|w| w[1] > w[0]);
        if sd.time_s.is_empty()
            || sd.time_s.len() != sd.values.len()
            || !increasing
            || sd.time_s.iter().chain(&sd.values).any(|v| !v.is_finite())
        {
            return Err((
                key,
                "time_s must increase and have one finite value per point".into(),
            ));
        }
        let values = sd.values.iter().map(|v| v * scale).collect();
        drive.push((c, sd.time_s.clone(), values));
    }
    let mut goals = Vec::new();
    for (k, g) in fit.goal.iter().enumerate() {
        let key = format!("fit.goal[{k}]");
        if !matches!(g.channel, Var::Phi | Var::Theta | Var::Psi) {
            return Err((
                format!("{key}.channel"),
                format!(
                    "the pilot tracks attitudes: expected phi, theta or psi, found {}",
                    g.channel
                ),
            ));
        }
        let control = match ControlId::from_name(&g.control, n_engines) {
            Some(c @ (ControlId::Elevator | ControlId::Aileron | ControlId::Rudder)) => c,
            _ => {
                return Err((
                    format!("{key}.control"),
                    format!(
                        "expected elevator, aileron or rudder, found '{}'",
                        g.control
                    ),
                ));
            }
        };
        if !(g.gain.is_finite() && g.rate_gain.is_finite() && g.integral_gain.is_finite()) {
            return Err((format!("{key}.gain"), "gains must be finite numbers".into()));
        }
        let ch = rec.by_var(g.channel).ok_or_else(|| {
            (
                key.clone(),
                format!("the recording has no {} channel", g.channel),
            )
        })?;
        let (times, values) = window_samples(ch, t0, t1);
        if times.is_empty() {
            return Err((key, format!("{} has no samples in the window", g.channel)));
        }
        goals.push(Goal {
            var: g.channel,
            control,
            gain: g.gain,
            rate_gain: g.rate_gain,
            integral_gain: g.integral_gain,
            track_rate: g
                .track_rate
                .unwrap_or(drive.iter().any(|(c, _, _)| *c == control)),
            times,
            values,
        });
    }
    let mut references = Vec::new();
    for (k, c) in fit.compare.iter().enumerate() {
        let key = format!("fit.compare[{k}]");
        let sigma = units::parse_quantity_of(&c.sigma, c.channel.unit().dimension)
            .map_err(|e| (format!("{key}.sigma"), e.to_string()))?;
        if sigma.is_nan() || sigma <= 0.0 {
            return Err((format!("{key}.sigma"), "σ must be positive".into()));
        }
        let ch = rec.by_var(c.channel).ok_or_else(|| {
            (
                key.clone(),
                format!("the recording has no {} channel", c.channel),
            )
        })?;
        let (times, values) = window_samples(ch, t0, t1);
        references.push(Reference {
            var: c.channel,
            sigma,
            times,
            values,
        });
    }
    if references.iter().all(|r| r.times.is_empty()) {
        return Err((
            "fit.compare".into(),
            "no compared channel has samples in the window: nothing to fit".into(),
        ));
    }
    let duration_s = t1 - t0;
    if fit.wind.node_spacing_s.is_nan() || fit.wind.node_spacing_s <= 0.0 {
        return Err(("fit.wind.node_spacing_s".into(), "must be positive".into()));
    }
    let n_nodes = (duration_s / fit.wind.node_spacing_s).ceil() as usize + 1;
    let node_times: Vec<f64> = (0..n_nodes)
        .map(|k| (k as f64 * fit.wind.node_spacing_s).min(duration_s + fit.wind.node_spacing_s))
        .collect();
    let mut axes = Vec::new();
    for a in &fit.wind.axes {
        axes.push(match a.as_str() {
            "north" => 0,
            "east" => 1,
            "down" => 2,
            other => {
                return Err((
                    "fit.wind.axes".into(),
                    format!("expected north, east or down, found '{other}'"),
                ));
            }
        });
    }
    let smooth_sigma = units::parse_quantity_of(&fit.wind.smoothness, Dimension::Velocity)
        .map_err(|e| ("fit.wind.smoothness".to_string(), e.to_string()))?;
    if smooth_sigma.is_nan() || smooth_sigma <= 0.0 {
        return Err(("fit.wind.smoothness".into(), "σ must be positive".into()));
    }
    let anchor_sigma = match &fit.wind.anchor {
        None => None,
        Some(text) => {
            let s = units::parse_quantity_of(text, Dimension::Velocity)
                .map_err(|e| ("fit.wind.anchor".to_string(), e.to_string()))?;
            if s.is_nan() || s <= 0.0 {
                return Err(("fit.wind.anchor".into(), "σ must be positive".into()));
            }
            Some(s)
        }
    };
    let mut tune = Vec::new();
    for (k, t) in fit.tune.iter().enumerate() {
        let (param, scale) = TuneParam::parse(&t.parameter).ok_or_else(|| {
            (format!("fit.tune[{k}].parameter"), format!("unknown parameter '{}' (expected delta_cl, delta_cd, delta_cm, delta_c_roll, delta_c_yaw, thrust_factor, alpha_bias, altitude_bias, nz_bias, nx_bias, initial_alpha, initial_beta, initial_tas, initial_altitude, initial_theta, initial_phi, initial_psi, initial_p, initial_q, initial_r, microburst_north, microburst_east, microburst_radius, microburst_outflow_depth, microburst_boundary_layer, microburst_peak_outflow)", t.parameter))
        })?;
        let (lo, hi) = (t.bounds[0] * scale, t.bounds[1] * scale);
        if hi.is_nan() || hi <= lo {
            return Err((
                format!("fit.tune[{k}].bounds"),
                "bounds must be [min, max] with max > min".into(),
            ));
        }
        if let Some(i) = t.initial
            && !(t.bounds[0]..=t.bounds[1]).contains(&i)
        {
            return Err((
                format!("fit.tune[{k}].initial"),
                format!("the initial value {i} is outside the bounds {:?}", t.bounds),
            ));
        }
        tune.push((param, lo, hi));
    }
    let microburst = match &fit.wind.microburst {
        None => None,
        Some(def) => Some(
            def.microburst()
                .map_err(|(f, e)| (format!("fit.wind.microburst{f}"), e))?,
        ),
    };
    validate_microburst_bounds(microburst.as_ref(), &tune)?;
    let kin_times: Vec<f64> = node_times.iter().map(|t| t + t0).collect();
    let mut kin = kinematic::estimate(rec, atm, &kin_times, 2.0);
    let mut base = crate::simulate::model_of(case);
    base.env.wind = crate::dynamics::wind::WindField::calm();
    let mut controls0 = Controls::default();
    for k in n_engines..crate::aircraft::MAX_ENGINES {
        controls0.engine_running[k] = false;
    }
    if let crate::scenario::case::InitialCondition::Trim(req) = &case.initial {
        controls0.flap = req.config.flap;
        controls0.gear = req.config.gear;
        // the surfaces a pilot loop moves start from the case's trim (the configured
        // value a loop adds to when the record has no such surface)
        if let Ok(trim) = crate::dynamics::trim::trim_airborne(&base, req) {
            for g in &goals {
                if !drive.iter().any(|(c, _, _)| *c == g.control) {
                    g.control.set(&mut controls0, g.control.get(&trim.controls));
                }
            }
        }
    }
    let mut problem = Reconstruction {
        base,
        dt_s: fit.dt_s,
        duration_s,
        drive,
        drive_notes,
        goals,
        references,
        node_times,
        axes,
        smooth_sigma,
        anchor: None,
        tune,
        initial,
        controls0,
        max_iterations: fit.max_iterations,
        field: fit.wind.field,
        microburst,
        first_stage: None,
    };
    // no AoA: the vertical wind triangle from the α that gives the recorded nz
    if !kin.vertical && rec.by_var(Var::Nz).is_some() {
        let alpha_of = |t: f64, tas: f64, h: f64, euler: (f64, f64, f64), nz: f64| {
            problem.alpha_for_load_factor(t - t0, tas, h, euler, nz)
        };
        kin.down = kinematic::vertical_from_load_factor(rec, atm, &kin_times, 2.0, &alpha_of);
        kin.vertical = kin.down.iter().any(|d| d.is_finite());
        kin.method.push_str(
            "; no AoA recorded: vertical from the alpha at which the model gives the recorded nz \
             (recorded TAS, attitude, levers, flaps; the case's trim elevator)",
        );
    }
    let mut p0 = DVector::zeros(problem.n_params());
    let n = problem.node_times.len();
    if fit.wind.initial == "kinematic" {
        for (a, &axis) in problem.axes.iter().enumerate() {
            let series = [&kin.north, &kin.east, &kin.down][axis];
            for k in 0..n {
                let v = series[k];
                p0[a * n + k] = if v.is_finite() { v } else { 0.0 };
            }
        }
    }
    problem.anchor = anchor_sigma.map(|s| {
        let guess = (0..problem.axes.len()).map(|a| p0[a * n]).collect();
        (s, guess)
    });
    for (i, t) in fit.tune.iter().enumerate() {
        let (param, scale) = TuneParam::parse(&t.parameter).unwrap_or((TuneParam::DeltaCd, 1.0));
        let default = match (param, &problem.microburst) {
            (TuneParam::ThrustFactor, _) => 1.0,
            (TuneParam::MicroburstNorth, Some(m)) => m.centre_north_m,
            (TuneParam::MicroburstEast, Some(m)) => m.centre_east_m,
            (TuneParam::MicroburstRadius, Some(m)) => m.radius_m,
            (TuneParam::MicroburstOutflowDepth, Some(m)) => m.outflow_depth_m,
            (TuneParam::MicroburstBoundaryLayer, Some(m)) => m.boundary_layer_m,
            (TuneParam::MicroburstPeakOutflow, Some(m)) => m.peak_outflow_m_s(),
            _ => 0.0,
        };
        let value = t.initial.unwrap_or(default);
        // (an explicit `initial` was checked with the bounds above)
        if t.initial.is_none()
            && param.is_microburst()
            && !(t.bounds[0]..=t.bounds[1]).contains(&value)
        {
            return Err((
                format!("fit.tune[{i}].bounds"),
                format!(
                    "the first guess {value} (from [fit.wind] microburst) is outside the bounds {:?}",
                    t.bounds
                ),
            ));
        }
        p0[problem.n_wind() + i] = value * scale;
    }
    // with a downburst hypothesis the nodes carry the rest of the wind met: the
    // triangle's estimate less the downburst's along the flight (flown twice, the
    // second time with the first pass's nodes)
    if fit.wind.initial == "kinematic" && problem.microburst.is_some() {
        problem.first_stage = first_stage::place_microburst(&mut problem, &mut p0, &kin);
        let kinematic_nodes = p0.clone();
        let mut burst_only = p0.clone();
        burst_only.rows_mut(0, problem.n_wind()).fill(0.0);
        for _ in 0..2 {
            let path = problem.path_at_nodes(&p0);
            let met = problem.wind_met(&burst_only, &path);
            for (a, &axis) in problem.axes.iter().enumerate() {
                for (k, w) in met.iter().enumerate() {
                    p0[a * n + k] = kinematic_nodes[a * n + k] - w[axis];
                }
            }
        }
    }
    Ok((problem, p0, kin))
}

/// Checks that the `microburst_*` unknowns have a downburst to tune and that
/// their bounds keep it a downburst (radius and boundary layer positive, the
/// outflow deeper than the boundary layer).
fn validate_microburst_bounds(
    guess: Option<&Microburst>,
    tune: &[(TuneParam, f64, f64)],
) -> Result<(), KeyErr> {
    let range = |which: TuneParam, fixed: f64| {
        tune.iter()
            .find(|(t, _, _)| *t == which)
            .map_or((fixed, fixed), |(_, lo, hi)| (*lo, *hi))
    };
    let Some(m) = guess else {
        return match tune
            .iter()
            .position(|(t, _, _)| t.is_microburst())
        {
            Some(k) => Err((
                format!("fit.tune[{k}].parameter"),
                "a microburst parameter needs a downburst hypothesis: [fit.wind] microburst = { north, east, radius, outflow_depth, boundary_layer, peak_outflow }".into(),
            )),
            None => Ok(()),
        };
    };
    let radius = range(TuneParam::MicroburstRadius, m.radius_m);
    let layer = range(TuneParam::MicroburstBoundaryLayer, m.boundary_layer_m);
    let depth = range(TuneParam::MicroburstOutflowDepth, m.outflow_depth_m);
    if radius.0 <= 0.0 || layer.0 <= 0.0 || depth.0 <= layer.1 {
        return Err((
            "fit.tune".into(),
            format!(
                "the microburst bounds must keep radius > 0 (lowest {} m), boundary_layer > 0 (lowest {} m) and outflow_depth above boundary_layer (lowest depth {} m, highest layer {} m)",
                radius.0, layer.0, depth.0, layer.1
            ),
        ));
    }
    Ok(())
}

/// A channel's valid samples in [t0, t1], with times from t0 (case time).
fn window_samples(ch: &crate::recording::Channel, t0: f64, t1: f64) -> (Vec<f64>, Vec<f64>) {
    let w = ch.window(t0, t1);
    w.times
        .iter()
        .zip(&w.values)
        .filter(|(_, v)| v.is_finite())
        .map(|(t, v)| (t - t0, *v))
        .unzip()
}

/// The value of an output a fraction `f` of the way through a step from `a` to
/// `b` (SI): heading and track along the shorter arc, since a track about north
/// crosses 0/360 (read straight, that sample would be 180° off, and its residual
/// would jump whenever a parameter moved the crossing across it).
fn output_between(var: Var, a: f64, b: f64, f: f64) -> f64 {
    if matches!(var, Var::Psi | Var::Track) {
        crate::recording::recording::interpolate_angle(a, b, f)
    } else {
        a + (b - a) * f
    }
}

/// Runs the fit and assembles the report.
pub fn run(case_path: &Path, case: &Case) -> Result<FitOutcome, FileError> {
    let started = std::time::Instant::now();
    let (problem, recording, rec_def, p0, kin) = setup(case_path, case)?;
    let n = problem.n_params();
    let mut lower = DVector::from_element(n, -40.0);
    let mut upper = DVector::from_element(n, 40.0);
    for (i, (_, lo, hi)) in problem.tune.iter().enumerate() {
        lower[problem.n_wind() + i] = *lo;
        upper[problem.n_wind() + i] = *hi;
    }
    let before = problem.simulate(&p0, None);
    let solver = lm::LevenbergMarquardt::new(lower.clone(), upper.clone());
    let max_iters = problem.max_iterations;
    let mut result = Executor::new(problem, solver)
        .configure(|s| s.param(p0.clone()).max_iters(max_iters))
        .run()
        .map_err(|e| FileError::whole(case_path, format!("the fit failed: {e}")))?;
    let termination = result
        .state()
        .get_termination_reason()
        .map_or("not terminated".to_string(), |r| r.to_string());
    let iterations = result.state().get_iter();
    let params = result
        .state()
        .get_best_param()
        .cloned()
        .unwrap_or_else(|| p0.clone());
    let cost_history = result.solver().cost_history.clone();
    // the executor owns the problem: take it back
    let problem = result
        .problem
        .take_problem()
        .ok_or_else(|| FileError::whole(case_path, "the fit lost its problem".to_string()))?;
    let after = problem.simulate(&params, None);
    let j = problem.jacobian_at(&params);
    // rank of J with its columns scaled to unit norm (unknowns of different units
    // compare fairly), and the covariance (JᵀJ)⁻¹ in units of σ² from the same
    // scaled SVD: D (V Σ⁻² Vᵀ) D with D the column scales, so that unknowns of very
    // different sizes (a drag increment, a downburst's centre in metres) do not
    // drown each other's singular values
    let mut scaled = j.clone();
    let mut column_scale = DVector::from_element(n, 1.0);
    for (k, mut c) in scaled.column_iter_mut().enumerate() {
        let norm = c.norm();
        if norm > 0.0 {
            c /= norm;
            column_scale[k] = 1.0 / norm;
        }
    }
    let svd = scaled.svd(false, true);
    let sv = &svd.singular_values;
    let max_sv = sv.max();
    let rank = sv.iter().filter(|s| **s > max_sv * 1e-8).count();
    let mut cov = DMatrix::zeros(n, n);
    if let Some(v_t) = &svd.v_t {
        for (k, s) in sv.iter().enumerate() {
            if *s > max_sv * 1e-8 {
                let v = v_t.row(k).transpose().component_mul(&column_scale);
                cov += (&v * v.transpose()) / (s * s);
            }
        }
    }
    let sigma_of = |i: usize| cov[(i, i)].max(0.0).sqrt();
    let mut diagnostics = problem.drive_notes.clone();
    let missing: Vec<&str> = [
        (
            !kin.horizontal,
            "horizontal (no ground speed and track recorded)",
        ),
        (!kin.vertical, "vertical (no angle of attack recorded)"),
    ]
    .into_iter()
    .filter_map(|(m, what)| m.then_some(what))
    .collect();
    if !missing.is_empty() {
        diagnostics.push(format!(
            "the wind triangle cannot estimate the {} wind: those components start from zero and come from the inverse dynamics alone",
            missing.join(" or the ")
        ));
    }
    if rank < n {
        diagnostics.push(format!(
            "the Jacobian has rank {rank} of {n}: {} combination(s) of unknowns are not determined by the data (see the σ of each value)",
            n - rank
        ));
    }
    let mut tuning = Vec::new();
    for (i, (param, lo, hi)) in problem.tune.iter().enumerate() {
        let k = problem.n_wind() + i;
        let (unit, scale) = param.unit();
        let v = params[k];
        let s = sigma_of(k);
        let at_bound = (v - lo).abs() < 1e-9 * (hi - lo) || (v - hi).abs() < 1e-9 * (hi - lo);
        if at_bound {
            diagnostics.push(format!(
                "{} ended at a bound ({:.4} {unit}): the data push it beyond its range",
                param.name(),
                v / scale
            ));
        }
        if s > (hi - lo) {
            diagnostics.push(format!(
                "{} is poorly observable: its σ ({:.4} {unit}) exceeds its whole range",
                param.name(),
                s / scale
            ));
        }
        tuning.push(Identified {
            name: param.name().into(),
            unit: unit.into(),
            value: v / scale,
            sigma: s / scale,
            at_bound,
        });
    }
    let nt = problem.tune.len();
    let corr: Vec<Vec<f64>> = (0..nt)
        .map(|a| {
            (0..nt)
                .map(|b| {
                    let (ka, kb) = (problem.n_wind() + a, problem.n_wind() + b);
                    let d = (cov[(ka, ka)] * cov[(kb, kb)]).sqrt();
                    if d > 0.0 { cov[(ka, kb)] / d } else { 0.0 }
                })
                .collect()
        })
        .collect();
    // the wind met at the node times, and its σ from the covariance of the
    // unknowns it depends on (its node, and the downburst's parameters at the
    // fitted path: derivatives by central differences there)
    let nodes = problem.node_times.len();
    let path = problem.path_at_nodes(&params);
    let met = problem.wind_met(&params, &path);
    let burst_indices: Vec<usize> = (0..problem.tune.len())
        .filter(|i| problem.tune[*i].0.is_microburst())
        .map(|i| problem.n_wind() + i)
        .collect();
    let burst_slopes: Vec<Vec<Vector3<f64>>> = burst_indices
        .iter()
        .map(|&j| {
            let h = 1e-4 * (1.0 + params[j].abs());
            let (mut up, mut down) = (params.clone(), params.clone());
            up[j] += h;
            down[j] -= h;
            let (a, b) = (problem.wind_met(&up, &path), problem.wind_met(&down, &path));
            a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * h)).collect()
        })
        .collect();
    let sigma_met = |axis: usize, k: usize| {
        let mut grad: Vec<(usize, f64)> = burst_indices
            .iter()
            .zip(&burst_slopes)
            .map(|(&j, slope)| (j, slope[k][axis]))
            .collect();
        if let Some(a) = problem.axes.iter().position(|a| *a == axis) {
            grad.push((a * nodes + k, 1.0));
        }
        let mut var = 0.0;
        for (i, gi) in &grad {
            for (j, gj) in &grad {
                var += gi * gj * cov[(*i, *j)];
            }
        }
        var.max(0.0).sqrt()
    };
    let wind_nodes = (0..nodes)
        .map(|k| WindNode {
            time_s: problem.node_times[k],
            north_m_s: met[k].x,
            east_m_s: met[k].y,
            down_m_s: met[k].z,
            sigma_north_m_s: sigma_met(0, k),
            sigma_east_m_s: sigma_met(1, k),
            sigma_down_m_s: sigma_met(2, k),
        })
        .collect();
    // RMS of recorded − simulated (with the sensor biases of the parameters used), display units
    let rms = |run: &Run, p: &DVector<f64>, j: usize| {
        let r = &problem.references[j];
        let bias = problem.sensor_bias(p, r.var);
        let mut s = 0.0;
        let mut c = 0.0;
        for (k, rec) in r.values.iter().enumerate() {
            let mut d = rec - (run.simulated[j][k] + bias);
            if r.var == Var::Psi || r.var == Var::Track {
                d = crate::pilot::wrap_angle(d);
            }
            if d.is_finite() {
                s += d * d;
                c += 1.0;
            }
        }
        if c > 0.0 {
            r.var.unit().from_si((s / c).sqrt()) - r.var.unit().from_si(0.0)
        } else {
            f64::NAN
        }
    };
    let channels = problem
        .references
        .iter()
        .enumerate()
        .map(|(j, r)| ChannelFit {
            channel: r.var.name().to_string(),
            unit: r.var.spec().unit.to_string(),
            samples: r.times.len(),
            sigma: r.var.unit().from_si(r.sigma) - r.var.unit().from_si(0.0),
            rms_before: rms(&before, &p0, j),
            rms_after: rms(&after, &params, j),
        })
        .collect();
    if let Some(d) = &after.diverged {
        diagnostics.push(format!("the fitted flight diverged: {d}"));
    }
    let traces = problem
        .references
        .iter()
        .enumerate()
        .map(|(j, r)| {
            let u = r.var.unit();
            (
                r.var,
                r.times.clone(),
                r.values.iter().map(|v| u.from_si(*v)).collect(),
                after.simulated[j].iter().map(|v| u.from_si(*v)).collect(),
            )
        })
        .collect();
    let report = FitReport {
        tool: format!("recon {}", env!("CARGO_PKG_VERSION")),
        case: case.name.clone(),
        recording: recording.source.display().to_string(),
        window_s: rec_def.window_s,
        solver: "argmin Executor with a bounded Levenberg-Marquardt solver (src/fit/lm.rs), forward-difference Jacobian in parallel (rayon)".into(),
        termination,
        iterations,
        cost_history,
        wall_time_s: started.elapsed().as_secs_f64(),
        parameters: n,
        residuals: after.residuals.len(),
        jacobian_rank: rank,
        diagnostics,
        channels,
        tuning,
        wind_nodes,
        kinematic_wind: kin,
        tuning_correlation: corr,
        first_stage: problem.first_stage.clone(),
    };
    Ok(FitOutcome {
        report,
        problem,
        params,
        traces,
        recording,
    })
}

/// Writes fit.json, traces.csv and the reconstructed scenario S0 (s0.toml) into `dir`.
pub fn write(dir: &Path, case_path: &Path, out: &FitOutcome) -> std::io::Result<PathBuf> {
    use std::io::Write;
    std::fs::create_dir_all(dir)?;
    std::fs::write(
        dir.join("fit.json"),
        serde_json::to_string_pretty(&out.report).map_err(std::io::Error::other)? + "\n",
    )?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(dir.join("traces.csv"))?);
    writeln!(w, "channel,unit,time [s],recorded,simulated")?;
    for (var, times, rec, sim) in &out.traces {
        for k in 0..times.len() {
            writeln!(
                w,
                "{},{},{},{},{}",
                var.name(),
                var.spec().unit,
                times[k],
                rec[k],
                sim[k]
            )?;
        }
    }
    w.flush()?;
    let s0 = s0_scenario(case_path, out).map_err(std::io::Error::other)?;
    let path = dir.join("s0.toml");
    std::fs::write(&path, s0)?;
    Ok(path)
}

/// The reconstructed scenario S0 (seed 001, step 8) as a case file that
/// `recon simulate` and `recon tree` load: the case with its aircraft path made
/// absolute, the identified initial state (`mode = "state"`), the recorded
/// controls as H processes opened at the start, the identified wind as a W
/// profile in place of the case's own, and the identified model corrections
/// in `[tuning]`. Simulated, it flies the fitted flight over the window.
fn s0_scenario(case_path: &Path, out: &FitOutcome) -> Result<String, String> {
    use toml::{Table, Value};
    let text = std::fs::read_to_string(case_path).map_err(|e| e.to_string())?;
    let mut doc: Table = toml::from_str(&text).map_err(|e| e.to_string())?;
    let prob = &out.problem;
    let p = &out.params;
    let case_dir = case_path.parent().unwrap_or(Path::new("."));
    let num = |x: f64| Value::Float((x * 1e6).round() / 1e6);
    let q = |x: f64, unit: &str| Value::String(format!("{x} {unit}"));
    let table = |pairs: Vec<(&str, Value)>| {
        Value::Table(pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
    };
    if let Some(Value::Table(case)) = doc.get_mut("case")
        && let Some(Value::String(rel)) = case.get("aircraft").cloned()
    {
        let abs =
            std::fs::canonicalize(case_dir.join(&rel)).unwrap_or_else(|_| case_dir.join(&rel));
        case.insert("aircraft".into(), Value::String(abs.display().to_string()));
    }
    // the identified initial state, with the case's configuration and mass
    let i = prob.initial_state_at(p);
    let mut initial = Table::new();
    if let Some(Value::Table(old)) = doc.get("initial") {
        for key in ["fuel_fraction", "gross_mass"] {
            if let Some(v) = old.get(key) {
                initial.insert(key.into(), v.clone());
            }
        }
    }
    let u0 = prob.command(0.0);
    let (phi, theta, psi) = i.euler_rad;
    for (k, v) in [
        ("mode", Value::String("state".into())),
        ("tas", q(i.tas_m_s, "m/s")),
        ("altitude", q(i.altitude_m, "m")),
        ("pitch", q(theta.to_degrees(), "deg")),
        ("alpha", q(i.alpha_rad.to_degrees(), "deg")),
        ("beta", q(i.beta_rad.to_degrees(), "deg")),
        ("bank", q(phi.to_degrees(), "deg")),
        ("heading", q(psi.to_degrees().rem_euclid(360.0), "deg")),
        ("north", q(prob.initial.north_m, "m")),
        ("east", q(prob.initial.east_m, "m")),
        ("p", q(i.rates_rad_s.x.to_degrees(), "deg/s")),
        ("q", q(i.rates_rad_s.y.to_degrees(), "deg/s")),
        ("r", q(i.rates_rad_s.z.to_degrees(), "deg/s")),
        ("flap", q(u0.flap.to_degrees(), "deg")),
        (
            "gear",
            Value::String(if u0.gear > 0.5 { "down" } else { "up" }.into()),
        ),
        ("throttle", q(100.0 * u0.throttle[0], "%")),
    ] {
        initial.insert(k.into(), v);
    }
    doc.insert("initial".into(), Value::Table(initial));
    // the recorded controls drive the flight as H processes from the start
    let names: Vec<String> = doc
        .get("fit")
        .and_then(|f| f.get("drive"))
        .and_then(|d| d.as_array())
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    // then the scheduled controls, in the order `build` appended them
    let n_recorded = names.len();
    let names: Vec<String> = names
        .into_iter()
        .chain(
            doc.get("fit")
                .and_then(|f| f.get("schedule"))
                .and_then(|d| d.as_array())
                .into_iter()
                .flatten()
                .filter_map(|e| e.get("control").and_then(|c| c.as_str()).map(String::from)),
        )
        .collect();
    let mut events = vec![table(vec![
        ("id", Value::String("E0".into())),
        ("name", Value::String("reconstruction window starts".into())),
        ("when", Value::String("time >= 0 s".into())),
    ])];
    if let Some(Value::Array(old)) = doc.get("events") {
        events.extend(old.iter().cloned());
    }
    doc.insert("events".into(), Value::Array(events));
    let mut processes: Vec<Value> = Vec::new();
    // controls the pilot loops moved: the commands the fitted flight used, every step
    // each piloted control once, in the order of the goals
    let mut piloted: Vec<ControlId> = Vec::new();
    for g in &prob.goals {
        if !piloted.contains(&g.control) {
            piloted.push(g.control);
        }
    }
    type ControlTable = (ControlId, String, &'static str, Vec<f64>, Vec<f64>);
    let piloted_tables: Vec<ControlTable> = if piloted.is_empty() {
        Vec::new()
    } else {
        let (times, commands) = prob.commands(p);
        piloted
            .iter()
            .map(|c| {
                let name = match c {
                    ControlId::Elevator => "elevator",
                    ControlId::Aileron => "aileron",
                    _ => "rudder",
                };
                let values = commands.iter().map(|u| c.get(u)).collect();
                (
                    *c,
                    name.to_string(),
                    "flown (recorded + pilot loop)",
                    times.clone(),
                    values,
                )
            })
            .collect()
    };
    let driven = prob
        .drive
        .iter()
        .zip(&names)
        .enumerate()
        .filter(|(_, ((c, _, _), _))| !piloted.contains(c))
        .map(|(k, ((c, t, v), n))| {
            let how = if k < n_recorded {
                "recorded"
            } else {
                "scheduled"
            };
            (*c, n.clone(), how, t.clone(), v.clone())
        });
    let all: Vec<ControlTable> = driven.chain(piloted_tables).collect();
    for (k, (c, name, how, times, values)) in all.iter().enumerate() {
        let angle = c.dimension() == Dimension::Angle;
        let (unit, scale) = if angle {
            ("deg", 180.0 / std::f64::consts::PI)
        } else {
            ("1", 1.0)
        };
        processes.push(table(vec![
            ("kind", Value::String("time_history".into())),
            ("id", Value::String(format!("H{}", k + 1))),
            ("name", Value::String(format!("{how} {name}"))),
            ("from", Value::String("E0".into())),
            ("variable", Value::String(name.clone())),
            ("unit", Value::String(unit.into())),
            ("time_origin", Value::String("case".into())),
            (
                "time_s",
                Value::Array(times.iter().map(|t| num(*t)).collect()),
            ),
            (
                "values",
                Value::Array(values.iter().map(|v| num(v * scale)).collect()),
            ),
        ]));
    }
    if let Some(Value::Array(old)) = doc.get("processes") {
        processes.extend(old.iter().cloned());
    }
    doc.insert("processes".into(), Value::Array(processes));
    // the identified wind replaces the case's: the nodes, and the downburst
    let n = prob.node_times.len();
    let axis_column = |axis: usize| {
        Value::Array(
            (0..n)
                .map(|k| {
                    prob.axes
                        .iter()
                        .position(|a| *a == axis)
                        .map_or(num(0.0), |a| num(p[a * n + k]))
                })
                .collect(),
        )
    };
    let argument = match prob.field {
        WindFieldKind::Time => "time",
        WindFieldKind::Frozen => "path_time",
    };
    let mut wind = vec![table(vec![(
        "profile",
        table(vec![
            ("argument", Value::String(argument.into())),
            ("argument_unit", Value::String("s".into())),
            (
                "breakpoints",
                Value::Array(prob.node_times.iter().map(|t| num(*t)).collect()),
            ),
            ("unit", Value::String("m/s".into())),
            ("north", axis_column(0)),
            ("east", axis_column(1)),
            ("down", axis_column(2)),
        ]),
    )])];
    if let Some(b) = prob.microburst_at(p) {
        // full precision: the S0 flight must meet the fitted field
        let metres = |x: f64| Value::String(format!("{x} m"));
        wind.push(table(vec![(
            "microburst",
            table(vec![
                ("north", metres(b.centre_north_m)),
                ("east", metres(b.centre_east_m)),
                ("radius", metres(b.radius_m)),
                ("outflow_depth", metres(b.outflow_depth_m)),
                ("boundary_layer", metres(b.boundary_layer_m)),
                (
                    "peak_outflow",
                    Value::String(format!("{} m/s", b.peak_outflow_m_s())),
                ),
            ]),
        )]));
    }
    doc.insert("wind".into(), Value::Array(wind));
    let mut tuning = match doc.get("tuning") {
        Some(Value::Table(t)) => t.clone(),
        _ => Table::new(),
    };
    for (k, (param, _, _)) in prob.tune.iter().enumerate() {
        // initial-state corrections are in [initial], the downburst in [[wind]]; the
        // accelerometer biases are the recorder's, not the model's
        if param.name().starts_with("initial_")
            || param.is_microburst()
            || matches!(param, TuneParam::NzBias | TuneParam::NxBias)
        {
            continue;
        }
        let (_, scale) = param.unit();
        // full precision: small coefficients (ΔCl ~ 1e-5) would lose digits
        tuning.insert(
            param.name().into(),
            Value::Float(p[prob.n_wind() + k] / scale),
        );
    }
    doc.insert("tuning".into(), Value::Table(tuning));
    // the window's duration and the fit's step; the fit's own sections go
    let mut output = match doc.get("output") {
        Some(Value::Table(t)) => t.clone(),
        _ => Table::new(),
    };
    output.insert("duration_s".into(), num(prob.duration_s));
    output.insert("dt_s".into(), num(prob.dt_s));
    // every step: the reconstruction at the fit's resolution
    output.insert("rate_hz".into(), num(1.0 / prob.dt_s));
    doc.insert("output".into(), Value::Table(output));
    doc.remove("recording");
    doc.remove("fit");
    let body = toml::to_string(&doc).map_err(|e| e.to_string())?;
    Ok(format!(
        "# Reconstructed scenario S0 written by `recon fit` from {}\n\
         # (the identified initial state, the recorded controls as H processes, the\n\
         # identified wind and model corrections; fit.json has their σ and diagnostics).\n\
         # Time 0 is the start of the reconstruction window.\n\n{body}",
        case_path.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_track_sample_in_a_step_across_north_is_on_the_short_arc() {
        let (a, b) = (359.9f64.to_radians(), 0.1f64.to_radians());
        // a quarter of the way from 359.9° to 0.1° is 359.95° (−0.05°), not 270°
        for var in [Var::Track, Var::Psi] {
            let v = output_between(var, a, b, 0.25).to_degrees();
            assert!((v.rem_euclid(360.0) - 359.95).abs() < 1e-9, "{var}: {v}");
        }
        // other outputs are interpolated straight
        let v = output_between(Var::Phi, a, b, 0.25).to_degrees();
        assert!((v - 269.95).abs() < 1e-9, "{v}");
    }
}
