//! Validation of the 6-DOF model against analytic results and its own
//! linearisation (issue: foundation, "Validation").

mod common;

use common::*;
use nalgebra::Vector3;
use recon::aircraft::{MAX_ENGINES, Table};
use recon::dynamics::ground;
use recon::dynamics::linear::{self, LATERAL, LONGITUDINAL};
use recon::dynamics::model::{StateVec, ix, ned_from_body, state_from};
use recon::dynamics::trim::{trim_airborne, trim_on_ground};
use recon::dynamics::wind::WindField;
use recon::dynamics::{Controls, DEFAULT_DT_S, Integrator, Model, Simulation};

fn quat(x: &StateVec) -> [f64; 4] {
    [x[6], x[7], x[8], x[9]]
}

/// Torque-free rigid body: the commuter with no aerodynamics, no thrust, far from the ground.
/// Reference: Euler's equations conserve the inertial angular momentum R·I·ω and the energy ½ωᵀIω.
#[test]
fn torque_free_rigid_body_conserves_momentum_and_energy() {
    let mut ac = commuter();
    ac.aero.axes = Default::default();
    let zero = Table::new(vec![vec![0.0, 1.0], vec![0.0, 1.0]], vec![0.0; 4]).unwrap();
    for e in &mut ac.engines {
        e.thrust_n = Table::new(
            vec![vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, 1.0]],
            vec![0.0; 8],
        )
        .unwrap();
        e.windmill_thrust_n = zero.clone();
    }
    // products of inertia make the test meaningful: add Ixz
    ac.empty_inertia_kg_m2[(0, 2)] = -4000.0;
    ac.empty_inertia_kg_m2[(2, 0)] = -4000.0;
    let mass = ac.mass_properties(0.5);
    let model = Model::new(ac, mass, environment(WindField::calm()));
    // thrown upward from 12 km at 250 m/s so that it stays far from the ground for 60 s
    let euler = (0.2, 0.1, 0.5);
    let r_nb = ned_from_body(&recon::dynamics::model::quat_from_euler(
        euler.0, euler.1, euler.2,
    ));
    let x0 = state_from(
        Vector3::new(0.0, 0.0, -12_000.0),
        r_nb.transpose() * Vector3::new(0.0, 0.0, -250.0),
        euler,
        Vector3::new(0.5, -0.3, 0.4),
        [0.0; MAX_ENGINES],
    );
    let i = model.mass.inertia_kg_m2;
    let momentum = |x: &StateVec| ned_from_body(&quat(x)) * (i * Vector3::new(x[10], x[11], x[12]));
    let energy = |x: &StateVec| {
        let w = Vector3::new(x[10], x[11], x[12]);
        0.5 * w.dot(&(i * w))
    };
    let (h0, e0) = (momentum(&x0), energy(&x0));
    // RK4 to 1e-6; Heun and AB2, second order, to 1e-5 and 2e-5 (their truncation
    // error over the 6,000 steps of |ω| dt = 0.007 rad: measured 1.5e-6 on the
    // momentum for Heun, 1.0e-5 for AB2, whose error constant is larger)
    for (integrator, tolerance) in [
        (Integrator::Rk4, 1e-6),
        (Integrator::Heun, 1e-5),
        (Integrator::Ab2, 2e-5),
    ] {
        let mut sim =
            Simulation::new(&model, x0, Controls::default(), 0.01).with_integrator(integrator);
        for _ in 0..6000 {
            sim.step(&Controls::default()).unwrap();
        }
        let dh = (momentum(&sim.state) - h0).norm() / h0.norm();
        let de = (energy(&sim.state) - e0).abs() / e0;
        assert!(
            dh < tolerance,
            "{integrator:?}: angular momentum relative error {dh:e} over 60 s (tolerance {tolerance:e})"
        );
        assert!(
            de < tolerance,
            "{integrator:?}: rotational energy relative error {de:e} over 60 s (tolerance {tolerance:e})"
        );
    }
}

/// Trim: residual accelerations < 1e-6, and 60 s of trimmed flight holds altitude within
/// 1 m and airspeed within 0.1 m/s.
#[test]
fn trimmed_flight_stays_trimmed_for_60_s() {
    for (cas, alt, flap, gear) in [
        (100.0, 1500.0, 18.0, true),
        (140.0, 5000.0, 0.0, false),
        (170.0, 8000.0, 0.0, false),
    ] {
        let model = model_at_weight_lb(10429.0);
        let t = trim_airborne(&model, &level(cas, alt, flap, gear)).unwrap();
        let dx = model.derivatives(0.0, &t.state, &t.controls, None, None);
        let worst = [dx[3], dx[4], dx[5], dx[10], dx[11], dx[12]]
            .iter()
            .fold(0.0_f64, |a, b| a.max(b.abs()));
        assert!(
            worst < 1e-6,
            "trim residual {worst:e} at {cas} kt (tolerance 1e-6)"
        );
        let o0 = model.outputs(0.0, &t.state, &t.controls);
        let mut sim = Simulation::new(&model, t.state, t.controls, 0.01);
        for _ in 0..6000 {
            sim.step(&t.controls).unwrap();
        }
        let o = sim.outputs();
        let dh =
            (o[recon::vars::Var::AltMsl as usize] - o0[recon::vars::Var::AltMsl as usize]).abs();
        let dv = (o[recon::vars::Var::Tas as usize] - o0[recon::vars::Var::Tas as usize]).abs();
        assert!(
            dh < 1.0,
            "altitude drift {dh} m at {cas} kt (tolerance 1 m)"
        );
        assert!(
            dv < 0.1,
            "airspeed drift {dv} m/s at {cas} kt (tolerance 0.1 m/s)"
        );
    }
}

/// Short period and phugoid: the modes identified from the simulated response
/// (least-squares linear map of the sampled trajectory) match the eigenvalues of
/// the numerically linearised model within 5 %. The commuter's short period is
/// overdamped (JSBSim's Cmq = −50, Cmα̇ = −30 give two real roots), so its two
/// roots are compared; the phugoid is an oscillation, compared by natural frequency
/// and damping.
#[test]
fn longitudinal_modes_match_the_linearised_model() {
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(140.0, 5000.0, 0.0, false)).unwrap();
    let a = linear::jacobian(&model, &t.state, &t.controls, &LONGITUDINAL);
    let eig = a.complex_eigenvalues();
    let mut real: Vec<f64> = eig
        .iter()
        .filter(|l| l.im.abs() < 1e-9 && l.re < -0.5)
        .map(|l| l.re)
        .collect();
    real.sort_by(f64::total_cmp);
    assert_eq!(
        real.len(),
        2,
        "two fast real short-period roots expected: {eig:?}"
    );
    let ph = linear::oscillatory_modes(&a);
    assert_eq!(ph.len(), 1, "one phugoid pair expected: {eig:?}");
    let ph = ph[0];

    let run = |perturb: Vector3<f64>, seconds: f64, every: usize| {
        let mut x = t.state;
        x[3] += perturb.x;
        x[5] += perturb.y;
        x[11] += perturb.z;
        let c0 = linear::coords_of(&t.state);
        let mut sim = Simulation::new(&model, x, t.controls, 0.01);
        let mut rows = Vec::new();
        let steps = (seconds / 0.01) as usize;
        for k in 0..=steps {
            if k % every == 0 {
                let c = linear::coords_of(&sim.state);
                rows.push(
                    LONGITUDINAL
                        .iter()
                        .map(|&i| c[i] - c0[i])
                        .collect::<Vec<_>>(),
                );
            }
            sim.step(&t.controls).unwrap();
        }
        rows
    };
    let close = |a: f64, b: f64| (a - b).abs() / b.abs();
    // short period: 4 s after a 0.5 m/s w and 0.01 rad/s q disturbance, sampled at 100 Hz
    let sp_id = linear::identified_eigenvalues(&run(Vector3::new(0.0, 0.5, 0.01), 4.0, 1), 0.01);
    let mut sp_real: Vec<f64> = sp_id
        .iter()
        .filter(|l| l.im.abs() < 1e-6 && l.re < -0.5)
        .map(|l| l.re)
        .collect();
    sp_real.sort_by(f64::total_cmp);
    assert_eq!(sp_real.len(), 2, "identified short-period roots: {sp_id:?}");
    for (id, lin) in sp_real.iter().zip(&real) {
        assert!(
            close(*id, *lin) < 0.05,
            "short-period root {id} vs linearised {lin}"
        );
    }
    // phugoid: 300 s after a 1 m/s u disturbance, sampled at 2 Hz
    let ph_id = linear::identified_eigenvalues(&run(Vector3::new(1.0, 0.0, 0.0), 300.0, 50), 0.5);
    let ph_sim = ph_id
        .iter()
        .filter(|l| l.im > 1e-6)
        .map(|l| linear::Mode::of(*l))
        .min_by(|a, b| {
            a.natural_frequency_rad_s
                .total_cmp(&b.natural_frequency_rad_s)
        })
        .expect("an identified phugoid");
    assert!(
        close(ph_sim.natural_frequency_rad_s, ph.natural_frequency_rad_s) < 0.05,
        "phugoid ωn {ph_sim:?} vs {ph:?}"
    );
    assert!(
        close(ph_sim.damping_ratio, ph.damping_ratio) < 0.05,
        "phugoid ζ {ph_sim:?} vs {ph:?}"
    );
    // the lateral-directional model has a damped Dutch roll (sanity of the linearisation)
    let lat = linear::oscillatory_modes(&linear::jacobian(&model, &t.state, &t.controls, &LATERAL));
    assert!(
        !lat.is_empty() && lat[0].damping_ratio > 0.0,
        "Dutch roll expected and damped: {lat:?}"
    );
}

/// A uniform steady wind: motion relative to the air mass is the same with and without it,
/// and the ground track differs by exactly W·t.
#[test]
fn uniform_wind_only_translates_the_flight() {
    // horizontal: a vertical wind would carry the air mass through the stratified atmosphere
    let w = Vector3::new(-6.18, -3.29, 0.0);
    let calm = model_at_weight_lb(9859.0);
    let windy = model_with(9859.0, WindField::uniform(w));
    let t_calm = trim_airborne(&calm, &level(100.0, 1500.0, 18.0, true)).unwrap();
    let t_wind = trim_airborne(&windy, &level(100.0, 1500.0, 18.0, true)).unwrap();
    // an elevator doublet makes the flight non-trivial
    let mut a = Simulation::new(&calm, t_calm.state, t_calm.controls, 0.01);
    let mut b = Simulation::new(&windy, t_wind.state, t_wind.controls, 0.01);
    for k in 0..3000 {
        let mut u = t_calm.controls;
        if (100..200).contains(&k) {
            u.elevator += 0.02;
        }
        a.step(&u).unwrap();
        b.step(&u).unwrap();
    }
    let t = a.time_s;
    let (oa, ob) = (a.outputs(), b.outputs());
    use recon::vars::Var;
    for v in [
        Var::Tas,
        Var::Alpha,
        Var::Beta,
        Var::Theta,
        Var::Phi,
        Var::Q,
        Var::Nz,
    ] {
        let d = (oa[v as usize] - ob[v as usize]).abs();
        assert!(
            d < 1e-9 * (1.0 + oa[v as usize].abs()),
            "{v}: {d:e} differs with a uniform wind"
        );
    }
    let pa = Vector3::new(a.state[0], a.state[1], a.state[2]);
    let pb = Vector3::new(b.state[0], b.state[1], b.state[2]);
    let err = (pb - pa - w * t).norm();
    assert!(
        err < 1e-6,
        "ground track offset differs from W·t by {err:e} m"
    );
}

/// Left engine failure: the nose yaws toward the dead engine (r < 0) and the relative wind
/// comes from the right (β > 0); the thrust yawing moment equals −T·y of the live engine.
#[test]
fn left_engine_failure_yaws_left_with_the_thrust_moment_t_y() {
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(140.0, 5000.0, 0.0, false)).unwrap();
    let mut u = t.controls;
    u.engine_running[0] = false;
    let mut sim = Simulation::new(&model, t.state, t.controls, 0.01);
    for _ in 0..300 {
        sim.step(&u).unwrap();
    }
    let o = sim.outputs();
    use recon::vars::Var;
    assert!(
        o[Var::R as usize] < -0.005,
        "yaw rate {} rad/s should be left",
        o[Var::R as usize]
    );
    assert!(
        o[Var::Beta as usize] > 0.005,
        "sideslip {} rad should be positive",
        o[Var::Beta as usize]
    );
    // after the core has spooled down (10 s) the propeller windmills
    for _ in 0..700 {
        sim.step(&u).unwrap();
    }
    let parts = model.forces(sim.time_s, &sim.state, &sim.controls);
    let right = model.engine_positions_body()[1];
    let t_right = parts.thrust_n[1];
    let t_left = parts.thrust_n[0];
    let expected = -(right.y * t_right) - model.engine_positions_body()[0].y * t_left;
    let got = parts.thrust_moment_body.z;
    assert!(
        (got - expected).abs() < 1e-9 * expected.abs(),
        "thrust yawing moment {got} vs T·y {expected}"
    );
    assert!(
        t_left < 0.0,
        "the failed engine windmills: thrust {t_left} N"
    );
}

/// The commuter at 10,429 lb with its engines off and both brakes on.
fn braked_with_engines_off() -> (Model, Controls) {
    let c = Controls {
        engine_running: [false; MAX_ENGINES],
        brake_left: 1.0,
        brake_right: 1.0,
        ..Controls::default()
    };
    (model_at_weight_lb(10429.0), c)
}

/// On the ground at rest the strut loads sum to the weight within 0.5 %.
#[test]
fn strut_loads_sum_to_the_weight_at_rest() {
    let (model, c) = braked_with_engines_off();
    let t = trim_on_ground(&model, 0.0, &c).unwrap();
    let parts = model.forces(0.0, &t.state, &c);
    let weight = model.mass.mass_kg
        * model.env.plane.gravity_m_s2(
            model
                .env
                .plane
                .altitude_msl_m(&Vector3::new(0.0, 0.0, t.state[2])),
        );
    let sum: f64 = parts.gear_loads_n.iter().sum();
    assert!(
        (sum - weight).abs() / weight < 0.005,
        "strut loads {sum} N vs weight {weight} N"
    );
    // and the nose/main split follows the lever arms (statics): nose share = x_main / (x_main - x_nose)
    let g = model.gear_positions_body();
    let share = g[1].x / (g[1].x - g[0].x);
    assert!(
        (parts.gear_loads_n[0] / sum - share).abs() < 0.02,
        "nose share {} vs {share}",
        parts.gear_loads_n[0] / sum
    );
}

/// A symmetric pitch disturbance at 120 kt / 3000 ft flown 8 s with `integrator`:
/// the state error at each of the steps `dts` (s) against RK4 at 1.6 kHz. "Smooth":
/// airspeed, altitude and angle of attack stay inside one segment of every table (a
/// breakpoint crossing is a kink in the derivatives and lowers the observed order).
fn pitch_disturbance_errors(integrator: Integrator, dts: [f64; 3]) -> [StateVec; 3] {
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(120.0, 3000.0, 0.0, false)).unwrap();
    let mut x0 = t.state;
    x0[11] += 0.02;
    let fly = |dt: f64, integrator: Integrator| {
        let mut sim = Simulation::new(&model, x0, t.controls, dt).with_integrator(integrator);
        let n = (8.0 / dt).round() as usize;
        for _ in 0..n {
            sim.step(&t.controls).unwrap();
        }
        sim.state
    };
    let reference = fly(0.000625, Integrator::Rk4);
    dts.map(|dt| fly(dt, integrator) - reference)
}

/// The observed order log2(e(dt) / e(dt/2)) of each halving, on the first 13 states.
fn observed_orders(errors: &[StateVec; 3]) -> Vec<f64> {
    let norms: Vec<f64> = errors
        .iter()
        .map(|e| e.fixed_rows::<13>(0).norm())
        .collect();
    norms.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// RK4: the global error of a smooth flight shrinks with order ≈ 4 when the step is halved.
#[test]
fn rk4_error_shrinks_with_order_four() {
    let orders = observed_orders(&pitch_disturbance_errors(
        Integrator::Rk4,
        [0.02, 0.01, 0.005],
    ));
    assert!(
        orders.iter().all(|o| (3.5..4.5).contains(o)),
        "observed orders {orders:?}"
    );
}

/// Heun's method (the explicit trapezoidal rule) converges with order two on the
/// same disturbance, to the same reference; at 100 Hz it ends within 1 mm and 1 mm/s.
#[test]
fn heun_error_shrinks_with_order_two() {
    let errors = pitch_disturbance_errors(Integrator::Heun, [0.02, 0.01, 0.005]);
    let orders = observed_orders(&errors);
    assert!(
        orders.iter().all(|o| (1.7..2.3).contains(o)),
        "observed orders {orders:?}"
    );
    let (pos, vel) = (
        errors[1].fixed_rows::<3>(0).norm(),
        errors[1].fixed_rows::<3>(3).norm(),
    );
    assert!(
        pos < 1e-3 && vel < 1e-3,
        "position {pos} m, velocity {vel} m/s"
    );
}

/// Second-order Adams–Bashforth (the default) converges with order two on the same
/// disturbance, to the same reference, at dt = 0.01, 0.005 and 0.0025 s (at 0.02 s
/// the main struts' free decay, c_s/k_s = 40 ms, does not exceed two steps and the
/// run is Heun's).
/// Its error constant is 5/12 against Heun's 1/6 on a linear mode, so at 100 Hz it
/// ends within 3 mm and 3 mm/s (Heun: 1 mm).
#[test]
fn ab2_error_shrinks_with_order_two() {
    let errors = pitch_disturbance_errors(Integrator::Ab2, [0.01, 0.005, 0.0025]);
    let orders = observed_orders(&errors);
    assert!(
        orders.iter().all(|o| (1.7..2.3).contains(o)),
        "observed orders {orders:?}"
    );
    let (pos, vel) = (
        errors[0].fixed_rows::<3>(0).norm(),
        errors[0].fixed_rows::<3>(3).norm(),
    );
    println!("AB2 at 100 Hz: position {pos:e} m, velocity {vel:e} m/s");
    assert!(
        pos < 3e-3 && vel < 3e-3,
        "position {pos} m, velocity {vel} m/s"
    );
}

/// The quaternion of a state normalised as the integrator does after each step.
fn normalised(mut x: StateVec) -> StateVec {
    let n = (x[ix::QUAT].powi(2)
        + x[ix::QUAT + 1].powi(2)
        + x[ix::QUAT + 2].powi(2)
        + x[ix::QUAT + 3].powi(2))
    .sqrt();
    for k in 0..4 {
        x[ix::QUAT + k] /= n;
    }
    x
}

/// AB2 in the air, worked by hand from the model's derivatives: the first step of a
/// run is Heun's x₁ = x₀ + dt/2·(f(x₀) + f(x₀ + dt·f(x₀))); every later one is
/// x₂ = x₁ + dt·(3/2·f(x₁) − 1/2·f(x₀)), one evaluation. Bit for bit.
#[test]
fn ab2_steps_are_the_two_step_formula_in_the_air() {
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(120.0, 3000.0, 0.0, false)).unwrap();
    let (u, dt) = (t.controls, 0.01);
    let mut x0 = t.state;
    x0[ix::RATES + 1] += 0.02;
    let mut sim = Simulation::new(&model, x0, u, dt);
    assert_eq!(sim.integrator, Integrator::Ab2, "the default method");
    let f0 = model.derivatives(0.0, &x0, &u, None, None);
    let heun =
        normalised(x0 + (f0 + model.derivatives(dt, &(x0 + f0 * dt), &u, None, None)) * (0.5 * dt));
    sim.step(&u).unwrap();
    assert_eq!(sim.state, heun, "the first step is Heun's");
    let x1 = sim.state;
    let f1 = model.derivatives(sim.time_s, &x1, &u, None, None);
    sim.step(&u).unwrap();
    assert_eq!(
        sim.state,
        normalised(x1 + (f1 * 1.5 - f0 * 0.5) * dt),
        "the second is AB2's"
    );
}

/// Where AB2 does not step: on the runway (within the gear's reach) an AB2 run is a
/// Heun run, step for step; in the air a control that moves (the elevator) or a
/// discrete input that jumps (an engine that fails) and a state set from outside (a
/// freeze) make that step Heun's.
#[test]
fn ab2_takes_heun_steps_on_the_ground_and_after_a_jump() {
    let (model, c) = braked_with_engines_off();
    let t = trim_on_ground(&model, 0.0, &c).unwrap();
    let mut ab2 = Simulation::new(&model, t.state, c, 0.01);
    let mut heun = Simulation::new(&model, t.state, c, 0.01).with_integrator(Integrator::Heun);
    for _ in 0..200 {
        ab2.step(&c).unwrap();
        heun.step(&c).unwrap();
        assert_eq!(
            ab2.state, heun.state,
            "on the runway at t = {} s",
            ab2.time_s
        );
    }
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(120.0, 3000.0, 0.0, false)).unwrap();
    let mut ab2 = Simulation::new(&model, t.state, t.controls, 0.01);
    for _ in 0..50 {
        ab2.step(&t.controls).unwrap();
    }
    let pulled = Controls {
        elevator: t.controls.elevator - 0.001,
        ..t.controls
    };
    let mut heun = ab2.clone().with_integrator(Integrator::Heun);
    ab2.step(&pulled).unwrap();
    heun.step(&pulled).unwrap();
    assert_eq!(ab2.state, heun.state, "the step of the elevator's move");
    let failed = Controls {
        engine_running: [false, true, true, true],
        ..pulled
    };
    let mut heun = ab2.clone().with_integrator(Integrator::Heun);
    ab2.step(&failed).unwrap();
    heun.step(&failed).unwrap();
    assert_eq!(ab2.state, heun.state, "the step of the failure");
    // the step after it is AB2's again: it differs from Heun's
    let mut heun = ab2.clone().with_integrator(Integrator::Heun);
    ab2.step(&failed).unwrap();
    heun.step(&failed).unwrap();
    assert_ne!(ab2.state, heun.state, "the step after the failure");
    // a state held from outside
    ab2.state[ix::RATES + 1] = 0.0;
    let mut heun = ab2.clone().with_integrator(Integrator::Heun);
    ab2.step(&failed).unwrap();
    heun.step(&failed).unwrap();
    assert_eq!(ab2.state, heun.state, "the step after a state was set");
}

/// A run continued from a saved point with its history (a fit's checkpoint,
/// `Simulation::resume_with`) takes the steps of the run it was saved from, bit for
/// bit; without the history its first step is Heun's, and the flights part.
#[test]
fn ab2_resumes_from_a_checkpoint_bit_for_bit() {
    let model = model_at_weight_lb(10429.0);
    let t = trim_airborne(&model, &level(120.0, 3000.0, 0.0, false)).unwrap();
    let u = t.controls;
    let mut x0 = t.state;
    x0[ix::RATES + 1] += 0.02;
    let mut run = Simulation::new(&model, x0, u, 0.01);
    for _ in 0..150 {
        run.step(&u).unwrap();
    }
    let mut resumed = Simulation::new(&model, run.state, run.controls, 0.01);
    resumed.resume_with(run.time_s, run.steps(), run.history());
    let mut restarted = Simulation::new(&model, run.state, run.controls, 0.01);
    restarted.resume_at(run.time_s, run.steps());
    for _ in 0..150 {
        run.step(&u).unwrap();
        resumed.step(&u).unwrap();
        restarted.step(&u).unwrap();
    }
    assert_eq!((resumed.state, resumed.time_s), (run.state, run.time_s));
    assert_ne!(restarted.state, run.state);
}

/// At rest every strut and its tyre carry the same load in series: the gear's total
/// compression (the contact point's depth, from the geometry) is F·(1/k_s + 1/k_t) and
/// the stroke F/k_s, exactly (static equilibrium of two springs in series).
#[test]
fn strut_and_tyre_compress_in_series_at_rest() {
    let (model, c) = braked_with_engines_off();
    let t = trim_on_ground(&model, 0.0, &c).unwrap();
    let x = t.state;
    let parts = model.forces(0.0, &x, &c);
    let r_nb = ned_from_body(&quat(&x));
    let pos = Vector3::new(x[0], x[1], x[2]);
    for (k, strut) in model.aircraft.gear.iter().enumerate() {
        let load = parts.gear_loads_n[k];
        let compression = -model
            .env
            .ground
            .height_m(&(pos + r_nb * model.gear_positions_body()[k]));
        let expected = load * (1.0 / strut.spring_n_m + 1.0 / strut.tyre_spring_n_m);
        println!(
            "{}: load {load:.0} N, compression {:.2} mm (strut {:.2} mm, tyre {:.2} mm)",
            strut.name,
            compression * 1e3,
            x[ix::STROKE + k] * 1e3,
            (compression - x[ix::STROKE + k]) * 1e3
        );
        assert!(load > 1000.0, "{} carries {load} N", strut.name);
        assert!(
            (compression - expected).abs() < 1e-6 * expected,
            "{}: compression {compression} m vs F(1/k_s + 1/k_t) = {expected} m",
            strut.name
        );
        let stroke = x[ix::STROKE + k];
        assert!(
            (stroke - load / strut.spring_n_m).abs() < 1e-6 * stroke,
            "{}: stroke {stroke} m vs F/k_s = {} m",
            strut.name,
            load / strut.spring_n_m
        );
    }
}

/// Drop test of one main strut and its tyre: a mass m (lift equal to its weight, as at a
/// touchdown) meets the runway at 1.8 m/s of sink. While the tyre is loaded the system is
/// linear, ÿ = −k_t(y − s)/m, ṡ = (k_t(y − s) − k_s·s)/c_s, and its exact solution is the
/// matrix exponential e^{At}·x₀. The model's strut law (ground::strut_normal), stepped with
/// RK4 at the simulations' 0.01 s, gives the same force history within 0.05 % of the peak;
/// the force starts from zero (no step at the contact) and rises at k_t times the sink rate.
#[test]
fn strut_drop_matches_the_exact_linear_solution() {
    let ac = commuter();
    let strut = ac.gear[1].clone();
    let (k_s, c_s, k_t) = (strut.spring_n_m, strut.damping_n_s_m, strut.tyre_spring_n_m);
    assert_eq!(
        strut.tyre_damping_n_s_m, 0.0,
        "the exact solution assumes no tyre damping"
    );
    let mass_kg = 2000.0;
    let sink_m_s = 1.8;
    // state (y, ẏ, s): y the gear's compression, s the stroke
    let a = nalgebra::Matrix3::new(
        0.0,
        1.0,
        0.0,
        -k_t / mass_kg,
        0.0,
        k_t / mass_kg,
        k_t / c_s,
        0.0,
        -(k_t + k_s) / c_s,
    );
    let x0 = Vector3::new(0.0, sink_m_s, 0.0);
    let exact_force = |t: f64| {
        let x = (a * t).exp() * x0;
        k_t * (x[0] - x[2])
    };
    let rate = |x: &Vector3<f64>| {
        let n = ground::strut_normal(&strut, x[0], x[1], x[2]);
        Vector3::new(x[1], -n.normal_n / mass_kg, n.stroke_rate_m_s)
    };
    let dt = DEFAULT_DT_S;
    let mut x = x0;
    let mut t = 0.0;
    let (mut peak_exact, mut peak_model, mut worst) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut first_force = None;
    while t < 1.0 {
        let k1 = rate(&x);
        let k2 = rate(&(x + k1 * (0.5 * dt)));
        let k3 = rate(&(x + k2 * (0.5 * dt)));
        let k4 = rate(&(x + k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
        t += dt;
        let f_exact = exact_force(t);
        if f_exact <= 0.0 {
            break; // the tyre leaves the runway: the linear solution ends here
        }
        let f_model = ground::strut_normal(&strut, x[0], x[1], x[2]).normal_n;
        first_force.get_or_insert(f_model);
        peak_exact = peak_exact.max(f_exact);
        peak_model = peak_model.max(f_model);
        worst = worst.max((f_model - f_exact).abs());
    }
    let first = first_force.unwrap();
    println!(
        "drop {sink_m_s} m/s, {mass_kg} kg: peak {peak_exact:.0} N exact, {peak_model:.0} N model, \
         worst difference {worst:.1} N; first step {first:.0} N (k_t·v·dt = {:.0} N; c_s·v = {:.0} N)",
        k_t * sink_m_s * dt,
        c_s * sink_m_s
    );
    assert!(
        peak_exact > 20_000.0,
        "the drop loads the strut: {peak_exact} N"
    );
    assert!(
        worst < 0.0005 * peak_exact,
        "model force differs from the exact solution by {worst} N (peak {peak_exact} N)"
    );
    // no step at the contact: after one step the force is at most k_t·v·dt
    assert!(
        first <= k_t * sink_m_s * dt && first > 0.5 * k_t * sink_m_s * dt,
        "force {first} N one step after contact (k_t·v·dt = {} N)",
        k_t * sink_m_s * dt
    );
}

/// The stroke is a stiff state: its shortest time constant, (c_s + c_t)/(k_s + k_t) with the
/// tyre loaded, must leave the integrators (stable on a decay for dt < 2 τ with Heun,
/// dt < 2.785 τ with RK4) a wide margin at the default step and stay inside the
/// stricter limit, Heun's, at the largest step a case may set (0.05 s).
#[test]
fn stroke_time_constants_suit_the_integration_step() {
    let ac = commuter();
    for strut in &ac.gear {
        let tau = ground::stroke_time_constant_s(strut);
        println!(
            "{}: stroke time constant {:.1} ms; dt/τ = {:.2} at 0.01 s",
            strut.name,
            tau * 1e3,
            DEFAULT_DT_S / tau
        );
        assert!(DEFAULT_DT_S / tau < 0.5, "{}: τ = {tau} s", strut.name);
        assert!(0.05 / tau < 2.0, "{}: τ = {tau} s", strut.name);
    }
}

/// A landing of the whole aircraft: the commuter at its resting attitude, 5 cm above the
/// runway, sinking at 1.8 m/s with the strokes extended. The gear's load after the first
/// step on the runway is at most Σ k_t·v·dt of the struts touching (it builds up over the
/// contact; a lone spring–damper would give c_s·v ≈ 74 kN per main strut at once), and
/// the aircraft comes to rest with the strokes at their static equilibrium
/// ([`Model::settle_strokes`], what the ground trim uses).
#[test]
fn landing_gear_force_builds_up_from_contact() {
    let (model, c) = braked_with_engines_off();
    let rest = trim_on_ground(&model, 0.0, &c).unwrap();
    let mut x0 = rest.state;
    let gear = model.gear_positions_body();
    let r_nb = ned_from_body(&quat(&x0));
    let lowest = |x: &StateVec| {
        gear.iter()
            .map(|r| {
                model
                    .env
                    .ground
                    .height_m(&(Vector3::new(x[0], x[1], x[2]) + r_nb * r))
            })
            .fold(f64::INFINITY, f64::min)
    };
    x0[2] += lowest(&x0) - 0.05; // the lowest tyre 5 cm above the runway
    assert!((lowest(&x0) - 0.05).abs() < 1e-9);
    for k in 0..model.aircraft.gear.len() {
        x0[ix::STROKE + k] = 0.0;
    }
    let sink = 1.8;
    let v_b = r_nb.transpose() * Vector3::new(0.0, 0.0, sink);
    for i in 0..3 {
        x0[ix::VEL + i] = v_b[i];
    }
    let mut sim = Simulation::new(&model, x0, c, DEFAULT_DT_S);
    let mut first = None;
    let mut peak = 0.0_f64;
    // 30 s: the aircraft bounces (no lift), then rocks in pitch on its braked gear
    for _ in 0..3000 {
        let before = sim.state;
        sim.step(&c).unwrap();
        let loads = model.forces(sim.time_s, &sim.state, &c).gear_loads_n;
        let total: f64 = loads.iter().sum();
        peak = peak.max(total);
        if first.is_none() && total > 0.0 {
            // the struts touching, their sink at the step's start
            let bound: f64 = (0..3)
                .filter(|&k| loads[k] > 0.0)
                .map(|k| {
                    let s = &model.aircraft.gear[k];
                    let r = gear[k];
                    let rn = ned_from_body(&quat(&before));
                    let v = rn * Vector3::new(before[3], before[4], before[5])
                        + rn * Vector3::new(before[10], before[11], before[12]).cross(&r);
                    s.tyre_spring_n_m * v.z.max(0.0) * DEFAULT_DT_S * 1.05
                })
                .sum();
            first = Some((total, bound));
        }
    }
    let (first_load, bound) = first.expect("the aircraft lands");
    println!("first step on the runway: {first_load:.0} N (bound {bound:.0} N); peak {peak:.0} N");
    assert!(
        first_load <= bound,
        "{first_load} N after one step > {bound} N"
    );
    // at rest again, the strokes back at their static equilibrium with the tyres
    let mut settled = sim.state;
    model.settle_strokes(&mut settled, 1.0);
    for k in 0..model.aircraft.gear.len() {
        let (got, want) = (sim.state[ix::STROKE + k], settled[ix::STROKE + k]);
        assert!(
            (got - want).abs() < 1e-4,
            "strut {k}: stroke {got} m at rest vs static {want} m"
        );
    }
}
