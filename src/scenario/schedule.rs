//! Scheduled controls: planned control time histories (seed 001 frame (17),
//! the H process in its "planned data" use) as steps, ramps at a duration or
//! at a standard rate (seed 000 Table 4), and time tables. Each segment starts
//! from the value its control has when it begins, so segments chain.

use crate::aircraft::{ControlLimit, ControlLimits, MAX_ENGINES, Table};
use crate::dynamics::Controls;
use crate::units::Dimension;

/// A control a schedule can drive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlId {
    Elevator,
    Aileron,
    Rudder,
    Flap,
    Gear,
    Spoiler,
    Airbrake,
    /// Both brakes.
    Brake,
    BrakeLeft,
    BrakeRight,
    Steering,
    /// All power levers together.
    Throttle,
    /// One power lever (0-based engine index).
    ThrottleOf(usize),
    /// An engine's running state (0-based index): 1 running, 0 failed (F processes).
    Engine(usize),
}

const NAMES: &[&str] = &[
    "elevator",
    "aileron",
    "rudder",
    "flap",
    "gear",
    "spoiler",
    "airbrake",
    "brake",
    "brake_left",
    "brake_right",
    "steering",
    "throttle",
    "throttle_1",
    "throttle_2",
    "throttle_3",
    "throttle_4",
    "engine_1",
    "engine_2",
    "engine_3",
    "engine_4",
];

impl ControlId {
    pub fn from_name(name: &str, n_engines: usize) -> Option<ControlId> {
        Some(match name {
            "elevator" => ControlId::Elevator,
            "aileron" => ControlId::Aileron,
            "rudder" => ControlId::Rudder,
            "flap" => ControlId::Flap,
            "gear" => ControlId::Gear,
            "spoiler" => ControlId::Spoiler,
            "airbrake" => ControlId::Airbrake,
            "brake" => ControlId::Brake,
            "brake_left" => ControlId::BrakeLeft,
            "brake_right" => ControlId::BrakeRight,
            "steering" => ControlId::Steering,
            "throttle" => ControlId::Throttle,
            _ => {
                let (prefix, k) = name.rsplit_once('_')?;
                let k: usize = k.parse().ok()?;
                if k == 0 || k > n_engines.min(MAX_ENGINES) {
                    return None;
                }
                match prefix {
                    "throttle" => ControlId::ThrottleOf(k - 1),
                    "engine" => ControlId::Engine(k - 1),
                    _ => return None,
                }
            }
        })
    }

    pub fn names() -> String {
        NAMES.join(", ")
    }

    /// The controls it stands for (`throttle` is every lever).
    pub fn expand(self, n_engines: usize) -> Vec<ControlId> {
        match self {
            ControlId::Throttle => (0..n_engines).map(ControlId::ThrottleOf).collect(),
            ControlId::Brake => vec![ControlId::BrakeLeft, ControlId::BrakeRight],
            other => vec![other],
        }
    }

    /// The kind of quantity its values are.
    pub fn dimension(self) -> Dimension {
        match self {
            ControlId::Elevator
            | ControlId::Aileron
            | ControlId::Rudder
            | ControlId::Flap
            | ControlId::Spoiler
            | ControlId::Airbrake
            | ControlId::Steering => Dimension::Angle,
            _ => Dimension::Dimensionless,
        }
    }

    pub fn limit(self, l: &ControlLimits) -> ControlLimit {
        match self {
            ControlId::Elevator => l.elevator,
            ControlId::Aileron => l.aileron,
            ControlId::Rudder => l.rudder,
            ControlId::Flap => l.flap,
            ControlId::Gear => l.gear,
            ControlId::Spoiler => l.spoiler,
            ControlId::Airbrake => l.airbrake,
            ControlId::Brake | ControlId::BrakeLeft | ControlId::BrakeRight => l.brake,
            ControlId::Steering => l.steering,
            ControlId::Throttle | ControlId::ThrottleOf(_) => l.throttle,
            ControlId::Engine(_) => ControlLimit {
                min: 0.0,
                max: 1.0,
                rates: [f64::INFINITY; 4],
            },
        }
    }

    /// The control's value in a set of controls.
    pub fn get(self, c: &Controls) -> f64 {
        match self {
            ControlId::Elevator => c.elevator,
            ControlId::Aileron => c.aileron,
            ControlId::Rudder => c.rudder,
            ControlId::Flap => c.flap,
            ControlId::Gear => c.gear,
            ControlId::Spoiler => c.spoiler,
            ControlId::Airbrake => c.airbrake,
            ControlId::Brake | ControlId::BrakeLeft => c.brake_left,
            ControlId::BrakeRight => c.brake_right,
            ControlId::Steering => c.steering,
            ControlId::Throttle => c.throttle[0],
            ControlId::ThrottleOf(k) => c.throttle[k],
            ControlId::Engine(k) => f64::from(u8::from(c.engine_running[k])),
        }
    }

    pub fn set(self, c: &mut Controls, value: f64) {
        match self {
            ControlId::Elevator => c.elevator = value,
            ControlId::Aileron => c.aileron = value,
            ControlId::Rudder => c.rudder = value,
            ControlId::Flap => c.flap = value,
            ControlId::Gear => c.gear = value,
            ControlId::Spoiler => c.spoiler = value,
            ControlId::Airbrake => c.airbrake = value,
            ControlId::Brake => {
                c.brake_left = value;
                c.brake_right = value;
            }
            ControlId::BrakeLeft => c.brake_left = value,
            ControlId::BrakeRight => c.brake_right = value,
            ControlId::Steering => c.steering = value,
            ControlId::Throttle => c.throttle = [value; MAX_ENGINES],
            ControlId::ThrottleOf(k) => c.throttle[k] = value,
            ControlId::Engine(k) => c.engine_running[k] = value >= 0.5,
        }
    }
}

/// What a segment does.
#[derive(Debug, Clone, PartialEq)]
pub enum SegmentShape {
    /// From the value at the segment's start to `target` (SI), added to the
    /// run's initial value when `relative`; over `duration_s`, or at
    /// `rate_per_s`, or at once.
    Ramp {
        target: f64,
        relative: bool,
        duration_s: Option<f64>,
        rate_per_s: Option<f64>,
    },
    /// A time table (absolute times, SI values).
    Table { table: Table, relative: bool },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    pub control: ControlId,
    pub start_s: f64,
    pub shape: SegmentShape,
}

/// The segments of a case, in time order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Schedule {
    segments: Vec<Segment>,
}

/// A schedule with each segment's start value known (from the initial controls).
#[derive(Debug, Clone)]
pub struct ResolvedSchedule {
    /// (segment, value at its start, value of its control at the run start)
    segments: Vec<(Segment, f64, f64)>,
}

impl Schedule {
    pub fn new(mut segments: Vec<Segment>) -> Schedule {
        segments.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        Schedule { segments }
    }

    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Resolves start values from the controls at the start of the run.
    pub fn resolve(&self, initial: &Controls) -> ResolvedSchedule {
        let mut out: Vec<(Segment, f64, f64)> = Vec::with_capacity(self.segments.len());
        for s in &self.segments {
            let base = s.control.get(initial);
            // value of this control just before the segment starts
            let previous = out
                .iter()
                .rev()
                .find(|(p, _, _)| p.control == s.control)
                .map_or(base, |(p, v0, b)| value_at(p, *v0, *b, s.start_s));
            out.push((s.clone(), previous, base));
        }
        ResolvedSchedule { segments: out }
    }
}

fn value_at(s: &Segment, v0: f64, base: f64, t: f64) -> f64 {
    match &s.shape {
        SegmentShape::Ramp {
            target,
            relative,
            duration_s,
            rate_per_s,
        } => {
            let goal = if *relative { base + target } else { *target };
            let duration = match (duration_s, rate_per_s) {
                (Some(d), _) => *d,
                (None, Some(r)) => (goal - v0).abs() / r,
                (None, None) => 0.0,
            };
            if duration <= 0.0 || t >= s.start_s + duration {
                goal
            } else {
                v0 + (goal - v0) * ((t - s.start_s) / duration).max(0.0)
            }
        }
        SegmentShape::Table { table, relative } => {
            let v = table.eval(&[t, 0.0, 0.0]);
            if *relative { base + v } else { v }
        }
    }
}

impl ResolvedSchedule {
    /// The command at time `t`: `initial` with every scheduled control set.
    pub fn command(&self, t: f64, initial: &Controls) -> Controls {
        let mut c = *initial;
        self.set_controls(t, &mut c);
        c
    }

    /// Sets every scheduled control of `c` to its value at time `t` (the others are
    /// left as they are): [`ResolvedSchedule::command`] in place.
    #[inline]
    pub fn set_controls(&self, t: f64, c: &mut Controls) {
        // (most scenarios schedule nothing: then no call)
        if !self.segments.is_empty() {
            self.set_scheduled(t, c);
        }
    }

    fn set_scheduled(&self, t: f64, c: &mut Controls) {
        for (s, v0, base) in &self.segments {
            if s.start_s <= t {
                s.control.set(c, value_at(s, *v0, *base, t));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(
        control: ControlId,
        start: f64,
        target: f64,
        relative: bool,
        duration: Option<f64>,
    ) -> Segment {
        Segment {
            control,
            start_s: start,
            shape: SegmentShape::Ramp {
                target,
                relative,
                duration_s: duration,
                rate_per_s: None,
            },
        }
    }

    #[test]
    fn doublet_from_steps_relative_to_trim() {
        let trim = Controls {
            elevator: -0.05,
            ..Controls::default()
        };
        let d = 1.0_f64.to_radians();
        let s = Schedule::new(vec![
            ramp(ControlId::Elevator, 1.0, d, true, None),
            ramp(ControlId::Elevator, 2.0, -d, true, None),
            ramp(ControlId::Elevator, 3.0, 0.0, true, None),
        ])
        .resolve(&trim);
        assert_eq!(s.command(0.5, &trim).elevator, -0.05);
        assert!((s.command(1.5, &trim).elevator - (-0.05 + d)).abs() < 1e-15);
        assert!((s.command(2.5, &trim).elevator - (-0.05 - d)).abs() < 1e-15);
        assert!((s.command(9.0, &trim).elevator + 0.05).abs() < 1e-15);
    }

    #[test]
    fn ramps_chain_from_the_previous_value_and_rates_set_the_duration() {
        let init = Controls::default();
        let segs = vec![
            ramp(ControlId::Throttle, 0.0, 1.0, false, Some(10.0)),
            Segment {
                control: ControlId::Throttle,
                start_s: 5.0,
                shape: SegmentShape::Ramp {
                    target: 0.0,
                    relative: false,
                    duration_s: None,
                    rate_per_s: Some(0.25),
                },
            },
        ];
        let s = Schedule::new(segs).resolve(&init);
        assert!((s.command(2.5, &init).throttle[1] - 0.25).abs() < 1e-12);
        // the second ramp starts at 0.5 and takes 0.5/0.25 = 2 s
        assert!((s.command(6.0, &init).throttle[0] - 0.25).abs() < 1e-12);
        assert_eq!(s.command(7.5, &init).throttle[0], 0.0);
    }
}
