mod common;
use common::*;
use recon::dynamics::trim::*;
use recon::units::*;
#[test]
fn scratch() {
    let model = model_airborne(10429.0);
    for cas in [120.0, 130.0] {
        let mut req = level(cas, 5000.0, 0.0, false);
        req.altitude_msl_m = 1524.0;
        req.fixed_lever = Some(1.0);
        req.config.engine_running[0] = false;
        req.coordinated_turn = false;
        req.fixed_rudder_rad = Some(-0.35);
        req.bank_rad = deg(10.0);
        let t = trim_airborne(&model, &req).unwrap();
        let p = model.forces(0.0, &t.state, &t.controls);
        println!(
            "{cas}: roc {} beta {} phi {} ail {} alpha {} thrust {:?}",
            t.tas_m_s * t.gamma_rad.sin() / 0.00508,
            t.beta_rad.to_degrees(),
            t.phi_rad.to_degrees(),
            t.controls.aileron,
            t.alpha_rad.to_degrees(),
            p.thrust_n
        );
        let mut req2 = level(cas, 5000.0, 0.0, false);
        req2.altitude_msl_m = 1524.0;
        req2.fixed_lever = Some(1.0);
        let t2 = trim_airborne(&model, &req2).unwrap();
        println!(
            "  aeo thrust {:?} roc {}",
            model.forces(0.0, &t2.state, &t2.controls).thrust_n,
            t2.tas_m_s * t2.gamma_rad.sin() / 0.00508
        );
    }
    for cas in [70.0, 75.0, 80.0, 90.0] {
        let mut req = level(cas, 0.0, 0.0, false);
        req.altitude_msl_m = 1354.0;
        req.fixed_lever = Some(0.0);
        let t = trim_airborne(&model, &req);
        println!("{cas}: {:?}", t.map(|t| (t.alpha_rad, t.gamma_rad)));
    }
}
