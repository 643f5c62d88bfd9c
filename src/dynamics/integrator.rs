//! Fixed-step propagation (100 Hz by default) with the control actuators and
//! the divergence guard. Three explicit methods ([`Integrator`]):
//!
//! - second-order Adams–Bashforth (AB2, JSBSim's default for the rates), one
//!   model evaluation a step: x' = x + dt·(3/2·f(x) − 1/2·f(x₋₁)), the default.
//!   It carries the previous step's derivative, so it steps this way only where
//!   that history is valid and the method is stable; anywhere else the step is
//!   Heun's (below), which is self-starting and needs no history:
//!   - the first step of a run, and a step whose state or time is not the one
//!     the previous step ended at (a freeze that holds a state, a restart);
//!   - a step whose controls differ from the previous step's (a control that
//!     moves, an engine that fails, a W process gate, rain, the runway's
//!     adhesion factor): controls are held through a step, so a change is a
//!     jump of the derivative at the step's start, which Heun's step takes as
//!     the held controls define it, and which AB2's history would carry into
//!     the step (every control change would lead by half a step);
//!   - within [`GEAR_REACH_M`] of the runway, where the struts and tyres can touch
//!     it: the tyres' friction and the loaded struts are the model's fastest modes
//!     (time constants of a few tens of milliseconds), and AB2 is stable on a decay
//!     only for a step below one time constant (Heun below two). In the air the
//!     fastest mode is the free strokes' extension, c_s/k_s (40 ms for the
//!     commuter's main struts, 71 ms for its nose strut), and an aircraft whose free strokes are faster than two steps
//!     flies Heun's method throughout ([`Simulation::new`]);
//! - Heun's second-order trapezoidal rule, two model evaluations a step;
//! - the classical fourth-order Runge–Kutta method, four evaluations.
//!
//! The history travels with the run: a [`Simulation`] clone (a tree's
//! checkpoint) carries it, and [`Simulation::history`] /
//! [`Simulation::resume_with`] carry it through a fit's checkpoint, so a run
//! continued from a checkpoint is the run it was copied from, bit for bit.
//!
//! Why second order is enough at 100 Hz: on the seven baseline scenarios of
//! seed 000 Heun's and RK4's flights differ by at most 1 cm of height, 0.03 km/h
//! of IAS and 0.003° of pitch, a hundredth of what the step's 10 ms timing of
//! events and pilot updates moves them (RK4 at 1 kHz against 100 Hz: up to 1 m
//! and 1.2 km/h); on the 2,315 branches of the seed forest every branch ends in
//! the same safety category (README, "Integration method", which gives AB2's
//! differences too).
//!
//! Control positions move toward their commands at each control's fastest
//! standard rate (seed 000 Table 4 "fast"; slower rates are the business of
//! the procedures that issue the commands) and are held through a step.
//! A step allocates nothing. A run that produces a non-finite state or leaves
//! the vocabulary's limits stops with a [`Divergence`] naming the variable,
//! its value and the time; it never panics.

use super::model::{
    Controls, FORCE_OUTPUTS, GEAR_OUTPUTS, Model, N_STATE, Outputs, StateVec, ix, set_gear_outputs,
};
use super::wind::{MAX_WIND_GATES, WindGate};
use crate::aircraft::{ControlLimit, ControlLimits, MAX_ENGINES};
use crate::vars::{Var, VarSet};
use nalgebra::Vector3;

/// Default integration step, s (100 Hz).
pub const DEFAULT_DT_S: f64 = 0.01;

/// The integration method of a run (a case's `[output] integrator`).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Second-order Adams–Bashforth: one model evaluation a step where the previous
    /// step's derivative is a valid history and the aircraft is clear of the runway,
    /// Heun's step elsewhere (see the module documentation); local error O(dt³).
    #[default]
    Ab2,
    /// Heun's method (the explicit trapezoidal rule, second-order Runge–Kutta):
    /// two model evaluations a step, at its start and its end; local error O(dt³).
    Heun,
    /// Classical fourth-order Runge–Kutta: four model evaluations a step; local
    /// error O(dt⁵).
    Rk4,
}

impl Integrator {
    /// The name in case files.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Ab2 => "ab2",
            Integrator::Rk4 => "rk4",
            Integrator::Heun => "heun",
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Divergence {
    #[error("state became non-finite at t = {time_s:.3} s (state index {index})")]
    NonFinite { time_s: f64, index: usize },
    #[error(
        "{var} = {value:.4} {unit} is outside the vocabulary's limits [{min}, {max}] at t = {time_s:.3} s"
    )]
    OutOfLimits {
        time_s: f64,
        var: &'static str,
        value: f64,
        unit: &'static str,
        min: f64,
        max: f64,
    },
}

/// Guarded variables and the factor on their vocabulary range that counts as divergence.
const GUARDED: [(Var, f64); 5] = [
    (Var::U, 2.0),
    (Var::P, 2.0),
    (Var::Q, 2.0),
    (Var::R, 2.0),
    (Var::HeightAgl, 1.0),
];

/// One simulation run: model, time, state and actual control positions.
#[derive(Debug, Clone)]
pub struct Simulation<'m> {
    pub model: &'m Model,
    pub time_s: f64,
    pub dt_s: f64,
    pub state: StateVec,
    /// Actual control positions (after the actuators).
    pub controls: Controls,
    /// The integration method (Heun unless set).
    pub integrator: Integrator,
    steps: u64,
    start_s: f64,
    /// The guarded variables' limits in SI (looked up once, not per step).
    guard_limits: [(f64, f64); GUARDED.len()],
    /// The derivative [`Simulation::observe_and_keep`] evaluated, with what it was evaluated at.
    kept: Option<Kept>,
    /// The previous step's derivative and where it ended.
    history: Option<StepHistory>,
    /// Whether AB2 is stable in the air at this step: the free strokes' time
    /// constants are at least [`AB2_MIN_STEPS_PER_TIME_CONSTANT`] steps.
    multistep_stable: bool,
}

/// Height above the runway below which an AB2 run takes Heun's steps, m: the
/// model's reach of the landing gear ([`super::model::GEAR_REACH_M`]).
pub const GEAR_REACH_M: f64 = super::model::GEAR_REACH_M;

/// AB2 steps only where every free stroke's time constant c_s/k_s spans at least
/// this many steps (AB2 is stable on a decay up to one: a margin of two).
pub const AB2_MIN_STEPS_PER_TIME_CONSTANT: f64 = 2.0;

/// What a step leaves to the next: its first-stage derivative (AB2's second point,
/// and the angular accelerations the silicon pilot perceives, see
/// [`StateObserver::last_step_derivative`]), and the state and step count it ended at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepHistory {
    /// The model derivative at the previous step's start.
    derivative: StateVec,
    /// The state the previous step ended at (the history is valid from there only).
    end_state: StateVec,
    /// The step count at that end.
    end_steps: u64,
    /// Height of the CG above the runway at that end, m.
    end_height_m: f64,
}

/// An observation's evaluation of the model: the time and state it belongs to and
/// the derivative. Its controls are the simulation's at that time and state (only a
/// step moves them, and a step moves on in time): not copied, but for the check of
/// that in builds with debug assertions.
#[derive(Debug, Clone)]
struct Kept {
    time_s: f64,
    state: StateVec,
    #[cfg(debug_assertions)]
    controls: Controls,
    derivative: StateVec,
}

impl Kept {
    /// Whether the evaluation belongs to time `t_s` and state `x` (the state compared
    /// as a slice of numbers: nalgebra's matrix comparison walks an iterator, several
    /// times dearer).
    #[inline]
    fn is_at(&self, t_s: f64, x: &StateVec) -> bool {
        self.time_s == t_s && self.state.as_slice() == x.as_slice()
    }
}

#[inline]
fn move_toward(current: f64, target: f64, limit: &ControlLimit, dt: f64) -> f64 {
    let target = limit.clamp(target);
    let max_step = limit.rates[3] * dt;
    current + (target - current).clamp(-max_step, max_step)
}

/// Applies the actuators' rate and position limits to a command: `current`
/// becomes the command with each rate-limited control moved toward it from where
/// it stood (written in place, field by field: nothing is copied but the fields
/// that follow the command at once).
///
/// A control already at a command inside its limits stays where it is (moving
/// toward it would add zero); when all of them are, nothing is computed.
pub fn actuate(current: &mut Controls, command: &Controls, limits: &ControlLimits, dt: f64) {
    actuate_and_tell::<false>(current, command, limits, dt);
}

/// [`actuate`], which with `TELL` also tells whether any control or input changed
/// (without, the comparisons compile away).
#[inline(always)]
fn actuate_and_tell<const TELL: bool>(
    current: &mut Controls,
    command: &Controls,
    limits: &ControlLimits,
    dt: f64,
) -> bool {
    // every field by name (a new one is a compile error here until it is handled)
    let Controls {
        elevator,
        aileron,
        rudder,
        flap,
        gear,
        spoiler,
        airbrake,
        brake_left,
        brake_right,
        steering,
        throttle,
        engine_running,
        rain,
        runway_mu,
        wind_gates,
    } = command;
    // the controls without actuators: as commanded
    let changed = TELL
        && (current.engine_running != *engine_running
            || current.rain.to_bits() != rain.to_bits()
            || current.runway_mu.map(f64::to_bits) != runway_mu.map(f64::to_bits)
            || gates_differ(&current.wind_gates, wind_gates));
    current.engine_running = *engine_running;
    current.rain = *rain;
    current.runway_mu = *runway_mu;
    current.wind_gates = *wind_gates;
    let lim = limits;
    let moved = toward::<TELL>(&mut current.elevator, *elevator, &lim.elevator, dt)
        | toward::<TELL>(&mut current.aileron, *aileron, &lim.aileron, dt)
        | toward::<TELL>(&mut current.rudder, *rudder, &lim.rudder, dt)
        | toward::<TELL>(&mut current.flap, *flap, &lim.flap, dt)
        | toward::<TELL>(&mut current.gear, *gear, &lim.gear, dt)
        | toward::<TELL>(&mut current.spoiler, *spoiler, &lim.spoiler, dt)
        | toward::<TELL>(&mut current.airbrake, *airbrake, &lim.airbrake, dt)
        | toward::<TELL>(&mut current.brake_left, *brake_left, &lim.brake, dt)
        | toward::<TELL>(&mut current.brake_right, *brake_right, &lim.brake, dt)
        | toward::<TELL>(&mut current.steering, *steering, &lim.steering, dt);
    let mut throttles_moved = false;
    for (position, target) in current.throttle.iter_mut().zip(throttle) {
        throttles_moved |= toward::<TELL>(position, *target, &lim.throttle, dt);
    }
    changed | moved | throttles_moved
}

/// Whether two sets of W process gates differ in any bit (one branch for all of
/// them: the bits are or-ed together).
#[inline(always)]
fn gates_differ(a: &[WindGate; MAX_WIND_GATES], b: &[WindGate; MAX_WIND_GATES]) -> bool {
    let mut bits = 0u64;
    for (x, y) in a.iter().zip(b) {
        bits |= (x.open_s.to_bits() ^ y.open_s.to_bits())
            | (x.close_s.to_bits() ^ y.close_s.to_bits())
            | (x.scale.to_bits() ^ y.scale.to_bits());
    }
    bits != 0
}

/// Moves one control toward its target ([`move_toward`]) unless it stands at a target
/// inside its limits (where moving would add zero); with `TELL`, returns whether it
/// moved.
#[inline(always)]
fn toward<const TELL: bool>(
    position: &mut f64,
    target: f64,
    limit: &ControlLimit,
    dt: f64,
) -> bool {
    let settled = *position == target && limit.min <= target && target <= limit.max;
    if settled {
        return false;
    }
    let moved = move_toward(*position, target, limit, dt);
    let changed = TELL && moved != *position;
    *position = moved;
    changed
}

/// Clamps a command to the control limits without rate limiting (initial conditions).
pub fn clamp_controls(c: &Controls, limits: &ControlLimits) -> Controls {
    let mut n = *c;
    n.elevator = limits.elevator.clamp(c.elevator);
    n.aileron = limits.aileron.clamp(c.aileron);
    n.rudder = limits.rudder.clamp(c.rudder);
    n.flap = limits.flap.clamp(c.flap);
    n.gear = limits.gear.clamp(c.gear);
    n.spoiler = limits.spoiler.clamp(c.spoiler);
    n.airbrake = limits.airbrake.clamp(c.airbrake);
    n.brake_left = limits.brake.clamp(c.brake_left);
    n.brake_right = limits.brake.clamp(c.brake_right);
    n.steering = limits.steering.clamp(c.steering);
    for k in 0..MAX_ENGINES {
        n.throttle[k] = limits.throttle.clamp(c.throttle[k]);
    }
    n
}

impl<'m> Simulation<'m> {
    pub fn new(model: &'m Model, state: StateVec, controls: Controls, dt_s: f64) -> Simulation<'m> {
        let guard_limits = GUARDED.map(|(var, factor)| {
            let (lo, hi) = var.range_si();
            let (lo, hi) = if lo < 0.0 {
                (lo * factor, hi * factor)
            } else {
                (lo, hi * factor)
            };
            if var == Var::U { (-hi, hi) } else { (lo, hi) }
        });
        Simulation {
            guard_limits,
            model,
            time_s: 0.0,
            dt_s,
            state,
            controls: clamp_controls(&controls, &model.aircraft.controls),
            integrator: Integrator::default(),
            steps: 0,
            start_s: 0.0,
            kept: None,
            history: None,
            multistep_stable: model.aircraft.gear.iter().all(|strut| {
                super::ground::free_stroke_time_constant_s(strut)
                    >= AB2_MIN_STEPS_PER_TIME_CONSTANT * dt_s
            }),
        }
    }

    /// The same run with another integration method.
    pub fn with_integrator(mut self, integrator: Integrator) -> Simulation<'m> {
        self.integrator = integrator;
        self
    }

    /// Continues a run from a saved point: its time and step count.
    pub fn resume_at(&mut self, time_s: f64, steps: u64) {
        self.start_s = time_s - steps as f64 * self.dt_s;
        self.steps = steps;
        self.time_s = time_s;
    }

    /// The previous step's derivative and where it ended, for [`Simulation::resume_with`]
    /// (None before the first step).
    pub fn history(&self) -> Option<StepHistory> {
        self.history
    }

    /// Continues a run from a saved point ([`Simulation::resume_at`]) with the AB2
    /// history saved there ([`Simulation::history`]): the continued run takes the
    /// steps the saved run took from that point.
    pub fn resume_with(&mut self, time_s: f64, steps: u64, history: Option<StepHistory>) {
        self.resume_at(time_s, steps);
        self.history = history;
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Advances one step with `command` (rate-limited by the actuators).
    pub fn step(&mut self, command: &Controls) -> Result<(), Divergence> {
        let dt = self.dt_s;
        // the previous step's controls are the ones before the actuators move them:
        // told whether they did (AB2 needs them unchanged, and so does a kept derivative)
        let limits = &self.model.aircraft.controls;
        let controls_held = !actuate_and_tell::<true>(&mut self.controls, command, limits, dt);
        let u = &self.controls;
        let t = self.time_s;
        let x = &self.state;
        let m = self.model;
        let k1 = match &self.kept {
            // evaluated at this very time and state, with the controls before the
            // actuators moved them: the same numbers if they have not moved (a fresh
            // evaluation if they have: one that reused the observation's state part would
            // take no less time, its work overlapping the rest of the evaluation's)
            Some(k) if controls_held && k.is_at(t, x) => {
                #[cfg(debug_assertions)]
                debug_assert!(k.controls == *u);
                k.derivative
            }
            _ => m.derivatives(t, x, u, None, None),
        };
        // (the kept evaluation stays: it belongs to this time and state only, and an
        // observation of a later point overwrites it)
        let mut next = match self.integrator {
            Integrator::Ab2 => {
                let previous = self.history.as_ref().filter(|h| {
                    controls_held
                        && self.multistep_stable
                        && h.end_steps == self.steps
                        && h.end_height_m >= GEAR_REACH_M
                        && h.end_state.as_slice() == x.as_slice()
                });
                match previous {
                    Some(h) => x + (k1 * 1.5 - h.derivative * 0.5) * dt,
                    None => heun_step(m, t, x, &k1, u, dt),
                }
            }
            Integrator::Rk4 => {
                let k2 = m.derivatives(t + 0.5 * dt, &(x + k1 * (0.5 * dt)), u, None, None);
                let k3 = m.derivatives(t + 0.5 * dt, &(x + k2 * (0.5 * dt)), u, None, None);
                let k4 = m.derivatives(t + dt, &(x + k3 * dt), u, None, None);
                x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0)
            }
            Integrator::Heun => heun_step(m, t, x, &k1, u, dt),
        };
        normalize_quaternion(&mut next);
        self.steps += 1;
        let height_m = self
            .model
            .env
            .ground
            .height_m(&Vector3::new(next[0], next[1], next[2]));
        // the step's history, kept by every method (AB2 steps on it, the pilot perceives
        // its angular accelerations), with where the step ended (the quaternion
        // normalised)
        self.history = Some(StepHistory {
            derivative: k1,
            end_state: next,
            end_steps: self.steps,
            end_height_m: height_m,
        });
        // time from the step count: no drift from summing dt
        self.time_s = self.start_s + self.steps as f64 * dt;
        // a sum of finite numbers is finite unless it overflows: one test for all
        // of them, and the search for the culprit only when it fails
        if !next.sum().is_finite()
            && let Some(index) = (0..N_STATE).find(|&i| !next[i].is_finite())
        {
            self.state = next;
            return Err(Divergence::NonFinite {
                time_s: self.time_s,
                index,
            });
        }
        self.state = next;
        self.check_limits(height_m)
    }

    /// All vocabulary variables now.
    pub fn outputs(&self) -> Outputs {
        self.model.outputs(self.time_s, &self.state, &self.controls)
    }

    /// All vocabulary variables but latitude and longitude (see [`Model::observe`]).
    pub fn observe(&self) -> Outputs {
        self.model.observe(self.time_s, &self.state, &self.controls)
    }

    /// [`Simulation::observe`], keeping the derivative the observation evaluates: the
    /// next step uses it as its first stage if its actuated controls are the ones
    /// observed (and time and state have not been changed meanwhile), which saves one
    /// of the step's model evaluations and gives the same numbers.
    pub fn observe_and_keep(&mut self) -> Outputs {
        let mut o = [0.0; super::model::N_VARS];
        self.observe_into_and_keep(VarSet::ALL, &mut o);
        o
    }

    /// [`Simulation::observe_and_keep`] of the variables in `needed` (the others are
    /// left exact, NaN or as they were, see [`Model::derivatives`]), written into `o`. If none of
    /// them needs the forces ([`FORCE_OUTPUTS`]) other than the gear loads, the
    /// observation evaluates nothing and keeps nothing
    /// ([`StateObserver::observe_state_into`]).
    pub fn observe_into_and_keep(&mut self, needed: VarSet, o: &mut Outputs) {
        self.state_and_observer().1.observe_into_and_keep(needed, o);
    }

    /// The state, and the means to observe it while it is read
    /// ([`StateObserver::observe_into_and_keep`]): two borrows of the simulation, so
    /// that a scenario step reads the state without a copy of it.
    #[inline]
    pub fn state_and_observer(&mut self) -> (&StateVec, StateObserver<'_, 'm>) {
        let observer = StateObserver {
            model: self.model,
            time_s: self.time_s,
            state: &self.state,
            controls: &self.controls,
            kept: &mut self.kept,
            history: &self.history,
            steps: self.steps,
        };
        (&self.state, observer)
    }

    /// [`Simulation::outputs`] (all variables, geodetic position included), keeping
    /// the derivative as [`Simulation::observe_and_keep`] does.
    pub fn outputs_and_keep(&mut self) -> Outputs {
        let mut o = self.observe_and_keep();
        self.model.add_geodetic(&self.state, &mut o);
        o
    }

    /// The guard on the state, whose CG stands `height` m above the runway.
    fn check_limits(&self, height: f64) -> Result<(), Divergence> {
        let x = &self.state;
        let speed = x.fixed_rows::<3>(ix::VEL).norm();
        let values = [
            speed,
            x[ix::RATES],
            x[ix::RATES + 1],
            x[ix::RATES + 2],
            height,
        ];
        for (((var, _), value), (lo, hi)) in GUARDED.iter().zip(values).zip(self.guard_limits) {
            if value < lo || value > hi {
                let spec = var.spec();
                return Err(Divergence::OutOfLimits {
                    time_s: self.time_s,
                    var: spec.name,
                    value: var.display(value),
                    unit: spec.unit,
                    min: var.display(lo),
                    max: var.display(hi),
                });
            }
        }
        Ok(())
    }
}

/// What observes a simulation's state at its time with its controls, keeping the
/// evaluation for the next step ([`Simulation::state_and_observer`]).
pub struct StateObserver<'a, 'm> {
    model: &'m Model,
    time_s: f64,
    state: &'a StateVec,
    controls: &'a Controls,
    kept: &'a mut Option<Kept>,
    /// The simulation's history and step count (the history is of the step that
    /// reached this point if it ended at this count).
    history: &'a Option<StepHistory>,
    steps: u64,
}

impl StateObserver<'_, '_> {
    /// The model derivative at the start of the step that reached this point (its
    /// first stage, with the controls that flew it), if the simulation took that
    /// step: None before its first step and after a restart without its history
    /// ([`Simulation::resume_at`]). A state changed after the step (a frozen state
    /// variable) leaves it as the step evaluated it.
    #[inline]
    pub fn last_step_derivative(&self) -> Option<&StateVec> {
        self.history
            .as_ref()
            .filter(|h| h.end_steps == self.steps)
            .map(|h| &h.derivative)
    }

    /// The simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The variables of `needed`, of the forces ([`FORCE_OUTPUTS`]) the gear loads
    /// ([`GEAR_OUTPUTS`]) only, written into `o`: [`Model::observe_state_into`] (and the
    /// struts alone, [`Model::gear_loads`]); nothing is kept (the next step evaluates
    /// its first stage itself, as it does without an observation).
    #[inline]
    pub fn observe_state_into(&self, needed: VarSet, o: &mut Outputs) {
        debug_assert!(!needed.difference(GEAR_OUTPUTS).intersects(FORCE_OUTPUTS));
        let (model, t, x, u) = (self.model, self.time_s, self.state, self.controls);
        model.observe_state_into(t, x, u, o, needed.difference(GEAR_OUTPUTS));
        if needed.intersects(GEAR_OUTPUTS) {
            set_gear_outputs(o, &model.gear_loads(t, x, u));
        }
    }

    /// [`Simulation::observe_into_and_keep`].
    pub fn observe_into_and_keep(&mut self, needed: VarSet, o: &mut Outputs) {
        if !needed.difference(GEAR_OUTPUTS).intersects(FORCE_OUTPUTS) {
            self.observe_state_into(needed, o);
            return;
        }
        let (t, x, u) = (self.time_s, self.state, self.controls);
        let derivative = self.model.derivatives(t, x, u, Some((o, needed)), None);
        *self.kept = Some(Kept {
            time_s: t,
            state: *x,
            #[cfg(debug_assertions)]
            controls: *u,
            derivative,
        });
    }
}

/// Heun's step from `x` at `t` with its first stage `k1`: the stage at the
/// Euler predictor's end, and the mean of the two (before normalisation).
#[inline(always)]
fn heun_step(m: &Model, t: f64, x: &StateVec, k1: &StateVec, u: &Controls, dt: f64) -> StateVec {
    let k2 = m.derivatives(t + dt, &(x + k1 * dt), u, None, None);
    x + (k1 + k2) * (0.5 * dt)
}

#[inline]
fn normalize_quaternion(x: &mut StateVec) {
    let n = (x[ix::QUAT].powi(2)
        + x[ix::QUAT + 1].powi(2)
        + x[ix::QUAT + 2].powi(2)
        + x[ix::QUAT + 3].powi(2))
    .sqrt();
    if n > 0.0 && n.is_finite() {
        for k in 0..4 {
            x[ix::QUAT + k] /= n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rate limit worked by hand on the commuter's limits: a control moves by its
    /// fast rate times the step toward its command and ends exactly on it; one standing
    /// at its command stays; one at a command outside its range (equal to its position)
    /// still goes to the limit; the controls without actuators follow at once.
    #[test]
    fn actuate_moves_at_the_fast_rate_and_settles_on_the_command() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/aircraft/commuter.toml");
        let ac = crate::aircraft::Aircraft::load(&path).unwrap();
        let lim = &ac.controls;
        let dt = 0.01;
        let mut current = Controls {
            flap: 0.2,
            gear: 2.0,
            ..Controls::default()
        };
        let command = Controls {
            elevator: lim.elevator.max,
            flap: 0.2,
            gear: 2.0,
            rain: 1e-5,
            engine_running: [false, true, true, true],
            ..Controls::default()
        };
        actuate(&mut current, &command, lim, dt);
        assert_eq!(
            current.elevator,
            (lim.elevator.rates[3] * dt).min(lim.elevator.max)
        );
        assert_eq!(current.flap, 0.2);
        assert_eq!(
            current.gear,
            2.0 - (lim.gear.rates[3] * dt).min(2.0 - lim.gear.max)
        );
        assert_eq!(
            (current.rain, current.engine_running),
            (1e-5, [false, true, true, true])
        );
        for _ in 0..100_000 {
            actuate(&mut current, &command, lim, dt);
        }
        assert_eq!(current.elevator, lim.elevator.max);
        assert_eq!(current.gear, lim.gear.max);
    }
}
