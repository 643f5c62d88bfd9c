//! Shared by the twin-experiment tests (tests/fit_twin_*.rs, issue 5): fly a
//! case's hidden truth, check its shipped recording is what recon's exporter
//! makes from it, and compare an identified wind with the truth's.
#![allow(dead_code)]

use recon::recording::RecorderMap;
use recon::recording::arinc717::{self, WordFormat};
use recon::recording::export;
use recon::recording::sensors::SensorModel;
use recon::scenario::Case;
use recon::simulate::Flight;
use recon::vars::Var;
use std::path::Path;

/// The truth flight of a twin case (`<case>/truth/truth.toml`).
pub fn truth(case_dir: &Path) -> Flight {
    truth_with(case_dir, &[])
}

/// The truth flight with `extra` variables recorded besides the case's own
/// (the body rates, which the truth's output list leaves out).
pub fn truth_with(case_dir: &Path, extra: &[Var]) -> Flight {
    let mut case = Case::load(&case_dir.join("truth/truth.toml")).unwrap();
    case.outputs.extend_from_slice(extra);
    recon::simulate::run(&case).unwrap().0
}

pub fn column(flight: &Flight, v: Var) -> Vec<f64> {
    let i = flight.vars.iter().position(|x| *x == v).unwrap();
    flight.rows.iter().map(|r| r[i]).collect()
}

/// The truth recorded through `recorder` with `<case>/truth/sensors.toml`, as
/// `make_recording.sh` does it: the bytes of the raw frames.
pub fn record(case_dir: &Path, recorder: &Path) -> Vec<u8> {
    let case = Case::load(&case_dir.join("truth/truth.toml")).unwrap();
    let (flight, summary, log) = recon::simulate::run(&case).unwrap();
    let dir = tempfile::tempdir().unwrap();
    recon::simulate::write_outputs(dir.path(), &flight, &summary, &log).unwrap();
    let csv = export::read_flight_csv(&dir.path().join("flight.csv")).unwrap();
    let map = RecorderMap::load(recorder).unwrap();
    let layout = arinc717::load_layout(&map).unwrap();
    let sensors = SensorModel::load(
        &case_dir.join("truth/sensors.toml"),
        &map.resolve().unwrap(),
    )
    .unwrap();
    let (bytes, report) =
        export::export_arinc717_with_sensors(&csv, &map, &layout, WordFormat::Aligned16, &sensors)
            .unwrap();
    assert!(report.missing.is_empty(), "{:?}", report.missing);
    bytes
}

/// Linear interpolation of a truth column at `t`.
pub fn at(times: &[f64], values: &[f64], t: f64) -> f64 {
    let i = times.partition_point(|x| *x < t).clamp(1, times.len() - 1);
    let w = (t - times[i - 1]) / (times[i] - times[i - 1]);
    values[i - 1] + (values[i] - values[i - 1]) * w
}

/// RMS of (identified − true) wind over recording times [from, to], at the truth's
/// samples: (north, east, down, horizontal vector) m/s.
pub fn wind_rms(report: &recon::fit::FitReport, flight: &Flight, from: f64, to: f64) -> [f64; 4] {
    let t0 = report.window_s[0];
    let t = column(flight, Var::Time);
    let truth = [
        column(flight, Var::WindNorth),
        column(flight, Var::WindEast),
        column(flight, Var::WindDown),
    ];
    let nodes = &report.wind_nodes;
    let node_at = |tc: f64, f: &dyn Fn(&recon::fit::WindNode) -> f64| {
        let i = nodes
            .partition_point(|n| n.time_s <= tc)
            .clamp(1, nodes.len() - 1);
        let (a, b) = (&nodes[i - 1], &nodes[i]);
        f(a) + (f(b) - f(a)) * (tc - a.time_s) / (b.time_s - a.time_s)
    };
    let mut se = [0.0; 4];
    let mut count = 0.0;
    for (k, &tk) in t.iter().enumerate() {
        if !(from..=to).contains(&tk) {
            continue;
        }
        let got = [
            node_at(tk - t0, &|n| n.north_m_s),
            node_at(tk - t0, &|n| n.east_m_s),
            node_at(tk - t0, &|n| n.down_m_s),
        ];
        for a in 0..3 {
            se[a] += (got[a] - truth[a][k]).powi(2);
        }
        se[3] += (got[0] - truth[0][k]).powi(2) + (got[1] - truth[1][k]).powi(2);
        count += 1.0;
    }
    se.map(|s| (s / count).sqrt())
}

/// Issue 5's bar for a fitted record: altitude RMS ≤ 3 m (9.8 ft), CAS RMS ≤
/// 1 m/s (1.94 kt), pitch RMS ≤ 0.5°, after the fit.
pub fn assert_record_fitted(r: &recon::fit::FitReport) {
    let ch = |name: &str| r.channels.iter().find(|c| c.channel == name).unwrap();
    for (name, limit) in [("pressure_altitude", 9.8), ("cas", 1.94), ("theta", 0.5)] {
        assert!(ch(name).rms_after < limit, "{:?}", ch(name));
    }
}

/// Each hidden offset (name, truth) lies within 3σ of its identified value.
pub fn assert_within_3_sigma(r: &recon::fit::FitReport, truths: &[(&str, f64)]) {
    for &(name, truth) in truths {
        let p = r.tuning.iter().find(|t| t.name == name).unwrap();
        println!("{name} = {} ± {} (truth {truth})", p.value, p.sigma);
        assert!(
            (p.value - truth).abs() < 3.0 * p.sigma,
            "{name}: {} ± {} vs truth {truth}",
            p.value,
            p.sigma
        );
    }
}
