//! Flight events (seed 001, "FLIGHT EVENT", frames (5)–(6)):
//! R[E] = {i, j^F, Nm, (v₁ … vₙ), Cr, τ, Δt}: an if-event precondition, the
//! variables memorised at recognition, the recognition criterion, the delay τ
//! (the criterion must hold that long) and the life cycle Δt of periodic events.
//!
//! States (formula (4)): NR not recognised → JR just recognised (the step it
//! happens) → FR frozen (a periodic event during its life cycle) or R
//! recognised (past). Criteria are checked after every integration step, so
//! an event's time is located to within one step.

use super::criterion::Criterion;
use crate::dynamics::model::Outputs;
use crate::vars::Var;
use serde::{Deserialize, Serialize};

/// An event as written in a case file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EventDef {
    /// Code, e.g. "E3".
    pub id: String,
    pub name: String,
    /// The precondition j^F: this event is only looked for once `if_event` has been recognised.
    #[serde(default)]
    pub if_event: Option<String>,
    /// The recognition criterion Cr, e.g. "ias >= 190 km/h".
    pub when: String,
    /// τ: how long the criterion must hold before the event is recognised, s.
    #[serde(default)]
    pub delay_s: f64,
    /// Variables memorised when the event is recognised.
    #[serde(default)]
    pub memorize: Vec<Var>,
    /// Δt: a periodic event is active this long after each recognition, then looked for again, s.
    #[serde(default)]
    pub period_s: Option<f64>,
    /// The scenario ends when this event is recognised.
    #[serde(default)]
    pub stop: bool,
}

/// Event states of formula (4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum EventState {
    NotRecognized,
    JustRecognized,
    Frozen,
    Recognized,
}

/// A validated event.
#[derive(Debug, Clone)]
pub struct Event {
    pub id: String,
    pub name: String,
    /// Index of the if-event, if any.
    pub if_event: Option<usize>,
    pub criterion: Criterion,
    pub delay_s: f64,
    pub memorize: Vec<Var>,
    pub period_s: Option<f64>,
    pub stop: bool,
}

/// One recognition, for the event log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Recognition {
    pub event: String,
    pub name: String,
    pub time_s: f64,
    /// (variable, SI value) memorised at recognition.
    pub memorized: Vec<(Var, f64)>,
}

/// The run-time state of one event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRun {
    pub state: EventState,
    /// Since when the criterion has held without interruption.
    true_since: Option<f64>,
    /// Times of every recognition.
    pub times: Vec<f64>,
}

impl Default for EventRun {
    fn default() -> Self {
        EventRun {
            state: EventState::NotRecognized,
            true_since: None,
            times: Vec::new(),
        }
    }
}

impl EventRun {
    /// Whether the event has ever been recognised.
    pub fn happened(&self) -> bool {
        !self.times.is_empty()
    }

    /// The first recognition time.
    pub fn first_time(&self) -> Option<f64> {
        self.times.first().copied()
    }

    /// Since when its criterion has held, while it is not recognised.
    pub fn holding_since(&self) -> Option<f64> {
        if self.state == EventState::NotRecognized {
            self.true_since
        } else {
            None
        }
    }
}

/// Advances one event to time `t_s` given the variables `o`; `precondition_met`
/// says whether its if-event has happened. Returns true when it is just recognised.
/// `half_step_s` absorbs the rounding of accumulated delays to the step grid.
pub fn update(
    event: &Event,
    run: &mut EventRun,
    t_s: f64,
    o: &Outputs,
    precondition_met: bool,
    half_step_s: f64,
) -> bool {
    match run.state {
        EventState::JustRecognized => {
            run.state = if event.period_s.is_some() {
                EventState::Frozen
            } else {
                EventState::Recognized
            };
        }
        EventState::Frozen => {
            let since = run.times.last().copied().unwrap_or(t_s);
            if t_s - since >= event.period_s.unwrap_or(0.0) - half_step_s {
                run.state = EventState::NotRecognized;
                run.true_since = None;
            }
            return false;
        }
        EventState::Recognized => return false,
        EventState::NotRecognized => {}
    }
    if run.state != EventState::NotRecognized || !precondition_met {
        return false;
    }
    if event.criterion.holds(o) {
        let since = *run.true_since.get_or_insert(t_s);
        if t_s - since >= event.delay_s - half_step_s {
            run.state = EventState::JustRecognized;
            run.times.push(t_s);
            run.true_since = None;
            return true;
        }
    } else {
        run.true_since = None;
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::model::N_VARS;

    fn event(when: &str, delay: f64, period: Option<f64>) -> Event {
        Event {
            id: "E".into(),
            name: "e".into(),
            if_event: None,
            criterion: Criterion::parse(when).unwrap(),
            delay_s: delay,
            memorize: vec![],
            period_s: period,
            stop: false,
        }
    }

    fn o(v: Var, x: f64) -> Outputs {
        let mut o = [0.0; N_VARS];
        o[v as usize] = x;
        o
    }

    #[test]
    fn delay_requires_the_criterion_to_hold_without_interruption() {
        let e = event("q > 0.1 rad/s", 0.5, None);
        let mut r = EventRun::default();
        let dt = 0.01;
        // holds 0.3 s, breaks, then holds again from 1.0 s: recognised at 1.5 s
        let mut recognized = None;
        for k in 0..300 {
            let t = k as f64 * dt;
            let q = if (0.0..0.3).contains(&t) || t >= 1.0 {
                0.2
            } else {
                0.0
            };
            if update(&e, &mut r, t, &o(Var::Q, q), true, dt / 2.0) {
                recognized = Some(t);
            }
        }
        assert!((recognized.unwrap() - 1.5).abs() < 1e-9, "{recognized:?}");
        assert_eq!(r.state, EventState::Recognized);
        assert_eq!(r.times.len(), 1);
    }

    #[test]
    fn just_recognized_lasts_one_step_and_periodic_events_recur_after_their_life_cycle() {
        let e = event("time >= 0 s", 0.0, Some(1.0));
        let mut r = EventRun::default();
        let dt = 0.1;
        let mut states = Vec::new();
        for k in 0..25 {
            let t = k as f64 * dt;
            update(&e, &mut r, t, &o(Var::Time, t), true, dt / 2.0);
            states.push(r.state);
        }
        assert_eq!(states[0], EventState::JustRecognized);
        assert_eq!(states[1], EventState::Frozen);
        // after 1 s of life cycle it is looked for again and recognised at once
        assert_eq!(r.times.len(), 3, "{:?}", r.times);
        assert!(
            (r.times[1] - r.times[0] - 1.1).abs() < 1e-9,
            "{:?}",
            r.times
        );
    }

    #[test]
    fn an_unmet_precondition_blocks_recognition() {
        let e = event("time >= 0 s", 0.0, None);
        let mut r = EventRun::default();
        assert!(!update(&e, &mut r, 0.0, &o(Var::Time, 0.0), false, 0.005));
        assert!(update(&e, &mut r, 0.01, &o(Var::Time, 0.01), true, 0.005));
    }
}
