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
    // Flare to touchdown: 9 m at a mean 1.5-3 m/s of sink, 3-12 s (flown with P2: 7.9 s).
    assert!((3.0..12.0).contains(&(e24 - e21)), "flare {}", e24 - e21);
    // Touchdown below the approach speed (idle from 9 m) and above the flaps-42 stall
    // (125 km/h), at a sink rate under 2 m/s (flown with P2: 144 km/h, 1.8 m/s).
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
    // 130-260 m; with the margins 250-600 m (flown with P2: 412 m).
    let roll = value_at(&f, Var::RunwayX, e27) - value_at(&f, Var::RunwayX, e24);
    assert!((250.0..600.0).contains(&roll), "roll {roll} m");
    // On the centreline (no wind), and the ground spoilers and brakes were used.
    let (y0, y1) = range(&f, Var::RunwayY, e24, e27);
    assert!(y0 > -5.0 && y1 < 5.0, "runway_y {y0}..{y1}");
    let (_, sp) = range(&f, Var::Spoiler, e24, e27);
    let (_, br) = range(&f, Var::BrakeLeft, e25, e27);
    assert!(sp > 45.0 * DEG && br > 0.9, "spoiler {sp}, brake {br}");
}

#[test]
fn s2_continued_takeoff_with_the_left_engine_out() {
    let (f, s, _) = fly("cases/seed-000/s2-engine-out-takeoff/case.toml");
    let (e2, e3, e4, e5) = (at(&s, "E2"), at(&s, "E3"), at(&s, "E4"), at(&s, "E5"));
    let (e6, e7, e8, end) = (at(&s, "E6"), at(&s, "E7"), at(&s, "E8"), at(&s, "E99"));
    // Seed 000 S2: E2 (V_EF) between E1 and E3, then as S1.
    assert!(e2 < e3 && e3 <= e5 && e5 < e6 && e6 < e7 && e7 < e8 && e8 < end);
    assert!(e3 < e4, "{:?}", s.event_times);
    // V_EF -> V_R (215 -> 220 km/h): the acceleration just before the failure (a2, from the
    // recorded IAS) less the thrust engine 1 loses as it spools down (recorded thrust_1,
    // over the mass), integrated until the 5 km/h are gained, gives the time to expect;
    // rudder, steering and sideslip drag add to it: flown within -5 %...+30 % of it.
    let time = col(&f, Var::Time);
    let (ias, thrust) = (col(&f, Var::Ias), col(&f, Var::Thrust1));
    let i2 = time.iter().position(|t| *t >= e2 - 1e-9).unwrap();
    let a2 = (ias[i2] - ias[i2 - 5]) / (time[i2] - time[i2 - 5]);
    let (mut dv, mut t_pred) = (0.0, 0.0);
    for i in i2..time.len() - 1 {
        let dt = time[i + 1] - time[i];
        dv += (a2 - (thrust[i2] - thrust[i]) / s.mass_kg) * dt;
        t_pred += dt;
        if dv >= 5.0 * KMH {
            break;
        }
    }
    let t_flown = e3 - e2;
    assert!(
        (0.95 * t_pred..1.3 * t_pred).contains(&t_flown),
        "V_EF->V_R {t_flown} s, expected {t_pred} s from a2 = {a2} m/s2"
    );
    // On the runway until lift-off: within half a 30 m runway (flown: 0.02 m).
    let (y0, y1) = range(&f, Var::RunwayY, 0.0, e5);
    assert!(y0 > -15.0 && y1 < 15.0, "runway_y {y0}..{y1} m");
    // (flown: 0.6 deg at ~200 km/h, 0.55 m/s; 11.4 m at the bottom of the zoom after rotation)
    assert_one_engine_climb(&f, e6, e7, end);
    // Heading held once the engine-out bank is set: drift under 0.1 deg/s from E6 + 20 s
    // to E7 (flown: 0.05 deg/s), bank within 1.5 deg of O3's 12.5 deg (flown 11.1-13.8).
    let (p0, p1) = (
        value_at(&f, Var::Psi, e6 + 20.0),
        value_at(&f, Var::Psi, e7),
    );
    let drift = recon::pilot::wrap_angle(p1 - p0).abs() / (e7 - e6 - 20.0);
    assert!(drift < 0.1 * DEG, "heading drift {} deg/s", drift / DEG);
    let (b0, b1) = range(&f, Var::Phi, e6 + 20.0, e7);
    assert!(b0 > 11.0 * DEG && b1 < 14.0 * DEG, "bank {b0}..{b1}");
    // The IAS task keeps the live engine's lever within its limits (idle..100 %).
    let (l0, l1) = range(&f, Var::Throttle2, e8, end);
    assert!(l0 >= 0.07 - 1e-12 && l1 <= 1.0 + 1e-12, "lever {l0}..{l1}");
}

/// Last sample with weight on any wheel before `t_end` (the end of the ground roll).
fn last_on_ground(f: &Flight, t_end: f64) -> f64 {
    let time = col(f, Var::Time);
    let on = col(f, Var::OnGround);
    time.iter()
        .zip(&on)
        .filter(|(t, g)| **t < t_end && **g > 0.5)
        .map(|(t, _)| *t)
        .fold(f64::NAN, f64::max)
}

#[test]
fn s3_continued_takeoff_on_a_wet_runway_in_a_cross_wind() {
    let (f, s, log) = fly("cases/seed-000/s3-crosswind-wet-takeoff/case.toml");
    let (e2, e3, e4, e5) = (at(&s, "E2"), at(&s, "E3"), at(&s, "E4"), at(&s, "E5"));
    let (e6, e7, e8, end) = (at(&s, "E6"), at(&s, "E7"), at(&s, "E8"), at(&s, "E99"));
    // Seed 000 S3: S2's events (E2 V_EF between E1 and E3, then as S1) ...
    assert!(e2 < e3 && e3 <= e5 && e5 < e6 && e6 < e7 && e7 < e8 && e8 < end);
    assert!(e3 < e4, "{:?}", s.event_times);
    // ... with Y1 and W1 opened at the start event E1.
    for id in ["Y1", "W1"] {
        let open = log
            .processes
            .iter()
            .find(|p| p.process == id && p.reason.contains("source event E1"))
            .unwrap_or_else(|| panic!("{id} not opened by E1"));
        assert!(open.time_s.abs() < 1e-9, "{id} opened at {} s", open.time_s);
    }
    // W1 is Table 8's W_yg (0, 10, 10, 10 m/s at 0, 3, 10, 20 s; the seed's y to the left,
    // on a runway heading 000: wind_east = -W_yg), interpolated linearly: -5 m/s at 1.5 s.
    for (t, east) in [(1.5, -5.0), (3.0, -10.0), (10.0, -10.0), (e5, -10.0)] {
        let (w_e, w_n) = (
            value_at(&f, Var::WindEast, t),
            value_at(&f, Var::WindNorth, t),
        );
        assert!(
            (w_e - east).abs() < 1e-6 && w_n.abs() < 1e-6,
            "wind at {t} s"
        );
    }
    // The ground roll (E1 to the last sample with weight on a wheel) stays on the runway:
    // the main wheels, 1.77 m either side of the centreline (commuter.toml), on a 30 m
    // runway (ICAO Annex 14 Table 3-1: code 3 -- field length 1200-1800 m, as this
    // engine-out takeoff needs -- letter B, span 15-24 m, the commuter's 19.7 m), so
    // |runway_y| < 15 - 1.77 = 13.2 m, inside seed 000 Table 12's safe band for E (+-25 m).
    // (flown: -2.5...5.6 m; the heading-holding task this case had before drifted 31 m by V_R.)
    let t_lof = last_on_ground(&f, e6);
    assert!(t_lof > e3 && t_lof < e6, "last on ground at {t_lof} s");
    let (y0, y1) = range(&f, Var::RunwayY, 0.0, t_lof);
    assert!(y0 > -13.2 && y1 < 13.2, "runway_y {y0}..{y1} m");
    // Lift-off within Table 12's safe ground-roll distance N (0...1500 m; flown 1039 m).
    let x_lof = value_at(&f, Var::RunwayX, t_lof);
    assert!((0.0..1500.0).contains(&x_lof), "lift-off at {x_lof} m");
    // Rolling straight on the wet runway the airplane crabs into the wind from the right:
    // nose right of the runway heading (psi > 0) but not past the relative wind (beta > 0),
    // from 100 km/h (the wind then blows from ~20 deg off the nose) to V_EF (flown:
    // psi 6.6...10.7 deg, beta 0.8...12.4 deg).
    let time = col(&f, Var::Time);
    let (ias, psi, beta) = (col(&f, Var::Ias), col(&f, Var::Psi), col(&f, Var::Beta));
    let fast: Vec<usize> = (0..time.len())
        .filter(|&i| time[i] < e2 && ias[i] >= 100.0 * KMH)
        .collect();
    assert!(fast.len() > 100, "{} samples above 100 km/h", fast.len());
    for &i in &fast {
        let p = recon::pilot::wrap_angle(psi[i]);
        assert!(
            p > 0.0 && beta[i] > 0.0,
            "t {}: psi {p}, beta {}",
            time[i],
            beta[i]
        );
    }
    // P12 has released the brakes by the time the wheels leave the runway.
    let (_, bl) = range(&f, Var::BrakeLeft, e3 + 0.5, t_lof);
    let (_, br) = range(&f, Var::BrakeRight, e3 + 0.5, t_lof);
    assert!(bl < 1e-9 && br < 1e-9, "brakes {bl}, {br} after V_R");
    // Then the one-engine climb of S2 (flown ~0.55 m/s)
    assert_one_engine_climb(&f, e6, e7, end);
}

/// S2's one-engine climb from gear up (E6) to 120 m (E7): a positive rate below the
/// validated one-engine capability (README: best 2.4 m/s clean, left engine
/// windmilling, +10 %), never below 8 m after gear up, and the gear up from E6 + 5 s.
fn assert_one_engine_climb(f: &Flight, e6: f64, e7: f64, end: f64) {
    let climb_rate =
        (value_at(f, Var::RadioAlt, e7) - value_at(f, Var::RadioAlt, e6 + 10.0)) / (e7 - e6 - 10.0);
    assert!(
        (0.2..2.4 * 1.1).contains(&climb_rate),
        "mean climb {climb_rate} m/s"
    );
    let (h0, _) = range(f, Var::RadioAlt, e6, end);
    assert!(h0 > 8.0, "sank to {h0} m after gear up");
    let (g0, _) = range(f, Var::Gear, e6 + 5.0, end);
    assert!(g0 < 1e-9, "gear up");
}

#[test]
fn s6_go_around_in_wind_shear_with_the_left_engine_failing() {
    let (f, s, log) = fly("cases/seed-000/s6-go-around-engine-out/case.toml");
    let (e11, e12, e7) = (at(&s, "E11"), at(&s, "E12"), at(&s, "E7"));
    let (e8, e13, end) = (at(&s, "E8"), at(&s, "E13"), at(&s, "E99"));
    assert!(e11 < e12 && e12 < e7 && e7 < e8 && e8 <= e13 && e13 < end);
    // F1 opens at E12 (positive climb), as the seed says.
    let f1 = log
        .processes
        .iter()
        .find(|p| p.process == "F1" && p.reason.contains("source"))
        .expect("F1 opened");
    assert!((f1.time_s - e12).abs() < 0.011, "F1 at {} s", f1.time_s);
    let (r0, _) = range(&f, Var::Running1, e12 + 0.1, end);
    assert!(r0 == 0.0, "engine 1 stopped");
    // E11 as S5: 120 m at 3.5 m/s is 34 s (flown 32.7 s).
    assert!((28.0..40.0).contains(&e11), "E11 at {e11}");
    // Through the shear's downdraft after the failure it stays clear of the runway
    // (flown: 14.6 m minimum) and above the flaps-18 stall (135 km/h; flown 205 km/h).
    let (h0, _) = range(&f, Var::RadioAlt, e11, end);
    assert!(h0 > 5.0, "min height {h0} m");
    let (v0, _) = range(&f, Var::Ias, e11, end);
    assert!(v0 > 150.0 * KMH, "min ias {} km/h", v0 / KMH);
    // 120 m from ~15 m at the one-engine 0.6 deg and ~210 km/h (0.6 m/s) is 175 s;
    // flown 153 s (the shear's headwind at the start helps): 100-250 s.
    assert!((100.0..250.0).contains(&(e7 - e12)), "E12->E7 {}", e7 - e12);
    // Safe altitude reached within 90 s of flaps up (flown 57 s).
    assert!(e13 - e8 < 90.0, "E8->E13 {}", e13 - e8);
}
