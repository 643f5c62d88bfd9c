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

#[test]
fn s5_approach_and_go_around_in_wind_shear() {
    let (f, s, _) = fly("cases/seed-000/s5-approach-go-around-windshear/case.toml");
    let (e11, e12, e7) = (at(&s, "E11"), at(&s, "E12"), at(&s, "E7"));
    let (e8, e13, end) = (at(&s, "E8"), at(&s, "E13"), at(&s, "E99"));
    assert!(
        e11 < e12 && e12 < e7 && e7 < e8 && e8 <= e13 && e13 < end,
        "{:?}",
        s.event_times
    );
    // From 150 m at the O10 descent rate of 3.5 m/s, 30 m is reached after 120/3.5 = 34 s;
    // W2's downdraft and the loop's overshoots shift it by a few seconds (flown: 32.8 s).
    assert!((28.0..40.0).contains(&e11), "E11 at {e11}");
    // Power from ~40 % to 100 % at 25 %/s and the pitch-up stop the 3.5 m/s descent within
    // 2-10 s (flown: 4.8 s).
    assert!((2.0..10.0).contains(&(e12 - e11)), "E11->E12 {}", e12 - e11);
    // The minimum height after the decision stays above the runway (flown: 21 m, about
    // 9 m lost in the shear's tailwind and downdraft); the IAS never falls below
    // 150 km/h (flaps-18 stall 135 km/h; flown: 163 km/h).
    let (h0, _) = range(&f, Var::RadioAlt, e11, end);
    assert!(h0 > 10.0, "min height {h0} m after E11");
    let (v0, _) = range(&f, Var::Ias, e11, end);
    assert!(v0 > 150.0 * KMH, "min ias {} km/h", v0 / KMH);
    // 120 m climbed from the bottom of the go-around at 5 deg and ~170 km/h (~4 m/s)
    // within 15-40 s of E12 (flown: 22 s); safe altitude within 30 s of flaps up.
    assert!((15.0..40.0).contains(&(e7 - e12)), "E12->E7 {}", e7 - e12);
    assert!(e13 - e8 < 30.0, "E8->E13 {}", e13 - e8);
    // Wings level and heading held (no lateral wind in W2).
    let (p0, p1) = range(&f, Var::Phi, 0.0, end);
    assert!(p0 > -2.0 * DEG && p1 < 2.0 * DEG);
}

#[test]
fn s7_landing_and_ground_roll() {
    let (f, s, _) = fly("cases/seed-000/s7-landing/case.toml");
    let (e21, e22, e23) = (at(&s, "E21"), at(&s, "E22"), at(&s, "E23"));
    let (e24, e25, e26, e27) = (at(&s, "E24"), at(&s, "E25"), at(&s, "E26"), at(&s, "E27"));
    // Seed 000 S7: flare, pull (nz >= 1.15), small descent rate, touchdown, +5 s,
    // 100 km/h, 30 km/h.
    assert!(
        e21 < e22 && e22 < e23 && e23 < e24 && e24 < e26 && e26 < e27,
        "{:?}",
        s.event_times
    );
    assert!((e25 - e24 - 5.0).abs() < 0.05, "E25 - E24 = {}", e25 - e24);
    // From 100 m at 3.5 m/s the flare height 9 m comes after 91/3.5 = 26 s (flown 25.2 s).
    assert!((24.0..28.0).contains(&e21), "E21 at {e21}");
    // Flare to touchdown: 9 m at a mean 1.5-3 m/s of sink, 3-12 s (flown: 7.7 s).
    assert!((3.0..12.0).contains(&(e24 - e21)), "flare {}", e24 - e21);
    // Touchdown below the approach speed (idle from 9 m) and above the flaps-42 stall
    // (125 km/h), at a sink rate under 2 m/s (flown: 145 km/h, 1.0 m/s).
    let (v_td, w_td) = (
        value_at(&f, Var::Ias, e24),
        value_at(&f, Var::VerticalSpeed, e24 - 0.1),
    );
    assert!(
        (125.0 * KMH..165.0 * KMH).contains(&v_td),
        "touchdown {} km/h",
        v_td / KMH
    );
    assert!(w_td > -2.0, "touchdown sink {w_td} m/s");
    // Stopping distance, touchdown to 30 km/h: 5 s of roll at ~140 km/h with spoilers only
    // (~190 m), then from ~37 m/s to 8 m/s at 2.5-5 m/s^2 (brakes at mu = 1 and reverse):
    // 130-260 m; with the margins 250-600 m (flown: 416 m).
    let roll = value_at(&f, Var::RunwayX, e27) - value_at(&f, Var::RunwayX, e24);
    assert!((250.0..600.0).contains(&roll), "roll {roll} m");
    // On the centreline (no wind), and the ground spoilers and brakes were used.
    let (y0, y1) = range(&f, Var::RunwayY, e24, e27);
    assert!(y0 > -5.0 && y1 < 5.0, "runway_y {y0}..{y1}");
    let (_, sp) = range(&f, Var::Spoiler, e24, e27);
    let (_, br) = range(&f, Var::BrakeLeft, e25, e27);
    assert!(sp > 45.0 * DEG && br > 0.9, "spoiler {sp}, brake {br}");
}
