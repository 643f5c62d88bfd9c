//! The scenario language as a user writes it: validation before any run, and the
//! semantics of priorities, REL/ABS/THR goals, delays and stop events, each checked
//! against the value the seed's definitions give (seed 001 frames (5), (11), (20)).

mod common;

use common::repo;
use recon::scenario::Case;
use recon::simulate::{self, RunStatus};
use recon::vars::Var;

const HEAD: &str = r#"
[case]
aircraft = "AIRCRAFT"

[initial]
mode = "trim"
cas = "140 kt"
altitude = "5000 ft"
flap = "0 deg"
gear = "up"

[output]
duration_s = 6.0
rate_hz = 100.0
variables = ["time", "elevator", "ias", "throttle_1"]
"#;

fn case(body: &str) -> Result<Case, String> {
    case_with_head(HEAD, body)
}

/// A case of `head` (the aircraft, initial condition and output) and `body`.
fn case_with_head(head: &str, body: &str) -> Result<Case, String> {
    let dir = std::env::temp_dir().join(format!(
        "recon-lang-{}-{:x}",
        std::process::id(),
        fxhash(&format!("{head}{body}"))
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    let text = format!("{head}{body}").replace(
        "AIRCRAFT",
        &repo()
            .join("cases/aircraft/commuter.toml")
            .display()
            .to_string(),
    );
    std::fs::write(&path, text).unwrap();
    let c = Case::load(&path).map_err(|e| e.to_string());
    std::fs::remove_dir_all(&dir).unwrap();
    c
}

fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

const EVENTS: &str = r#"
[[events]]
id = "E1"
name = "start"
when = "time >= 0 s"

[[events]]
id = "E2"
name = "one second"
when = "time >= 1 s"

[[events]]
id = "E3"
name = "three seconds"
when = "time >= 3 s"
"#;

fn at(flight: &recon::simulate::Flight, var: Var, t: f64) -> f64 {
    let times = flight.column(Var::Time).unwrap();
    let k = times.iter().position(|x| (x - t).abs() < 1e-6).unwrap();
    flight.column(var).unwrap()[k]
}

#[test]
fn validation_names_the_element_and_its_line() {
    let cases = [
        (
            "[[processes]]\nkind = \"procedure\"\nid = \"P1\"\nfrom = \"E7\"\ncontrols = [\"elevator\"]\ngoal = \"1 deg\"\n",
            "unknown source event 'E7'",
            "processes[0].from",
        ),
        (
            "[[events]]\nid = \"E4\"\nname = \"x\"\nif_event = \"E9\"\nwhen = \"time > 0 s\"\n",
            "unknown event 'E9'",
            "events[3].if_event",
        ),
        (
            "[[events]]\nid = \"E4\"\nname = \"a\"\nif_event = \"E5\"\nwhen = \"time > 0 s\"\n[[events]]\nid = \"E5\"\nname = \"b\"\nif_event = \"E4\"\nwhen = \"time > 0 s\"\n",
            "if-event cycle",
            "events[3].if_event",
        ),
        (
            "[[events]]\nid = \"E4\"\nname = \"a\"\nwhen = \"ias > 5 deg\"\n",
            "the variable needs a unit of velocity",
            "events[3].when",
        ),
        (
            "[[processes]]\nkind = \"procedure\"\nid = \"P1\"\nfrom = \"E1\"\ncontrols = [\"elevator\"]\ngoal = \"1 deg\"\n[[processes]]\nkind = \"task\"\nid = \"T1\"\nfrom = \"E1\"\ncontrols = [\"elevator\"]\n",
            "both drive Elevator with priority 10",
            "processes[1].priority",
        ),
        (
            "[[processes]]\nkind = \"procedure\"\nid = \"P1\"\nfrom = \"E1\"\ncontrols = [\"elevator\"]\ngoal = \"1 kt\"\n",
            "angle",
            "processes[0].goal",
        ),
        (
            "[[processes]]\nkind = \"sorcery\"\nid = \"X\"\nfrom = \"E1\"\n",
            "unknown variant `sorcery`",
            "",
        ),
    ];
    for (body, needle, key) in cases {
        let e = case(&format!("{EVENTS}{body}")).unwrap_err();
        assert!(e.contains(needle), "{e}");
        assert!(e.contains("case.toml:"), "no file:line in {e}");
        if !key.is_empty() {
            assert!(e.contains(&format!("key '{key}'")), "{e}");
        }
    }
}

/// Of two open processes sharing a control the higher priority runs and the other is
/// frozen; when the higher one closes the lower one resumes (seed 001, frame (11)).
#[test]
fn priority_freezes_the_lower_process_and_abs_rel_goals() {
    let body = format!(
        "{EVENTS}{}",
        r#"
[[processes]]
kind = "procedure"
id = "P1"
name = "elevator to -2 deg, absolute"
from = "E1"
to = "E3"
controls = ["elevator"]
mode = "ABS"
goal = "-2 deg"
rate = "fast"
priority = 5

[[processes]]
kind = "procedure"
id = "P2"
name = "elevator up by 1 deg, relative, after 1 s + 0.5 s delay"
from = "E2"
to = "E3"
delay_s = 0.5
controls = ["elevator"]
mode = "REL"
goal = "1 deg"
rate = "fast"
priority = 20
"#
    );
    let c = case(&body).unwrap();
    let (flight, summary, log) = simulate::run(&c).unwrap();
    assert_eq!(summary.status, RunStatus::Completed);
    let deg = |x: f64| x.to_degrees();
    // P1 (ABS) reaches -2 deg at 40 deg/s within 0.1 s
    assert!((deg(at(&flight, Var::Elevator, 1.0)) + 2.0).abs() < 1e-9);
    // P2 opens at 1.5 s (E2 at 1.0 s + τ 0.5 s) from -2 deg: REL goal -2 + 1 = -1 deg
    let p2 = log
        .processes
        .iter()
        .find(|p| p.process == "P2" && p.reason.contains("source"))
        .unwrap();
    assert!(
        (p2.time_s - 1.5).abs() < 0.011,
        "P2 opened at {}",
        p2.time_s
    );
    assert!((deg(at(&flight, Var::Elevator, 1.49)) + 2.0).abs() < 1e-9);
    assert!((deg(at(&flight, Var::Elevator, 2.5)) + 1.0).abs() < 1e-9);
    let frozen = log
        .processes
        .iter()
        .find(|p| p.process == "P1" && p.reason.contains("P2"))
        .unwrap();
    assert!((frozen.time_s - 1.5).abs() < 0.011);
    // at E3 both close; the elevator keeps the last commanded value
    assert!((deg(at(&flight, Var::Elevator, 5.0)) + 1.0).abs() < 1e-9);
}

/// THR (seed 001 frame (11)): the power levers hold an airspeed. On the ground, where the
/// levers set the speed directly (in the air the elevator does), a taxi at 30 kt.
#[test]
fn thr_procedure_holds_the_airspeed() {
    let body = format!(
        "{EVENTS}{}",
        r#"
[[processes]]
kind = "procedure"
id = "P1"
name = "taxi at 30 kt by throttles"
from = "E1"
controls = ["throttle"]
mode = "THR"
goal = "30 kt"
rate = "medium"
"#
    )
    .replace("duration_s = 6.0", "duration_s = 60.0")
    .replace("mode = \"trim\"\ncas = \"140 kt\"\naltitude = \"5000 ft\"\nflap = \"0 deg\"\ngear = \"up\"", "mode = \"ground\"\nbrakes = 0.0");
    let (flight, _, _) = simulate::run(&case(&body).unwrap()).unwrap();
    let ias = flight.column(Var::Ias).unwrap();
    let times = flight.column(Var::Time).unwrap();
    // after 30 s the speed stays within the deadband (±0.5 m/s ≈ ±1 kt) plus the overshoot of a
    // lever moving at 25 %/s against a 1-2 s spool lag: ±3 kt
    for (t, v) in times.iter().zip(&ias) {
        if *t > 30.0 {
            let kt = recon::units::to_kt(*v);
            assert!((kt - 30.0).abs() < 3.0, "IAS {kt} kt at {t} s");
        }
    }
}

/// A scenario whose stop event is never recognised ends at its time limit with that status.
#[test]
fn an_unreached_stop_event_ends_at_the_time_limit() {
    let body = format!(
        "{EVENTS}[[events]]\nid = \"E99\"\nname = \"stop\"\nwhen = \"ias > 400 kt\"\nstop = true\n"
    );
    let (_, summary, log) = simulate::run(&case(&body).unwrap()).unwrap();
    match summary.status {
        RunStatus::TimeLimit {
            time_s,
            waiting_for,
        } => {
            assert!((time_s - 6.0).abs() < 1e-9);
            assert!(waiting_for.contains("E99"));
        }
        other => panic!("expected a time limit, got {other:?}"),
    }
    // E1..E3 were recognised on the step where their criterion first held
    let times: Vec<f64> = log.events.iter().map(|r| r.time_s).collect();
    assert_eq!(times.len(), 3);
    assert!(
        (times[1] - 1.0).abs() < 0.011 && (times[2] - 3.0).abs() < 0.011,
        "{times:?}"
    );
}

/// A stop event ends the run where it is recognised; memorised variables are logged.
#[test]
fn a_stop_event_ends_the_run_and_memorises_variables() {
    let body = format!(
        "{EVENTS}[[events]]\nid = \"E99\"\nname = \"stop\"\nif_event = \"E3\"\nwhen = \"time >= 0 s\"\ndelay_s = 1.0\nstop = true\nmemorize = [\"ias\", \"alt_msl\"]\n"
    );
    let (flight, summary, log) = simulate::run(&case(&body).unwrap()).unwrap();
    match &summary.status {
        RunStatus::Stopped { event, time_s } => {
            assert_eq!(event, "E99");
            assert!((time_s - 4.0).abs() < 0.011, "{time_s}");
        }
        other => panic!("{other:?}"),
    }
    let stop = log.events.iter().find(|r| r.event == "E99").unwrap();
    assert_eq!(stop.memorized.len(), 2);
    // trimmed at 140 kt: the memorised IAS is 140 kt within the drift of 4 s of trimmed flight
    assert!((recon::units::to_kt(stop.memorized[0].1) - 140.0).abs() < 0.05);
    let last_t = *flight.column(Var::Time).unwrap().last().unwrap();
    assert!((last_t - 4.0).abs() < 0.011);
}

/// Per-task control limits and the proportional observer mode are checked like the
/// rest: the element, its key and the line.
#[test]
fn task_limits_and_observer_modes_are_validated() {
    let task = |extra: &str| {
        format!(
            "{EVENTS}[[processes]]\nkind = \"task\"\nid = \"T1\"\nfrom = \"E1\"\ncontrols = [\"throttle\"]\n{extra}\n"
        )
    };
    let cases = [
        (
            task("limits = [{ control = \"elevator\", min = \"-5 deg\" }]"),
            "'elevator' is not one of this task's controls",
            "processes[0].limits[0].control",
        ),
        (
            task("limits = [{ control = \"throttle\", min = \"7 deg\" }]"),
            "",
            "processes[0].limits[0].min",
        ),
        (
            task("limits = [{ control = \"throttle\", max = \"120 %\" }]"),
            "must lie inside the aircraft's",
            "processes[0].limits[0].max",
        ),
        (
            task("limits = [{ control = \"throttle\", min = \"50 %\", max = \"20 %\" }]"),
            "min <= max",
            "processes[0].limits[0].min",
        ),
        (
            task("limits = [{ control = \"throttle\" }]"),
            "give min, max or both",
            "processes[0].limits[0].min",
        ),
        (
            task("limits = [{ control = \"nozzle\", min = \"0 %\" }]"),
            "unknown control 'nozzle'",
            "processes[0].limits[0].control",
        ),
        (
            format!(
                "{}[[processes]]\nkind = \"observer\"\nid = \"O1\"\nfrom = \"E1\"\nobservers = [{{ task = \"T1\", variable = \"ias\", goal = \"100 kt\", gain = 1.0, mode = \"derivative\" }}]\n",
                task("")
            ),
            "unknown variant `derivative`, expected `integral` or `proportional`",
            "",
        ),
    ];
    for (body, needle, key) in cases {
        let e = case(&body).unwrap_err();
        assert!(e.contains(needle), "{e}");
        assert!(e.contains("case.toml:"), "no file:line in {e}");
        if !key.is_empty() {
            assert!(e.contains(&format!("key '{key}'")), "{e}");
        }
    }
}

/// An IAS task asked for 100 kt at 140 kt pulls the levers back as far as it may: with
/// `min = "7 %"` they stop at idle, exactly; without a limit they go into reverse (the
/// aircraft's range reaches -100 %).
#[test]
fn a_task_limit_keeps_the_levers_at_or_above_idle() {
    let body = |limits: &str| {
        format!(
            "{EVENTS}{}",
            r#"
[[processes]]
kind = "task"
id = "T8"
from = "E1"
controls = ["throttle"]
update_s = [0.1]
LIMITS

[[processes]]
kind = "observer"
id = "O8"
from = "E1"
observers = [{ task = "T8", variable = "ias", goal = "100 kt", gain = -10.0 }]
"#
            .replace("LIMITS", limits)
        )
    };
    let limited = case(&body(
        r#"limits = [{ control = "throttle", min = "7 %", max = "100 %" }]"#,
    ))
    .unwrap();
    let (f, _, _) = simulate::run(&limited).unwrap();
    let lever = f.column(Var::Throttle1).unwrap();
    let lowest = lever.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((lowest - 0.07).abs() < 1e-12, "lowest lever {lowest}");
    assert!((lever[lever.len() - 1] - 0.07).abs() < 1e-12);
    let free = case(&body("")).unwrap();
    let (f, _, _) = simulate::run(&free).unwrap();
    let lowest = f
        .column(Var::Throttle1)
        .unwrap()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < -0.1,
        "without the limit the lever reaches {lowest}"
    );
}

/// The proportional mode: an observer of `time` (goal 0 s) with gain 0.5 deg per s moves
/// the elevator by 0.5 deg/s x t (u = k ε), not by its integral 0.25 deg/s² x t²
/// (the integral mode's ∫ k ε dt); the task starts without a jump. The value recorded
/// at t was commanded one integration step earlier, from the observation before it
/// (Δo = Δ = 0.05 s), so it is k (t - 0.05 s) to within the 0.01 s step.
#[test]
fn a_proportional_observer_adds_k_times_the_error() {
    let body = |mode: &str| {
        format!(
            "{EVENTS}{}",
            r#"
[[processes]]
kind = "task"
id = "T2"
from = "E1"
controls = ["elevator"]
update_s = [0.05]

[[processes]]
kind = "observer"
id = "O2"
from = "E1"
observers = [{ task = "T2", variable = "time", goal = "0 s", gain = 0.5, step_s = 0.05, mode = "MODE" }]
"#
            .replace("MODE", mode)
        )
    };
    let (f, _, _) = simulate::run(&case(&body("proportional")).unwrap()).unwrap();
    let e0 = at(&f, Var::Elevator, 0.0).to_degrees();
    for t in [1.0, 2.0, 4.0] {
        let de = at(&f, Var::Elevator, t).to_degrees() - e0;
        assert!((de - 0.5 * (t - 0.05)).abs() < 0.006, "t = {t}: {de} deg");
    }
    let (f, _, _) = simulate::run(&case(&body("integral")).unwrap()).unwrap();
    let de = at(&f, Var::Elevator, 4.0).to_degrees() - at(&f, Var::Elevator, 0.0).to_degrees();
    // integral: Σ Δ k t_i over the updates, ≈ 0.25 t² = 4 deg at 4 s
    assert!((de - 0.25 * 16.0).abs() < 0.1, "integral mode: {de} deg");
}

/// An elementary observer whose goal is an H process observes only while that process
/// is open (seed 001, frame (10): the goal is the process's value): from the first step
/// the H process is open, then every Δo of its own, while the observers of its process
/// keep theirs. O2 opens at 0 s with two proportional observers of the time, Δo = 0.1 s:
/// the first with goal H1 (0 s throughout) and k = 1 deg per s of error, the second
/// with the constant goal 0 s and k = 2 deg per s; H1 opens 0.25 s after E1. So the
/// elevator offset is t₁ + 2 t₂, the times of their last observations: t₁ = 0.25 s,
/// 0.35 s … from 0.25 s, t₂ = 0 s, 0.1 s, 0.2 s … The value recorded at t was
/// commanded a step (0.01 s) before.
#[test]
fn an_observer_with_a_history_goal_observes_from_its_opening_on_its_own_clock() {
    let body = format!(
        "{EVENTS}{}",
        r#"
[[processes]]
kind = "task"
id = "T2"
from = "E1"
controls = ["elevator"]
update_s = [0.01]

[[processes]]
kind = "time_history"
id = "H1"
from = "E1"
delay_s = 0.25
variable = "time"
unit = "s"
time_s = [0.0, 10.0]
values = [0.0, 0.0]

[[processes]]
kind = "observer"
id = "O2"
from = "E1"
observers = [
  { task = "T2", variable = "time", goal = "H1", gain = 1.0, step_s = 0.1, mode = "proportional" },
  { task = "T2", variable = "time", goal = "0 s", gain = 2.0, step_s = 0.1, mode = "proportional" },
]
"#
    );
    let (f, _, _) = simulate::run(&case(&body).unwrap()).unwrap();
    let e0 = at(&f, Var::Elevator, 0.0).to_degrees();
    // (t recorded, t₁, t₂ of the command a step before)
    for (t, t1, t2) in [
        (0.2, 0.0, 0.1),
        (0.25, 0.0, 0.2),
        (0.26, 0.25, 0.2),
        (0.31, 0.25, 0.3),
        (0.35, 0.25, 0.3),
        (0.36, 0.35, 0.3),
        (0.46, 0.45, 0.4),
    ] {
        let de = at(&f, Var::Elevator, t).to_degrees() - e0;
        let expected = t1 + 2.0 * t2;
        assert!(
            (de - expected).abs() < 1e-6,
            "t = {t} s: {de} deg, expected {expected}"
        );
    }
}

/// The executor's observation after each step keeps its model evaluation, and the next
/// step reuses it as its first RK4 stage when the actuated controls have not moved:
/// the flight must be the same to the last bit as with a fresh evaluation.
#[test]
fn reusing_the_observed_derivative_changes_no_bit_of_the_flight() {
    let c = case(EVENTS).unwrap();
    let model = simulate::model_of(&c);
    let (x0, u0, _) = simulate::initial_state(&c, &model).unwrap();
    let mut a = recon::dynamics::Simulation::new(&model, x0, u0, c.dt_s);
    let mut b = recon::dynamics::Simulation::new(&model, x0, u0, c.dt_s);
    for k in 0..600 {
        // the elevator command changes every third step (held in between, so that
        // some steps reuse the kept derivative and others cannot)
        let mut u = u0;
        u.elevator += 0.01 * ((k / 3) % 5) as f64;
        a.step(&u).unwrap();
        b.step(&u).unwrap();
        let oa = a.observe();
        let ob = b.observe_and_keep();
        assert_eq!(oa.map(f64::to_bits), ob.map(f64::to_bits));
    }
    assert_eq!(a.state, b.state);
    assert_eq!(a.controls, b.controls);
}

/// An event on the time alone waits for its delay without being looked at (the
/// executor puts it to sleep): it is recognised at the step the delay gives,
/// t − since ≥ τ − dt/2 (seed 001 frame (5)), the very step of the same criterion
/// joined to one that reads the flight (always true here), which is looked at every step.
#[test]
fn a_time_event_waiting_for_its_delay_is_recognised_at_its_step() {
    let body = r#"
[[events]]
id = "E1"
name = "one second"
when = "time >= 1 s"

[[events]]
id = "E2"
name = "then 2.5 s, on the time alone"
if_event = "E1"
when = "time > 0 s"
delay_s = 2.5

[[events]]
id = "E3"
name = "then 2.5 s, reading the airspeed too"
if_event = "E1"
when = "time > 0 s and ias >= 0 kt"
delay_s = 2.5

[[events]]
id = "E4"
name = "from 2 s, 1.25 s"
when = "time >= 2 s"
delay_s = 1.25
"#;
    let (_, summary, log) = simulate::run(&case(body).unwrap()).unwrap();
    let time_of = |id: &str| {
        log.events
            .iter()
            .find(|r| r.event == id)
            .unwrap_or_else(|| panic!("{id} recognised: {summary:?}"))
            .time_s
    };
    // E1 at 1.00 s; E2 holds from that very step (its precondition met by it), for
    // 2.5 s less half a step: 3.50 s
    assert!((time_of("E1") - 1.0).abs() < 1e-9);
    assert!((time_of("E2") - 3.5).abs() < 1e-9, "{}", time_of("E2"));
    assert_eq!(time_of("E2").to_bits(), time_of("E3").to_bits());
    // from 2.00 s, 1.25 s less half a step: 3.25 s
    assert!((time_of("E4") - 3.25).abs() < 1e-9, "{}", time_of("E4"));
}

/// The yaw damper (a B process) adds k·(r − washed-out r) to the rudder the rest of the
/// command leaves (here the trim's: nothing else moves the rudder), at every step anew:
/// with the ailerons deflected the airplane yaws, and the rudder stays within
/// k·max|r − r_lp| ≤ 2k·max|r| of its trim value, where an addition carried over from
/// step to step would run it to its stop.
#[test]
fn the_yaw_damper_adds_to_the_rudder_at_every_step_anew() {
    let body = format!(
        r#"{EVENTS}
[[processes]]
kind = "procedure"
id = "P1"
name = "ailerons 5 deg"
from = "E2"
controls = ["aileron"]
goal = "5 deg"
rate = "fast"

[[processes]]
kind = "function"
id = "B1"
name = "yaw damper"
from = "E1"
function = "yaw_damper"
gain = 1.0
washout_s = 1.0
"#
    );
    let head = HEAD.replace(
        r#"variables = ["time", "elevator", "ias", "throttle_1"]"#,
        r#"variables = ["time", "elevator", "ias", "throttle_1", "rudder", "r"]"#,
    );
    let case = case_with_head(&head, &body).unwrap();
    let (flight, _, _) = simulate::run(&case).unwrap();
    let rudder = flight.column(Var::Rudder).unwrap();
    let r = flight.column(Var::R).unwrap();
    let trim = rudder[0];
    let max_r = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let max_d = rudder.iter().fold(0.0_f64, |m, x| m.max((x - trim).abs()));
    assert!(max_r > 0.5_f64.to_radians(), "the airplane yaws: {max_r}");
    assert!(
        max_d > 0.1_f64.to_radians(),
        "the damper moves the rudder: {max_d}"
    );
    assert!(max_d <= 2.0 * max_r + 1e-9, "{max_d} > 2·{max_r}");
}
