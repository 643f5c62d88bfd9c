//! Flight processes Π (seed 001, "FLIGHT PROCESS" and frames (8)–(18)): each
//! runs from a source event (after a delay) to a target event, or until it
//! reaches its objective, with a priority ξ; states NO not open, A active,
//! F frozen (a higher-priority process holds one of its controls), CL closed.
//!
//! Kinds: T piloting task, O state observer (elementary observers), P control
//! procedure (REL/ABS/THR), F failure (an artificial procedure), W wind,
//! R rain, Y runway surface, H time history, B onboard function, and the
//! virtual freezing of a variable (seed 001, "TECHNICAL CAPABILITIES").

use crate::aircraft::RateClass;
use crate::vars::Var;
use serde::{Deserialize, Serialize};

/// A process as written in a case file (`[[processes]]`, `kind = "..."`).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProcessDef {
    Task(TaskDef),
    Observer(ObserverDef),
    Procedure(ProcedureDef),
    Failure(ProcedureDef),
    Wind(WindProcessDef),
    Rain(RainDef),
    Runway(RunwayDef),
    TimeHistory(TimeHistoryDef),
    Function(FunctionDef),
    Freeze(FreezeDef),
}

/// Attributes every process has.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Common {
    pub id: String,
    #[serde(default)]
    pub name: String,
    /// Source event E*.
    pub from: String,
    /// Target event E^*: closes the process (optional).
    #[serde(default)]
    pub to: Option<String>,
    /// Start delay τ after the source event, s.
    #[serde(default)]
    pub delay_s: f64,
    /// Priority ξ (0–99; failures default to 99).
    #[serde(default)]
    pub priority: Option<u8>,
}

macro_rules! with_common {
    ($(#[$m:meta])* pub struct $name:ident { $($(#[$fm:meta])* pub $f:ident : $t:ty,)* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            pub id: String,
            #[serde(default)]
            pub name: String,
            pub from: String,
            #[serde(default)]
            pub to: Option<String>,
            #[serde(default)]
            pub delay_s: f64,
            #[serde(default)]
            pub priority: Option<u8>,
            $($(#[$fm])* pub $f: $t,)*
        }
        impl $name {
            pub fn common(&self) -> Common {
                Common {
                    id: self.id.clone(),
                    name: self.name.clone(),
                    from: self.from.clone(),
                    to: self.to.clone(),
                    delay_s: self.delay_s,
                    priority: self.priority,
                }
            }
        }
    };
}

with_common! {
    /// T (frame (8)): controls and their update steps.
    pub struct TaskDef {
        pub controls: Vec<String>,
        /// Update step Δ of each control (one value for all), s.
        #[serde(default = "default_update")]
        pub update_s: Vec<f64>,
        /// Ranges the task keeps its controls in, inside the aircraft's
        /// (e.g. `{ control = "throttle", min = "7 %" }`: levers at or above idle).
        #[serde(default)]
        pub limits: Vec<LimitDef>,
    }
}

/// A task's limit on one of its controls, with units; either bound may be left out
/// (the aircraft's bound applies).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitDef {
    pub control: String,
    #[serde(default)]
    pub min: Option<String>,
    #[serde(default)]
    pub max: Option<String>,
}

/// How an elementary observer acts (see [`crate::pilot::Action`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObserverModeDef {
    /// The gain is a control rate per unit error (the seeds' integral action).
    #[default]
    Integral,
    /// The gain is a control offset per unit error (no integral term).
    Proportional,
}

fn default_update() -> Vec<f64> {
    vec![0.05]
}

with_common! {
    /// O (frames (9)–(10)): elementary observers.
    pub struct ObserverDef {
        pub observers: Vec<ElementaryDef>,
    }
}

/// One elementary observer (frame (10)).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementaryDef {
    /// The task it feeds (process id); default: any task moving `control`.
    #[serde(default)]
    pub task: Option<String>,
    /// The control it feeds; default: every control of the task.
    #[serde(default)]
    pub control: Option<String>,
    pub variable: Var,
    /// Observe the rate of the variable (backward difference) instead of the variable.
    #[serde(default)]
    pub rate: bool,
    /// Goal with unit ("8 deg", "250 km/h", "-3.5 m/s"), or the id of an H process.
    pub goal: String,
    /// k, in control display units per second per goal unit (e.g. deg/s per deg);
    /// in the proportional mode, control display units per goal unit (deg per deg).
    pub gain: f64,
    /// "integral" (default) or "proportional".
    #[serde(default)]
    pub mode: ObserverModeDef,
    /// Insensitivity zone [x₁, x₂] in the goal's unit (default [0, 0]: always on).
    #[serde(default)]
    pub zone: Option<[f64; 2]>,
    /// Observation step Δo, s.
    #[serde(default = "default_obs_step")]
    pub step_s: f64,
}

fn default_obs_step() -> f64 {
    0.05
}

with_common! {
    /// P (frame (11)) and F (frame (12)).
    pub struct ProcedureDef {
        /// Controls moved (for F also `engine_1` … `engine_4`).
        pub controls: Vec<String>,
        /// "ABS", "REL" or "THR".
        #[serde(default = "default_mode")]
        pub mode: String,
        /// The objective G with unit; for THR the airspeed to hold ("250 km/h").
        #[serde(default)]
        pub goal: Option<String>,
        /// Standard rate class (seed 000 Table 4).
        #[serde(default = "default_rate")]
        pub rate: RateClass,
        /// k_du/dt: factor on the standard rate.
        #[serde(default = "one")]
        pub rate_factor: f64,
    }
}

fn default_mode() -> String {
    "ABS".into()
}
fn default_rate() -> RateClass {
    RateClass::Normal
}
fn one() -> f64 {
    1.0
}

/// What a profile is tabulated against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileArg {
    /// Time since the process opened.
    TimeSinceOpen,
    /// Time from the case start.
    Time,
    /// Height above the case origin.
    Height,
    /// Distance along the runway heading.
    RunwayX,
}

with_common! {
    /// W (frames (15)–(16)): a wind profile, scaled by an intensity factor k_W.
    pub struct WindProcessDef {
        #[serde(default = "time_since_open")]
        pub argument: ProfileArg,
        pub argument_unit: String,
        pub breakpoints: Vec<f64>,
        pub unit: String,
        /// "ned" (north, east, down: where the air moves to) or "runway"
        /// (along the runway heading, to its right, up).
        #[serde(default = "ned")]
        pub frame: String,
        #[serde(default)]
        pub north: Vec<f64>,
        #[serde(default)]
        pub east: Vec<f64>,
        #[serde(default)]
        pub down: Vec<f64>,
        #[serde(default)]
        pub along: Vec<f64>,
        #[serde(default)]
        pub right: Vec<f64>,
        #[serde(default)]
        pub up: Vec<f64>,
        /// k_W (seed 000 Table 9, Φ6).
        #[serde(default = "one")]
        pub intensity: f64,
    }
}

fn time_since_open() -> ProfileArg {
    ProfileArg::TimeSinceOpen
}
fn ned() -> String {
    "ned".into()
}

with_common! {
    /// R (frames (13)–(14)): rain intensity J(x) = J_T(x) + ΔJ.
    pub struct RainDef {
        #[serde(default = "time_since_open")]
        pub argument: ProfileArg,
        pub argument_unit: String,
        pub breakpoints: Vec<f64>,
        /// Unit of the intensities ("mm/h").
        pub unit: String,
        pub values: Vec<f64>,
        #[serde(default)]
        pub offset: f64,
    }
}

with_common! {
    /// Y: runway adhesion factor µ while open (constant, or a profile).
    pub struct RunwayDef {
        pub mu: f64,
    }
}

with_common! {
    /// H (frames (17)–(18)): x(t) = x_T(t) + Δx, driving a control or serving as an observer goal.
    pub struct TimeHistoryDef {
        /// A control it drives, or a vocabulary variable it tabulates (as an observer goal).
        pub variable: String,
        /// Unit of the values and offset.
        pub unit: String,
        /// Times (s since the process opened, or from the case start: `time_origin`).
        pub time_s: Vec<f64>,
        pub values: Vec<f64>,
        #[serde(default)]
        pub offset: f64,
        /// "open" (default) or "case".
        #[serde(default = "open")]
        pub time_origin: String,
    }
}

fn open() -> String {
    "open".into()
}

with_common! {
    /// B: an onboard function; `yaw_damper` adds δr = −k·r (washed out) to the rudder.
    pub struct FunctionDef {
        pub function: String,
        /// Gain, deg of rudder per deg/s of yaw rate.
        #[serde(default = "one")]
        pub gain: f64,
        /// Washout time constant, s.
        #[serde(default = "washout")]
        pub washout_s: f64,
    }
}

fn washout() -> f64 {
    1.0
}

with_common! {
    /// Virtual freezing: hold a control or a state variable at its value when the process opens.
    pub struct FreezeDef {
        /// A control (elevator, flap, throttle_1, …) or one of alt_msl, tas, theta, phi, psi, p, q, r.
        pub variable: String,
    }
}

/// Process states (formula (20)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ProcessState {
    NotOpen,
    Active,
    Frozen,
    Closed,
}

impl ProcessDef {
    pub fn common(&self) -> Common {
        match self {
            ProcessDef::Task(d) => d.common(),
            ProcessDef::Observer(d) => d.common(),
            ProcessDef::Procedure(d) | ProcessDef::Failure(d) => d.common(),
            ProcessDef::Wind(d) => d.common(),
            ProcessDef::Rain(d) => d.common(),
            ProcessDef::Runway(d) => d.common(),
            ProcessDef::TimeHistory(d) => d.common(),
            ProcessDef::Function(d) => d.common(),
            ProcessDef::Freeze(d) => d.common(),
        }
    }

    /// The seed's letter for the kind.
    pub fn letter(&self) -> &'static str {
        match self {
            ProcessDef::Task(_) => "T",
            ProcessDef::Observer(_) => "O",
            ProcessDef::Procedure(_) => "P",
            ProcessDef::Failure(_) => "F",
            ProcessDef::Wind(_) => "W",
            ProcessDef::Rain(_) => "R",
            ProcessDef::Runway(_) => "Y",
            ProcessDef::TimeHistory(_) => "H",
            ProcessDef::Function(_) => "B",
            ProcessDef::Freeze(_) => "Z",
        }
    }
}
