//! Operational factors Φ (seed 000, "Operational factors", Table 9; sweep
//! ranges of Table 13).
//!
//! A factor is one attribute of one scenario element, addressed by the
//! element's id: an observer's goal (`O2` goal of `gamma`: the commanded
//! flight-path angle θ_G), a wind process's intensity k_W (`W2`), the runway
//! adhesion µ (`Y1`, or the case's runway), a process delay τ (`P4`), a
//! procedure's (or failure's) goal or rate factor, an event threshold
//! (`E21`), the steady crosswind.
//!
//! Why two stages: the sweep `{x_min, x_min+Δx, …, x_max}` needs only the
//! tree file, so branch counts are known (and tested) before any scenario
//! exists; [`Target::resolve`] then binds the attribute to a loaded [`Case`]
//! and checks that the element and attribute exist and the unit fits.
//! Applying a value is an in-memory edit of a cloned case ([`Target::apply`]);
//! the setters below are the only places that write into scenario data.

use crate::aircraft::table::Table;
use crate::dynamics::wind::{ProfileArgument, WindComponent};
use crate::scenario::Case;
use crate::scenario::graph::Kind;
use crate::units::{self, Dimension};
use crate::vars::Var;
use nalgebra::Vector3;

/// A factor's sweep, in SI, with the unit it was written in (for display).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The values x_min, x_min+Δx, …, x_max in SI.
    pub values_si: Vec<f64>,
    /// The unit symbol the file used (e.g. "deg").
    pub unit: String,
    /// Dimension of that unit.
    pub dimension: Dimension,
    /// Factor from SI to the written unit.
    to_display: f64,
}

impl Sweep {
    /// Parses `[x_min]` (a constant) or `[x_min, x_max, Δx]`, each with its
    /// unit ("2 deg"), all of one dimension. Errors: empty sweep, Δx zero or
    /// of the wrong sign, a range that is not a whole number of steps, mixed
    /// units.
    pub fn parse(items: &[String]) -> Result<Sweep, String> {
        let parsed: Vec<(f64, units::Unit)> = items
            .iter()
            .map(|t| units::parse_quantity(t).map_err(|e| format!("'{t}': {e}")))
            .collect::<Result<_, _>>()?;
        let Some((first, unit)) = parsed.first().cloned() else {
            return Err(
                "empty sweep: expected [x_min] or [x_min, x_max, dx], each with its unit".into(),
            );
        };
        if parsed.iter().any(|(_, u)| u.dimension != unit.dimension) {
            return Err(format!(
                "all sweep values must have one dimension (found {})",
                items.join(", ")
            ));
        }
        if !first.is_finite() {
            return Err("sweep values must be finite".into());
        }
        let values_si = match parsed.as_slice() {
            [_] => vec![first],
            [_, (max, _), (dx, _)] => {
                if !(max.is_finite() && dx.is_finite()) {
                    return Err("sweep values must be finite".into());
                }
                let span = max - first;
                if *dx == 0.0 {
                    if span != 0.0 {
                        return Err("dx is zero but x_max differs from x_min".into());
                    }
                    vec![first]
                } else if span != 0.0 && span.signum() != dx.signum() {
                    return Err(format!(
                        "dx = {} has the wrong sign: from {} to {} it must be {}",
                        items[2],
                        items[0],
                        items[1],
                        if span > 0.0 { "positive" } else { "negative" }
                    ));
                } else {
                    let steps = span / dx;
                    let n = steps.round();
                    if (steps - n).abs() > 1e-6 * n.max(1.0) {
                        return Err(format!(
                            "the range {} … {} is not a whole number of steps of {}",
                            items[0], items[1], items[2]
                        ));
                    }
                    if n > 100_000.0 {
                        return Err(format!("{n} steps: too many values in one sweep"));
                    }
                    (0..=n as usize)
                        .map(|i| {
                            let x = first + i as f64 * dx;
                            // snap values that should be exactly zero (e.g. -42 + 7·6)
                            if x.abs() < 1e-12 * dx.abs() { 0.0 } else { x }
                        })
                        .collect()
                }
            }
            _ => {
                return Err(format!(
                    "expected [x_min] or [x_min, x_max, dx], found {} values",
                    items.len()
                ));
            }
        };
        Ok(Sweep {
            values_si,
            unit: unit.symbol.to_string(),
            dimension: unit.dimension,
            to_display: unit.from_si(1.0) - unit.from_si(0.0),
        })
    }

    /// A value in the unit the file used.
    pub fn display(&self, value_si: f64) -> f64 {
        let x = value_si * self.to_display;
        // round away binary noise (0.30000000000000004 → 0.3)
        let r = (x * 1e9).round() / 1e9;
        if r == 0.0 { 0.0 } else { r }
    }

    pub fn len(&self) -> usize {
        self.values_si.len()
    }

    pub fn is_empty(&self) -> bool {
        self.values_si.is_empty()
    }
}

/// The scenario attribute a factor sets, bound to a loaded case.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Goals of an observer's elementary observers on `variable` (rate order 0).
    ObserverGoal {
        process: usize,
        observers: Vec<usize>,
    },
    /// k_W of a W process.
    WindIntensity { process: usize },
    /// µ of a Y process.
    RunwayProcessMu { process: usize },
    /// µ of the case's runway (no Y process needed).
    RunwayMu,
    /// A steady wind across the runway, m/s, + from the left (blowing to the right).
    Crosswind,
    /// τ of a process.
    ProcessDelay { process: usize },
    /// The delay of an event.
    EventDelay { event: usize },
    /// The goal of a procedure or failure (SI of its control).
    ProcedureGoal { process: usize },
    /// k_du/dt: scales the procedure's baseline rates.
    ProcedureRateFactor {
        process: usize,
        baseline_per_s: Vec<f64>,
    },
    /// The value `a` of one elementary criterion of an event.
    EventThreshold { event: usize, term: (usize, usize) },
}

/// The attributes a file may name, for error messages.
pub const ATTRIBUTES: &str = "goal (observer, with `variable`; procedure, failure), intensity (W), \
mu (Y, or element \"runway\"), crosswind (element \"wind\"), delay (process or event), \
rate_factor (procedure, failure), threshold (event)";

/// Dimension of a vocabulary variable (from its display unit).
fn var_dimension(var: Var) -> Dimension {
    units::unit(var.spec().unit).map_or(Dimension::Dimensionless, |u| u.dimension)
}

impl Target {
    /// Binds `element.attribute` to `case`, checking that the value's
    /// dimension fits. `variable` selects an observer's elementary observers;
    /// `term` an event criterion's elementary condition (`[i, j]`: the j-th
    /// condition of the i-th alternative).
    pub fn resolve(
        case: &Case,
        element: &str,
        attribute: &str,
        variable: Option<&str>,
        term: Option<(usize, usize)>,
        dimension: Dimension,
    ) -> Result<Target, String> {
        let s = &case.scenario;
        let need = |expected: Dimension| -> Result<(), String> {
            if dimension == expected {
                Ok(())
            } else {
                Err(format!(
                    "{element}.{attribute} takes a value of dimension {}, the sweep is {}",
                    expected, dimension
                ))
            }
        };
        match (element, attribute) {
            ("runway", "mu") => {
                need(Dimension::Dimensionless)?;
                return Ok(Target::RunwayMu);
            }
            ("wind", "crosswind") => {
                need(Dimension::Velocity)?;
                return Ok(Target::Crosswind);
            }
            ("runway" | "wind", _) => {
                return Err(format!(
                    "unknown attribute '{attribute}' of '{element}' (attributes: {ATTRIBUTES})"
                ));
            }
            _ => {}
        }
        if let Some(event) = s.event(element) {
            let e = &s.events[event];
            return match attribute {
                "delay" => {
                    need(Dimension::Time)?;
                    Ok(Target::EventDelay { event })
                }
                "threshold" => {
                    let n: usize = e.criterion.any_of.iter().map(Vec::len).sum();
                    let (i, j) = match term {
                        Some(t) => t,
                        None if n == 1 => (0, 0),
                        None => {
                            return Err(format!(
                                "event {element} ('{}') has {n} conditions: name one with term = [i, j]",
                                e.criterion.text
                            ));
                        }
                    };
                    let Some(cond) = e.criterion.any_of.get(i).and_then(|a| a.get(j)) else {
                        return Err(format!(
                            "event {element} has no condition term = [{i}, {j}] ('{}')",
                            e.criterion.text
                        ));
                    };
                    if let Some(v) = cond.vars.first() {
                        need(var_dimension(*v))?;
                    }
                    Ok(Target::EventThreshold {
                        event,
                        term: (i, j),
                    })
                }
                _ => Err(format!(
                    "unknown attribute '{attribute}' of event {element} (an event has: delay, threshold)"
                )),
            };
        }
        let Some(process) = s.processes.iter().position(|p| p.id == element) else {
            let mut ids: Vec<&str> = s.events.iter().map(|e| e.id.as_str()).collect();
            ids.extend(s.processes.iter().map(|p| p.id.as_str()));
            return Err(format!(
                "unknown element '{element}' in case {} (elements: {}, runway, wind)",
                case.path.display(),
                ids.join(", ")
            ));
        };
        let p = &s.processes[process];
        if attribute == "delay" {
            need(Dimension::Time)?;
            return Ok(Target::ProcessDelay { process });
        }
        match (&p.kind, attribute) {
            (Kind::Observer(list), "goal") => {
                let Some(name) = variable else {
                    return Err(format!(
                        "{element} is an observer: name the observed variable (variable = \"gamma\")"
                    ));
                };
                let var =
                    Var::from_name(name).ok_or_else(|| format!("unknown variable '{name}'"))?;
                let observers: Vec<usize> = list
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| o.variable == var && o.rate_order == 0)
                    .map(|(k, _)| k)
                    .collect();
                if observers.is_empty() {
                    let seen: Vec<&str> = list.iter().map(|o| o.variable.name()).collect();
                    return Err(format!(
                        "observer {element} has no elementary observer of '{name}' (it observes: {})",
                        seen.join(", ")
                    ));
                }
                need(var_dimension(var))?;
                Ok(Target::ObserverGoal { process, observers })
            }
            (Kind::Wind { .. }, "intensity") => {
                need(Dimension::Dimensionless)?;
                Ok(Target::WindIntensity { process })
            }
            (Kind::Runway { .. }, "mu") => {
                need(Dimension::Dimensionless)?;
                Ok(Target::RunwayProcessMu { process })
            }
            (Kind::Procedure { controls, mode, .. }, "goal") => {
                let expected = match (mode, controls.first()) {
                    (crate::scenario::graph::Mode::Thr, _) => Dimension::Velocity,
                    (_, Some(c)) => c.dimension(),
                    (_, None) => Dimension::Dimensionless,
                };
                need(expected)?;
                Ok(Target::ProcedureGoal { process })
            }
            (Kind::Procedure { rates_per_s, .. }, "rate_factor") => {
                need(Dimension::Dimensionless)?;
                Ok(Target::ProcedureRateFactor {
                    process,
                    baseline_per_s: rates_per_s.clone(),
                })
            }
            _ => Err(format!(
                "unknown attribute '{attribute}' of {element} (a {} process; attributes: {ATTRIBUTES})",
                p.letter
            )),
        }
    }

    /// Writes `value_si` into `case`.
    pub fn apply(&self, case: &mut Case, value_si: f64) {
        match self {
            Target::ObserverGoal { process, observers } => {
                set_observer_goal(case, *process, observers, value_si)
            }
            Target::WindIntensity { process } => set_wind_intensity(case, *process, value_si),
            Target::RunwayProcessMu { process } => set_runway_process_mu(case, *process, value_si),
            Target::RunwayMu => set_runway_mu(case, value_si),
            Target::Crosswind => add_crosswind(case, value_si),
            Target::ProcessDelay { process } => set_process_delay(case, *process, value_si),
            Target::EventDelay { event } => set_event_delay(case, *event, value_si),
            Target::ProcedureGoal { process } => set_procedure_goal(case, *process, value_si),
            Target::ProcedureRateFactor {
                process,
                baseline_per_s,
            } => set_procedure_rates(
                case,
                *process,
                &baseline_per_s
                    .iter()
                    .map(|r| r * value_si)
                    .collect::<Vec<_>>(),
            ),
            Target::EventThreshold { event, term } => {
                set_event_threshold(case, *event, *term, value_si)
            }
        }
    }
}

/// When a run first reads a factor's attribute: before that moment all values of
/// the factor fly alike, bit for bit, which is what lets a tree fly the prefix
/// its branches share once ([`crate::tree::share`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FirstRead {
    /// From the start: the attribute is part of the environment the model flies
    /// in (the runway's µ, a steady crosswind) and of the initial condition.
    Start,
    /// When process `k`'s source event is recognised: its delay is read then,
    /// its other attributes once it is open.
    ProcessStart(usize),
    /// When event `i` is first looked for (its if-event recognised): its
    /// criterion's thresholds and its delay are read from then on.
    EventLookedFor(usize),
}

impl FirstRead {
    /// Whether a run whose executor is in the state `executor` may have read the
    /// attribute (true from the step where it may first have been read on).
    pub fn has_come(self, executor: &crate::scenario::executor::Executor<'_>) -> bool {
        match self {
            FirstRead::Start => true,
            FirstRead::ProcessStart(k) => executor.process_started(k),
            FirstRead::EventLookedFor(i) => executor.event_looked_for(i),
        }
    }
}

impl Target {
    /// When a run first reads this attribute (see [`FirstRead`]).
    pub fn first_read(&self) -> FirstRead {
        match self {
            Target::RunwayMu | Target::Crosswind => FirstRead::Start,
            Target::ObserverGoal { process, .. }
            | Target::WindIntensity { process }
            | Target::RunwayProcessMu { process }
            | Target::ProcessDelay { process }
            | Target::ProcedureGoal { process }
            | Target::ProcedureRateFactor { process, .. } => FirstRead::ProcessStart(*process),
            Target::EventDelay { event } | Target::EventThreshold { event, .. } => {
                FirstRead::EventLookedFor(*event)
            }
        }
    }
}

/// Sets the constant goal of elementary observers `observers` of process `process`.
pub fn set_observer_goal(case: &mut Case, process: usize, observers: &[usize], goal_si: f64) {
    if let Some(Kind::Observer(list)) = case
        .scenario
        .processes
        .get_mut(process)
        .map(|p| &mut p.kind)
    {
        for &k in observers {
            if let Some(o) = list.get_mut(k) {
                o.goal = crate::pilot::Goal::Constant(goal_si);
            }
        }
    }
}

/// Sets k_W of a W process.
pub fn set_wind_intensity(case: &mut Case, process: usize, k_w: f64) {
    if let Some(Kind::Wind { intensity, .. }) = case
        .scenario
        .processes
        .get_mut(process)
        .map(|p| &mut p.kind)
    {
        *intensity = k_w;
    }
}

/// Applies a tree's fixed setting to `case`: `element.attribute` set to
/// `values_si` (of `dimension`). The one setting: `breakpoints` of a W process,
/// new argument nodes of its profile (the node values kept; as many nodes,
/// increasing, of the profile argument's dimension).
pub fn apply_setting(
    case: &mut Case,
    element: &str,
    attribute: &str,
    values_si: &[f64],
    dimension: Dimension,
) -> Result<(), String> {
    let Some(p) = case.scenario.processes.iter().find(|p| p.id == element) else {
        return Err(format!(
            "unknown element '{element}' in case {} (a setting names a W process)",
            case.path.display()
        ));
    };
    let (Kind::Wind { gate, .. }, "breakpoints") = (&p.kind, attribute) else {
        return Err(format!(
            "unknown setting '{attribute}' of {element} (a {} process; settings: breakpoints of a W process)",
            p.letter
        ));
    };
    let gate = *gate;
    let component = case
        .scenario
        .wind_components
        .iter_mut()
        .find_map(|c| match c {
            WindComponent::Gated {
                gate: g,
                argument,
                north,
                east,
                down,
                ..
            } if *g == gate => Some((argument, north, east, down)),
            _ => None,
        });
    let Some((argument, north, east, down)) = component else {
        return Err(format!("{element} has no wind profile"));
    };
    let expected = match argument {
        ProfileArgument::Time | ProfileArgument::TimeSinceOpen | ProfileArgument::PathTime => {
            Dimension::Time
        }
        ProfileArgument::Height
        | ProfileArgument::RunwayX
        | ProfileArgument::North
        | ProfileArgument::East => Dimension::Length,
    };
    if dimension != expected {
        return Err(format!(
            "{element}'s profile runs against {expected}; the values are of dimension {dimension}"
        ));
    }
    let n = north.breakpoints(0).len();
    if values_si.len() != n {
        return Err(format!(
            "{element}'s profile has {n} nodes; {} values given",
            values_si.len()
        ));
    }
    let rebuilt =
        [&*north, &*east, &*down].map(|t| Table::new_1d(values_si.to_vec(), t.values().to_vec()));
    let [Ok(n_t), Ok(e_t), Ok(d_t)] = rebuilt else {
        return Err("the nodes must be strictly increasing".into());
    };
    *north = n_t;
    *east = e_t;
    *down = d_t;
    Ok(())
}

/// Sets µ of a Y process.
pub fn set_runway_process_mu(case: &mut Case, process: usize, mu: f64) {
    if let Some(Kind::Runway { mu: m }) = case
        .scenario
        .processes
        .get_mut(process)
        .map(|p| &mut p.kind)
    {
        *m = mu;
    }
}

/// Sets the adhesion factor of the case's runway.
pub fn set_runway_mu(case: &mut Case, mu: f64) {
    case.environment.ground.runway.mu = mu;
}

/// Adds a steady uniform wind across the runway: `speed_m_s` > 0 blows from
/// the left of the runway heading to the right.
pub fn add_crosswind(case: &mut Case, speed_m_s: f64) {
    let along = case.environment.ground.along;
    // right of the heading, horizontal (NED: along × down)
    let right = along.cross(&Vector3::new(0.0, 0.0, 1.0));
    case.environment
        .wind
        .components
        .push(WindComponent::Uniform(right * speed_m_s));
}

/// Sets τ of a process.
pub fn set_process_delay(case: &mut Case, process: usize, delay_s: f64) {
    if let Some(p) = case.scenario.processes.get_mut(process) {
        p.delay_s = delay_s;
    }
}

/// Sets the delay of an event.
pub fn set_event_delay(case: &mut Case, event: usize, delay_s: f64) {
    if let Some(e) = case.scenario.events.get_mut(event) {
        e.delay_s = delay_s;
    }
}

/// Sets the goal of a procedure or failure.
pub fn set_procedure_goal(case: &mut Case, process: usize, goal_si: f64) {
    if let Some(Kind::Procedure { goal, .. }) = case
        .scenario
        .processes
        .get_mut(process)
        .map(|p| &mut p.kind)
    {
        *goal = goal_si;
    }
}

/// Sets the rates of a procedure or failure, one per control.
pub fn set_procedure_rates(case: &mut Case, process: usize, rates: &[f64]) {
    if let Some(Kind::Procedure { rates_per_s, .. }) = case
        .scenario
        .processes
        .get_mut(process)
        .map(|p| &mut p.kind)
    {
        for (r, v) in rates_per_s.iter_mut().zip(rates) {
            *r = *v;
        }
    }
}

/// Sets the threshold `a` of condition `term` of an event's criterion.
pub fn set_event_threshold(case: &mut Case, event: usize, term: (usize, usize), a: f64) {
    if let Some(c) = case
        .scenario
        .events
        .get_mut(event)
        .and_then(|e| e.criterion.any_of.get_mut(term.0))
        .and_then(|alt| alt.get_mut(term.1))
    {
        c.a = a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(items: &[&str]) -> Result<Sweep, String> {
        Sweep::parse(&items.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    }

    #[test]
    fn sweeps_of_table_13() {
        let s = sweep(&["2 deg", "16 deg", "1 deg"]).unwrap();
        assert_eq!(s.len(), 15);
        assert!((s.display(s.values_si[14]) - 16.0).abs() < 1e-9);
        assert_eq!(sweep(&["-45 deg", "45 deg", "7.5 deg"]).unwrap().len(), 13);
        assert_eq!(sweep(&["-3 m/s", "-7 m/s", "-2 m/s"]).unwrap().len(), 3);
        assert_eq!(sweep(&["1", "0.2", "-0.8"]).unwrap().len(), 2);
        assert_eq!(sweep(&["-5 %"]).unwrap().len(), 1);
        let mu = sweep(&["0.2", "0.6", "0.1"]).unwrap();
        assert_eq!(mu.len(), 5);
        assert_eq!(mu.display(mu.values_si[1]), 0.3);
    }

    #[test]
    fn bad_sweeps() {
        assert!(sweep(&[]).unwrap_err().contains("empty"));
        assert!(
            sweep(&["2 deg", "16 deg", "-1 deg"])
                .unwrap_err()
                .contains("wrong sign")
        );
        assert!(sweep(&["2 deg", "16 deg"]).is_err());
        assert!(sweep(&["2 deg", "16 m", "1 deg"]).is_err());
        assert!(
            sweep(&["0 s", "10 s", "3 s"])
                .unwrap_err()
                .contains("whole number")
        );
    }
}
