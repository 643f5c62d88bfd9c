//! Engine-out twin experiment (issue 5): seed 000's S2 (left engine out at V_EF,
//! continued takeoff) in a steady 5 m/s wind from 300°, with ΔCD = +0.004 and
//! thrust factor 0.96 (cases/twin-engine-out/truth/), flown by recon and recorded
//! by the synthetic full FDR (recorders/commuter-fdr-717.toml) with the noise and
//! AoA-vane bias (+0.4°) of its sensors.toml. After lift-off the airplane flies
//! the engine-out sideslip (5–7°) at full rudder, which the wind triangle takes
//! as zero; the fit must beat it: ≤ 0.2 m/s horizontal, ≤ 0.25 m/s vertical.

mod fit_twin_common;

use fit_twin_common as twin;
use recon::scenario::Case;
use recon::vars::Var;

fn case_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/twin-engine-out")
}

#[test]
fn the_engine_out_recording_is_made_by_recon_and_reproducible() {
    let recorder =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recorders/commuter-fdr-717.toml");
    let bytes = twin::record(&case_dir(), &recorder);
    let shipped = std::fs::read(case_dir().join("recording.dat")).unwrap();
    assert!(
        bytes == shipped,
        "recording.dat is not what make_recording.sh makes from the truth: run it again"
    );
    // the truth flies the engine-out sideslip through the window
    let flight = twin::truth(&case_dir());
    let t = twin::column(&flight, Var::Time);
    let beta = twin::column(&flight, Var::Beta);
    let running = twin::column(&flight, Var::Running1);
    for (k, &tk) in t.iter().enumerate() {
        if (40.0..=100.0).contains(&tk) {
            assert!(
                beta[k].to_degrees() > 4.0,
                "beta {} at {tk}",
                beta[k].to_degrees()
            );
            assert!(running[k] < 0.5, "engine 1 runs at {tk}");
        }
    }
}

#[test]
fn fit_beats_the_wind_triangle_in_the_engine_out_sideslip() {
    let path = case_dir().join("case.toml");
    let case = Case::load(&path).unwrap();
    let out = recon::fit::run(&path, &case).unwrap();
    let r = &out.report;
    println!("{} after {} iterations", r.termination, r.iterations);
    // the truth with its body rates, for the initial state below
    let flight = twin::truth_with(&case_dir(), &[Var::P, Var::Q, Var::R]);
    let [n, e, d, horizontal] = twin::wind_rms(r, &flight, r.window_s[0], r.window_s[1]);
    // the wind triangle on the same record, at its estimate times
    let t = twin::column(&flight, Var::Time);
    let truth = [
        twin::column(&flight, Var::WindNorth),
        twin::column(&flight, Var::WindEast),
        twin::column(&flight, Var::WindDown),
    ];
    let kin = &r.kinematic_wind;
    let (mut kh, mut kd, mut count) = (0.0, 0.0, 0.0);
    for (j, &tk) in kin.times_s.iter().enumerate() {
        if !(r.window_s[0]..=r.window_s[1]).contains(&tk) {
            continue;
        }
        let tr: Vec<f64> = truth.iter().map(|c| twin::at(&t, c, tk)).collect();
        kh += (kin.north[j] - tr[0]).powi(2) + (kin.east[j] - tr[1]).powi(2);
        kd += (kin.down[j] - tr[2]).powi(2);
        count += 1.0;
    }
    let (kh, kd) = ((kh / count).sqrt(), (kd / count).sqrt());
    println!(
        "wind RMS against the truth: fit north {n:.3}, east {e:.3}, down {d:.3}, horizontal {horizontal:.3} m/s; \
         wind triangle horizontal {kh:.3}, down {kd:.3} m/s"
    );
    // measured: fit horizontal 0.069 (north 0.060, east 0.035), down 0.024 m/s;
    // triangle horizontal 5.62 (V·β), down 1.00 m/s (sideslip and AoA-vane bias ignored)
    assert!(
        kh > 0.5,
        "the triangle should suffer from the sideslip: {kh}"
    );
    assert!(
        horizontal <= 0.2 && horizontal < kh,
        "horizontal {horizontal}"
    );
    assert!(d <= 0.25 && d < kd, "vertical {d}");

    twin::assert_record_fitted(r);

    // the AoA-vane bias, drag increment and thrust factor within 3σ of the truth (0.4°,
    // 0.004, 0.96). Measured 0.413 ± 0.012°, 0.00482 ± 0.00116 and 0.966 ± 0.009 (seeds 7
    // and 42 of the same sensors: 0.00553 / 0.973 and 0.00412 / 0.961). Before, a track
    // sample whose step crossed north (359.9° → 0.1°) was interpolated without the wrap:
    // that residual jumped by ~900σ when a parameter moved the crossing, the yaw
    // increment's column came out 48 times too large, and the fit stopped on the jump at
    // 0.0054 ± 0.0002 and 0.971 ± 0.0005.
    twin::assert_within_3_sigma(
        r,
        &[
            ("alpha_bias", 0.4),
            ("delta_cd", 0.004),
            ("thrust_factor", 0.96),
        ],
    );
    // every identified initial-state value within 3σ of the truth's at the window
    // start, and the coefficient increments the truth does not have within 3σ of
    // zero; the sideslip is found from a start of zero (the case gives no first
    // guess). Measured (σ from the fit): α 2.956 vs 2.914° (0.7σ), β 5.369 ± 0.040 vs
    // 5.318° (1.3σ), θ 0.6σ, φ 8.999 vs 8.997°, ψ 0.03σ, p −0.79 ± 0.26 vs −1.08°/s
    // (1.1σ), q 0.6σ, r 0.4σ, altitude 0.7σ; ΔCm, ΔCl, ΔCn 0.6σ, 1.5σ, 0.8σ. Before
    // (session 6) the aileron loop damped the body rate p: on top of the recorded
    // aileron it opposed the pilot's rolls (±1.5° of aileron in the first seconds,
    // where the pilot swings it 9° → 20°), and the fit took that up in the initial
    // state and the first wind node: β 5.055° (6.6σ), φ 5.1σ, p +1.08°/s (8.2σ), and
    // the first east node 4.58 ± 0.11 m/s against 4.33. With the rate term on p − φ̇_rec
    // (the default on a recorded surface) that node is 4.25.
    let truth_at = |v: Var| twin::at(&t, &twin::column(&flight, v), r.window_s[0]);
    let fitted = out.problem.initial_state_at(&out.params);
    let (phi, theta, psi) = fitted.euler_rad;
    let deg = f64::to_degrees;
    let heading_error = recon::pilot::wrap_angle(psi - truth_at(Var::Psi));
    let checks = [
        (
            "initial_alpha",
            deg(fitted.alpha_rad - truth_at(Var::Alpha)),
        ),
        ("initial_beta", deg(fitted.beta_rad - truth_at(Var::Beta))),
        ("initial_theta", deg(theta - truth_at(Var::Theta))),
        ("initial_phi", deg(phi - truth_at(Var::Phi))),
        ("initial_psi", deg(heading_error)),
        ("initial_p", deg(fitted.rates_rad_s.x - truth_at(Var::P))),
        ("initial_q", deg(fitted.rates_rad_s.y - truth_at(Var::Q))),
        ("initial_r", deg(fitted.rates_rad_s.z - truth_at(Var::R))),
        (
            "initial_altitude",
            (fitted.altitude_m - truth_at(Var::AltMsl)) / 0.3048,
        ),
    ];
    for (name, error) in checks {
        let p = r.tuning.iter().find(|t| t.name == name).unwrap();
        println!(
            "{name}: fitted − truth {error:.4} {} (σ {:.4}, {:.2}σ)",
            p.unit,
            p.sigma,
            error / p.sigma
        );
        assert!(
            error.abs() < 3.0 * p.sigma,
            "{name}: fitted − truth {error} {}, σ {}",
            p.unit,
            p.sigma
        );
    }
    twin::assert_within_3_sigma(
        r,
        &[
            ("delta_cm", 0.0),
            ("delta_c_roll", 0.0),
            ("delta_c_yaw", 0.0),
        ],
    );
}

/// The Jacobian the fit uses is the slope of the residuals over a step 100 times
/// larger: near the truth's tuning (from the fit's first guess of the wind and
/// initial state) every model/initial-state column agrees with a central
/// difference at step 1e-3 · (1 + |p|) to 5 % (measured: 1.4 % for ΔCD, the most
/// curved, below 1 % for the other 14). A residual that jumps inside the
/// Jacobian's step, or a column taken from an inconsistent restart, fails this.
/// (The jump found in session 5, a track sample across north, shows only where a
/// record sample falls in the crossing step: src/fit/mod.rs tests it directly.)
#[test]
fn the_fit_jacobian_is_the_slope_of_the_residuals() {
    use argmin::core::Operator;
    let path = case_dir().join("case.toml");
    let case = Case::load(&path).unwrap();
    let (problem, _, _, p, _) = recon::fit::setup(&path, &case).unwrap();
    // a point near the solution: the fit's first guess moved to the truth's tuning
    let mut p = p;
    let nw = problem.n_wind();
    for (i, (param, _, _)) in problem.tune.iter().enumerate() {
        match param.name() {
            "delta_cd" => p[nw + i] = 0.004,
            "thrust_factor" => p[nw + i] = 0.96,
            _ => {}
        }
    }
    let jac = problem.jacobian_at(&p);
    for (i, (param, _, _)) in problem.tune.iter().enumerate() {
        let j = nw + i;
        let h = 1e-3 * (1.0 + p[j].abs());
        let (mut up, mut down) = (p.clone(), p.clone());
        up[j] += h;
        down[j] -= h;
        let slope = (problem.apply(&up).unwrap() - problem.apply(&down).unwrap()) / (2.0 * h);
        let column = jac.column(j);
        let rel = (column - &slope).norm() / slope.norm();
        println!(
            "{}: |J| {:.4e}, relative difference {rel:.2e}",
            param.name(),
            slope.norm()
        );
        assert!(rel < 0.05, "{}: relative difference {rel}", param.name());
    }
}
