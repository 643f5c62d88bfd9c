//! S1 through the scenario executor (MODE=scenario, default) or as a bare RK4 loop of the
//! same number of steps (MODE=bare): a fixed workload for instruction counts, e.g.
//! `MODE=bare valgrind --tool=callgrind target/release/examples/profile_scenario`.
use recon::dynamics::Simulation;
use recon::scenario::Case;
use recon::simulate;
use std::path::Path;

fn main() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/s1-normal-takeoff/case.toml");
    let Ok(case) = Case::load(&path) else { return };
    let model = simulate::model_of(&case);
    let Ok((x0, u0, _)) = simulate::initial_state(&case, &model) else {
        return;
    };
    if std::env::var("MODE").as_deref() == Ok("bare") {
        // as many steps as S1 takes to its stop event (`MODE=scenario` prints it)
        let steps: usize = std::env::var("STEPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(7569);
        let mut sim = Simulation::new(&model, x0, u0, case.dt_s);
        for _ in 0..steps {
            if sim.step(&u0).is_err() {
                break;
            }
        }
        println!("{}", sim.state[0]);
    } else if let Ok((_, summary, _)) = simulate::run(&case) {
        println!("{} steps", summary.steps);
    }
}
