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
    let flight = twin::truth(&case_dir());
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
    // measured: fit horizontal 0.099 (north 0.077, east 0.063), down 0.025 m/s;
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
    // 0.004, 0.96). Measured 0.410 ± 0.012°, 0.00416 ± 0.00114 and 0.961 ± 0.009 (seeds 7
    // and 42 of the same sensors: 0.00417 / 0.963 and 0.00324 / 0.953). Before, a track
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
    // the identified initial sideslip against the truth's at the window start, found
    // from a start of zero (the case gives no first guess). Measured: 4.79 ± 0.04° vs
    // 5.25°: found, but not within 3σ. At the window start the pilot is working the
    // ailerons (9° → 20° in one second) that the record samples at 2 Hz, and the first
    // wind node takes the rest: the fitted east wind there is 4.77 against 4.33 m/s, the
    // V·β of the 0.46° (by 45 s sideslip and wind agree with the truth to 0.05° and
    // 0.05 m/s, S0 flown against the truth flight)
    let beta0 = twin::at(&t, &twin::column(&flight, Var::Beta), r.window_s[0]).to_degrees();
    let b = r.tuning.iter().find(|t| t.name == "initial_beta").unwrap();
    println!("initial_beta = {} ± {} (truth {beta0})", b.value, b.sigma);
    assert!(
        (b.value - beta0).abs() < 1.0,
        "initial beta {} vs {beta0}",
        b.value
    );
}

/// The Jacobian the fit uses is the slope of the residuals over a step 100 times
/// larger: near the truth's tuning (from the fit's first guess of the wind and
/// initial state) every model/initial-state column agrees with a central
/// difference at step 1e-3 · (1 + |p|) to 5 % (measured: 1.3 % for ΔCD, the most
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
