//! Legacy-record twin experiment (issue 5): seed 000's S5 (approach and
//! go-around in the Table 8 wind shear W2) with ΔCD = +0.004 and thrust factor
//! 0.96 (cases/twin-legacy-shear/truth/), flown by recon and recorded by the
//! synthetic legacy DFDR (recorders/commuter-legacy-717.toml: pressure altitude,
//! CAS, heading, nz, nx, pitch, roll, one power lever, flaps; no ground speed,
//! track, position, AoA or surfaces) with noise and a +0.01 g normal
//! accelerometer bias. The wind triangle can estimate nothing from such a
//! record: the wind must come from the inverse dynamics.

mod fit_twin_common;

use fit_twin_common as twin;
use recon::scenario::Case;

fn case_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/twin-legacy-shear")
}

#[test]
fn the_legacy_recording_is_made_by_recon_and_reproducible() {
    let recorder =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recorders/commuter-legacy-717.toml");
    let bytes = twin::record(&case_dir(), &recorder);
    let shipped = std::fs::read(case_dir().join("recording.dat")).unwrap();
    assert!(
        bytes == shipped,
        "recording.dat is not what make_recording.sh makes from the truth: run it again"
    );
    // the legacy channels only
    let map = recon::recording::RecorderMap::load(&recorder).unwrap();
    let rec = recon::recording::import(&case_dir().join("recording.dat"), &map).unwrap();
    use recon::vars::Var;
    for v in [
        Var::GroundSpeed,
        Var::Track,
        Var::Alpha,
        Var::Elevator,
        Var::Latitude,
    ] {
        assert!(
            rec.by_var(v).is_none(),
            "{v} must not be in a legacy record"
        );
    }
}

#[test]
fn fit_finds_the_shear_from_a_legacy_record() {
    let path = case_dir().join("case.toml");
    let case = Case::load(&path).unwrap();
    let out = recon::fit::run(&path, &case).unwrap();
    let r = &out.report;
    println!("{} after {} iterations", r.termination, r.iterations);
    // the wind triangle sees no horizontal wind and says so; its vertical wind
    // comes from the α that gives the recorded nz (no AoA vane)
    let kin = &r.kinematic_wind;
    assert!(!kin.horizontal && kin.vertical);
    assert!(kin.north.iter().all(|v| v.is_nan()));
    assert!(
        r.diagnostics
            .iter()
            .any(|d| d.contains("cannot estimate the horizontal") && !d.contains("vertical")),
        "{:?}",
        r.diagnostics
    );

    // wind against the truth over the (all airborne) window, at the truth's 50 Hz
    let flight = twin::truth(&case_dir());
    let [n, e, d, horizontal] = twin::wind_rms(r, &flight, r.window_s[0], r.window_s[1]);
    let t = twin::column(&flight, recon::vars::Var::Time);
    let truth_down = twin::column(&flight, recon::vars::Var::WindDown);
    let (mut kse, mut count) = (0.0, 0.0);
    for (tk, down) in kin.times_s.iter().zip(&kin.down) {
        if down.is_finite() && (r.window_s[0]..=r.window_s[1]).contains(tk) {
            kse += (down - twin::at(&t, &truth_down, *tk)).powi(2);
            count += 1.0;
        }
    }
    let kd = (kse / count).sqrt();
    println!(
        "wind RMS against the truth: north {n:.3}, east {e:.3}, down {d:.3}, horizontal {horizontal:.3} m/s; load-factor triangle down {kd:.3} m/s"
    );
    // measured: load-factor triangle down 0.60 m/s: a usable estimate, but as the
    // first guess it sent the solver into a wrong minimum (cost 91,483 against 839
    // from zero), so the case starts from zero and the fit must beat it
    assert!(kd < 1.0 && d < kd, "vertical: fit {d}, triangle {kd}");
    // measured: north 1.33, east 0 (not identified; the truth has none), down 0.25 m/s.
    // W2 swings the along-path wind by 20 m/s (a 14 m/s headwind to a 6 m/s tailwind).
    assert!(horizontal <= 1.5, "horizontal {horizontal}");
    assert!(d <= 0.7, "vertical {d}");

    // the record is fitted: altitude ≤ 3 m (9.8 ft), CAS ≤ 1 m/s (1.94 kt), pitch ≤ 0.5°
    twin::assert_record_fitted(r);

    // the hidden offsets, each within 3σ of its identified value
    twin::assert_within_3_sigma(
        r,
        &[
            ("delta_cd", 0.004),
            ("thrust_factor", 0.96),
            ("nz_bias", 0.01),
        ],
    );

    // S0 flies the fitted flight: the scheduled gear and the flown elevator and
    // aileron (recorded pitch and bank through the pilot loops) as H processes
    let dir = tempfile::tempdir().unwrap();
    let s0_path = recon::fit::write(dir.path(), &path, &out).unwrap();
    let s0_text = std::fs::read_to_string(&s0_path).unwrap();
    assert!(s0_text.contains("scheduled gear"), "{s0_text}");
    assert!(
        !s0_text.contains("nz_bias"),
        "a recorder bias is not a model tuning"
    );
    let s0 = Case::load(&s0_path).unwrap();
    let (s0_flight, _, _) = recon::simulate::run(&s0).unwrap();
    let st = twin::column(&s0_flight, recon::vars::Var::Time);
    for (var, times, _, simulated) in &out.traces {
        let Some(ci) = s0_flight.vars.iter().position(|v| v == var) else {
            continue;
        };
        let values: Vec<f64> = s0_flight
            .rows
            .iter()
            .map(|r| var.unit().from_si(r[ci]))
            .collect();
        let mut worst: f64 = 0.0;
        for (tk, sim) in times.iter().zip(simulated) {
            let mut d = twin::at(&st, &values, *tk) - sim;
            if *var == recon::vars::Var::Psi {
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
            }
            worst = worst.max(d.abs());
        }
        // the same integration from the same state: agreement to rounding of S0's numbers
        let tol = match var {
            recon::vars::Var::PressureAlt => 0.05,                // ft
            recon::vars::Var::Cas => 0.01,                        // kt
            recon::vars::Var::Nz | recon::vars::Var::Nx => 0.002, // g
            _ => 0.02,                                            // deg
        };
        assert!(worst < tol, "{var}: S0 differs from the fit by {worst}");
    }
}

#[test]
fn schedule_and_anchor_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(case_dir().join("case.toml")).unwrap();
    let abs = |rel: &str| case_dir().join(rel).display().to_string();
    let text = src
        .replace(
            "\"../aircraft/commuter.toml\"",
            &format!("\"{}\"", abs("../aircraft/commuter.toml")),
        )
        .replace(
            "\"recording.dat\"",
            &format!("\"{}\"", abs("recording.dat")),
        )
        .replace(
            "\"../../recorders/commuter-legacy-717.toml\"",
            &format!("\"{}\"", abs("../../recorders/commuter-legacy-717.toml")),
        );
    let schedule = "time_s = [37.2, 42.2], values = [1.0, 0.0]";
    for (edit, needle) in [
        (
            (schedule, "time_s = [42.2, 37.2], values = [1.0, 0.0]"),
            "fit.schedule[0]",
        ),
        (
            (schedule, "time_s = [37.2], values = [1.0, 0.0]"),
            "one finite value per point",
        ),
        (
            ("control = \"gear\"", "control = \"flap\""),
            "already driven by the record",
        ),
        (
            ("control = \"gear\"", "control = \"gears\""),
            "unknown control 'gears'",
        ),
        (
            (schedule, "time_s = [37.2], values = [1.0], unit = \"kt\""),
            "fit.schedule[0].unit",
        ),
        (
            ("anchor = \"0.5 m/s\"", "anchor = \"0 m/s\""),
            "fit.wind.anchor",
        ),
        (
            ("anchor = \"0.5 m/s\"", "anchor = \"0.5 deg\""),
            "fit.wind.anchor",
        ),
        (("integral_gain = 4.0", "integral_gain = nan"), "finite"),
    ] {
        assert!(text.contains(edit.0), "{}", edit.0);
        let path = dir.path().join("case.toml");
        std::fs::write(&path, text.replace(edit.0, edit.1)).unwrap();
        let case = Case::load(&path).unwrap();
        let err = recon::fit::run(&path, &case)
            .err()
            .expect("an error")
            .to_string();
        assert!(
            err.contains(needle) && err.contains("case.toml"),
            "{needle}: {err}"
        );
    }
}
