//! The scenario S = Ω(E) ∪ Ω(Π) (seed 001 frame (19)) as a validated graph:
//! events are vertices, processes arcs from a source to a target event.
//! Validation happens before any run: unknown names, processes without a
//! source event, if-event cycles, two processes of equal priority driving one
//! control, and unit mistakes are errors naming the element (the case loader
//! adds the file and line).

use super::criterion::Criterion;
use super::event::{Event, EventDef};
use super::process::{ElementaryDef, LimitDef, ObserverModeDef, ProcessDef, ProfileArg};
use super::schedule::ControlId;
use crate::aircraft::{Aircraft, Table};
use crate::dynamics::wind::MAX_WIND_GATES;
use crate::pilot::{Action, ElementaryObserver, Goal, Task};
use crate::units::{self, Dimension, Unit};
use crate::vars::Var;
use nalgebra::Vector3;

/// P mode (frame (11)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Mode {
    Abs,
    Rel,
    Thr,
}

/// What an H process drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HistoryTarget {
    Control(ControlId),
    /// A vocabulary variable: only a goal for observers.
    Variable(Var),
}

/// What a freeze holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FreezeTarget {
    Control(ControlId),
    State(Var),
}

/// The validated content of a process.
#[derive(Debug, Clone)]
pub enum Kind {
    Task(Task),
    Observer(Vec<ElementaryObserver>),
    Procedure {
        controls: Vec<ControlId>,
        mode: Mode,
        goal: f64,
        rates_per_s: Vec<f64>,
    },
    Wind {
        gate: usize,
        intensity: f64,
    },
    Rain {
        argument: ProfileArg,
        table: Table,
        offset: f64,
    },
    Runway {
        mu: f64,
    },
    History {
        target: HistoryTarget,
        table: Table,
        offset: f64,
        from_case_start: bool,
    },
    YawDamper {
        gain: f64,
        washout_s: f64,
    },
    Freeze(FreezeTarget),
}

/// A validated process.
#[derive(Debug, Clone)]
pub struct Process {
    pub id: String,
    pub name: String,
    pub letter: &'static str,
    pub from: usize,
    pub to: Option<usize>,
    pub delay_s: f64,
    pub priority: u8,
    pub kind: Kind,
    /// The controls it drives (for priority arbitration), computed once.
    controls: Vec<ControlId>,
}

impl Process {
    /// The controls this process drives (for priority arbitration).
    pub fn controls(&self) -> &[ControlId] {
        &self.controls
    }

    fn driven_controls(kind: &Kind) -> Vec<ControlId> {
        match kind {
            Kind::Task(t) => t.controls.clone(),
            Kind::Procedure { controls, .. } => controls.clone(),
            Kind::History {
                target: HistoryTarget::Control(c),
                ..
            } => vec![*c],
            Kind::Freeze(FreezeTarget::Control(c)) => vec![*c],
            _ => Vec::new(),
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, Default)]
pub struct Scenario {
    pub events: Vec<Event>,
    pub processes: Vec<Process>,
    /// Gated wind components to add to the model's wind field, one per W process.
    pub wind_components: Vec<crate::dynamics::wind::WindComponent>,
}

/// An error about one element: (dotted key, reason).
pub type KeyError = (String, String);

impl Scenario {
    pub fn is_empty(&self) -> bool {
        self.events.is_empty() && self.processes.is_empty()
    }

    /// Index of an event by id.
    pub fn event(&self, id: &str) -> Option<usize> {
        self.events.iter().position(|e| e.id == id)
    }

    /// Validates events and processes against the aircraft.
    pub fn build(
        events: &[EventDef],
        processes: &[ProcessDef],
        aircraft: &Aircraft,
        runway_heading_rad: f64,
    ) -> Result<Scenario, KeyError> {
        let mut out = Scenario::default();
        for (k, e) in events.iter().enumerate() {
            let key = |f: &str| format!("events[{k}].{f}");
            if events[..k].iter().any(|p| p.id == e.id) {
                return Err((key("id"), format!("event '{}' is defined twice", e.id)));
            }
            let criterion =
                Criterion::parse(&e.when).map_err(|err| (key("when"), err.to_string()))?;
            if !(e.delay_s.is_finite() && e.delay_s >= 0.0) {
                return Err((key("delay_s"), "delay must be zero or positive".into()));
            }
            if let Some(p) = e.period_s
                && !(p.is_finite() && p > 0.0)
            {
                return Err((key("period_s"), "life cycle must be positive".into()));
            }
            out.events.push(Event {
                id: e.id.clone(),
                name: e.name.clone(),
                if_event: None,
                criterion,
                delay_s: e.delay_s,
                memorize: e.memorize.clone(),
                period_s: e.period_s,
                stop: e.stop,
            });
        }
        for (k, e) in events.iter().enumerate() {
            if let Some(f) = &e.if_event {
                let idx = out.event(f).ok_or_else(|| {
                    (
                        format!("events[{k}].if_event"),
                        format!("unknown event '{f}' (events: {})", ids(&out)),
                    )
                })?;
                out.events[k].if_event = Some(idx);
            }
        }
        // if-event cycles
        for start in 0..out.events.len() {
            let mut seen = vec![false; out.events.len()];
            let mut at = Some(start);
            while let Some(i) = at {
                if seen[i] {
                    return Err((
                        format!("events[{start}].if_event"),
                        format!("if-event cycle through '{}'", out.events[i].id),
                    ));
                }
                seen[i] = true;
                at = out.events[i].if_event;
            }
        }
        let n_engines = aircraft.engines.len();
        let control = |key: &str, name: &str| -> Result<Vec<ControlId>, KeyError> {
            ControlId::from_name(name, n_engines)
                .map(|c| c.expand(n_engines))
                .ok_or_else(|| {
                    (
                        key.to_string(),
                        format!(
                            "unknown control '{name}' (expected one of: {})",
                            ControlId::names()
                        ),
                    )
                })
        };
        // first pass: ids, so that observers can name tasks and H processes
        let process_ids: Vec<String> = processes.iter().map(|p| p.common().id).collect();
        for (k, id) in process_ids.iter().enumerate() {
            if process_ids[..k].contains(id) || out.event(id).is_some() {
                return Err((
                    format!("processes[{k}].id"),
                    format!("'{id}' is defined twice"),
                ));
            }
        }
        let mut gate = 0;
        for (k, def) in processes.iter().enumerate() {
            let key = |f: &str| format!("processes[{k}].{f}");
            let c = def.common();
            let from = out.event(&c.from).ok_or_else(|| {
                (
                    key("from"),
                    format!("unknown source event '{}' (events: {})", c.from, ids(&out)),
                )
            })?;
            let to = match &c.to {
                None => None,
                Some(t) => Some(out.event(t).ok_or_else(|| {
                    (
                        key("to"),
                        format!("unknown target event '{t}' (events: {})", ids(&out)),
                    )
                })?),
            };
            if !(c.delay_s.is_finite() && c.delay_s >= 0.0) {
                return Err((key("delay_s"), "delay must be zero or positive".into()));
            }
            let default_priority = if matches!(def, ProcessDef::Failure(_)) {
                99
            } else {
                10
            };
            let priority = c.priority.unwrap_or(default_priority);
            if priority > 99 {
                return Err((
                    key("priority"),
                    format!("priority must be 0–99, found {priority}"),
                ));
            }
            let kind = match def {
                ProcessDef::Task(t) => {
                    let mut controls = Vec::new();
                    for name in &t.controls {
                        controls.extend(control(&key("controls"), name)?);
                    }
                    if controls.is_empty() {
                        return Err((key("controls"), "a task needs at least one control".into()));
                    }
                    let update_s = match t.update_s.len() {
                        1 => vec![t.update_s[0]; controls.len()],
                        n if n == controls.len() => t.update_s.clone(),
                        n => {
                            return Err((
                                key("update_s"),
                                format!(
                                    "one step, or one per control ({}), expected; found {n}",
                                    controls.len()
                                ),
                            ));
                        }
                    };
                    if update_s.iter().any(|d| !(d.is_finite() && *d > 0.0)) {
                        return Err((key("update_s"), "update steps must be positive".into()));
                    }
                    let limits = task_limits(&key("limits"), &t.limits, &controls, aircraft)?;
                    Kind::Task(Task {
                        controls,
                        update_s,
                        limits,
                    })
                }
                ProcessDef::Observer(o) => {
                    let mut list = Vec::new();
                    for (j, e) in o.observers.iter().enumerate() {
                        list.push(elementary(
                            &format!("processes[{k}].observers[{j}]"),
                            e,
                            processes,
                            &process_ids,
                            n_engines,
                            aircraft,
                        )?);
                    }
                    if list.is_empty() {
                        return Err((
                            key("observers"),
                            "an observer needs at least one elementary observer".into(),
                        ));
                    }
                    Kind::Observer(list)
                }
                ProcessDef::Procedure(p) | ProcessDef::Failure(p) => {
                    let mut controls = Vec::new();
                    for name in &p.controls {
                        controls.extend(control(&key("controls"), name)?);
                    }
                    if controls.is_empty() {
                        return Err((
                            key("controls"),
                            "a procedure needs at least one control".into(),
                        ));
                    }
                    let mode = match p.mode.as_str() {
                        "ABS" | "abs" => Mode::Abs,
                        "REL" | "rel" => Mode::Rel,
                        "THR" | "thr" => Mode::Thr,
                        other => {
                            return Err((
                                key("mode"),
                                format!("expected \"ABS\", \"REL\" or \"THR\", found \"{other}\""),
                            ));
                        }
                    };
                    let dim = if mode == Mode::Thr {
                        Dimension::Velocity
                    } else {
                        controls[0].dimension()
                    };
                    if mode == Mode::Thr
                        && !controls
                            .iter()
                            .all(|c| matches!(c, ControlId::ThrottleOf(_)))
                    {
                        return Err((key("mode"), "THR procedures move power levers only".into()));
                    }
                    if controls
                        .iter()
                        .any(|c| c.dimension() != controls[0].dimension())
                    {
                        return Err((
                            key("controls"),
                            "all controls of a procedure must be of one kind".into(),
                        ));
                    }
                    let goal = match &p.goal {
                        Some(g) => units::parse_quantity_of(g, dim)
                            .map_err(|e| (key("goal"), e.to_string()))?,
                        None if controls.iter().all(|c| matches!(c, ControlId::Engine(_))) => 0.0,
                        None => {
                            return Err((
                                key("goal"),
                                "a goal with its unit is required (e.g. \"-8 deg\", \"100 %\")"
                                    .into(),
                            ));
                        }
                    };
                    if !(p.rate_factor.is_finite() && p.rate_factor > 0.0) {
                        return Err((key("rate_factor"), "k_du/dt must be positive".into()));
                    }
                    let rates_per_s = controls
                        .iter()
                        .map(|c| c.limit(&aircraft.controls).rates[p.rate as usize] * p.rate_factor)
                        .collect();
                    Kind::Procedure {
                        controls,
                        mode,
                        goal,
                        rates_per_s,
                    }
                }
                ProcessDef::Wind(w) => {
                    if gate >= MAX_WIND_GATES {
                        return Err((
                            key("kind"),
                            format!("at most {MAX_WIND_GATES} wind processes"),
                        ));
                    }
                    let component = wind_component(&key(""), w, gate, runway_heading_rad)?;
                    out.wind_components.push(component);
                    gate += 1;
                    if !(w.intensity.is_finite()) {
                        return Err((key("intensity"), "intensity must be finite".into()));
                    }
                    Kind::Wind {
                        gate: gate - 1,
                        intensity: w.intensity,
                    }
                }
                ProcessDef::Rain(r) => {
                    let arg = arg_unit(&key("argument_unit"), r.argument, &r.argument_unit)?;
                    let unit = units::unit_of(&r.unit, Dimension::Velocity)
                        .map_err(|e| (key("unit"), e.to_string()))?;
                    let table = Table::new_1d(
                        r.breakpoints.iter().map(|b| arg.to_si(*b)).collect(),
                        r.values.iter().map(|v| unit.to_si(*v)).collect(),
                    )
                    .map_err(|e| (key("breakpoints"), e.to_string()))?;
                    Kind::Rain {
                        argument: r.argument,
                        table,
                        offset: unit.to_si(r.offset),
                    }
                }
                ProcessDef::Runway(y) => {
                    if !(y.mu.is_finite() && (0.0..=1.5).contains(&y.mu)) {
                        return Err((
                            key("mu"),
                            format!("adhesion factor must be in [0, 1.5], found {}", y.mu),
                        ));
                    }
                    Kind::Runway { mu: y.mu }
                }
                ProcessDef::TimeHistory(h) => {
                    let target = match ControlId::from_name(&h.variable, n_engines) {
                        Some(c) => HistoryTarget::Control(c),
                        None => HistoryTarget::Variable(Var::from_name(&h.variable).ok_or_else(
                            || {
                                (
                                    key("variable"),
                                    format!(
                                        "'{}' is neither a control ({}) nor a flight variable",
                                        h.variable,
                                        ControlId::names()
                                    ),
                                )
                            },
                        )?),
                    };
                    let dim = match target {
                        HistoryTarget::Control(c) => c.dimension(),
                        HistoryTarget::Variable(v) => v.unit().dimension,
                    };
                    let unit =
                        units::unit_of(&h.unit, dim).map_err(|e| (key("unit"), e.to_string()))?;
                    let table = Table::new_1d(
                        h.time_s.clone(),
                        h.values.iter().map(|v| unit.to_si(*v)).collect(),
                    )
                    .map_err(|e| (key("time_s"), e.to_string()))?;
                    let from_case_start = match h.time_origin.as_str() {
                        "open" => false,
                        "case" => true,
                        other => {
                            return Err((
                                key("time_origin"),
                                format!("expected \"open\" or \"case\", found \"{other}\""),
                            ));
                        }
                    };
                    Kind::History {
                        target,
                        table,
                        offset: unit.scale * h.offset,
                        from_case_start,
                    }
                }
                ProcessDef::Function(b) => match b.function.as_str() {
                    "yaw_damper" => {
                        if b.washout_s.is_nan() || b.washout_s <= 0.0 {
                            return Err((
                                key("washout_s"),
                                "washout time constant must be positive".into(),
                            ));
                        }
                        Kind::YawDamper {
                            gain: b.gain,
                            washout_s: b.washout_s,
                        }
                    }
                    other => {
                        return Err((
                            key("function"),
                            format!("unknown onboard function '{other}' (expected \"yaw_damper\")"),
                        ));
                    }
                },
                ProcessDef::Freeze(z) => {
                    let target = match ControlId::from_name(&z.variable, n_engines) {
                        Some(c) => FreezeTarget::Control(c),
                        None => match Var::from_name(&z.variable) {
                            Some(
                                v @ (Var::AltMsl
                                | Var::Tas
                                | Var::Theta
                                | Var::Phi
                                | Var::Psi
                                | Var::P
                                | Var::Q
                                | Var::R),
                            ) => FreezeTarget::State(v),
                            _ => {
                                return Err((
                                    key("variable"),
                                    format!(
                                        "cannot freeze '{}': a control or one of alt_msl, tas, theta, phi, psi, p, q, r",
                                        z.variable
                                    ),
                                ));
                            }
                        },
                    };
                    Kind::Freeze(target)
                }
            };
            let priority = if matches!(kind, Kind::Freeze(_)) {
                c.priority.unwrap_or(99)
            } else {
                priority
            };
            out.processes.push(Process {
                id: c.id.clone(),
                name: c.name.clone(),
                letter: def.letter(),
                from,
                to,
                delay_s: c.delay_s,
                priority,
                controls: Process::driven_controls(&kind),
                kind,
            });
        }
        // two processes of equal priority driving one control
        for (i, a) in out.processes.iter().enumerate() {
            for (j, b) in out.processes.iter().enumerate().skip(i + 1) {
                if a.priority == b.priority {
                    let shared = a.controls().iter().find(|c| b.controls().contains(c));
                    if let Some(c) = shared {
                        return Err((
                            format!("processes[{j}].priority"),
                            format!(
                                "'{}' and '{}' both drive {c:?} with priority {}: give them different priorities",
                                a.id, b.id, a.priority
                            ),
                        ));
                    }
                }
            }
        }
        Ok(out)
    }
}

fn ids(s: &Scenario) -> String {
    s.events
        .iter()
        .map(|e| e.id.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

fn arg_unit(key: &str, arg: ProfileArg, text: &str) -> Result<Unit, KeyError> {
    let dim = match arg {
        ProfileArg::Time | ProfileArg::TimeSinceOpen => Dimension::Time,
        ProfileArg::Height | ProfileArg::RunwayX => Dimension::Length,
    };
    units::unit_of(text, dim).map_err(|e| (key.to_string(), e.to_string()))
}

fn wind_component(
    key: &str,
    w: &super::process::WindProcessDef,
    gate: usize,
    runway_heading_rad: f64,
) -> Result<crate::dynamics::wind::WindComponent, KeyError> {
    use crate::dynamics::wind::{ProfileArgument, WindComponent};
    let arg = arg_unit(&format!("{key}argument_unit"), w.argument, &w.argument_unit)?;
    let unit = units::unit_of(&w.unit, Dimension::Velocity)
        .map_err(|e| (format!("{key}unit"), e.to_string()))?;
    let n = w.breakpoints.len();
    let pick = |v: &Vec<f64>| {
        if v.is_empty() {
            vec![0.0; n]
        } else {
            v.clone()
        }
    };
    let (north, east, down) = match w.frame.as_str() {
        "ned" => (pick(&w.north), pick(&w.east), pick(&w.down)),
        "runway" => {
            let (along, right, up) = (pick(&w.along), pick(&w.right), pick(&w.up));
            let (s, c) = runway_heading_rad.sin_cos();
            let north = along
                .iter()
                .zip(&right)
                .map(|(a, r)| a * c - r * s)
                .collect();
            let east = along
                .iter()
                .zip(&right)
                .map(|(a, r)| a * s + r * c)
                .collect();
            let down = up.iter().map(|u| -u).collect();
            (north, east, down)
        }
        other => {
            return Err((
                format!("{key}frame"),
                format!("expected \"ned\" or \"runway\", found \"{other}\""),
            ));
        }
    };
    let bps: Vec<f64> = w.breakpoints.iter().map(|b| arg.to_si(*b)).collect();
    let table = |name: &str, v: Vec<f64>| {
        Table::new_1d(bps.clone(), v.iter().map(|x| unit.to_si(*x)).collect())
            .map_err(|e| (format!("{key}{name}"), e.to_string()))
    };
    let argument = match w.argument {
        ProfileArg::TimeSinceOpen => ProfileArgument::TimeSinceOpen,
        ProfileArg::Time => ProfileArgument::Time,
        ProfileArg::Height => ProfileArgument::Height,
        ProfileArg::RunwayX => ProfileArgument::RunwayX,
    };
    let (s, c) = runway_heading_rad.sin_cos();
    Ok(WindComponent::Gated {
        gate,
        argument,
        runway_along: Vector3::new(c, s, 0.0),
        north: table("north", north)?,
        east: table("east", east)?,
        down: table("down", down)?,
    })
}

fn elementary(
    key: &str,
    e: &ElementaryDef,
    processes: &[ProcessDef],
    ids: &[String],
    n_engines: usize,
    aircraft: &Aircraft,
) -> Result<ElementaryObserver, KeyError> {
    let task = match &e.task {
        None => None,
        Some(t) => {
            let i = ids
                .iter()
                .position(|x| x == t)
                .ok_or_else(|| (format!("{key}.task"), format!("unknown task '{t}'")))?;
            if !matches!(processes[i], ProcessDef::Task(_)) {
                return Err((
                    format!("{key}.task"),
                    format!("'{t}' is not a piloting task"),
                ));
            }
            Some(i)
        }
    };
    let control = match &e.control {
        None => None,
        Some(c) => {
            let id = ControlId::from_name(c, n_engines).ok_or_else(|| {
                (
                    format!("{key}.control"),
                    format!(
                        "unknown control '{c}' (expected one of: {})",
                        ControlId::names()
                    ),
                )
            })?;
            Some(id)
        }
    };
    let var_dim = e.variable.unit().dimension;
    // the goal: a quantity of the variable's kind (its rate's, if `rate`), or an H process id
    let (goal, goal_unit) = if let Some(i) = ids.iter().position(|x| x == &e.goal) {
        if !matches!(processes[i], ProcessDef::TimeHistory(_)) {
            return Err((
                format!("{key}.goal"),
                format!("'{}' is not a time history (H) process", e.goal),
            ));
        }
        (Goal::History(i), e.variable.unit())
    } else {
        let (v, unit) = units::parse_quantity(&e.goal).map_err(|err| {
            (
                format!("{key}.goal"),
                format!("{err} (or the id of an H process)"),
            )
        })?;
        let expected = if e.rate {
            rate_dimension(var_dim)
        } else {
            Some(var_dim)
        };
        if Some(unit.dimension) != expected {
            return Err((
                format!("{key}.goal"),
                format!(
                    "goal unit '{}' is a {}, but {}{} is expected",
                    unit.symbol,
                    unit.dimension,
                    if e.rate { "the rate of " } else { "" },
                    e.variable
                ),
            ));
        }
        (Goal::Constant(v), unit)
    };
    let zone = e.zone.unwrap_or([0.0, 0.0]);
    if !(zone[0] >= 0.0 && zone[1] >= zone[0]) {
        return Err((
            format!("{key}.zone"),
            format!("insensitivity zone must satisfy 0 ≤ x1 ≤ x2, found {zone:?}"),
        ));
    }
    if !(e.step_s.is_finite() && e.step_s > 0.0) {
        return Err((
            format!("{key}.step_s"),
            "observation step must be positive".into(),
        ));
    }
    // gain in display units: control unit per second per goal unit; the control is the
    // observer's own, or else its task's (an observer naming neither has no unit for its gain)
    let task_control = task.and_then(|i| match &processes[i] {
        ProcessDef::Task(t) => t
            .controls
            .first()
            .and_then(|c| ControlId::from_name(c, n_engines)),
        _ => None,
    });
    let Some(scale_control) = control.or(task_control) else {
        return Err((
            format!("{key}.control"),
            "name the control or the task the observer feeds".into(),
        ));
    };
    let control_scale = control_unit_scale(scale_control, aircraft);
    if !e.gain.is_finite() {
        return Err((format!("{key}.gain"), "gain must be finite".into()));
    }
    let gain = e.gain * control_scale / goal_unit.scale;
    Ok(ElementaryObserver {
        task,
        control,
        variable: e.variable,
        rate_order: u8::from(e.rate),
        goal,
        gain,
        action: match e.mode {
            ObserverModeDef::Integral => Action::Integral,
            ObserverModeDef::Proportional => Action::Proportional,
        },
        zone: (zone[0] * goal_unit.scale, zone[1] * goal_unit.scale),
        step_s: e.step_s,
    })
}

/// A task's control ranges: the aircraft's, narrowed by the task's `limits`.
fn task_limits(
    key: &str,
    defs: &[LimitDef],
    controls: &[ControlId],
    aircraft: &Aircraft,
) -> Result<Vec<(f64, f64)>, KeyError> {
    let n_engines = aircraft.engines.len();
    let mut out: Vec<(f64, f64)> = controls
        .iter()
        .map(|c| {
            let l = c.limit(&aircraft.controls);
            (l.min, l.max)
        })
        .collect();
    for (j, d) in defs.iter().enumerate() {
        let key = |f: &str| format!("{key}[{j}].{f}");
        let named = ControlId::from_name(&d.control, n_engines)
            .map(|c| c.expand(n_engines))
            .ok_or_else(|| {
                (
                    key("control"),
                    format!(
                        "unknown control '{}' (expected one of: {})",
                        d.control,
                        ControlId::names()
                    ),
                )
            })?;
        if !named.iter().all(|c| controls.contains(c)) {
            return Err((
                key("control"),
                format!("'{}' is not one of this task's controls", d.control),
            ));
        }
        let bound = |f: &str, text: &Option<String>| -> Result<Option<f64>, KeyError> {
            text.as_ref()
                .map(|t| {
                    units::parse_quantity_of(t, named[0].dimension())
                        .map_err(|e| (key(f), e.to_string()))
                })
                .transpose()
        };
        let (min, max) = (bound("min", &d.min)?, bound("max", &d.max)?);
        if min.is_none() && max.is_none() {
            return Err((key("min"), "give min, max or both".into()));
        }
        for (k, c) in controls
            .iter()
            .enumerate()
            .filter(|(_, c)| named.contains(c))
        {
            let (lo, hi) = out[k];
            let (new_lo, new_hi) = (min.unwrap_or(lo), max.unwrap_or(hi));
            if new_lo < lo - 1e-12 || new_hi > hi + 1e-12 || new_lo > new_hi {
                let scale = control_unit_scale(*c, aircraft);
                return Err((
                    key(if min.is_some() { "min" } else { "max" }),
                    format!(
                        "the range [{:.4}, {:.4}] must lie inside the aircraft's [{:.4}, {:.4}] (in {}) with min <= max",
                        new_lo / scale,
                        new_hi / scale,
                        lo / scale,
                        hi / scale,
                        if c.dimension() == Dimension::Angle {
                            "deg"
                        } else if scale == 0.01 {
                            "%"
                        } else {
                            "1"
                        }
                    ),
                ));
            }
            out[k] = (new_lo, new_hi);
        }
    }
    Ok(out)
}

/// The dimension of a variable's time rate.
fn rate_dimension(d: Dimension) -> Option<Dimension> {
    Some(match d {
        Dimension::Angle => Dimension::AngularRate,
        Dimension::AngularRate => Dimension::AngularAcceleration,
        Dimension::Length => Dimension::Velocity,
        Dimension::Velocity => Dimension::Acceleration,
        Dimension::Acceleration => Dimension::Jerk,
        _ => return None,
    })
}

/// Scale from a control's display unit (deg for surfaces, % for levers, 1 otherwise) to SI.
pub fn control_unit_scale(c: ControlId, _aircraft: &Aircraft) -> f64 {
    match c.dimension() {
        Dimension::Angle => std::f64::consts::PI / 180.0,
        _ if matches!(c, ControlId::Throttle | ControlId::ThrottleOf(_)) => 0.01,
        _ => 1.0,
    }
}
