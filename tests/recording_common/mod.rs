//! Shared helpers of the recording tests (tests/recording_*.rs): the L410 truth (JSBSim, 40 Hz)
//! written as the flight CSV `recon simulate` writes (vocabulary names,
//! display units), to feed the exporters.
#![allow(dead_code)]

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn case(file: &str) -> PathBuf {
    root().join("cases/l410-approach-crosswind").join(file)
}

pub fn recorder(file: &str) -> PathBuf {
    root().join("recorders").join(file)
}

/// truth.csv as (header, rows).
pub fn truth() -> (Vec<String>, Vec<Vec<f64>>) {
    let mut rdr = csv::Reader::from_path(case("truth.csv")).unwrap();
    let head: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rdr
        .records()
        .map(|r| {
            r.unwrap()
                .iter()
                .map(|c| c.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (head, rows)
}

/// The truth as a `recon simulate` flight CSV, every `every`-th truth row.
pub fn truth_flight_csv(every: usize) -> String {
    let (head, rows) = truth();
    let col: HashMap<&str, usize> = head
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    type F = fn(&dyn Fn(&str) -> f64) -> f64;
    let cols: &[(&str, F)] = &[
        ("pressure_altitude [ft]", |g| g("pressure_alt_ft")),
        ("cas [kt]", |g| g("cas_kt")),
        ("mach [Mach]", |g| g("mach")),
        ("alpha [deg]", |g| g("alpha_deg")),
        ("temperature [degC]", |g| g("sat_degc")),
        ("theta [deg]", |g| g("theta_deg")),
        ("phi [deg]", |g| g("phi_deg")),
        ("psi [deg]", |g| g("psi_deg")),
        ("nz [g]", |g| g("nz_g")),
        ("nx [g]", |g| g("nx_g")),
        ("ny [g]", |g| g("ny_g")),
        ("radio_altitude [ft]", |g| g("h_agl_m") / 0.3048 - 7.12),
        ("ground_speed [kt]", |g| g("gs_kt")),
        ("track [deg]", |g| g("track_deg")),
        ("latitude [deg]", |g| g("lat_deg")),
        ("longitude [deg]", |g| g("lon_deg")),
        ("elevator [deg]", |g| g("elevator_deg")),
        ("aileron [deg]", |g| g("aileron_l_deg")),
        ("aileron_right [deg]", |g| g("aileron_r_deg")),
        ("rudder [deg]", |g| g("rudder_deg")),
        ("throttle_1 [%]", |g| g("throttle_1") * 100.0),
        ("throttle_2 [%]", |g| g("throttle_2") * 100.0),
        ("torque_1 [%]", |g| g("torque_1_pct")),
        ("torque_2 [%]", |g| g("torque_2_pct")),
        ("prop_rpm_1 [rpm]", |g| g("prop_rpm_1")),
        ("prop_rpm_2 [rpm]", |g| g("prop_rpm_2")),
        ("ng_1 [%]", |g| g("ng_1_pct")),
        ("ng_2 [%]", |g| g("ng_2_pct")),
        ("flap [deg]", |g| g("flap_deg")),
        ("gear [1]", |g| g("gear_pos_norm")),
        ("on_ground [1]", |g| {
            g("wow_left").max(g("wow_right")).max(g("wow_nose"))
        }),
        ("mass [kg]", |g| g("mass_kg")),
    ];
    let mut out = String::from("time [s]");
    for (h, _) in cols {
        out.push(',');
        out.push_str(h);
    }
    out.push('\n');
    for row in rows.iter().step_by(every) {
        let g = |c: &str| row[col[c]];
        write!(out, "{}", g("time_s")).unwrap();
        for (_, f) in cols {
            write!(out, ",{}", f(&g)).unwrap();
        }
        out.push('\n');
    }
    out
}

pub fn write_temp(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// An 80 s synthetic flight (5 superframes at 4 Hz) of every channel of `map`,
/// smooth sines within their ranges, as the flight CSV the exporters read.
pub fn synthetic_flight(map: &recon::recording::RecorderMap) -> recon::recording::export::Flight {
    let resolved = map.resolve().unwrap();
    let mut csv = String::from("time [s]");
    for rc in &resolved {
        let _ = write!(csv, ",{} [{}]", rc.name, rc.spec.unit);
    }
    csv.push('\n');
    for i in 0..320 {
        let t = f64::from(i) * 0.25;
        let _ = write!(csv, "{t}");
        for k in 0..resolved.len() {
            let _ = write!(csv, ",{}", 1.0 + 0.5 * (t * 0.1 + k as f64).sin());
        }
        csv.push('\n');
    }
    recon::recording::export::read_flight(csv.as_bytes(), Path::new("f.csv")).unwrap()
}

/// `rec` tiled in time `copies` times, each copy 75.125 s after the one before
/// (the L410 recording's span and a gap).
pub fn tiled(rec: &recon::recording::Recording, copies: usize) -> recon::recording::Recording {
    let mut big = recon::recording::Recording {
        channels: rec.channels.iter().map(|c| c.clone_meta()).collect(),
        ..rec.clone()
    };
    for k in 0..copies {
        for (b, c) in big.channels.iter_mut().zip(&rec.channels) {
            b.times
                .extend(c.times.iter().map(|t| t + k as f64 * 75.125));
            b.values.extend(&c.values);
        }
    }
    big
}
