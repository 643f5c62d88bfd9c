//! The scenario executor: after every integration step it recognises events,
//! opens, freezes and closes processes (priority ξ resolves two open processes
//! that share a control: the higher runs, the other is frozen), and builds the
//! next control command from the schedule, the active processes and the
//! silicon pilot. The order of work in one step is written down here once.

use super::event::{self, EventRun, EventState, Recognition};
use super::graph::{FreezeTarget, HistoryTarget, Kind, Mode, Scenario};
use super::process::{ProcessState, ProfileArg};
use super::schedule::ControlId;
use crate::dynamics::model::{Controls, Model, Outputs, StateVec, ix};
use crate::dynamics::wind::{MAX_WIND_GATES, WindGate};
use crate::dynamics::{Divergence, Simulation};
use crate::pilot::{
    Action, ElementaryObserver, Goal, LAST_STEP_ACCELERATIONS, ObserverRun, TaskControlRun,
};
use crate::vars::{Var, VarSet};
use nalgebra::Vector3;
use serde::Serialize;

/// What the executor observes: the vocabulary variables at the time and state of
/// its command. It asks for the variables it is about to read, so that an
/// observation can compute only those ([`crate::simulate`] evaluates the model as
/// far as asked).
pub trait Observation {
    /// The values, the variables of `vars` among them exact (the others may be
    /// stale or NaN: not to be read).
    fn values_of(&mut self, vars: VarSet) -> &Outputs;

    /// The values as they stand: those of the variables asked for so far exact.
    fn values(&self) -> &Outputs;

    /// The values as the pilot's observers perceive them: those of `vars` as
    /// [`Observation::values_of`] gives them, but for the angular accelerations ṗ, q̇,
    /// ṙ, which are of the start of the integration step that reached this point
    /// ([`LAST_STEP_ACCELERATIONS`]; without such a step, of this point). They stand
    /// in the values until asked for again: [`Observation::values_of`] then gives
    /// this point's.
    fn values_perceived(&mut self, vars: VarSet) -> &Outputs {
        self.values_of(vars.union(LAST_STEP_ACCELERATIONS))
    }
}

/// All variables, computed beforehand.
impl Observation for Outputs {
    fn values_of(&mut self, _vars: VarSet) -> &Outputs {
        self
    }

    fn values(&self) -> &Outputs {
        self
    }
}

/// A process state change, for the process log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Transition {
    pub time_s: f64,
    pub process: String,
    pub kind: &'static str,
    pub from: ProcessState,
    pub to: ProcessState,
    pub reason: String,
}

/// How a scenario run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Ending {
    /// Ran to the case's duration (no stop event defined).
    Completed,
    /// The stop event was recognised.
    Stopped { event: String, time_s: f64 },
    /// A stop event exists but was not recognised before the time limit.
    TimeLimit { time_s: f64, waiting_for: String },
    /// The simulation diverged.
    Diverged { reason: String, time_s: f64 },
}

/// What a run produced besides the flight.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RunLog {
    pub events: Vec<Recognition>,
    pub processes: Vec<Transition>,
}

/// An elementary observer of an active observer process, as the executor walks it:
/// an observer of process `k`, its run state (entry `run` of
/// [`Executor::observer_runs`]), and its error (a copy of [`ObserverRun::error`], kept
/// with each observation).
#[derive(Debug, Clone, Copy)]
struct ActiveObserver<'s> {
    k: usize,
    run: usize,
    observer: &'s ElementaryObserver,
    error: f64,
}

/// Active observers that observe at the same steps: of one process, with the same
/// observation step and the same next observation (they opened together), each with a
/// constant goal (one whose goal is an H process observes only while that is open: it
/// is a group of its own). Their next observation (a copy of their
/// [`ObserverRun::next_observation_s`], kept with each observation), their variables,
/// and their entries of `active_observers`: entries `members.0..members.1` of
/// [`Executor::group_members`]. `reads` leaves out the accelerations perceived as of
/// the last step ([`LAST_STEP_ACCELERATIONS`]); `last_step`: whether a member
/// observes one of those.
#[derive(Debug, Clone, Copy)]
struct ObservationGroup {
    next_s: f64,
    reads: VarSet,
    last_step: bool,
    members: (usize, usize),
}

/// A control of an active REL or ABS procedure `k`: its target (within the control's
/// limits) and the most it moves in a step (copies of the scenario's values, made with
/// the lists), and whether it is the procedure's last and the procedure closes when its
/// controls reach their targets (it has no target event).
#[derive(Debug, Clone, Copy)]
struct ProcedureMove {
    k: usize,
    control: ControlId,
    target: f64,
    step: f64,
    last: bool,
    closes_at_target: bool,
}

/// A control of an active task process, as the executor walks it: its run state
/// (entry `run` of [`Executor::task_runs`]), the task's limits and update step of it
/// (copies of the scenario's, made with the lists), and copies of its next update
/// time and value (kept with each update), which the control holds between updates.
#[derive(Debug, Clone, Copy)]
struct ActiveTaskControl {
    run: usize,
    control: ControlId,
    limits: (f64, f64),
    update_s: f64,
    next_update_s: f64,
    value: f64,
    /// Its terms in [`Executor::active_feeds`]: `feeds.0..feeds.1`.
    feeds: (usize, usize),
}

/// An active elementary observer's term in a task control's update: entry `observer`
/// of [`Executor::active_observers`], its gain and action (copies of the scenario's,
/// made with the lists: a scenario with other values, [`Executor::with_scenario`],
/// lists anew).
#[derive(Debug, Clone, Copy)]
struct FeedTerm {
    observer: usize,
    gain: f64,
    action: Action,
}

#[derive(Debug, Clone, Default)]
struct ProcRun {
    state: Option<ProcessState>,
    open_at: Option<f64>,
    opened_s: f64,
    /// Procedure: start values; freeze: held values.
    values: Vec<f64>,
    /// Task: whether its controls' run states start from the controls' values when
    /// it is next listed active (false after it opens or is frozen).
    task_synced: bool,
    held_state: Option<StateVec>,
    washout_lp: f64,
}

impl ProcRun {
    fn state(&self) -> ProcessState {
        self.state.unwrap_or(ProcessState::NotOpen)
    }
    fn is_open(&self) -> bool {
        matches!(self.state(), ProcessState::Active | ProcessState::Frozen)
    }
}

/// Whether an observer's control feeds a task's control.
fn feeds(observer: Option<ControlId>, task: ControlId) -> bool {
    match observer {
        None => true,
        Some(ControlId::Throttle) => matches!(task, ControlId::ThrottleOf(_)),
        Some(ControlId::Brake) => matches!(task, ControlId::BrakeLeft | ControlId::BrakeRight),
        Some(c) => c == task,
    }
}

/// The scenario executor for one run.
#[derive(Clone)]
pub struct Executor<'s> {
    scenario: &'s Scenario,
    events: Vec<EventRun>,
    procs: Vec<ProcRun>,
    pub log: RunLog,
    half_step_s: f64,
    stop: Option<(String, f64)>,
    /// A process opened, closed, froze or resumed since arbitration last ran.
    dirty: bool,
    /// The controls of the processes that have opened (each once) that no active process
    /// sets this step, with the last value commanded when they were listed, which they
    /// keep (each step commands it again).
    taken_over: Vec<(ControlId, f64)>,
    /// Whether the scenario has W processes (else no command moves a wind gate).
    has_wind: bool,
    /// A process changed state since the lists of what each step walks (`taken_over`,
    /// `active_others`, `active_observers`, `active_tasks`) were made.
    lists_stale: bool,
    /// The processes of `other_procs` with something to do in their present state
    /// (active, or closed and resetting a condition: W, R, Y), ascending, but the REL
    /// and ABS procedures (`procedure_moves`).
    active_others: Vec<usize>,
    /// The controls of the active REL and ABS procedures (not in `active_others`),
    /// ascending by process.
    procedure_moves: Vec<ProcedureMove>,
    /// The elementary observers of the active observer processes, and the controls
    /// of the active task processes, in the order of work.
    active_observers: Vec<ActiveObserver<'s>>,
    active_task_controls: Vec<ActiveTaskControl>,
    /// The run states of every elementary observer of every observer process, and of
    /// every control of every task process, each process's together from its entry of
    /// `run_base` (in its list's order).
    observer_runs: Vec<ObserverRun>,
    task_runs: Vec<TaskControlRun>,
    run_base: Vec<usize>,
    /// The active observers in groups that observe together, and the entries of
    /// `active_observers` of each group, in its order.
    observation_groups: Vec<ObservationGroup>,
    group_members: Vec<usize>,
    /// The terms of the active observers in the updates of `active_task_controls`.
    active_feeds: Vec<FeedTerm>,
    /// The earliest next observation of the active observers (−∞: not known, look):
    /// before it, no observer is due and none is looked at.
    next_observation_s: f64,
    /// The processes whose source event has been recognised that have not opened yet.
    pending_opens: usize,
    /// The events not recognised for good (ascending: the order of work).
    live_events: Vec<usize>,
    /// Of those, the ones with something to do at a step as the events stood when it
    /// began: looked for with their precondition met, or just recognised, or frozen
    /// (ascending; listed anew after an event changes state).
    working_events: Vec<usize>,
    /// The entries of `observation_groups` with an observation due now (room for all
    /// of them: no allocation during the run), their variables, and the earliest next
    /// observation of the others; `due_listed`: listed at this step, by
    /// [`Executor::step_reads`], for [`Executor::observe`]; `due_last_step`: whether a
    /// due group reads the last step's accelerations.
    due_groups: Vec<usize>,
    due_reads: VarSet,
    due_last_step: bool,
    waiting_next_s: f64,
    due_listed: bool,
    /// For each task process and each of its controls: the (observer process,
    /// elementary observer) pairs that feed it.
    feeds: Vec<Vec<Vec<(usize, usize)>>>,
    /// Indices of the observer processes, the task processes, the processes that
    /// freeze a state variable, and all the others (each list ascending: the order
    /// of work is that of the scenario file).
    observer_procs: Vec<usize>,
    task_procs: Vec<usize>,
    state_freeze_procs: Vec<usize>,
    other_procs: Vec<usize>,
    /// The variables each event's criterion reads from the observation (those it
    /// memorises are read at its recognition only).
    event_reads: Vec<VarSet>,
    /// The variables the events looked for read (those not recognised with their
    /// precondition met), and whether an event has changed state since they were listed.
    looked_for_reads: VarSet,
    events_changed: bool,
    /// Per event: whether its criterion, once true, holds for good
    /// ([`super::criterion::Criterion::holds_for_good_once_true`]); and until when it
    /// sleeps (−∞: awake), out of the events' lists: one whose criterion holds for good
    /// waits for its delay with nothing to look at, and is looked at again a step
    /// before its recognition.
    holds_for_good: Vec<bool>,
    asleep_until_s: Vec<f64>,
    /// The earliest of `asleep_until_s` (∞: none asleep).
    next_wake_s: f64,
}

impl<'s> Executor<'s> {
    pub fn new(scenario: &'s Scenario, dt_s: f64) -> Executor<'s> {
        let feeds: Vec<Vec<Vec<(usize, usize)>>> = scenario
            .processes
            .iter()
            .enumerate()
            .map(|(k, p)| match &p.kind {
                Kind::Task(task) => task
                    .controls
                    .iter()
                    .map(|c| {
                        let mut list = Vec::new();
                        for (j, q) in scenario.processes.iter().enumerate() {
                            if let Kind::Observer(obs) = &q.kind {
                                for (m, eo) in obs.iter().enumerate() {
                                    if eo.task.is_none_or(|tk| tk == k) && feeds(eo.control, *c) {
                                        list.push((j, m));
                                    }
                                }
                            }
                        }
                        list
                    })
                    .collect(),
                _ => Vec::new(),
            })
            .collect();
        let of_kind = |pick: fn(&Kind) -> bool| -> Vec<usize> {
            (0..scenario.processes.len())
                .filter(|&k| pick(&scenario.processes[k].kind))
                .collect()
        };
        let event_reads = scenario
            .events
            .iter()
            .map(|e| e.criterion.variables().collect())
            .collect();
        let n_elementary = scenario
            .processes
            .iter()
            .map(|p| match &p.kind {
                Kind::Observer(list) => list.len(),
                _ => 0,
            })
            .sum();
        let n_task_controls = scenario
            .processes
            .iter()
            .map(|p| match &p.kind {
                Kind::Task(task) => task.controls.len(),
                _ => 0,
            })
            .sum();
        let (mut n_observers, mut n_controls) = (0, 0);
        let run_base = scenario
            .processes
            .iter()
            .map(|p| match &p.kind {
                Kind::Observer(list) => {
                    n_observers += list.len();
                    n_observers - list.len()
                }
                Kind::Task(task) => {
                    n_controls += task.controls.len();
                    n_controls - task.controls.len()
                }
                _ => 0,
            })
            .collect();
        Executor {
            has_wind: scenario
                .processes
                .iter()
                .any(|p| matches!(p.kind, Kind::Wind { .. })),
            event_reads,
            looked_for_reads: VarSet::EMPTY,
            events_changed: true,
            holds_for_good: scenario
                .events
                .iter()
                .map(|e| e.criterion.holds_for_good_once_true())
                .collect(),
            asleep_until_s: vec![f64::NEG_INFINITY; scenario.events.len()],
            next_wake_s: f64::INFINITY,
            observer_procs: of_kind(|k| matches!(k, Kind::Observer(_))),
            task_procs: of_kind(|k| matches!(k, Kind::Task(_))),
            state_freeze_procs: of_kind(|k| matches!(k, Kind::Freeze(FreezeTarget::State(_)))),
            other_procs: of_kind(|k| !matches!(k, Kind::Observer(_) | Kind::Task(_))),
            scenario,
            events: vec![EventRun::default(); scenario.events.len()],
            procs: vec![ProcRun::default(); scenario.processes.len()],
            log: RunLog::default(),
            half_step_s: 0.5 * dt_s,
            stop: None,
            dirty: false,
            // room for every control of every process: no allocation during the run
            taken_over: Vec::with_capacity(
                scenario.processes.iter().map(|p| p.controls().len()).sum(),
            ),
            lists_stale: true,
            active_others: Vec::with_capacity(scenario.processes.len()),
            procedure_moves: Vec::with_capacity(
                scenario.processes.iter().map(|p| p.controls().len()).sum(),
            ),
            active_observers: Vec::with_capacity(n_elementary),
            active_task_controls: Vec::with_capacity(n_task_controls),
            observer_runs: vec![ObserverRun::default(); n_elementary],
            task_runs: vec![TaskControlRun::start(0.0, 0.0); n_task_controls],
            run_base,
            active_feeds: Vec::with_capacity(
                feeds
                    .iter()
                    .map(|f| f.iter().map(Vec::len).sum::<usize>())
                    .sum(),
            ),
            next_observation_s: f64::NEG_INFINITY,
            pending_opens: 0,
            live_events: (0..scenario.events.len()).collect(),
            working_events: Vec::with_capacity(scenario.events.len()),
            observation_groups: Vec::with_capacity(n_elementary),
            group_members: Vec::with_capacity(n_elementary),
            due_groups: Vec::with_capacity(n_elementary),
            due_reads: VarSet::EMPTY,
            due_last_step: false,
            waiting_next_s: f64::INFINITY,
            due_listed: false,
            feeds,
        }
    }

    /// This executor's run state under `scenario`, which must be its own with
    /// other attribute values only (the same events and processes in the same
    /// order, as a tree branch's factor values make it): the run goes on from
    /// where it is with the new values.
    pub fn with_scenario<'t>(&self, scenario: &'t Scenario) -> Executor<'t> {
        debug_assert_eq!(scenario.events.len(), self.scenario.events.len());
        debug_assert_eq!(scenario.processes.len(), self.scenario.processes.len());
        Executor {
            scenario,
            events: self.events.clone(),
            procs: self.procs.clone(),
            log: self.log.clone(),
            half_step_s: self.half_step_s,
            stop: self.stop.clone(),
            dirty: self.dirty,
            taken_over: self.taken_over.clone(),
            has_wind: self.has_wind,
            // (the lists copy some of the scenario's values: made anew from the new one)
            lists_stale: true,
            active_others: self.active_others.clone(),
            procedure_moves: self.procedure_moves.clone(),
            // (lists of the old scenario's elements: room for as many)
            active_observers: Vec::with_capacity(self.active_observers.capacity()),
            active_task_controls: Vec::with_capacity(self.active_task_controls.capacity()),
            observer_runs: self.observer_runs.clone(),
            task_runs: self.task_runs.clone(),
            run_base: self.run_base.clone(),
            active_feeds: self.active_feeds.clone(),
            next_observation_s: self.next_observation_s,
            pending_opens: self.pending_opens,
            live_events: self.live_events.clone(),
            working_events: self.working_events.clone(),
            observation_groups: Vec::with_capacity(self.observation_groups.capacity()),
            group_members: Vec::with_capacity(self.group_members.capacity()),
            due_groups: Vec::with_capacity(self.due_groups.capacity()),
            due_reads: self.due_reads,
            due_last_step: self.due_last_step,
            waiting_next_s: self.waiting_next_s,
            due_listed: false,
            feeds: self.feeds.clone(),
            observer_procs: self.observer_procs.clone(),
            task_procs: self.task_procs.clone(),
            state_freeze_procs: self.state_freeze_procs.clone(),
            other_procs: self.other_procs.clone(),
            event_reads: self.event_reads.clone(),
            looked_for_reads: self.looked_for_reads,
            // (the new scenario's delays: every event awake, and listed anew)
            events_changed: true,
            holds_for_good: self.holds_for_good.clone(),
            asleep_until_s: vec![f64::NEG_INFINITY; self.asleep_until_s.len()],
            next_wake_s: f64::INFINITY,
        }
    }

    /// Whether process `k`'s source event has been recognised. Before, nothing
    /// reads the process's attributes (delay, goal, rates, intensity, µ, observer
    /// goals): its delay is read at that recognition, the rest once it is open.
    pub fn process_started(&self, k: usize) -> bool {
        self.procs
            .get(k)
            .is_some_and(|p| p.open_at.is_some() || p.state.is_some())
    }

    /// Whether event `i` is looked for: its if-event has been recognised, or it has
    /// none. Before, nothing reads its criterion's thresholds or its delay.
    pub fn event_looked_for(&self, i: usize) -> bool {
        self.scenario
            .events
            .get(i)
            .is_some_and(|e| e.if_event.is_none_or(|j| self.events[j].happened()))
    }

    /// Recognition times of each event (first recognition), by id.
    pub fn event_times(&self) -> Vec<(String, Option<f64>)> {
        self.scenario
            .events
            .iter()
            .zip(&self.events)
            .map(|(e, r)| (e.id.clone(), r.first_time()))
            .collect()
    }

    /// The stop event and its time, once recognised.
    pub fn stopped(&self) -> Option<&(String, f64)> {
        self.stop.as_ref()
    }

    #[cold]
    #[inline(never)]
    fn transition(&mut self, k: usize, t: f64, to: ProcessState, reason: &str) {
        let from = self.procs[k].state();
        if from == to {
            return;
        }
        self.procs[k].state = Some(to);
        self.dirty = true;
        self.lists_stale = true;
        let p = &self.scenario.processes[k];
        self.log.processes.push(Transition {
            time_s: t,
            process: p.id.clone(),
            kind: p.letter,
            from,
            to,
            reason: reason.to_string(),
        });
    }

    /// One step of scenario logic at time `t` (the state just reached): events,
    /// process life cycles, arbitration, and the command for the next step.
    /// `cmd` holds the scheduled command on entry and the command on return (written
    /// in place: no copy of the controls); `previous` is the last command issued. A
    /// control it has set once it sets at every later step, so that the caller may
    /// hand it the command it made two steps before, the schedule's controls set on it
    /// (and the rudder, which it adds the yaw damper to, reset).
    pub fn command(
        &mut self,
        t: f64,
        obs: &mut impl Observation,
        state: &StateVec,
        cmd: &mut Controls,
        previous: &Controls,
        model: &Model,
    ) {
        // 0. what the step reads, asked for at once: one observation of the state for
        // the events looked for and the observers due together (each then reads its own)
        if t >= self.next_wake_s {
            self.wake_events(t);
        }
        if self.events_changed {
            self.relist_events();
        }
        let reads = self.step_reads(t);
        if !reads.is_empty() {
            obs.values_of(reads);
        }
        // 1. events: those with something to do
        let recognized_now = !self.working_events.is_empty() && self.update_events(t, obs);
        // 2. opening and closing: a process opens or closes when its source or target
        // event is just recognised (now), or when its delayed opening is due
        if recognized_now || self.pending_opens > 0 {
            self.open_and_close(t, state, previous);
        }
        // 3. arbitration: of open processes sharing a control, the highest priority runs
        // (recomputed only when a process changed state)
        if self.dirty {
            self.arbitrate(t);
        }
        // 4. the command: what each step walks is listed anew only after a change of state
        if self.lists_stale {
            self.make_lists(t, previous, model);
        }
        // controls a process has taken over keep their last commanded value when it
        // closes (or is frozen); those an active process sets below are not listed
        for (c, value) in &self.taken_over {
            c.set(cmd, *value);
        }
        cmd.rain = previous.rain;
        cmd.runway_mu = previous.runway_mu;
        if self.has_wind {
            // (without W processes every command's gates are the initial ones)
            cmd.wind_gates = previous.wind_gates;
        }
        if !self.procedure_moves.is_empty() {
            self.move_procedures(t, cmd, previous);
        }
        let yaw_damper = if self.active_others.is_empty() {
            0.0
        } else {
            self.drive_others(t, obs, state, cmd, previous, model)
        };
        // observers observe (those with an observation due: the others would only
        // repeat their error); tasks move their controls
        if t + self.half_step_s >= self.next_observation_s {
            self.observe(t, obs);
        }
        let due_by = t + self.half_step_s;
        for i in 0..self.active_task_controls.len() {
            let tc = &self.active_task_controls[i];
            // between updates the control holds the task's value (what `Task::update`
            // returns when not due); the observers' errors count only at an update
            let (control, v) = (tc.control, tc.value);
            let v = if due_by >= tc.next_update_s {
                self.update_task_control(i, t)
            } else {
                v
            };
            control.set(cmd, v);
        }
        cmd.rudder = model
            .aircraft
            .controls
            .rudder
            .clamp(cmd.rudder + yaw_damper);
    }

    /// Step 1 of [`Executor::command`]: the events with something to do, in order;
    /// after a recognition the rest in order, as it may meet their precondition at
    /// this very step. Returns whether an event was recognised.
    fn update_events(&mut self, t: f64, obs: &mut impl Observation) -> bool {
        let mut w = 0;
        while w < self.working_events.len() {
            let i = self.working_events[w];
            w += 1;
            // (a working event's precondition is met)
            let (just, for_good) = self.update_event(i, t, obs, true);
            if just {
                self.update_after_recognition(i, t, obs, for_good);
                return true;
            }
            if for_good {
                self.forget_recognized_events();
            }
        }
        false
    }

    /// After event `i` was just recognised at `t` (`for_good`: for good), the live
    /// events after it in order, with their preconditions as they stand now.
    #[cold]
    #[inline(never)]
    fn update_after_recognition(
        &mut self,
        i: usize,
        t: f64,
        obs: &mut impl Observation,
        for_good: bool,
    ) {
        let sc = self.scenario;
        let mut recognized_for_good = for_good;
        for v in 0..self.live_events.len() {
            let k = self.live_events[v];
            if k > i {
                let pre = sc.events[k]
                    .if_event
                    .is_none_or(|j| self.events[j].happened());
                if pre && self.events[k].state == EventState::NotRecognized {
                    // (looked for: what it reads, asked for if the step has not yet)
                    obs.values_of(self.event_reads[k]);
                }
                let (_, for_good) = self.update_event(k, t, obs, pre);
                recognized_for_good |= for_good;
            }
        }
        if recognized_for_good {
            self.forget_recognized_events();
        }
    }

    /// Drops the events recognised for good from the live ones.
    #[cold]
    #[inline(never)]
    fn forget_recognized_events(&mut self) {
        let events = &self.events;
        self.live_events
            .retain(|&i| events[i].state != EventState::Recognized);
    }

    /// The events' lists anew after an event changed state: what those looked for
    /// read, and those with something to do.
    #[cold]
    #[inline(never)]
    fn relist_events(&mut self) {
        self.events_changed = false;
        self.looked_for_reads = self.events_reads();
        self.list_working_events();
    }

    /// Event `i`, whose criterion holds for good since `since_s`, sleeps at `t` until a
    /// step before its delay has passed (nothing changes for it meanwhile), if that is
    /// later.
    #[cold]
    #[inline(never)]
    fn put_to_sleep(&mut self, i: usize, since_s: f64, t: f64) {
        let dt = 2.0 * self.half_step_s;
        // recognised at the first step with t - since >= delay - half a step
        let wake_s = since_s + (self.scenario.events[i].delay_s - self.half_step_s) - dt;
        if wake_s > t {
            self.asleep_until_s[i] = wake_s;
            self.next_wake_s = self.next_wake_s.min(wake_s);
            self.events_changed = true;
        }
    }

    /// The sleeping events due by `t` wake (and are listed anew).
    #[cold]
    #[inline(never)]
    fn wake_events(&mut self, t: f64) {
        let mut next = f64::INFINITY;
        for until in &mut self.asleep_until_s {
            if *until <= t {
                *until = f64::NEG_INFINITY;
            } else if until.is_finite() {
                next = next.min(*until);
            }
        }
        self.next_wake_s = next;
        self.events_changed = true;
    }

    /// Task control `i` of `active_task_controls` at its update at `t`: its value from
    /// the errors of the observers that feed it. Returns the value.
    #[inline(never)]
    fn update_task_control(&mut self, i: usize, t: f64) -> f64 {
        let tc = self.active_task_controls[i];
        let (mut rate, mut offset) = (0.0, 0.0);
        for f in &self.active_feeds[tc.feeds.0..tc.feeds.1] {
            let u = f.gain * self.active_observers[f.observer].error;
            match f.action {
                Action::Integral => rate += u,
                Action::Proportional => offset += u,
            }
        }
        // (due: the caller has checked; the task's limits lie inside the aircraft's)
        let run = &mut self.task_runs[tc.run];
        let v = run.update_due(tc.limits, tc.update_s, t, rate, offset);
        let next_update_s = run.next_update_s;
        let tc = &mut self.active_task_controls[i];
        tc.next_update_s = next_update_s;
        tc.value = v;
        v
    }

    /// Step 4 of [`Executor::command`] for the active REL and ABS procedures: each of
    /// their controls moves toward its target at its rate; a procedure without a target
    /// event closes when all of its controls stand at theirs.
    #[inline(never)]
    fn move_procedures(&mut self, t: f64, cmd: &mut Controls, previous: &Controls) {
        let mut reached = true;
        for m in 0..self.procedure_moves.len() {
            let pm = self.procedure_moves[m];
            let current = pm.control.get(previous);
            let v = current + (pm.target - current).clamp(-pm.step, pm.step);
            reached &= (v - pm.target).abs() <= 1e-12;
            pm.control.set(cmd, v);
            if pm.last {
                if reached && pm.closes_at_target {
                    self.transition(pm.k, t, ProcessState::Closed, "objective reached");
                }
                reached = true;
            }
        }
    }

    /// Step 4 of [`Executor::command`] for the processes of `active_others` (W, R, Y,
    /// THR procedures, control histories and freezes, the yaw damper): their part of
    /// the command. Returns the yaw damper's rudder.
    #[inline(never)]
    fn drive_others(
        &mut self,
        t: f64,
        obs: &mut impl Observation,
        state: &StateVec,
        cmd: &mut Controls,
        previous: &Controls,
        model: &Model,
    ) -> f64 {
        let sc = self.scenario;
        let dt = 2.0 * self.half_step_s;
        let limits = &model.aircraft.controls;
        let mut yaw_damper = 0.0;
        for i in 0..self.active_others.len() {
            let k = self.active_others[i];
            let p = &sc.processes[k];
            let st = self.procs[k].state();
            match (&p.kind, st) {
                (Kind::Wind { gate, intensity }, ProcessState::Active)
                    if *gate < MAX_WIND_GATES && cmd.wind_gates[*gate].open_s.is_infinite() =>
                {
                    cmd.wind_gates[*gate] = WindGate {
                        open_s: self.procs[k].opened_s,
                        close_s: f64::INFINITY,
                        scale: *intensity,
                    };
                }
                (Kind::Wind { gate, .. }, ProcessState::Closed)
                    if *gate < MAX_WIND_GATES && cmd.wind_gates[*gate].close_s.is_infinite() =>
                {
                    cmd.wind_gates[*gate].close_s = t;
                }
                (
                    Kind::Rain {
                        argument,
                        table,
                        offset,
                    },
                    ProcessState::Active,
                ) => {
                    let x = profile_arg(*argument, t, self.procs[k].opened_s, state, model);
                    cmd.rain = (table.eval_1d(x) + offset).max(0.0);
                }
                (Kind::Rain { .. }, ProcessState::Closed) => cmd.rain = 0.0,
                (Kind::Runway { mu }, ProcessState::Active) => cmd.runway_mu = Some(*mu),
                (Kind::Runway { .. }, ProcessState::Closed) => cmd.runway_mu = None,
                (
                    Kind::Procedure {
                        controls,
                        mode: Mode::Thr,
                        goal,
                        rates_per_s,
                    },
                    ProcessState::Active,
                ) => {
                    // (never reached: it holds the airspeed until its target event)
                    for (j, c) in controls.iter().enumerate() {
                        let current = c.get(previous);
                        let ias = obs.values_of(VarSet::of(&[Var::Ias]))[Var::Ias as usize];
                        let err = goal - ias;
                        let deadband = 0.5;
                        let dir = if err > deadband {
                            1.0
                        } else if err < -deadband {
                            -1.0
                        } else {
                            0.0
                        };
                        c.set(
                            cmd,
                            c.limit(limits).clamp(current + dir * rates_per_s[j] * dt),
                        );
                    }
                }
                (
                    Kind::History {
                        target: HistoryTarget::Control(c),
                        table,
                        offset,
                        from_case_start,
                    },
                    ProcessState::Active,
                ) => {
                    let tt = if *from_case_start {
                        t
                    } else {
                        t - self.procs[k].opened_s
                    };
                    c.set(cmd, c.limit(limits).clamp(table.eval_1d(tt) + offset));
                }
                (Kind::Freeze(FreezeTarget::Control(c)), ProcessState::Active) => {
                    c.set(cmd, self.procs[k].values.first().copied().unwrap_or(0.0));
                }
                (Kind::YawDamper { gain, washout_s }, ProcessState::Active) => {
                    let r = state[ix::RATES + 2];
                    let run = &mut self.procs[k];
                    run.washout_lp += (r - run.washout_lp) * (dt / washout_s).min(1.0);
                    // rudder + yaws the nose left: oppose the washed-out yaw rate
                    yaw_damper += gain * (r - run.washout_lp);
                }
                _ => {}
            }
        }
        yaw_damper
    }

    /// Event `i` at `t`, as the events stand now (`pre`: whether its precondition is
    /// met, its if-event recognised): nothing if it is recognised for good or not
    /// looked for yet, else its life cycle ([`event::update`]), with its recognition
    /// logged. Returns whether it was just recognised, and whether it is now
    /// recognised for good.
    fn update_event(
        &mut self,
        i: usize,
        t: f64,
        obs: &mut impl Observation,
        pre: bool,
    ) -> (bool, bool) {
        let sc = self.scenario;
        let e = &sc.events[i];
        debug_assert_eq!(pre, e.if_event.is_none_or(|j| self.events[j].happened()));
        let run = &mut self.events[i];
        let st = run.state;
        if st == EventState::Recognized || (st == EventState::NotRecognized && !pre) {
            // recognised for good, or not looked for yet: nothing to do
            // (event::update would return at once)
            return (false, false);
        }
        // (only an event looked for with its precondition met reads its variables: the
        // step has asked for them, see `Executor::step_reads`, or the caller has)
        let just = event::update(e, run, t, obs.values(), pre, self.half_step_s);
        let now = run.state;
        let sleeps_from = if self.holds_for_good[i] {
            run.holding_since()
        } else {
            None
        };
        self.events_changed |= now != st;
        if let Some(since) = sleeps_from {
            self.put_to_sleep(i, since, t);
        }
        if just {
            self.log_recognition(i, t, obs);
        }
        (just, now == EventState::Recognized)
    }

    /// Event `i` just recognised at `t`: its recognition logged with the memorised
    /// variables (read at the recognition only), and the stop if it is the stop event.
    #[cold]
    #[inline(never)]
    fn log_recognition(&mut self, i: usize, t: f64, obs: &mut impl Observation) {
        let e = &self.scenario.events[i];
        let o = obs.values_of(e.memorize.iter().copied().collect());
        self.log.events.push(Recognition {
            event: e.id.clone(),
            name: e.name.clone(),
            time_s: t,
            memorized: e.memorize.iter().map(|v| (*v, o[*v as usize])).collect(),
        });
        if e.stop && self.stop.is_none() {
            self.stop = Some((e.id.clone(), t));
        }
    }

    /// Lists the events with something to do ([`Executor::update_event`] would do more
    /// than return): not recognised for good, and looked for with the precondition met
    /// unless already recognised (a precondition once met stays met).
    #[cold]
    #[inline(never)]
    fn list_working_events(&mut self) {
        let sc = self.scenario;
        self.working_events.clear();
        for &i in &self.live_events {
            let st = self.events[i].state;
            let pre = sc.events[i]
                .if_event
                .is_none_or(|j| self.events[j].happened());
            let asleep = self.asleep_until_s[i] > f64::NEG_INFINITY;
            if st != EventState::Recognized && (st != EventState::NotRecognized || pre) && !asleep {
                self.working_events.push(i);
            }
        }
    }

    /// Step 2 of [`Executor::command`]: processes open when their source event is
    /// just recognised (after their delay) and close when their target event is.
    #[cold]
    #[inline(never)]
    fn open_and_close(&mut self, t: f64, state: &StateVec, previous: &Controls) {
        let sc = self.scenario;
        for k in 0..sc.processes.len() {
            let p = &sc.processes[k];
            let st = self.procs[k].state();
            if st == ProcessState::NotOpen {
                if self.procs[k].open_at.is_none()
                    && self.events[p.from].state == EventState::JustRecognized
                {
                    self.procs[k].open_at = Some(t + p.delay_s);
                    self.pending_opens += 1;
                }
                if let Some(at) = self.procs[k].open_at
                    && t + self.half_step_s >= at
                {
                    self.pending_opens -= 1;
                    self.open(k, t, state, previous);
                    let reason = format!("source event {} recognised", sc.events[p.from].id);
                    self.transition(k, t, ProcessState::Active, &reason);
                }
            } else if self.procs[k].is_open()
                && let Some(to) = p.to
                && self.events[to].state == EventState::JustRecognized
            {
                let reason = format!("target event {} recognised", sc.events[to].id);
                self.transition(k, t, ProcessState::Closed, &reason);
            }
        }
    }

    /// Step 3 of [`Executor::command`]: of the open processes sharing a control, the
    /// one of the highest priority runs, the others are frozen.
    #[cold]
    #[inline(never)]
    fn arbitrate(&mut self, t: f64) {
        self.dirty = false;
        let sc = self.scenario;
        for k in 0..sc.processes.len() {
            if !self.procs[k].is_open() {
                continue;
            }
            let mine = sc.processes[k].controls();
            if mine.is_empty() {
                continue;
            }
            let blocker = (0..sc.processes.len()).find(|&j| {
                j != k
                    && self.procs[j].is_open()
                    && sc.processes[j].priority > sc.processes[k].priority
                    && sc.processes[j].controls().iter().any(|c| mine.contains(c))
            });
            match blocker {
                Some(j) => {
                    let reason = format!(
                        "{} (priority {}) holds a shared control",
                        sc.processes[j].id, sc.processes[j].priority
                    );
                    self.transition(k, t, ProcessState::Frozen, &reason);
                    self.procs[k].task_synced = false;
                }
                None if self.procs[k].state() == ProcessState::Frozen => {
                    self.transition(
                        k,
                        t,
                        ProcessState::Active,
                        "no higher-priority process holds its controls",
                    );
                }
                None => {}
            }
        }
    }

    /// Lists, after a change of state, what [`Executor::command`] walks at each step:
    /// the taken-over controls, the other processes with something to do, the active
    /// observers and the controls of the active tasks (the lists have room for all: no
    /// allocation). A task that has just become active starts from the controls'
    /// present values (`previous`).
    #[cold]
    #[inline(never)]
    fn make_lists(&mut self, t: f64, previous: &Controls, model: &Model) {
        let sc = self.scenario;
        self.taken_over.clear();
        for (k, p) in sc.processes.iter().enumerate() {
            if self.procs[k].state() != ProcessState::NotOpen {
                for c in p.controls() {
                    if !self.taken_over.iter().any(|(held, _)| held == c) {
                        self.taken_over.push((*c, c.get(previous)));
                    }
                }
            }
        }
        // an active process of those that drive controls (procedure, control history,
        // control freeze, task) sets each of its controls at every step, over the held value
        let procs = &self.procs;
        self.taken_over.retain(|(c, _)| {
            !sc.processes
                .iter()
                .zip(procs)
                .any(|(p, run)| run.state() == ProcessState::Active && p.controls().contains(c))
        });
        self.active_others.clear();
        self.procedure_moves.clear();
        for &k in &self.other_procs {
            let acts = match self.procs[k].state() {
                ProcessState::Active => true,
                // a closed W, R or Y process keeps its condition ended
                ProcessState::Closed => matches!(
                    sc.processes[k].kind,
                    Kind::Wind { .. } | Kind::Rain { .. } | Kind::Runway { .. }
                ),
                ProcessState::NotOpen | ProcessState::Frozen => false,
            };
            let moves = matches!(
                sc.processes[k].kind,
                Kind::Procedure {
                    mode: Mode::Abs | Mode::Rel,
                    ..
                }
            );
            if acts && !moves {
                self.active_others.push(k);
            }
            if let (
                ProcessState::Active,
                Kind::Procedure {
                    controls,
                    mode: mode @ (Mode::Abs | Mode::Rel),
                    goal,
                    rates_per_s,
                },
            ) = (self.procs[k].state(), &sc.processes[k].kind)
            {
                let limits = &model.aircraft.controls;
                for (j, c) in controls.iter().enumerate() {
                    let target = if *mode == Mode::Rel {
                        self.procs[k].values[j] + goal
                    } else {
                        *goal
                    };
                    self.procedure_moves.push(ProcedureMove {
                        k,
                        control: *c,
                        target: c.limit(limits).clamp(target),
                        step: rates_per_s[j] * (2.0 * self.half_step_s),
                        last: j + 1 == controls.len(),
                        closes_at_target: sc.processes[k].to.is_none(),
                    });
                }
            }
        }
        self.active_observers.clear();
        for &k in &self.observer_procs {
            if let (Kind::Observer(list), ProcessState::Active) =
                (&sc.processes[k].kind, self.procs[k].state())
            {
                let base = self.run_base[k];
                for (r, (eo, run)) in list.iter().zip(&self.observer_runs[base..]).enumerate() {
                    self.active_observers.push(ActiveObserver {
                        k,
                        run: base + r,
                        observer: eo,
                        error: run.error,
                    });
                }
            }
        }
        self.list_observation_groups();
        self.active_task_controls.clear();
        self.active_feeds.clear();
        for &k in &self.task_procs {
            let (Kind::Task(task), ProcessState::Active) =
                (&sc.processes[k].kind, self.procs[k].state())
            else {
                continue;
            };
            let base = self.run_base[k];
            if !self.procs[k].task_synced {
                for (ci, c) in task.controls.iter().enumerate() {
                    self.task_runs[base + ci] = TaskControlRun::start(c.get(previous), t);
                }
                self.procs[k].task_synced = true;
            }
            for (ci, c) in task.controls.iter().enumerate() {
                let from = self.active_feeds.len();
                for &(j, m) in &self.feeds[k][ci] {
                    // (an active observer process's elementary observers are listed
                    // together, in order)
                    if self.procs[j].state() == ProcessState::Active
                        && let Some(first) = self.active_observers.iter().position(|a| a.k == j)
                    {
                        let a = &self.active_observers[first + m];
                        debug_assert_eq!((a.k, a.run), (j, self.run_base[j] + m));
                        self.active_feeds.push(FeedTerm {
                            observer: first + m,
                            gain: a.observer.gain,
                            action: a.observer.action,
                        });
                    }
                }
                let run = &self.task_runs[base + ci];
                self.active_task_controls.push(ActiveTaskControl {
                    run: base + ci,
                    control: *c,
                    limits: task.limits[ci],
                    update_s: task.update_s[ci],
                    next_update_s: run.next_update_s,
                    value: run.value,
                    feeds: (from, self.active_feeds.len()),
                });
            }
        }
        self.next_observation_s = f64::NEG_INFINITY;
        self.due_listed = false;
        self.lists_stale = false;
    }

    /// The variables the events looked for read: those not recognised with their
    /// precondition met (an event's state or precondition changes only when some
    /// event changes state: listed anew then).
    fn events_reads(&self) -> VarSet {
        let sc = self.scenario;
        let mut reads = VarSet::EMPTY;
        for &i in &self.live_events {
            if self.events[i].state == EventState::NotRecognized
                && self.asleep_until_s[i] == f64::NEG_INFINITY
                && sc.events[i]
                    .if_event
                    .is_none_or(|j| self.events[j].happened())
            {
                reads = reads.union(self.event_reads[i]);
            }
        }
        reads
    }

    /// The variables step 1 of [`Executor::command`] at `t` reads (the events looked for)
    /// and those its observers due read, as far as the lists of the step are known
    /// (after a change of state the observers that open ask for theirs when they observe).
    #[inline]
    fn step_reads(&mut self, t: f64) -> VarSet {
        let due_by = t + self.half_step_s;
        if !self.lists_stale && due_by >= self.next_observation_s {
            self.list_due_observers(due_by);
            self.looked_for_reads.union(self.due_reads)
        } else {
            self.looked_for_reads
        }
    }

    /// Lists the active observers with an observation due by `due_by`, their variables,
    /// and the earliest next observation of the others.
    #[inline(never)]
    fn list_due_observers(&mut self, due_by: f64) {
        let mut due = VarSet::EMPTY;
        let mut last_step = false;
        self.due_groups.clear();
        let mut next_s = f64::INFINITY;
        for (g, group) in self.observation_groups.iter().enumerate() {
            // what `ObserverRun::waits` says (a NaN time waits for nothing)
            let waits = due_by < group.next_s;
            if waits {
                next_s = earliest(next_s, group.next_s);
            } else {
                due = due.union(group.reads);
                last_step |= group.last_step;
                self.due_groups.push(g);
            }
        }
        self.due_reads = due;
        self.due_last_step = last_step;
        self.waiting_next_s = next_s;
        self.due_listed = true;
    }

    /// Groups the active observers that observe at the same steps
    /// ([`ObservationGroup`]), each group in the order of its process's list (part of
    /// [`Executor::make_lists`]: no allocation).
    fn list_observation_groups(&mut self) {
        self.observation_groups.clear();
        self.group_members.clear();
        let n = self.active_observers.len();
        let runs = &self.observer_runs;
        let next_of = |a: &ActiveObserver<'_>| runs[a.run].next_observation_s();
        let together = |a: &ActiveObserver<'_>, b: &ActiveObserver<'_>| {
            a.k == b.k
                && matches!(a.observer.goal, Goal::Constant(_))
                && matches!(b.observer.goal, Goal::Constant(_))
                && a.observer.step_s.to_bits() == b.observer.step_s.to_bits()
                && next_of(a).to_bits() == next_of(b).to_bits()
        };
        for i in 0..n {
            let a = &self.active_observers[i];
            // (a group starts at its first member)
            if (0..i).any(|j| together(&self.active_observers[j], a)) {
                continue;
            }
            let from = self.group_members.len();
            let mut reads = VarSet::EMPTY;
            for j in i..n {
                let b = &self.active_observers[j];
                if j == i || together(a, b) {
                    self.group_members.push(j);
                    reads.insert(b.observer.variable);
                }
            }
            self.observation_groups.push(ObservationGroup {
                next_s: next_of(a),
                reads: reads.difference(LAST_STEP_ACCELERATIONS),
                last_step: reads.intersects(LAST_STEP_ACCELERATIONS),
                members: (from, self.group_members.len()),
            });
        }
    }

    /// The active observers with an observation due at `t` observe (the variables of
    /// all of them asked for at once); the earliest next observation is kept.
    #[inline(never)]
    fn observe(&mut self, t: f64, obs: &mut impl Observation) {
        // (listed by the step, which has asked for their variables)
        let asked = std::mem::take(&mut self.due_listed);
        if !asked {
            self.list_due_observers(t + self.half_step_s);
            self.due_listed = false;
        }
        // the earliest next observation: of those waiting here, of those due once observed
        let mut next_s = self.waiting_next_s;
        if !self.due_groups.is_empty() {
            let o = if self.due_last_step {
                obs.values_perceived(if asked { VarSet::EMPTY } else { self.due_reads })
            } else if asked {
                obs.values()
            } else {
                obs.values_of(self.due_reads)
            };
            for d in 0..self.due_groups.len() {
                let g = self.due_groups[d];
                let ObservationGroup {
                    next_s: mut group_next_s,
                    members: (from, to),
                    ..
                } = self.observation_groups[g];
                for &i in &self.group_members[from..to] {
                    let ActiveObserver { run, observer, .. } = self.active_observers[i];
                    let x = o[observer.variable as usize];
                    let goal = match observer.goal {
                        Goal::Constant(g) => Some(g),
                        Goal::History(h) => self.history_value(h, t),
                    };
                    let run = &mut self.observer_runs[run];
                    // (due: listed so)
                    if let Some(goal) = goal {
                        observer.observe_due(run, t, x, goal);
                    }
                    let error = run.error;
                    // (the same for all of the group)
                    group_next_s = run.next_observation_s();
                    self.active_observers[i].error = error;
                }
                self.observation_groups[g].next_s = group_next_s;
                next_s = earliest(next_s, group_next_s);
            }
        }
        self.next_observation_s = next_s;
    }

    /// The value of H process `h` now, if it is open.
    fn history_value(&self, h: usize, t: f64) -> Option<f64> {
        let run = &self.procs[h];
        if !run.is_open() {
            return None;
        }
        match &self.scenario.processes[h].kind {
            Kind::History {
                table,
                offset,
                from_case_start,
                ..
            } => {
                let tt = if *from_case_start {
                    t
                } else {
                    t - run.opened_s
                };
                Some(table.eval_1d(tt) + offset)
            }
            _ => None,
        }
    }

    fn open(&mut self, k: usize, t: f64, state: &StateVec, previous: &Controls) {
        let p = &self.scenario.processes[k];
        let run = &mut self.procs[k];
        run.opened_s = t;
        match &p.kind {
            Kind::Procedure { controls, .. } => {
                run.values = controls.iter().map(|c| c.get(previous)).collect()
            }
            Kind::Freeze(FreezeTarget::Control(c)) => run.values = vec![c.get(previous)],
            Kind::Freeze(FreezeTarget::State(_)) => run.held_state = Some(*state),
            Kind::Observer(list) => {
                let base = self.run_base[k];
                for r in &mut self.observer_runs[base..base + list.len()] {
                    r.reset(t);
                }
            }
            Kind::Task(_) => run.task_synced = false,
            Kind::YawDamper { .. } => run.washout_lp = state[ix::RATES + 2],
            _ => {}
        }
    }

    /// After a step: hold the frozen state variables (virtual freezing).
    #[inline]
    pub fn freeze_states(&self, sim: &mut Simulation<'_>) {
        // (most scenarios freeze none: no call then)
        if !self.state_freeze_procs.is_empty() {
            self.hold_frozen_states(sim);
        }
    }

    fn hold_frozen_states(&self, sim: &mut Simulation<'_>) {
        for &k in &self.state_freeze_procs {
            let p = &self.scenario.processes[k];
            if self.procs[k].state() != ProcessState::Active {
                continue;
            }
            let (Kind::Freeze(FreezeTarget::State(v)), Some(held)) =
                (&p.kind, &self.procs[k].held_state)
            else {
                continue;
            };
            let x = &mut sim.state;
            match v {
                Var::AltMsl => x[ix::POS + 2] = held[ix::POS + 2],
                Var::P => x[ix::RATES] = held[ix::RATES],
                Var::Q => x[ix::RATES + 1] = held[ix::RATES + 1],
                Var::R => x[ix::RATES + 2] = held[ix::RATES + 2],
                Var::Tas => {
                    let model = sim.model;
                    let pos = Vector3::new(x[0], x[1], x[2]);
                    let r_nb = crate::dynamics::model::ned_from_body(&[x[6], x[7], x[8], x[9]]);
                    let wind_b = r_nb.transpose()
                        * model
                            .env
                            .wind
                            .sample_gated(sim.time_s, &pos, &sim.controls.wind_gates)
                            .velocity_ned;
                    let v = Vector3::new(x[3], x[4], x[5]);
                    let air = v - wind_b;
                    let target = {
                        let hp = Vector3::new(held[0], held[1], held[2]);
                        let hr = crate::dynamics::model::ned_from_body(&[
                            held[6], held[7], held[8], held[9],
                        ]);
                        let hw = hr.transpose()
                            * model
                                .env
                                .wind
                                .sample_gated(sim.time_s, &hp, &sim.controls.wind_gates)
                                .velocity_ned;
                        (Vector3::new(held[3], held[4], held[5]) - hw).norm()
                    };
                    let now = air.norm();
                    if now > 0.0 {
                        let nv = air * (target / now) + wind_b;
                        x[3] = nv.x;
                        x[4] = nv.y;
                        x[5] = nv.z;
                    }
                }
                Var::Theta | Var::Phi | Var::Psi => {
                    let r = crate::dynamics::model::ned_from_body(&[x[6], x[7], x[8], x[9]]);
                    let (mut phi, mut theta, mut psi) = crate::dynamics::model::euler_from_dcm(&r);
                    let rh = crate::dynamics::model::ned_from_body(&[
                        held[6], held[7], held[8], held[9],
                    ]);
                    let (hphi, htheta, hpsi) = crate::dynamics::model::euler_from_dcm(&rh);
                    match v {
                        Var::Theta => theta = htheta,
                        Var::Phi => phi = hphi,
                        _ => psi = hpsi,
                    }
                    let q = crate::dynamics::model::quat_from_euler(phi, theta, psi);
                    for i in 0..4 {
                        x[ix::QUAT + i] = q[i];
                    }
                }
                _ => {}
            }
        }
    }

    /// Closes the log at the end of a run: open processes are reported as such.
    pub fn ending(&self, t: f64, diverged: Option<&Divergence>) -> Ending {
        if let Some(d) = diverged {
            let time_s = match d {
                Divergence::NonFinite { time_s, .. } | Divergence::OutOfLimits { time_s, .. } => {
                    *time_s
                }
            };
            return Ending::Diverged {
                reason: d.to_string(),
                time_s,
            };
        }
        if let Some((event, time_s)) = &self.stop {
            return Ending::Stopped {
                event: event.clone(),
                time_s: *time_s,
            };
        }
        match self.scenario.events.iter().find(|e| e.stop) {
            Some(e) => Ending::TimeLimit {
                time_s: t,
                waiting_for: format!("{} ({})", e.id, e.name),
            },
            None => Ending::Completed,
        }
    }
}

/// The earlier of two observation times; a NaN time counts as due at once (an
/// observer waits only while `t < next` holds, which NaN never does).
#[inline]
fn earliest(a: f64, b: f64) -> f64 {
    if b >= a {
        a
    } else if b.is_nan() {
        f64::NEG_INFINITY
    } else {
        b
    }
}

fn profile_arg(arg: ProfileArg, t: f64, opened: f64, state: &StateVec, model: &Model) -> f64 {
    match arg {
        ProfileArg::TimeSinceOpen => t - opened,
        ProfileArg::Time => t,
        ProfileArg::Height => -state[ix::POS + 2],
        ProfileArg::RunwayX => {
            model
                .env
                .ground
                .runway_xy(&Vector3::new(state[0], state[1], state[2]))
                .0
        }
    }
}
