//! Validation tier against JSBSim 1.3.3's L410, run live from Python
//! (tests/reference/jsbsim_l410.py; the environment is made by tests/run.sh).
//! The commuter's data come from that model, so trim and response must agree.

mod common;

use common::*;
use recon::dynamics::Simulation;
use recon::dynamics::trim::{Airspeed, trim_airborne};
use recon::vars::Var;

/// Trimmed α, elevator and power lever at JSBSim's three settled level-flight conditions.
/// Tolerances: α and elevator ±0.1° (JSBSim flies a rotating earth and propeller torque
/// that recon does not model: its settled state carries 0.3–0.6° of aileron and rudder);
/// lever ±0.01 (recon interpolates JSBSim's thrust on a 0.05-lever × 5 m/s grid).
#[test]
fn trim_matches_jsbsim_at_three_conditions() {
    let reference = jsbsim("trim");
    for case in ["A", "B", "C"] {
        let c = &reference["cases"][case];
        let weight_lb = f(c, &["target", "weight_lbs"]);
        let model = model_at_weight_lb(weight_lb);
        let mut req = level(
            0.0,
            0.0,
            f(c, &["target", "flaps_deg"]),
            c["target"]["gear_down"].as_bool().unwrap(),
        );
        req.airspeed = Airspeed::Cas(f(c, &["state", "cas_m_s"]));
        req.altitude_msl_m = f(c, &["state", "altitude_geometric_m"]);
        let t = trim_airborne(&model, &req).unwrap();
        let alpha_ref = f(c, &["state", "alpha_deg"]);
        let elev_ref = f(c, &["state", "elevator_pos_rad"]).to_degrees();
        let lever_ref = f(&c["engines"][0], &["throttle_pos_norm"]);
        let (alpha, elev, lever) = (
            t.alpha_rad.to_degrees(),
            t.controls.elevator.to_degrees(),
            t.controls.throttle[0],
        );
        println!(
            "{case}: alpha {alpha:.3} vs {alpha_ref:.3} deg, elevator {elev:.3} vs {elev_ref:.3} deg, lever {lever:.4} vs {lever_ref:.4}"
        );
        assert!(
            (alpha - alpha_ref).abs() < 0.1,
            "{case}: alpha {alpha} vs JSBSim {alpha_ref} deg"
        );
        assert!(
            (elev - elev_ref).abs() < 0.1,
            "{case}: elevator {elev} vs JSBSim {elev_ref} deg"
        );
        assert!(
            (lever - lever_ref).abs() < 0.01,
            "{case}: lever {lever} vs JSBSim {lever_ref}"
        );
        // mass properties are computed the same way (empty aircraft + tank point masses)
        let cg_ref_in = f(c, &["mass", "cg_x_in"]);
        assert!(
            (model.mass.cg_m.x / 0.0254 - cg_ref_in).abs() < 0.01,
            "{case}: CG {} vs {cg_ref_in} in",
            model.mass.cg_m.x / 0.0254
        );
    }
}

/// Response to a ±1° elevator doublet from condition B (140 kt, 5000 ft, clean): pitch rate,
/// pitch, angle of attack, airspeed and height deviations over 20 s. Tolerance: each
/// deviation stays within 10 % of its JSBSim peak (plus a floor for the ones that barely move).
#[test]
fn elevator_doublet_matches_jsbsim() {
    let reference = jsbsim("doublet");
    let cols = &reference["columns"];
    let col = |name: &str| -> Vec<f64> {
        cols[name]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let t_ref = col("t_s");
    let weight_lb = f(&reference, &["initial", "mass", "weight_lbs"]);
    let mut model = model_at_weight_lb(weight_lb);
    // JSBSim's L410 FCS moves the elevator without a rate limit: do the same here
    model.aircraft.controls.elevator.rates[3] = 1.0e3;
    let mut req = level(0.0, 0.0, 0.0, false);
    req.airspeed = Airspeed::Cas(f(&reference, &["initial", "flight_state", "cas_m_s"]));
    req.altitude_msl_m = f(
        &reference,
        &["initial", "flight_state", "altitude_geometric_m"],
    );
    let t = trim_airborne(&model, &req).unwrap();
    let mut sim = Simulation::new(&model, t.state, t.controls, 0.01);
    let o0 = sim.outputs();
    let mut ours: Vec<[f64; 5]> = Vec::new();
    let vars = [Var::Q, Var::Theta, Var::Alpha, Var::Tas, Var::AltMsl];
    let d = 1.0_f64.to_radians();
    for k in 0..2000 {
        let o = sim.outputs();
        ours.push(vars.map(|v| o[v as usize] - o0[v as usize]));
        let time = sim.time_s + 1e-9;
        let mut u = t.controls;
        if (1.0..2.0).contains(&time) {
            u.elevator += d;
        } else if (2.0..3.0).contains(&time) {
            u.elevator -= d;
        }
        sim.step(&u).unwrap();
        let _ = k;
    }
    let names = ["q_rad_s", "theta_rad", "alpha_rad", "tas_m_s", "h_m"];
    let floors = [1e-3, 1e-3, 1e-3, 0.05, 0.2];
    for (j, name) in names.iter().enumerate() {
        let r = col(name);
        let r0 = r[0];
        let mut peak: f64 = 0.0;
        let mut worst: f64 = 0.0;
        for (k, row) in ours.iter().enumerate() {
            let time = k as f64 * 0.01;
            // linear interpolation of the JSBSim samples (dt = 1/120 s)
            let i = t_ref
                .partition_point(|x| *x <= time)
                .clamp(1, t_ref.len() - 1);
            let f = (time - t_ref[i - 1]) / (t_ref[i] - t_ref[i - 1]);
            let rv = r[i - 1] + (r[i] - r[i - 1]) * f - r0;
            peak = peak.max(rv.abs());
            worst = worst.max((row[j] - rv).abs());
        }
        println!(
            "{name}: peak {peak:.5}, largest difference {worst:.5} ({:.1} %)",
            100.0 * worst / peak
        );
        assert!(
            worst < 0.1 * peak + floors[j] * 0.1,
            "{name}: difference {worst} vs JSBSim peak {peak}"
        );
    }
}
