//! Reconstruction of a recording made by an independent simulator (JSBSim 1.3.3's
//! L410, cases/l410-approach-crosswind: recorded at FDR rates with noise and
//! quantisation; truth.csv holds the true wind): `recon fit` must recover the wind
//! and fit the record, and its identified corrections must be consistent with the
//! truth (the commuter's data are JSBSim's L410, so the true ΔCD, thrust factor and
//! AoA bias are 0, 1 and 0).

mod common;

use common::repo;
use recon::scenario::Case;

fn truth_wind() -> Vec<(f64, [f64; 3])> {
    let mut rdr =
        csv::Reader::from_path(repo().join("cases/l410-approach-crosswind/truth.csv")).unwrap();
    let head: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (t, n, e, d) = (
        col("time_s"),
        col("wind_n_mps"),
        col("wind_e_mps"),
        col("wind_d_mps"),
    );
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            (f(t), [f(n), f(e), f(d)])
        })
        .collect()
}

#[test]
fn fit_recovers_the_wind_of_an_independent_recording() {
    let path = repo().join("cases/l410-approach-crosswind/case.toml");
    let case = Case::load(&path).unwrap();
    let out = recon::fit::run(&path, &case).unwrap();
    let r = &out.report;
    assert!(r.termination.contains("converged"), "{}", r.termination);
    // wind against the truth over the window (after the first node interval), per axis
    let nodes = &r.wind_nodes;
    let at = |t: f64, f: &dyn Fn(&recon::fit::WindNode) -> f64| {
        let i = nodes
            .partition_point(|n| n.time_s <= t)
            .clamp(1, nodes.len() - 1);
        let (a, b) = (&nodes[i - 1], &nodes[i]);
        let w = (t - a.time_s) / (b.time_s - a.time_s);
        f(a) + (f(b) - f(a)) * w
    };
    let mut se = [0.0; 3];
    let mut count = 0.0;
    for (t, w) in truth_wind() {
        if !(3.0..=72.0).contains(&t) {
            continue;
        }
        let got = [
            at(t, &|n| n.north_m_s),
            at(t, &|n| n.east_m_s),
            at(t, &|n| n.down_m_s),
        ];
        for k in 0..3 {
            se[k] += (got[k] - w[k]).powi(2);
        }
        count += 1.0;
    }
    let rms = se.map(|s| (s / count).sqrt());
    println!(
        "wind RMS against the truth: north {:.3}, east {:.3}, down {:.3} m/s",
        rms[0], rms[1], rms[2]
    );
    // measured 0.18 / 0.26 / 0.11 m/s; the commuter lacks JSBSim's propeller torque and
    // p-factor, so heading and track cannot both be matched exactly: horizontal ≤ 0.35 m/s,
    // vertical ≤ 0.25 m/s (the bar for a full record)
    assert!(
        rms[0] < 0.35 && rms[1] < 0.35,
        "horizontal wind RMS {rms:?}"
    );
    assert!(rms[2] < 0.25, "vertical wind RMS {rms:?}");
    // the record is fitted: altitude ≤ 3 m (9.8 ft), CAS ≤ 1 m/s (1.94 kt), pitch ≤ 0.5 deg
    let ch = |name: &str| r.channels.iter().find(|c| c.channel == name).unwrap();
    assert!(
        ch("pressure_altitude").rms_after < 9.8,
        "{:?}",
        ch("pressure_altitude")
    );
    assert!(ch("cas").rms_after < 1.94, "{:?}", ch("cas"));
    assert!(ch("theta").rms_after < 0.5, "{:?}", ch("theta"));
    // the fit improves every channel's match
    for c in &r.channels {
        assert!(c.rms_after <= c.rms_before * 1.05, "{c:?}");
    }
    // identified corrections within 3σ of the truth (plus a floor for model-form error)
    let tune = |name: &str| r.tuning.iter().find(|t| t.name == name).unwrap();
    let tf = tune("thrust_factor");
    assert!((tf.value - 1.0).abs() < 3.0 * tf.sigma + 0.02, "{tf:?}");
    let cd = tune("delta_cd");
    assert!(cd.value.abs() < 3.0 * cd.sigma + 0.002, "{cd:?}");
    let ab = tune("alpha_bias");
    assert!(ab.value.abs() < 3.0 * ab.sigma + 0.1, "{ab:?}");

    // the comparison plots: one PNG and one SVG per channel, with the samples drawn
    let dir = std::env::temp_dir().join(format!("recon-plots-{}", std::process::id()));
    let mut traces = out.traces.clone();
    traces.push((recon::vars::Var::Mach, vec![0.0], vec![f64::NAN], vec![0.2]));
    let set = recon::report::comparison_plots(&traces, &[], &dir, "test").unwrap();
    assert_eq!(set.files.len(), 2 * r.channels.len());
    assert_eq!(
        set.skipped.len(),
        1,
        "a channel without data is skipped, with a note: {:?}",
        set.skipped
    );
    let png = std::fs::read(dir.join("pressure_altitude.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 20_000,
        "a 1000x600 plot with 300 samples is not a blank image: {} bytes",
        png.len()
    );
    let svg = std::fs::read_to_string(dir.join("pressure_altitude.svg")).unwrap();
    let samples = out
        .traces
        .iter()
        .find(|t| t.0 == recon::vars::Var::PressureAlt)
        .unwrap()
        .1
        .len();
    // each sample is a circle in the upper panel and one in the residual panel
    assert!(
        svg.matches("<circle").count() >= 2 * samples,
        "{} circles for {samples} samples",
        svg.matches("<circle").count()
    );
    assert!(
        svg.contains("<polyline")
            && svg.contains("pressure_altitude [ft]")
            && svg.contains("time [s]")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_setup_errors_say_what_is_missing() {
    let dir = std::env::temp_dir().join(format!("recon-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src =
        std::fs::read_to_string(repo().join("cases/l410-approach-crosswind/case.toml")).unwrap();
    let abs = |rel: &str| {
        repo()
            .join("cases/l410-approach-crosswind")
            .join(rel)
            .display()
            .to_string()
    };
    let text = src
        .replace(
            "\"../aircraft/commuter.toml\"",
            &format!("\"{}\"", abs("../aircraft/commuter.toml")),
        )
        .replace("\"recorded.csv\"", &format!("\"{}\"", abs("recorded.csv")))
        .replace(
            "\"../../recorders/l410-fdr.toml\"",
            &format!("\"{}\"", abs("../../recorders/l410-fdr.toml")),
        );
    for (edit, needle) in [
        (
            (
                "thrust_factor\", bounds = [0.8, 1.2]",
                "thrust_factor\", bounds = [1.2, 0.8]",
            ),
            "max > min",
        ),
        (
            ("parameter = \"delta_cd\"", "parameter = \"delta_cx\""),
            "unknown parameter 'delta_cx'",
        ),
        (
            ("window_s = [0.0, 75.0]", "window_s = [75.0, 0.0]"),
            "t1 > t0",
        ),
        (
            (
                "\"rudder\", \"throttle_1\"",
                "\"rudder\", \"spoiler\", \"throttle_1\"",
            ),
            "cannot be driven",
        ),
        (
            (
                "wind = {",
                "goal = [{ channel = \"cas\", control = \"aileron\", gain = -1.0 }]\nwind = {",
            ),
            "expected phi, theta or psi",
        ),
        (
            (
                "wind = {",
                "goal = [{ channel = \"phi\", control = \"flap\", gain = -1.0 }]\nwind = {",
            ),
            "expected elevator, aileron or rudder",
        ),
        (
            (
                "initial = \"kinematic\", field = \"time\"",
                "field = \"space\"",
            ),
            "expected `time` or `frozen`",
        ),
    ] {
        let path = dir.join("case.toml");
        std::fs::write(&path, text.replace(edit.0, edit.1)).unwrap();
        let case = Case::load(&path).unwrap();
        let err = recon::fit::run(&path, &case)
            .err()
            .expect("an error")
            .to_string();
        assert!(err.contains(needle) && err.contains("case.toml"), "{err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
