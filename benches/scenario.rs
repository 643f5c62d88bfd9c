//! Cost of the scenario machinery (events, processes, the silicon pilot) on top of
//! the bare dynamics: the same number of 100-Hz steps of the commuter, once through
//! the executor with the S1 scenario (8 events, 15 processes, 5 piloting tasks) and
//! once as a bare RK4 loop from the same initial state.
//!
//! Run: `cargo bench --bench scenario`; it prints `scenario overhead: N %`.

use criterion::{Criterion, criterion_group, criterion_main};
use recon::dynamics::Simulation;
use recon::scenario::Case;
use recon::simulate;
use std::path::Path;
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/s1-normal-takeoff/case.toml");
    let case = Case::load(&path).expect("S1 loads");
    let model = simulate::model_of(&case);
    let (x0, u0, _) = simulate::initial_state(&case, &model).expect("initial state");
    let (_, summary, _) = simulate::run(&case).expect("S1 runs");
    let steps = summary.steps;
    c.bench_function("s1_with_scenario", |b| {
        b.iter(|| simulate::run(&case).expect("runs"))
    });
    c.bench_function("s1_bare_dynamics", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&model, x0, u0, case.dt_s);
            for _ in 0..steps {
                if sim.step(&u0).is_err() {
                    break;
                }
            }
            sim.state
        })
    });
    let reps = 20;
    let t0 = Instant::now();
    for _ in 0..reps {
        let _ = simulate::run(&case);
    }
    let with = t0.elapsed().as_secs_f64() / reps as f64;
    let t1 = Instant::now();
    for _ in 0..reps {
        let mut sim = Simulation::new(&model, x0, u0, case.dt_s);
        for _ in 0..steps {
            if sim.step(&u0).is_err() {
                break;
            }
        }
    }
    let bare = t1.elapsed().as_secs_f64() / reps as f64;
    println!(
        "scenario overhead: {:.0} % ({steps} steps: {:.2} ms with the scenario, {:.2} ms bare)",
        100.0 * (with / bare - 1.0),
        with * 1e3,
        bare * 1e3
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
