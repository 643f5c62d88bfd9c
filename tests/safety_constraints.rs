//! The shipped seed 000 constraints (Table 12) against the seed's numbers,
//! and the colour of every boundary of every constraint against the interval
//! rules of Figure 2 (green [b, c], yellow [a, b) ∪ (c, d], red [x_f1, a) ∪
//! (d, x_f2], black beyond).

use recon::safety::{FuzzyPoints, OutsideValidity, SafetyColor, load_constraints};
use recon::vars::Var;
use std::path::Path;

const DEG: f64 = std::f64::consts::PI / 180.0;
const KMH: f64 = 1.0 / 3.6;
const G: f64 = 9.806_65;

/// Table 12 as printed (x_f1 of β corrected to -45), the recon variable and
/// the factor from the seed's unit to SI. `None` = "-" (absent).
#[allow(clippy::type_complexity)]
fn seed_table_12() -> Vec<(Var, &'static str, &'static str, [Option<f64>; 6], f64)> {
    let s = Some;
    vec![
        (
            Var::Rudder,
            "E1",
            "E99",
            [None, s(-28.0), s(-20.0), s(20.0), s(28.0), None],
            DEG,
        ),
        (
            Var::Aileron,
            "E1",
            "E99",
            [None, s(-23.0), s(-15.0), s(10.0), s(18.0), None],
            DEG,
        ),
        (
            Var::Elevator,
            "E1",
            "E99",
            [None, s(-23.0), s(-19.0), s(9.0), s(13.0), None],
            DEG,
        ),
        (
            Var::Gear,
            "E1",
            "E6",
            [None, s(0.0), s(0.9), s(1.1), s(2.0), None],
            1.0,
        ),
        (
            Var::Gear,
            "E6",
            "E99",
            [None, s(-1.0), s(-0.1), s(0.1), s(1.0), None],
            1.0,
        ),
        (
            Var::Alpha,
            "E1",
            "E8",
            [s(-10.0), s(-2.5), s(0.0), s(10.0), s(20.0), s(25.0)],
            DEG,
        ),
        (
            Var::Alpha,
            "E8",
            "E99",
            [s(-10.0), s(-2.5), s(0.0), s(8.0), s(13.0), s(18.0)],
            DEG,
        ),
        (
            Var::VerticalSpeed,
            "E5",
            "E99",
            [s(-25.0), s(-7.0), s(-4.5), s(15.0), s(20.0), None],
            1.0,
        ),
        (
            Var::Theta,
            "E1",
            "E5",
            [s(-16.0), s(-6.0), s(-4.0), s(4.0), s(6.0), s(16.0)],
            DEG,
        ),
        (
            Var::Theta,
            "E5",
            "E99",
            [s(-40.0), s(-10.0), s(-5.0), s(17.5), s(25.0), s(55.0)],
            DEG,
        ),
        (
            Var::Phi,
            "E1",
            "E5",
            [s(-30.0), s(-7.5), s(-2.5), s(2.5), s(7.5), s(30.0)],
            DEG,
        ),
        (
            Var::Phi,
            "E5",
            "E99",
            [s(-75.0), s(-50.0), s(-25.0), s(25.0), s(50.0), s(75.0)],
            DEG,
        ),
        (
            Var::RunwayX,
            "E1",
            "E5",
            [
                s(-350.0),
                s(-100.0),
                s(0.0),
                s(1500.0),
                s(2000.0),
                s(2250.0),
            ],
            1.0,
        ),
        (
            Var::RunwayY,
            "E1",
            "E5",
            [s(-80.0), s(-50.0), s(-25.0), s(25.0), s(50.0), s(80.0)],
            1.0,
        ),
        (
            Var::Nz,
            "E1",
            "E99",
            [s(-2.5), s(0.25), s(0.5), s(1.5), s(1.75), s(3.75)],
            G,
        ),
        (
            Var::Beta,
            "E1",
            "E99",
            [s(-45.0), s(-15.0), s(-10.0), s(10.0), s(15.0), s(45.0)],
            DEG,
        ),
        (
            // the seed prints E1; monitored from lift-off (E5): see constraints.toml
            Var::Ias,
            "E5",
            "E8",
            [None, s(160.0), s(190.0), s(360.0), s(400.0), s(600.0)],
            KMH,
        ),
        (
            Var::Ias,
            "E8",
            "E99",
            [None, s(190.0), s(220.0), s(450.0), s(480.0), s(600.0)],
            KMH,
        ),
    ]
}

fn seed_file() -> recon::safety::ConstraintSet {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/constraints.toml");
    match load_constraints(&path) {
        Ok(set) => set,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn seed_constraints_match_table_12() {
    let set = seed_file();
    let table = seed_table_12();
    assert_eq!(set.outside_validity, OutsideValidity::None);
    assert_eq!(set.constraints.len(), table.len());
    for (c, (var, from, to, pts, scale)) in set.constraints.iter().zip(&table) {
        assert_eq!((c.var, c.from.as_str(), c.to.as_str()), (*var, *from, *to));
        let got = [
            Some(c.points.f1),
            Some(Some(c.points.a)),
            Some(Some(c.points.b)),
            Some(Some(c.points.c)),
            Some(Some(c.points.d)),
            Some(c.points.f2),
        ];
        for (k, (g, want)) in got.iter().zip(pts).enumerate() {
            let g = g.flatten();
            match (g, want) {
                (None, None) => {}
                // tolerance: 1e-12 relative (one unit conversion)
                (Some(g), Some(w)) => {
                    let w = w * scale;
                    assert!(
                        (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                        "{var} point {k}: {g} vs {w}"
                    );
                }
                _ => panic!("{var} point {k}: {g:?} vs {want:?}"),
            }
        }
    }
}

/// The colours just below, at and just above each present point, from the
/// rules (the reference), at the exact parsed point (exact: no tolerance).
fn check_boundaries(p: &FuzzyPoints, what: &str) {
    use SafetyColor::*;
    let below = |x: f64| x.next_down();
    let above = |x: f64| x.next_up();
    let mut expect = vec![
        (below(p.a), Red),
        (p.a, Yellow),
        (above(p.a), Yellow),
        (below(p.b), Yellow),
        (p.b, Green),
        (above(p.b), Green),
        (below(p.c), Green),
        (p.c, Green),
        (above(p.c), Yellow),
        (below(p.d), Yellow),
        (p.d, Yellow),
        (above(p.d), Red),
        (f64::NAN, Grey),
    ];
    match p.f1 {
        Some(f1) => expect.extend([
            (below(f1), Black),
            (f1, Red),
            (above(f1), Red),
            (f64::MIN, Black),
        ]),
        None => expect.push((f64::MIN, Red)),
    }
    match p.f2 {
        Some(f2) => expect.extend([
            (below(f2), Red),
            (f2, Red),
            (above(f2), Black),
            (f64::MAX, Black),
        ]),
        None => expect.push((f64::MAX, Red)),
    }
    for (x, want) in expect {
        assert_eq!(p.color(x), want, "{what}: x = {x:e}");
    }
}

#[test]
fn every_boundary_of_every_seed_constraint() {
    for c in seed_file().constraints {
        check_boundaries(&c.points, &format!("{} {}..{}", c.var, c.from, c.to));
    }
}

#[test]
fn hand_written_points_and_their_errors() {
    for text in [
        "-10 -2.5 0 10 20 25 deg",
        "- 160 190 360 400 600 km/h",
        "- -28 -20 20 28 - deg",
        "0.1 0.2 0.3 0.4 0.5 - 1",
        "-1e3 -5e2 0 5e2 1e3 2e3 ft",
    ] {
        let (p, _) = FuzzyPoints::parse(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        check_boundaries(&p, text);
    }
    for bad in [
        "-10 -2.5 0 10 20 deg",
        "-10 - 0 10 20 25 deg",
        "-10 -2.5 0 10 20 25",
        "a b c d e f deg",
        "1 2 3 4 5 5 deg",
        "1 2 3 4 5 6 parsec",
        "nan 2 3 4 5 6 deg",
    ] {
        assert!(FuzzyPoints::parse(bad).is_err(), "{bad} should be refused");
    }
}

#[test]
fn file_errors_name_file_line_and_key() {
    let dir = std::env::temp_dir().join(format!("recon-safety-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[[constraints]]\nvariable = \"alpha\"\nfrom = \"E1\"\nto = \"E8\"\npoints = \"-10 -2.5 0 10 20 25 deg\"\n\n[[constraints]]\nvariable = \"ias\"\nfrom = \"E1\"\nto = \"E8\"\npoints = \"- 190 160 360 400 600 km/h\"\n").unwrap();
    let e = load_constraints(&path).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains("bad.toml:11:10: key 'constraints[1].points'"),
        "{text}"
    );
    assert!(text.contains("strictly"), "{text}");
    std::fs::write(&path, "outside_validity = \"purple\"\n").unwrap();
    let e = load_constraints(&path).unwrap_err();
    assert_eq!(e.line, Some(1));
    let e = load_constraints(&dir.join("missing.toml")).unwrap_err();
    assert!(e.to_string().contains("cannot read"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn category_config_file_loads_with_defaults() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000/categories.toml");
    let config = recon::safety::CategoryConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(config, recon::safety::CategoryConfig::default());
}
