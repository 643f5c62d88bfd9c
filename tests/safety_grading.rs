//! Grading sampled flights: partial and integral spectra (formula (5)) from
//! a `Flight` and from borrowed slices, against colours worked out by hand
//! from the constraint points.

use SafetyColor::*;
use recon::safety::{
    CategoryConfig, FuzzyPoints, GradeError, Grader, OutsideValidity, SafetyCategory, SafetyColor,
    Series, Spectrum, TimedConstraint, grade_flight, load_constraints,
};
use recon::simulate::Flight;
use recon::vars::Var;
use std::path::Path;

fn pts(var: Var, text: &str) -> FuzzyPoints {
    FuzzyPoints::parse_for(var, text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// The colour at each sample time.
fn at_samples(s: &Spectrum, times: &[f64]) -> Vec<SafetyColor> {
    times
        .iter()
        .map(|&t| s.color_at(t).unwrap_or(Grey))
        .collect()
}

#[test]
fn flight_with_switched_ias_constraint() {
    // 10 samples at 1 Hz; IAS switches constraints at E8 = 5 s
    let ias_kmh = [
        150.0, 170.0, 200.0, 370.0, 410.0, 200.0, 210.0, 230.0, 490.0, 700.0,
    ];
    let alpha_deg = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, f64::NAN, 1.0, 1.0, 1.0];
    let flight = Flight {
        vars: vec![Var::Time, Var::Ias, Var::Alpha],
        rows: (0..10)
            .map(|i| vec![i as f64, ias_kmh[i] / 3.6, alpha_deg[i].to_radians()])
            .collect(),
    };
    let constraints = [
        TimedConstraint::between(
            Var::Ias,
            pts(Var::Ias, "- 160 190 360 400 600 km/h"),
            0.0,
            5.0,
        ),
        TimedConstraint::between(
            Var::Ias,
            pts(Var::Ias, "- 190 220 450 480 600 km/h"),
            5.0,
            f64::INFINITY,
        ),
        TimedConstraint::always(Var::Alpha, pts(Var::Alpha, "-10 -2.5 0 10 20 25 deg")),
    ];
    let g = grade_flight(
        &flight,
        &constraints,
        OutsideValidity::None,
        &CategoryConfig::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let times: Vec<f64> = (0..10).map(f64::from).collect();
    // by hand: 150 <160 red; 170 yellow; 200 green; 370 (360,400] yellow; 410 red;
    // after E8: 200 [190,220) yellow; 210 yellow; 230 green; 490 red; 700 > 600 black
    assert_eq!(
        at_samples(&g.partial[0].spectrum, &times),
        [
            Red, Yellow, Green, Yellow, Red, Yellow, Yellow, Green, Red, Black
        ]
    );
    assert_eq!(
        at_samples(&g.partial[1].spectrum, &times),
        [
            Green, Green, Green, Green, Green, Green, Grey, Green, Green, Green
        ]
    );
    // hottest per instant: the NaN alpha at 6 s is cooler than IAS yellow
    assert_eq!(
        at_samples(&g.integral, &times),
        at_samples(&g.partial[0].spectrum, &times)
    );
    assert_eq!(g.category, Some(SafetyCategory::V));
    // run-length encoding: 10 samples → 9 runs (the two yellows at 5, 6 s merge)
    assert_eq!(g.integral.runs.len(), 9);
    // exact: 1 s steps, last sample held 1 s
    assert_eq!(g.integral.duration_s(), 10.0);
    assert_eq!(g.integral.residence_s(Red), 3.0);
}

#[test]
fn outside_validity_gaps_or_grey_and_missing_variables() {
    let t = [0.0, 0.5, 1.0, 1.5];
    let q = [0.0; 4];
    let c = [
        TimedConstraint::between(
            Var::Q,
            FuzzyPoints::parse("- -2 -1 1 2 - 1").unwrap().0,
            0.5,
            1.5,
        ),
        TimedConstraint::always(Var::Nz, pts(Var::Nz, "-2.5 0.25 0.5 1.5 1.75 3.75 g")),
    ];
    let series = Series::new(&t).with(Var::Q, &q);
    let mut grader = Grader::new(CategoryConfig::default(), OutsideValidity::None);
    let g = grader.grade(&series, &c).unwrap();
    let s = &g.partial[0].spectrum;
    assert_eq!(
        (s.runs.len(), s.runs[0].start_s, s.runs[0].end_s),
        (1, 0.5, 1.5)
    );
    assert_eq!(s.color_at(0.0), None);
    assert_eq!(g.missing, vec![Var::Nz]);
    assert_eq!(at_samples(&g.partial[1].spectrum, &t), [Grey; 4]);
    // integral: green where q is monitored, grey elsewhere (nz is missing)
    assert_eq!(at_samples(&g.integral, &t), [Grey, Green, Green, Grey]);
    assert_eq!(g.category, Some(SafetyCategory::I));
    grader.outside_validity = OutsideValidity::Grey;
    let g = grader.grade(&series, &c).unwrap();
    assert_eq!(
        at_samples(&g.partial[0].spectrum, &t),
        [Grey, Green, Green, Grey]
    );
    assert_eq!(g.partial[0].spectrum.duration_s(), 2.0);
}

#[test]
fn residence_times_from_samples() {
    // 120 s at 10 Hz; alpha 12° (yellow under the E1–E8 constraint) for samples 100..160
    let t: Vec<f64> = (0..1200).map(|i| i as f64 * 0.1).collect();
    let alpha: Vec<f64> = (0..1200)
        .map(|i| {
            if (100..160).contains(&i) {
                12f64.to_radians()
            } else {
                5f64.to_radians()
            }
        })
        .collect();
    let c = [TimedConstraint::always(
        Var::Alpha,
        pts(Var::Alpha, "-10 -2.5 0 10 20 25 deg"),
    )];
    let g = Grader::new(CategoryConfig::default(), OutsideValidity::None)
        .grade(&Series::new(&t).with(Var::Alpha, &alpha), &c)
        .unwrap();
    // 60 samples × 0.1 s = 6 s of 120 s: 5 % = 6 s, tolerance 1e-9 s (summed steps)
    assert!((g.integral.residence_s(Yellow) - 6.0).abs() < 1e-9);
    assert!((g.integral.duration_s() - 120.0).abs() < 1e-9);
    assert_eq!(g.category, Some(SafetyCategory::I));
}

#[test]
fn seed_constraints_resolved_by_event_times() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/constraints.toml");
    let set = load_constraints(&path).unwrap_or_else(|e| panic!("{e}"));
    // E1 = 0, E5 = 20, E6 = 22, E8 = 40; E99 is t > t*: never inside the flight
    let resolved = set.resolve(|id| match id {
        "E1" => Some(0.0),
        "E5" => Some(20.0),
        "E6" => Some(22.0),
        "E8" => Some(40.0),
        _ => None,
    });
    let gear: Vec<_> = resolved.iter().filter(|c| c.var == Var::Gear).collect();
    assert_eq!((gear[0].start_s, gear[0].stop_s), (0.0, 22.0));
    assert_eq!((gear[1].start_s, gear[1].stop_s), (22.0, f64::INFINITY));
    // a flight whose gear stays down after E6: green before 22 s, then 1 is in (0.1, 1]: yellow
    let t: Vec<f64> = (0..60).map(f64::from).collect();
    let gear_down = vec![1.0; 60];
    let g = Grader::new(CategoryConfig::default(), set.outside_validity)
        .grade(&Series::new(&t).with(Var::Gear, &gear_down), &resolved)
        .unwrap();
    let gear_spectrum = &g
        .partial
        .iter()
        .find(|p| p.var == Var::Gear)
        .unwrap()
        .spectrum;
    assert_eq!(gear_spectrum.color_at(21.0), Some(Green));
    assert_eq!(gear_spectrum.color_at(22.0), Some(Yellow));
    // all other monitored variables are missing from this flight → grey, listed
    assert_eq!(g.missing.len(), 12);
    assert_eq!(g.category, Some(SafetyCategory::IIb)); // 38 s of 60 in yellow
}

#[test]
fn bad_flights_are_errors_not_panics() {
    let c = [TimedConstraint::always(
        Var::Alpha,
        pts(Var::Alpha, "-10 -2.5 0 10 20 25 deg"),
    )];
    let cfg = CategoryConfig::default();
    let no_time = Flight {
        vars: vec![Var::Alpha],
        rows: vec![vec![0.0]],
    };
    assert_eq!(
        grade_flight(&no_time, &c, OutsideValidity::None, &cfg),
        Err(GradeError::NoTime)
    );
    let short = Flight {
        vars: vec![Var::Time, Var::Alpha],
        rows: vec![vec![0.0, 0.0], vec![1.0]],
    };
    assert_eq!(
        grade_flight(&short, &c, OutsideValidity::None, &cfg),
        Err(GradeError::ShortRow { row: 1 })
    );
    let empty = Flight {
        vars: vec![Var::Time, Var::Alpha],
        rows: vec![],
    };
    let g = grade_flight(&empty, &c, OutsideValidity::None, &cfg).unwrap();
    assert_eq!((g.integral.runs.len(), g.category), (0, None));
    let no_constraints = Flight {
        vars: vec![Var::Time],
        rows: vec![vec![0.0], vec![1.0]],
    };
    let g = grade_flight(&no_constraints, &[], OutsideValidity::None, &cfg).unwrap();
    assert_eq!((g.integral.hottest(), g.category), (Some(Grey), None));
}
