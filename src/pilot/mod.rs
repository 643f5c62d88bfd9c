//! The silicon pilot (seed 001, "PILOTING TASK", "STATE OBSERVER",
//! "ELEMENTARY OBSERVER", frames (8)–(10); seed 000 Tables 5–6).
//!
//! An elementary observer O_kⁱ watches one variable x (or its rate), compares
//! it with a goal G (a constant or a pointer to an H time history) and, every
//! observation step Δo, reports the error ε = x − G through an insensitivity
//! zone x₁ < x₂: it switches on when |ε| exceeds x₂ and off when |ε| falls to
//! x₁ or below, and reports ε = 0 while off.
//!
//! A piloting task T moves its controls, every update step Δ, by
//! Δu = Δ · Σ kᵢ εᵢ over the observers that feed it: the rate of the control is
//! proportional to the errors. Since the observers of one task watch a state,
//! its rate and its acceleration (θ, θ̇, q …), this is the perceptual-motor
//! proportional–integral feedback of the seeds: integral action on the state
//! error, proportional on its rate, derivative on its acceleration. Gains are
//! written in display units (control unit per second per variable unit, e.g.
//! deg/s of elevator per deg of pitch error); positive k moves the control in
//! the direction of the error (elevator + is nose down, so a pitch error
//! θ − θ_G > 0 needs k > 0).
//!
//! An elementary observer in the *proportional* mode ([`Action::Proportional`])
//! has no integral term: its k·ε (control unit per variable unit, e.g. deg of
//! rudder per deg of sideslip) is added to the task's integrated value instead
//! of to its rate, u = ∫ Σ kᵢ εᵢ dt + Σ kⱼ εⱼ. It answers at once and leaves no
//! memory when its error goes away — a pilot pressing a brake pedal as far as
//! the nose is off the centreline. The task's integrated part starts from the
//! control's value minus the proportional part, so opening a task never makes
//! the control jump. A task may limit each of its controls to a range inside
//! the aircraft's (e.g. power levers ≥ idle); the integrated part is held in
//! the same range (no wind-up).
//!
//! What an observer watches is of its observation's time (the state the last step
//! reached, with the controls that flew that step), but for the angular
//! accelerations ṗ, q̇, ṙ ([`LAST_STEP_ACCELERATIONS`]): those are of the start of
//! that step (its first-stage derivative,
//! [`crate::dynamics::integrator::StateObserver::last_step_derivative`]), one
//! integration step (10 ms at 100 Hz) late, far below a pilot's own perceptual delay
//! (0.1–0.3 s) and the observers' steps (0.05–0.5 s). The integrator evaluates them
//! anyway; an acceleration at the observation's time would take a model evaluation
//! of its own, which the step after it could not reuse once the pilot has moved a
//! control (S1: 393 evaluations of the model more than its bare replay).

use crate::scenario::schedule::ControlId;
use crate::vars::{Var, VarSet};

/// The variables an elementary observer perceives as of the start of the step that
/// reached its observation (see the module's docs): the angular accelerations.
pub const LAST_STEP_ACCELERATIONS: VarSet = VarSet::of(&[Var::PDot, Var::QDot, Var::RDot]);

/// The goal of an elementary observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// A constant, SI.
    Constant(f64),
    /// The value of an H process (index into the scenario's processes).
    History(usize),
}

/// How an elementary observer's error acts on its task's control.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Action {
    /// k·ε is a control rate (integrated by the task): the seeds' elementary observer.
    #[default]
    Integral,
    /// k·ε is a control offset (no integral term).
    Proportional,
}

/// An elementary observer, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementaryObserver {
    /// The task it feeds (process index), or any task that moves `control`.
    pub task: Option<usize>,
    /// The control it feeds, or every control of the task.
    pub control: Option<ControlId>,
    pub variable: Var,
    /// 0: the variable itself; 1: its rate (backward difference over Δo).
    pub rate_order: u8,
    pub goal: Goal,
    /// Control rate (integral action) or control offset (proportional) per unit error,
    /// SI (e.g. rad/s per rad, or rad per rad).
    pub gain: f64,
    pub action: Action,
    /// Insensitivity zone thresholds x₁ (off) < x₂ (on), SI.
    pub zone: (f64, f64),
    /// Observation step Δo, s.
    pub step_s: f64,
}

/// The run-time state of an elementary observer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObserverRun {
    pub on: bool,
    /// The error reported (held between observations), SI.
    pub error: f64,
    next_observation_s: f64,
    previous: Option<(f64, f64)>,
}

impl ObserverRun {
    /// Whether the observer waits at `t_s` for its next observation (none is due;
    /// `half_step_s` absorbs the rounding of the observation times to the step grid).
    #[inline]
    pub fn waits(&self, t_s: f64, half_step_s: f64) -> bool {
        t_s + half_step_s < self.next_observation_s
    }

    /// When its next observation is due, s.
    #[inline]
    pub fn next_observation_s(&self) -> f64 {
        self.next_observation_s
    }

    /// Restarts the observer (when its observer process opens).
    pub fn reset(&mut self, t_s: f64) {
        *self = ObserverRun {
            next_observation_s: t_s,
            ..ObserverRun::default()
        };
    }
}

impl ElementaryObserver {
    /// Observes at `t_s` if an observation is due: `x` is the variable's value,
    /// `goal` the goal now. Returns the error reported.
    #[inline]
    pub fn observe(
        &self,
        run: &mut ObserverRun,
        t_s: f64,
        x: f64,
        goal: f64,
        half_step_s: f64,
    ) -> f64 {
        if run.waits(t_s, half_step_s) {
            return run.error;
        }
        self.observe_due(run, t_s, x, goal)
    }

    /// [`ElementaryObserver::observe`] when the observation is due at `t_s`.
    #[inline]
    pub fn observe_due(&self, run: &mut ObserverRun, t_s: f64, x: f64, goal: f64) -> f64 {
        run.next_observation_s = t_s + self.step_s;
        let value = match self.rate_order {
            0 => Some(x),
            _ => {
                let rate = run
                    .previous
                    .map(|(t0, x0)| if t_s > t0 { (x - x0) / (t_s - t0) } else { 0.0 });
                run.previous = Some((t_s, x));
                rate
            }
        };
        let Some(value) = value else {
            run.error = 0.0;
            return 0.0;
        };
        let eps = value - goal;
        let eps = if self.variable == Var::Psi && self.rate_order == 0 {
            wrap_angle(eps)
        } else {
            eps
        };
        let (x1, x2) = self.zone;
        if !run.on && eps.abs() > x2 {
            run.on = true;
        } else if run.on && eps.abs() <= x1 && (x1 > 0.0 || x2 > 0.0) {
            run.on = false;
        }
        // with no zone at all (x1 = x2 = 0) the observer is always on
        if x1 == 0.0 && x2 == 0.0 {
            run.on = true;
        }
        run.error = if run.on { eps } else { 0.0 };
        run.error
    }
}

/// Wraps an angle difference into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

/// A piloting task, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    pub controls: Vec<ControlId>,
    /// Update step Δ of each control, s.
    pub update_s: Vec<f64>,
    /// The range each control is limited to (already intersected with the aircraft's), SI.
    pub limits: Vec<(f64, f64)>,
}

/// The run-time state of one control of a task: the task's own value of it, the
/// integrated part of that value, and its next update time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskControlRun {
    /// The value commanded (integrated part + proportional part, within the limits).
    pub value: f64,
    /// The integrated part ∫ Σ kᵢ εᵢ dt.
    pub integral: f64,
    pub next_update_s: f64,
    /// The next update sets the integrated part so that the value does not jump.
    pub bumpless: bool,
}

impl TaskControlRun {
    /// Starts the control from its present value at `t_s` (its first update is due).
    pub fn start(value: f64, t_s: f64) -> TaskControlRun {
        TaskControlRun {
            value,
            integral: value,
            next_update_s: t_s,
            bumpless: true,
        }
    }

    /// Whether its update is due at `t_s` (else [`Task::update`] ignores its rate and
    /// offset).
    #[inline]
    pub fn is_due(&self, t_s: f64, half_step_s: f64) -> bool {
        t_s + half_step_s >= self.next_update_s
    }

    /// The update, due at `t_s`, of a control limited to `limits` and updated every
    /// `update_s`: adds Δ · `rate` to its integrated part and `offset` (the
    /// proportional part) on top, within the limits. Returns its value.
    #[inline]
    pub fn update_due(
        &mut self,
        limits: (f64, f64),
        update_s: f64,
        t_s: f64,
        rate: f64,
        offset: f64,
    ) -> f64 {
        let (lo, hi) = limits;
        if self.bumpless {
            self.integral = self.value - offset;
            self.bumpless = false;
        }
        let integral = (self.integral + update_s * rate).clamp(lo, hi);
        let value = (integral + offset).clamp(lo, hi);
        self.integral = integral;
        self.value = value;
        self.next_update_s = t_s + update_s;
        value
    }
}

impl Task {
    /// The update of control `k` (run state `run`) at `t_s`: when due, adds Δ · `rate`
    /// to its integrated part and `offset` (the proportional part) on top, within the
    /// task's limits ([`TaskControlRun::update_due`]); else it holds. Returns its value.
    #[inline]
    pub fn update(
        &self,
        run: &mut TaskControlRun,
        k: usize,
        t_s: f64,
        rate: f64,
        offset: f64,
        half_step_s: f64,
    ) -> f64 {
        if run.is_due(t_s, half_step_s) {
            run.update_due(self.limits[k], self.update_s[k], t_s, rate, offset)
        } else {
            run.value
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(zone: (f64, f64)) -> ElementaryObserver {
        ElementaryObserver {
            task: None,
            control: None,
            variable: Var::Beta,
            rate_order: 0,
            goal: Goal::Constant(0.0),
            gain: 1.0,
            action: Action::Integral,
            zone,
            step_s: 0.05,
        }
    }

    /// Seed 001's sideslip observer example: on beyond ±0.5°, off again within ±0.2°.
    #[test]
    fn insensitivity_zone_hysteresis_follows_the_seed_rule() {
        let o = obs((0.2_f64.to_radians(), 0.5_f64.to_radians()));
        let mut r = ObserverRun::default();
        let d = |x: f64| x.to_radians();
        let mut t = 0.0;
        let mut step = |x: f64, r: &mut ObserverRun| {
            let e = o.observe(r, t, d(x), 0.0, 0.001);
            t += 0.05;
            e
        };
        assert_eq!(step(0.4, &mut r), 0.0, "inside x2: off");
        assert!((step(0.6, &mut r) - d(0.6)).abs() < 1e-12, "beyond x2: on");
        assert!(
            (step(0.3, &mut r) - d(0.3)).abs() < 1e-12,
            "between x1 and x2: stays on"
        );
        assert_eq!(step(0.2, &mut r), 0.0, "at x1: off");
        assert_eq!(step(0.45, &mut r), 0.0, "between: stays off");
        assert!(
            (step(-0.51, &mut r) + d(0.51)).abs() < 1e-12,
            "beyond -x2: on"
        );
    }

    #[test]
    fn observations_are_held_between_steps_and_rates_are_backward_differences() {
        let mut o = obs((0.0, 0.0));
        o.rate_order = 1;
        let mut r = ObserverRun::default();
        assert_eq!(o.observe(&mut r, 0.0, 1.0, 0.0, 0.001), 0.0);
        // not due until 0.05 s: held
        assert_eq!(o.observe(&mut r, 0.02, 5.0, 0.0, 0.001), 0.0);
        assert!((o.observe(&mut r, 0.05, 1.5, 0.0, 0.001) - 10.0).abs() < 1e-9);
    }

    #[test]
    fn heading_errors_wrap() {
        assert!((wrap_angle(350f64.to_radians()) + 10f64.to_radians()).abs() < 1e-12);
        assert!((wrap_angle(-190f64.to_radians()) - 170f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn task_moves_its_control_by_step_times_rate_at_its_update_step() {
        let task = Task {
            controls: vec![ControlId::Elevator],
            update_s: vec![0.1],
            limits: vec![(-1.0, 1.0)],
        };
        let mut run = TaskControlRun::start(0.0, 0.0);
        let mut last = 0.0;
        for k in 0..10 {
            last = task.update(&mut run, 0, k as f64 * 0.01, 1.0, 0.0, 0.005);
        }
        // updates at 0.0 only within 0..0.09 s
        assert!((last - 0.1).abs() < 1e-12);
        assert!((task.update(&mut run, 0, 0.1, 1.0, 0.0, 0.005) - 0.2).abs() < 1e-12);
    }

    /// Proportional part: added on top of the integrated part, starting bumplessly, and
    /// gone when its error is; the integrated part keeps only what the rates added.
    #[test]
    fn proportional_part_adds_without_memory_and_starts_without_a_jump() {
        let task = Task {
            controls: vec![ControlId::BrakeRight],
            update_s: vec![0.1],
            limits: vec![(0.0, 1.0)],
        };
        let mut run = TaskControlRun::start(0.3, 0.0);
        // first update with an offset of 0.2: the value stays 0.3 (integral 0.1)
        assert!((task.update(&mut run, 0, 0.0, 0.0, 0.2, 0.005) - 0.3).abs() < 1e-12);
        // offset grows to 0.5: value 0.6
        assert!((task.update(&mut run, 0, 0.1, 0.0, 0.5, 0.005) - 0.6).abs() < 1e-12);
        // error gone: back to the integrated part 0.1, plus 0.1 s x 1.0/s of rate
        assert!((task.update(&mut run, 0, 0.2, 1.0, 0.0, 0.005) - 0.2).abs() < 1e-12);
    }

    /// Per-task limits: the value and the integrated part stay in the task's range
    /// (a throttle task held above idle cannot wind up below it).
    #[test]
    fn task_limits_bound_the_value_and_the_integrated_part() {
        let task = Task {
            controls: vec![ControlId::ThrottleOf(0)],
            update_s: vec![0.1],
            limits: vec![(0.07, 1.0)],
        };
        let mut run = TaskControlRun::start(0.5, 0.0);
        let mut t = 0.0;
        for _ in 0..100 {
            task.update(&mut run, 0, t, -1.0, 0.0, 0.005);
            t += 0.1;
        }
        assert!((run.value - 0.07).abs() < 1e-12, "{}", run.value);
        assert!((run.integral - 0.07).abs() < 1e-12);
        // one update of +1/s lifts it at once by 0.1 (no wound-up debt to pay back)
        task.update(&mut run, 0, t, 1.0, 0.0, 0.005);
        assert!((run.value - 0.17).abs() < 1e-12, "{}", run.value);
        // a proportional part beyond the limit is clipped, the integrated part is not moved
        task.update(&mut run, 0, t + 0.1, 0.0, -0.5, 0.005);
        assert!((run.value - 0.07).abs() < 1e-12);
        assert!((run.integral - 0.17).abs() < 1e-12);
    }
}
