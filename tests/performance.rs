//! Performance out of the model, against its source figures: JSBSim 1.3.3's L410
//! (the source of the commuter's data), flown by tests/reference/jsbsim_l410.py
//! performance and stored in tests/reference/l410_performance.json (its run takes
//! 20–30 s, so the stored output is used; `jsbsim_l410.py performance` regenerates it).
//! Tolerance ±10 % as the foundation issue states. Published L-410 UVP-E20 figures
//! differ (see README.md, "The commuter"); the JSBSim model is the source here.

mod common;

use common::*;
use recon::aircraft::MAX_ENGINES;
use recon::dynamics::trim::{Airspeed, Trim, trim_airborne, trim_on_ground};
use recon::dynamics::{Controls, Model, Simulation};
use recon::units::{deg, kt, to_kt};
use recon::vars::Var;

fn reference() -> serde_json::Value {
    read_json(&repo().join("tests/reference/l410_performance.json"))
}

fn within(got: f64, want: f64, tol: f64, what: &str) {
    let rel = (got - want).abs() / want.abs();
    println!(
        "{what}: recon {got:.1}, JSBSim {want:.1} ({:+.1} %)",
        100.0 * (got - want) / want
    );
    assert!(
        rel < tol,
        "{what}: recon {got} vs JSBSim {want} ({:.1} % > {:.0} %)",
        rel * 100.0,
        tol * 100.0
    );
}

/// Idle-power steady flight at a CAS (the glide angle is solved).
fn idle_glide(model: &Model, cas_m_s: f64, alt_m: f64, flap_deg: f64, gear: bool) -> Option<Trim> {
    let mut req = level(0.0, 0.0, flap_deg, gear);
    req.airspeed = Airspeed::Cas(cas_m_s);
    req.altitude_msl_m = alt_m;
    req.fixed_lever = Some(0.0);
    trim_airborne(model, &req).ok()
}

/// 1-g stall speed: the CAS at which steady idle-power flight needs the angle of
/// attack of maximum lift (0.22 rad, the peak of the CL table). Secant on CAS.
#[test]
fn stall_speeds_clean_and_with_flaps() {
    let r = reference();
    for case in r["stall"]["cases"].as_array().unwrap() {
        let flap = f(case, &["flaps_deg"]);
        let gear = case["gear_down"].as_bool().unwrap();
        let alt = f(case, &["at_stall", "pressure_altitude_m"]);
        let model = model_airborne(f(case, &["weight_lbs"]));
        // bisection: below the stall speed there is no steady flight under 0.22 rad
        let above_stall =
            |cas: f64| idle_glide(&model, cas, alt, flap, gear).is_some_and(|t| t.alpha_rad < 0.22);
        let (mut a, mut b) = (kt(50.0), kt(110.0));
        assert!(!above_stall(a) && above_stall(b), "stall bracket");
        while b - a > 1e-3 {
            let c = 0.5 * (a + b);
            if above_stall(c) { b = c } else { a = c }
        }
        within(
            to_kt(b),
            f(case, &["at_stall", "cas_kt"]),
            0.10,
            &format!("stall speed flaps {flap} deg, kt CAS"),
        );
    }
}

/// Best rate of climb at maximum power: the flight-path angle of steady flight at lever 1.0,
/// swept over CAS in 5-kt steps, both engines, and with the left engine windmilling (full
/// rudder against the live engine, the bank solved: how the JSBSim reference flew it).
#[test]
fn maximum_rate_of_climb_all_engines_and_one_engine_out() {
    let r = reference();
    let climb = &r["climb"];
    for (key, oei) in [
        ("aeo_sl", false),
        ("aeo_5000ft", false),
        ("oei_windmill_sl", true),
        ("oei_windmill_5000ft", true),
    ] {
        let c = &climb[key];
        let alt = f(c, &["pressure_altitude_m"]);
        let model = model_airborne(10429.0);
        let mut best = f64::NEG_INFINITY;
        let mut best_cas = 0.0;
        for cas_kt in (100..=170).step_by(5) {
            let mut req = level(0.0, 0.0, 0.0, false);
            req.airspeed = Airspeed::Cas(kt(cas_kt as f64));
            req.altitude_msl_m = alt;
            req.fixed_lever = Some(1.0);
            if oei {
                req.config.engine_running[0] = false;
                req.coordinated_turn = false;
                req.fixed_rudder_rad = Some(-0.35);
                req.bank_rad = deg(10.0);
            }
            let Ok(t) = trim_airborne(&model, &req) else {
                continue;
            };
            let roc = t.tas_m_s * t.gamma_rad.sin() / 0.00508;
            if roc > best {
                best = roc;
                best_cas = cas_kt as f64;
            }
        }
        println!("{key}: best {best:.0} fpm at {best_cas} kt");
        within(
            best,
            f(c, &["max", "roc_fpm"]),
            0.10,
            &format!("{key} maximum rate of climb, ft/min"),
        );
    }
}

/// Takeoff ground roll: sea level, 10429 lb, flaps 18, full power on the brakes, release,
/// rotate at 85 kt CAS to an 8° pitch attitude (as the JSBSim reference), distance of the
/// CG from brake release to lift-off (all struts unloaded).
#[test]
fn takeoff_ground_roll() {
    let r = reference();
    let t_ref = &r["takeoff"];
    let model = model_at_weight_lb(f(t_ref, &["weight_lbs"]));
    let c = Controls {
        flap: deg(f(t_ref, &["flaps_deg"])),
        throttle: [f(t_ref, &["throttle"]); MAX_ENGINES],
        engine_running: [true, true, false, false],
        brake_left: 1.0,
        brake_right: 1.0,
        ..Controls::default()
    };
    let ground = trim_on_ground(&model, 0.0, &c).unwrap();
    let mut u = c;
    u.brake_left = 0.0;
    u.brake_right = 0.0;
    let mut sim = Simulation::new(&model, ground.state, c, 0.01);
    let vr = kt(f(t_ref, &["vr_kt"]));
    let mut rotating = false;
    let mut integral = 0.0;
    let mut liftoff = None;
    for _ in 0..6000 {
        let o = sim.outputs();
        if o[Var::Cas as usize] >= vr {
            rotating = true;
        }
        if rotating {
            // pitch-attitude hold at 8 deg: PI on θ with q damping (elevator + is nose down)
            let err = deg(8.0) - o[Var::Theta as usize];
            integral += err * 0.01;
            u.elevator = -(2.0 * err + 0.5 * integral) + 0.6 * o[Var::Q as usize];
        }
        if rotating && o[Var::OnGround as usize] == 0.0 {
            liftoff = Some((o[Var::RunwayX as usize], sim.time_s, o[Var::Cas as usize]));
            break;
        }
        sim.step(&u).unwrap();
    }
    let (dist, time, cas) = liftoff.expect("the aircraft lifts off within 60 s");
    println!(
        "lift-off after {dist:.0} m, {time:.1} s, at {:.1} kt",
        to_kt(cas)
    );
    within(
        dist,
        f(t_ref, &["events", "liftoff", "distance_m"]),
        0.10,
        "takeoff ground roll, m",
    );
}
