//! Twin experiment on the demonstration case cases/microburst-takeoff (issue 5):
//! a known truth (truth/truth.toml: a downburst on the departure path, a steady
//! crosswind, ΔCD = +0.004, thrust factor 0.96) flown by recon and recorded by the
//! synthetic FDR with the noise and AoA-vane bias (+0.4°) of truth/sensors.toml;
//! `recon fit` must recover the wind and the offsets, and its S0 must fly the fit.

mod common;
mod fit_twin_common;

use common::repo;
use fit_twin_common::{assert_record_fitted, assert_within_3_sigma, column};
use recon::recording::RecorderMap;
use recon::scenario::Case;
use recon::vars::Var;

fn case_dir() -> std::path::PathBuf {
    repo().join("cases/microburst-takeoff")
}

/// The truth flight: time and the named variables, SI.
fn truth() -> recon::simulate::Flight {
    fit_twin_common::truth(&case_dir())
}

#[test]
fn the_demo_recording_is_made_by_recon_and_reproducible() {
    // what make_recording.sh does, in process: fly the truth, record it
    let flight = truth();
    assert_eq!(
        flight.rows,
        truth().rows,
        "the truth flight is deterministic"
    );
    let recorder = repo().join("recorders/commuter-fdr-717.toml");
    let bytes = fit_twin_common::record(&case_dir(), &recorder);
    let shipped = std::fs::read(case_dir().join("recording.dat")).unwrap();
    assert!(
        bytes == shipped,
        "recording.dat is not what make_recording.sh makes from the truth: run it again"
    );
    // the recorded AoA carries the vane bias: mean(recorded − true) over the climb ≈ +0.4°
    let map = RecorderMap::load(&recorder).unwrap();
    let rec = recon::recording::import(&case_dir().join("recording.dat"), &map).unwrap();
    let alpha = rec.by_var(Var::Alpha).unwrap();
    let t = column(&flight, Var::Time);
    let a = column(&flight, Var::Alpha);
    let mut sum = 0.0;
    let mut n = 0.0;
    for (k, &tk) in alpha.times.iter().enumerate() {
        if !(40.0..100.0).contains(&tk) {
            continue;
        }
        sum += alpha.values[k] - fit_twin_common::at(&t, &a, tk);
        n += 1.0;
    }
    // 240 samples of 0.1° noise and 0.05° quantisation: the mean is within 0.02° of the bias
    let bias_deg = (sum / n).to_degrees();
    assert!(
        (bias_deg - 0.4).abs() < 0.02,
        "AoA bias in the record {bias_deg}"
    );
}

#[test]
fn fit_recovers_the_microburst_and_the_offsets_and_s0_flies_the_fit() {
    let path = case_dir().join("case.toml");
    let case = Case::load(&path).unwrap();
    let out = recon::fit::run(&path, &case).unwrap();
    let r = &out.report;
    println!("{} after {} iterations", r.termination, r.iterations);
    let t0 = r.window_s[0];

    // wind against the truth, from 2 s into the window to its end, at the truth's samples
    let flight = truth();
    let t = column(&flight, Var::Time);
    let truth_wind = [
        column(&flight, Var::WindNorth),
        column(&flight, Var::WindEast),
        column(&flight, Var::WindDown),
    ];
    let rms = fit_twin_common::wind_rms(r, &flight, t0 + 2.0, r.window_s[1]);
    // the wind triangle on the same record, at its estimate times
    let kin = &r.kinematic_wind;
    let mut kse = [0.0; 3];
    let mut kcount = 0.0;
    for (j, &tk) in kin.times_s.iter().enumerate() {
        if !(t0 + 2.0..=r.window_s[1]).contains(&tk) {
            continue;
        }
        let est = [kin.north[j], kin.east[j], kin.down[j]];
        for a in 0..3 {
            kse[a] += (est[a] - fit_twin_common::at(&t, &truth_wind[a], tk)).powi(2);
        }
        kcount += 1.0;
    }
    let krms = kse.map(|s| (s / kcount).sqrt());
    println!("wind RMS against the truth: fit {rms:.3?} m/s, wind triangle {krms:.3?} m/s");
    // measured: fit 0.116 / 0.047 / 0.040 (horizontal 0.125), triangle 0.17 / 0.12 / 0.78
    // m/s (north, east, down). The bars for a full modern record: horizontal
    // ≤ 0.2 m/s, vertical ≤ 0.25 m/s, and better than the triangle, which the AoA vane
    // bias spoils. (Time nodes alone, without the downburst hypothesis, gave 0.32 / 0.07:
    // the along-path gradient misses the air-mass rotation across the path.)
    assert!(
        rms[2] < 0.25 && rms[2] < krms[2],
        "vertical {rms:?} vs {krms:?}"
    );
    assert!(rms[3] < 0.2, "horizontal {rms:?}");

    // the record is fitted: altitude ≤ 3 m (9.8 ft), CAS ≤ 1 m/s (1.94 kt), pitch ≤ 0.5°
    assert_record_fitted(r);

    // the derivative-free first stage placed the downburst on the wind triangle
    // (measured: the remainder about a steady wind 1.42 → 0.43 m/s RMS)
    let first = r.first_stage.as_ref().expect("the first stage ran");
    assert!(
        first.rms_after_m_s < 0.5 * first.rms_before_m_s,
        "{first:?}"
    );

    // the hidden downburst (truth/truth.toml: shaft 2200 m north, 150 m east, R = 800 m,
    // peak outflow 11 m/s), the AoA vane bias, and the drag increment and thrust factor
    // (truth 0.004, 0.96), each within 3σ of its identified value (measured 2153 ± 69,
    // 181 ± 22, 758 ± 60 m, 9.4 ± 1.0 m/s, 0.395 ± 0.010 deg, 0.00461 ± 0.00033 and
    // 0.9643 ± 0.0022; 2026-12-13, the bank loop's rate term on p − φ̇_rec). The last two were 4.2σ and 4.8σ off (0.00539, 0.9706) while the
    // gear discrete (up / in transit / down at 1 Hz) was read as straight lines between
    // its samples: its drag then sat up to a second away from the truth's in 31–36 s.
    // Flown as the gear actuator's 5 s ramp consistent with the samples they come back;
    // the same twin recorded without noise gives 0.00427 and 0.9623 (0.8σ, 1.0σ).
    assert_within_3_sigma(
        r,
        &[
            ("microburst_north", 2200.0),
            ("microburst_east", 150.0),
            ("microburst_radius", 800.0),
            ("microburst_peak_outflow", 11.0),
            ("alpha_bias", 0.4),
            ("delta_cd", 0.004),
            ("thrust_factor", 0.96),
        ],
    );
    // the gear transit is flown as its actuator moves, and the report says so
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.starts_with("gear: recorded in steps of 50 % of its travel")),
        "{:?}",
        r.diagnostics
    );
    // the outflow depth (truth 400 m) is not seen by a climb-out above it: the fit says so
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.contains("microburst_outflow_depth is poorly observable")),
        "{:?}",
        r.diagnostics
    );

    // S0 flies the fitted flight: simulated, it matches the fit's traces
    let dir = tempfile::tempdir().unwrap();
    let s0_path = recon::fit::write(dir.path(), &path, &out).unwrap();
    let s0 = Case::load(&s0_path).unwrap();
    let (s0_flight, _, _) = recon::simulate::run(&s0).unwrap();
    let st = column(&s0_flight, Var::Time);
    for (var, times, _, simulated) in &out.traces {
        let Some(ci) = s0_flight.vars.iter().position(|v| v == var) else {
            continue;
        };
        let u = var.unit();
        let mut worst: f64 = 0.0;
        for (tk, sim) in times.iter().zip(simulated) {
            let i = st.partition_point(|x| *x < *tk).clamp(1, st.len() - 1);
            let w = (tk - st[i - 1]) / (st[i] - st[i - 1]);
            let (a, b) = (s0_flight.rows[i - 1][ci], s0_flight.rows[i][ci]);
            let mut d = u.from_si(a + (b - a) * w) - sim;
            if matches!(var, Var::Psi | Var::Track) {
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
            }
            worst = worst.max(d.abs());
        }
        // the same integration from the same state: agreement to rounding of S0's numbers
        let tol = match var {
            Var::PressureAlt => 0.05,            // ft
            Var::Cas | Var::GroundSpeed => 0.01, // kt
            Var::Nz | Var::Nx => 0.002,          // g
            _ => 0.02,                           // deg
        };
        assert!(worst < tol, "{var}: S0 differs from the fit by {worst}");
    }
}
