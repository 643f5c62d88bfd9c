//! Grading speed: one 120 s flight at 10 Hz (1,200 samples) against 10 fuzzy
//! constraints (seed 000 Table 12 kind), as a tree grades every branch.
//!
//! `cargo bench --bench safety`

use criterion::{Criterion, criterion_group, criterion_main};
use recon::safety::{
    CategoryConfig, FuzzyPoints, Grader, OutsideValidity, Series, TimedConstraint, grade_flight,
};
use recon::simulate::Flight;
use recon::vars::Var;
use std::hint::black_box;

fn constraints() -> Vec<TimedConstraint> {
    let c = |var: Var, text: &str, start: f64, stop: f64| {
        let points = FuzzyPoints::parse_for(var, text).unwrap_or_else(|e| panic!("{text}: {e}"));
        TimedConstraint::between(var, points, start, stop)
    };
    let inf = f64::INFINITY;
    vec![
        c(Var::Alpha, "-10 -2.5 0 10 20 25 deg", 0.0, 40.0),
        c(Var::Alpha, "-10 -2.5 0 8 13 18 deg", 40.0, inf),
        c(Var::Ias, "- 160 190 360 400 600 km/h", 0.0, 40.0),
        c(Var::Ias, "- 190 220 450 480 600 km/h", 40.0, inf),
        c(Var::Theta, "-16 -6 -4 4 6 16 deg", 0.0, 20.0),
        c(Var::Theta, "-40 -10 -5 17.5 25 55 deg", 20.0, inf),
        c(Var::Phi, "-75 -50 -25 25 50 75 deg", 20.0, inf),
        c(Var::Nz, "-2.5 0.25 0.5 1.5 1.75 3.75 g", 0.0, inf),
        c(Var::Beta, "-45 -15 -10 10 15 45 deg", 0.0, inf),
        c(Var::VerticalSpeed, "-25 -7 -4.5 15 20 - m/s", 20.0, inf),
    ]
}

/// A takeoff-like flight: smooth signals that cross several zones.
fn flight() -> Flight {
    let vars = vec![
        Var::Time,
        Var::Alpha,
        Var::Ias,
        Var::Theta,
        Var::Phi,
        Var::Nz,
        Var::Beta,
        Var::VerticalSpeed,
    ];
    let rows = (0..1200)
        .map(|i| {
            let t = i as f64 * 0.1;
            vec![
                t,
                (6.0 + 6.0 * (t / 7.0).sin()).to_radians(),
                (50.0 + 3.0 * t) / 3.6,
                (10.0 * (t / 30.0).sin()).to_radians(),
                (30.0 * (t / 11.0).sin()).to_radians(),
                9.806_65 * (1.0 + 0.6 * (t / 3.0).sin()),
                (12.0 * (t / 5.0).cos()).to_radians(),
                8.0 * (t / 13.0).sin(),
            ]
        })
        .collect();
    Flight { vars, rows }
}

fn bench(c: &mut Criterion) {
    let constraints = constraints();
    let flight = flight();
    let vars: Vec<Var> = flight.vars.clone();
    let series = Series::from_flight(&flight, &vars).unwrap_or_else(|e| panic!("{e}"));
    let mut grader = Grader::new(CategoryConfig::default(), OutsideValidity::None);
    c.bench_function(
        "grade 1200 samples x 10 constraints (columns, partial spectra kept)",
        |b| b.iter(|| grader.grade(black_box(&series), black_box(&constraints))),
    );
    let mut lean = Grader::new(CategoryConfig::default(), OutsideValidity::None);
    lean.keep_partial = false;
    c.bench_function(
        "grade 1200 samples x 10 constraints (columns, integral only)",
        |b| b.iter(|| lean.grade(black_box(&series), black_box(&constraints))),
    );
    let config = CategoryConfig::default();
    c.bench_function(
        "grade_flight 1200 rows x 10 constraints (row-major Flight)",
        |b| {
            b.iter(|| {
                grade_flight(
                    black_box(&flight),
                    &constraints,
                    OutsideValidity::None,
                    &config,
                )
            })
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
