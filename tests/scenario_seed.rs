//! The baseline scenarios of seed 000 (Table 2) flown end to end by the silicon pilot:
//! each runs to its stop event, its events come in the scenario's order at plausible
//! times, and the flight holds what the pilot was asked to hold.

use recon::scenario::Case;
use recon::simulate::{Flight, RunLog, RunStatus, RunSummary, run};
use recon::vars::Var;
use std::path::Path;

fn fly(rel: &str) -> (Flight, RunSummary, RunLog) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    let case = Case::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let out = run(&case).unwrap_or_else(|e| panic!("{rel}: {e}"));
    assert!(
        matches!(out.1.status, RunStatus::Stopped { .. }),
        "{rel}: did not reach its stop event: {:?}",
        out.1.status
    );
    out
}

/// First recognition time of an event (panics if it was never recognised).
fn at(s: &RunSummary, id: &str) -> f64 {
    s.event_times
        .iter()
        .find(|(e, _)| e == id)
        .and_then(|(_, t)| *t)
        .unwrap_or_else(|| panic!("event {id} not recognised: {:?}", s.event_times))
}

fn col(f: &Flight, v: Var) -> Vec<f64> {
    f.column(v)
        .unwrap_or_else(|| panic!("{} not recorded", v.name()))
}

/// Value of `v` at the first sample at or after `t`.
fn value_at(f: &Flight, v: Var, t: f64) -> f64 {
    let time = col(f, Var::Time);
    let x = col(f, v);
    let i = time
        .iter()
        .position(|&s| s >= t - 1e-9)
        .expect("time in range");
    x[i]
}

/// (min, max) of `v` over [t0, t1].
fn range(f: &Flight, v: Var, t0: f64, t1: f64) -> (f64, f64) {
    let time = col(f, Var::Time);
    col(f, v)
        .iter()
        .zip(&time)
        .filter(|(_, t)| **t >= t0 && **t <= t1)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (x, _)| {
            (lo.min(*x), hi.max(*x))
        })
}

/// Largest control step between successive samples over [t0, t1] (limit-cycle check).
fn max_step(f: &Flight, v: Var, t0: f64, t1: f64) -> f64 {
    let time = col(f, Var::Time);
    let x = col(f, v);
    (1..x.len())
        .filter(|&i| time[i] >= t0 && time[i] <= t1)
        .map(|i| (x[i] - x[i - 1]).abs())
        .fold(0.0, f64::max)
}

const DEG: f64 = std::f64::consts::PI / 180.0;
const KMH: f64 = 1.0 / 3.6;

#[test]
fn s1_normal_takeoff_and_initial_climb() {
    let (f, s, _) = fly("cases/seed-000/s1-normal-takeoff/case.toml");
    let (e3, e4, e5) = (at(&s, "E3"), at(&s, "E4"), at(&s, "E5"));
    let (e6, e7, e8) = (at(&s, "E6"), at(&s, "E7"), at(&s, "E8"));
    // Seed 000, S1: VR, then airborne, gear up at 10.7 m, flaps up at 120 m, clean.
    // E4 (pitch 7 deg) may come just before or after lift-off on this airplane.
    assert!(e3 < e5 && e3 < e4, "{:?}", s.event_times);
    assert!(e5 < e6 && e6 < e7 && e7 < e8, "{:?}", s.event_times);
    // Full power from idle at 10 %/s: 160 km/h is reached after 15-30 s of roll
    // (flown: 21.4 s); rotation to lift-off takes 3-10 s (flown: 6.5 s).
    assert!((15.0..30.0).contains(&e3), "E3 at {e3}");
    assert!((3.0..10.0).contains(&(e5 - e3)), "rotation {}", e5 - e3);
    // Lift-off distance: README "The commuter": 706 m ground roll at this mass, flaps 18,
    // full power, rotating at JSBSim's 85 kt; our V_R is 86 kt, so no adjustment: +-15 %.
    // (E5 has a 0.2 s recognition delay: the distance is read at E5 - 0.2 s.)
    let x_lof = value_at(&f, Var::RunwayX, e5 - 0.2);
    assert!(
        (706.0 * 0.85..706.0 * 1.15).contains(&x_lof),
        "lift-off at {x_lof} m"
    );
    // Climb at 8 deg and ~215 km/h is ~8 m/s: 120 m is reached 8-20 s after E6 (flown 12 s).
    assert!((8.0..20.0).contains(&(e7 - e6)), "E6->E7 {}", e7 - e6);
    // Initial climb path (O2, 8 deg) held within 1 deg over the last 5 s before E7.
    let (g0, g1) = range(&f, Var::Gamma, e7 - 5.0, e7);
    assert!(g0 > 7.0 * DEG && g1 < 9.0 * DEG, "gamma {g0}..{g1} rad");
    // Clean climb (O6 5 deg, O4 250 km/h): settled within 0.5 deg and 5 km/h from E8 + 15 s.
    let end = at(&s, "E99");
    let (g0, g1) = range(&f, Var::Gamma, e8 + 15.0, end);
    assert!(g0 > 4.5 * DEG && g1 < 5.5 * DEG, "gamma {g0}..{g1} rad");
    let (v0, v1) = range(&f, Var::Ias, e8 + 15.0, end);
    assert!(v0 > 245.0 * KMH && v1 < 255.0 * KMH, "ias {v0}..{v1} m/s");
    // No limit cycling: the elevator moves less than 0.5 deg per 0.1 s sample and stays
    // in a band of 3 deg once settled; the throttle less than 3 % per sample.
    assert!(max_step(&f, Var::Elevator, e8 + 15.0, end) < 0.5 * DEG);
    let (d0, d1) = range(&f, Var::Elevator, e8 + 15.0, end);
    assert!(d1 - d0 < 3.0 * DEG, "elevator band {} deg", (d1 - d0) / DEG);
    assert!(max_step(&f, Var::Throttle1, e8 + 15.0, end) < 0.03);
}

#[test]
fn s4_level_flight_then_climb() {
    let (f, s, _) = fly("cases/seed-000/s4-level-then-climb/case.toml");
    let (e9, end) = (at(&s, "E9"), at(&s, "E99"));
    // E9 is a time event: t >= 30 s, located to within one integration step.
    assert!((e9 - 30.0).abs() < 0.05, "E9 at {e9}");
    assert!((end - 90.0).abs() < 0.05, "E99 at {end}");
    // Level flight: altitude within 3 m of the trimmed 1000 m until the decision point.
    let (a0, a1) = range(&f, Var::AltMsl, 0.0, e9);
    assert!(a0 > 997.0 && a1 < 1003.0, "alt {a0}..{a1} m");
    // Climb (O9, 5 deg) established within 20 s, then held within 0.3 deg;
    // IAS (O8, 300 km/h) within 5 km/h; the commuter climbs 5 deg at 300 km/h
    // (7.3 m/s), so it gains 200-400 m in the 40 s from E9 + 20 s to the stop.
    let (g0, g1) = range(&f, Var::Gamma, e9 + 20.0, end);
    assert!(g0 > 4.7 * DEG && g1 < 5.3 * DEG, "gamma {g0}..{g1}");
    let (v0, v1) = range(&f, Var::Ias, 0.0, end);
    assert!(v0 > 295.0 * KMH && v1 < 305.0 * KMH, "ias {v0}..{v1}");
    let climb = value_at(&f, Var::AltMsl, end) - value_at(&f, Var::AltMsl, e9 + 20.0);
    assert!((200.0..400.0).contains(&climb), "climbed {climb} m");
    assert!(max_step(&f, Var::Elevator, e9 + 20.0, end) < 0.5 * DEG);
    // Wings level, heading held.
    let (p0, p1) = range(&f, Var::Phi, 0.0, end);
    assert!(p0 > -2.0 * DEG && p1 < 2.0 * DEG);
    // E10 (high speed) belongs to the descent branch.
    assert!(s.event_times.iter().any(|(e, t)| e == "E10" && t.is_none()));
}
