//! Runs 20 s of the commuter at 100 Hz (2000 RK4 steps; `STEPS` sets the count,
//! `INTEGRATOR=heun` or `INTEGRATOR=ab2` the method): a fixed workload for instruction-count
//! profiling, e.g. `valgrind --tool=callgrind target/release/examples/profile_step`.
use recon::aircraft::Aircraft;
use recon::dynamics::atmosphere::Atmosphere;
use recon::dynamics::earth::{Origin, TangentPlane};
use recon::dynamics::ground::Runway;
use recon::dynamics::trim::{TrimRequest, trim_airborne};
use recon::dynamics::wind::WindField;
use recon::dynamics::{Controls, Environment, Integrator, Model, Simulation};
use std::path::Path;

fn main() {
    let ac =
        Aircraft::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/aircraft/commuter.toml"))
            .expect("loads");
    let mass = ac.mass_properties(0.7);
    let env = Environment::new(
        Atmosphere::default(),
        TangentPlane::new(Origin {
            lat_deg: 45.72,
            lon_deg: 16.07,
            elevation_m: 106.0,
        }),
        WindField::uniform(WindField::from_direction(28.0, 7.0)),
        Runway::default(),
    );
    let model = Model::new(ac, mass, env);
    let config = Controls {
        flap: 18f64.to_radians(),
        engine_running: [true, true, false, false],
        ..Controls::default()
    };
    let mut req = TrimRequest::level(51.44, 567.0, config);
    req.gamma_rad = -3f64.to_radians();
    let trim = trim_airborne(&model, &req).expect("trim");
    let integrator = match std::env::var("INTEGRATOR").as_deref() {
        Ok("heun") => Integrator::Heun,
        Ok("ab2") => Integrator::Ab2,
        _ => Integrator::Rk4,
    };
    let mut sim =
        Simulation::new(&model, trim.state, trim.controls, 0.01).with_integrator(integrator);
    let steps: usize = std::env::var("STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2000);
    for _ in 0..steps {
        if sim.step(&trim.controls).is_err() {
            break;
        }
    }
    println!("{}", sim.state[0]);
}
