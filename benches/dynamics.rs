//! Speed of the 6-DOF model: one step of the commuter at 100 Hz with each
//! integration method (AB2, the default: one derivative evaluation a step in
//! the air; Heun: two; RK4: four), one evaluation, and the real-time factor
//! that follows.
//!
//! The flight: level at 461 m above the runway, controls held (AB2 steps once started).
//!
//! Run: `cargo bench --bench dynamics`. The real-time factors are printed as
//! `real-time factor (ab2): N x` (simulated seconds per wall second, one core).

use criterion::{Criterion, criterion_group, criterion_main};
use recon::aircraft::Aircraft;
use recon::dynamics::atmosphere::Atmosphere;
use recon::dynamics::earth::{Origin, TangentPlane};
use recon::dynamics::ground::Runway;
use recon::dynamics::trim::{TrimRequest, trim_airborne};
use recon::dynamics::wind::WindField;
use recon::dynamics::{Controls, Environment, Integrator, Model, Simulation};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn model() -> Model {
    let ac =
        Aircraft::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/aircraft/commuter.toml"))
            .expect("commuter loads");
    let mass = ac.mass_properties(0.7);
    let env = Environment::new(
        Atmosphere::default(),
        TangentPlane::new(Origin {
            lat_deg: 45.72,
            lon_deg: 16.07,
            elevation_m: 106.0,
        }),
        WindField::from_direction(28.0, 7.0).pipe(WindField::uniform),
        Runway::default(),
    );
    Model::new(ac, mass, env)
}

trait Pipe: Sized {
    fn pipe<T>(self, f: impl FnOnce(Self) -> T) -> T {
        f(self)
    }
}
impl<T> Pipe for T {}

fn bench(c: &mut Criterion) {
    let model = model();
    let config = Controls {
        flap: 18f64.to_radians(),
        engine_running: [true, true, false, false],
        ..Controls::default()
    };
    // level flight at 567 m (461 m above the runway): it stays in the air for the
    // whole 600 s of the long run (a 3° descent from there reached the runway after
    // 171 s and slid on it, where every method takes Heun's steps)
    let req = TrimRequest::level(51.44, 567.0, config);
    let trim = trim_airborne(&model, &req).expect("trim");
    for integrator in [Integrator::Ab2, Integrator::Heun, Integrator::Rk4] {
        let fresh =
            || Simulation::new(&model, trim.state, trim.controls, 0.01).with_integrator(integrator);
        c.bench_function(&format!("{}_step_100hz", integrator.name()), |b| {
            // a fresh run every 60 s of flight, so every method times the same phase
            let mut sim = fresh();
            b.iter(|| {
                if sim.step(black_box(&trim.controls)).is_err() || sim.steps() >= 6_000 {
                    sim = fresh();
                }
            })
        });
    }
    c.bench_function("derivatives", |b| {
        b.iter(|| {
            model.derivatives(
                0.0,
                black_box(&trim.state),
                black_box(&trim.controls),
                None,
                None,
            )
        })
    });
    // one long run each: 600 s of flight, reported as a real-time factor
    for integrator in [Integrator::Ab2, Integrator::Heun, Integrator::Rk4] {
        let started = Instant::now();
        let mut sim =
            Simulation::new(&model, trim.state, trim.controls, 0.01).with_integrator(integrator);
        for _ in 0..60_000 {
            if sim.step(&trim.controls).is_err() {
                break;
            }
        }
        let wall = started.elapsed().as_secs_f64();
        println!(
            "real-time factor ({}): {:.0} x ({:.1} s simulated in {:.4} s wall, 100 Hz, one core)",
            integrator.name(),
            sim.time_s / wall,
            sim.time_s,
            wall
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
