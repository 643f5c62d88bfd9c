//! Cost of the scenario machinery (events, processes, the silicon pilot) on top of
//! the bare dynamics (the scenario issue's speed target: at most 25 % more per
//! simulated second), measured on the same flight: S1 (8 events, 15 processes, 5
//! piloting tasks, 7,554 steps of 100 Hz to its stop event) once through
//! `simulate::run`, and once as a bare loop (the default integrator, AB2, as S1 flies)
//! that replays, step by step, the control positions the scenario run commanded
//! (captured beforehand), so that both
//! fly the same takeoff and climb over the same ground contact and airborne phases.
//! Both iterations build the model and the initial state (trim), and both record the
//! flight the same way: the case's 10 Hz samples of its 37 variables through
//! `simulate::Sampler`, and both summarise it (the ranges of the recorded variables,
//! `Flight::variable_ranges`): recording and its summary are part of any simulation,
//! a bare `recon simulate` writes them too. So the difference is the executor and the
//! pilot (with its event and process log). The bench checks that the replay records the scenario run's
//! flight sample for sample.
//!
//! Run: `cargo bench --bench scenario`; besides criterion's two timings it prints the
//! overhead by the minima and by the medians of 20 interleaved pairs of single flights
//! (each flown after one of the other kind, with the other's code in the caches and
//! branch predictors), and of 20 pairs of blocks of 10 flights of each kind (flown
//! back to back as criterion flies them, the machine's drift shared by both kinds):
//! `RECON_BENCH_PAIRS` and `RECON_BENCH_BLOCK` set other numbers. On a shared machine,
//! several processes run in turn with the builds compared give steadier figures than
//! one.
//!
//! Instruction counts (repeatable on a loaded machine): with `RECON_BENCH_ONLY` set the
//! bench prepares (case, capture) and then flies one flight only, `scenario`, `bare`
//! (the replay) or `bare_idle` (the old baseline: the initial controls held, i.e. the
//! airplane standing on the runway at idle for as many steps), or none (`setup`):
//! `RECON_BENCH_ONLY=bare valgrind --tool=callgrind target/release/deps/scenario-<hash> --bench`
//! minus the same with `setup` is the flight's count. `RECON_BENCH_REPEAT=N` flies the
//! one flight N times (for a sampling profiler).

use criterion::{Criterion, criterion_group, criterion_main};
use recon::aircraft::MAX_ENGINES;
use recon::dynamics::Simulation;
use recon::dynamics::model::{CONTROL_OUTPUTS, Controls};
use recon::scenario::Case;
use recon::simulate::{self, Flight, Sampler, VarRange};
use recon::vars::{Var, VarSet};
use std::path::Path;
use std::time::Instant;

/// The actuated control positions of every step of the scenario's flight: the case
/// run with a sample at every step, each sample's controls kept.
fn captured_controls(case: &Case, u0: &Controls) -> Vec<Controls> {
    let mut every_step = case.clone();
    every_step.output_rate_hz = 1.0 / case.dt_s;
    let mut commands = Vec::new();
    // (the control positions it reads)
    simulate::run_until(&every_step, CONTROL_OUTPUTS, |o| {
        let mut c = *u0;
        c.elevator = o[Var::Elevator as usize];
        c.aileron = o[Var::Aileron as usize];
        c.rudder = o[Var::Rudder as usize];
        c.flap = o[Var::Flap as usize];
        c.gear = o[Var::Gear as usize];
        c.spoiler = o[Var::Spoiler as usize];
        c.airbrake = o[Var::Airbrake as usize];
        c.brake_left = o[Var::BrakeLeft as usize];
        c.brake_right = o[Var::BrakeRight as usize];
        c.steering = o[Var::Steering as usize];
        let levers = [Var::Throttle1, Var::Throttle2];
        for (k, v) in levers.iter().enumerate().take(MAX_ENGINES) {
            c.throttle[k] = o[*v as usize];
        }
        commands.push(c);
        false
    })
    .expect("S1 runs");
    commands
}

/// The bare flight: model, initial state, then the captured controls step by step,
/// recorded as `simulate::run` records (the first sample before the first step, one
/// every output interval, and the last state if the flight ends between two), and
/// the ranges of its recorded variables (as `simulate::run` summarises them).
fn bare_flight(case: &Case, commands: &[Controls]) -> (Flight, Vec<VarRange>) {
    let model = simulate::model_of(case);
    let (x0, u0, _) = simulate::initial_state(case, &model).expect("initial state");
    let mut sim = Simulation::new(&model, x0, u0, case.dt_s);
    let sampler = Sampler::new(case, VarSet::EMPTY);
    let mut flight = sampler.flight(case, commands.len() as u64);
    let mut values = sim.outputs();
    flight.push_sample(&values);
    let mut steps = 0;
    for c in commands {
        if sim.step(c).is_err() {
            flight.push_sample(&sim.outputs());
            let ranges = flight.variable_ranges();
            return (flight, ranges);
        }
        steps += 1;
        if sampler.due(steps) {
            sampler.sample(&mut sim, &mut values, &mut flight);
        }
    }
    if steps > 0 && !sampler.due(steps) {
        flight.push_sample(&sim.outputs());
    }
    let ranges = flight.variable_ranges();
    (flight, ranges)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn bench(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/s1-normal-takeoff/case.toml");
    let case = Case::load(&path).expect("S1 loads");
    let model = simulate::model_of(&case);
    let (_, u0, _) = simulate::initial_state(&case, &model).expect("initial state");
    let (flight, summary, _) = simulate::run(&case).expect("S1 runs");
    let commands = captured_controls(&case, &u0);
    assert_eq!(commands.len() as u64, summary.steps, "one command per step");
    // the replay flies and records the scenario's flight
    let (bare, bare_ranges) = bare_flight(&case, &commands);
    assert_eq!(bare_ranges, summary.variables, "the same summary");
    assert_eq!(bare.rows.len(), flight.rows.len(), "as many samples");
    let differing = bare
        .rows
        .iter()
        .zip(&flight.rows)
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        differing, 0,
        "the replay records the scenario run's samples"
    );
    println!(
        "bare replay: the scenario run's {} samples, bit for bit",
        bare.rows.len()
    );
    let last = flight.rows.last().expect("samples");
    let bare_last = bare.rows.last().expect("samples");
    for v in [Var::RunwayX, Var::RadioAlt, Var::Ias] {
        let j = flight.vars.iter().position(|x| *x == v).expect("recorded");
        println!(
            "{}: scenario {:.3}, bare replay {:.3} (SI)",
            v.name(),
            last[j],
            bare_last[j]
        );
    }
    // (`RECON_BENCH_REPEAT`: fly the one flight so many times, for a sampling profiler)
    let repeat: usize = std::env::var("RECON_BENCH_REPEAT")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(1);
    match std::env::var("RECON_BENCH_ONLY").as_deref() {
        Ok("setup") => return,
        Ok("scenario") => {
            for _ in 0..repeat {
                let _ = simulate::run(&case);
            }
            return;
        }
        Ok("bare") => {
            for _ in 0..repeat {
                let _ = bare_flight(&case, &commands);
            }
            return;
        }
        Ok("bare_idle") => {
            let idle = vec![u0; commands.len()];
            for _ in 0..repeat {
                let _ = bare_flight(&case, &idle);
            }
            return;
        }
        _ => {}
    }
    c.bench_function("s1_with_scenario", |b| {
        b.iter(|| simulate::run(&case).expect("runs"))
    });
    c.bench_function("s1_bare_dynamics_same_flight", |b| {
        b.iter(|| bare_flight(&case, &commands))
    });
    let env_usize = |name: &str, default: usize| -> usize {
        std::env::var(name)
            .ok()
            .and_then(|n| n.parse().ok())
            .unwrap_or(default)
    };
    let reps = env_usize("RECON_BENCH_PAIRS", 20);
    let block = env_usize("RECON_BENCH_BLOCK", 10).max(1);
    // single flights in turn (each after a flight of the other kind: caches and branch
    // predictors hold the other's code), then blocks of flights of each kind in turn
    // (as criterion times them, back to back, with the machine's drift shared)
    for (runs, label) in [(1, "interleaved pairs"), (block, "blocks")] {
        let (mut with, mut bare) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            for _ in 0..runs {
                let t0 = Instant::now();
                let _ = simulate::run(&case);
                with.push(t0.elapsed().as_secs_f64());
            }
            for _ in 0..runs {
                let t1 = Instant::now();
                let _ = bare_flight(&case, &commands);
                bare.push(t1.elapsed().as_secs_f64());
            }
        }
        let (with_min, bare_min) = (
            with.iter().copied().fold(f64::INFINITY, f64::min),
            bare.iter().copied().fold(f64::INFINITY, f64::min),
        );
        let (with, bare) = (median(with), median(bare));
        println!(
            "{label} ({reps} x {runs} flights of each): minima {:.3} ms with the scenario, {:.3} ms bare: {:.1} %; \
             medians {:.3} ms, {:.3} ms: {:.1} % ({} steps)",
            with_min * 1e3,
            bare_min * 1e3,
            100.0 * (with_min / bare_min - 1.0),
            with * 1e3,
            bare * 1e3,
            100.0 * (with / bare - 1.0),
            summary.steps,
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
