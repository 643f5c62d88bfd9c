//! Validation against an independent recording: the L410 approach flown in
//! JSBSim 1.3.3 (cases/l410-approach-crosswind/, described in its DATA.md).
//! References: the parameter table of DATA.md (rates, slots, resolutions,
//! noise sigmas) and truth.csv (the simulator's noise-free state, 40 Hz).

use recon::recording::{self, Format, RecorderMap, Recording};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn case(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases/l410-approach-crosswind")
        .join(file)
}

fn map() -> RecorderMap {
    RecorderMap::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("recorders/l410-fdr.toml"))
        .unwrap()
}

fn import(file: &str) -> Recording {
    recording::import(&case(file), &map()).unwrap()
}

/// DATA.md parameter table: (CSV name, rate Hz, slot, resolution, noise sigma).
/// Lat/lon sigma is 2 m, converted below.
const TABLE: &[(&str, u32, u32, f64, f64)] = &[
    ("PRESSURE ALTITUDE", 4, 0, 1.0, 2.0),
    ("COMPUTED AIRSPEED", 2, 2, 0.25, 0.3),
    ("MACH", 2, 2, 0.001, 0.0005),
    ("ANGLE OF ATTACK", 4, 0, 0.05, 0.1),
    ("STATIC AIR TEMPERATURE", 1, 3, 0.25, 0.2),
    ("PITCH ATTITUDE", 4, 1, 0.05, 0.03),
    ("ROLL ATTITUDE", 4, 1, 0.05, 0.03),
    ("HEADING TRUE", 1, 4, 0.05, 0.05),
    ("VERTICAL ACCELERATION", 8, 0, 0.001, 0.003),
    ("LONGITUDINAL ACCELERATION", 8, 0, 0.001, 0.002),
    ("LATERAL ACCELERATION", 8, 0, 0.001, 0.002),
    ("RADIO ALTITUDE", 4, 1, 1.0, 1.0),
    ("GROUND SPEED", 1, 5, 0.25, 0.3),
    ("TRACK ANGLE TRUE", 1, 5, 0.05, 0.1),
    ("LATITUDE", 1, 5, 1e-5, -2.0),
    ("LONGITUDE", 1, 5, 1e-5, -2.0),
    ("ELEVATOR POSITION", 4, 0, 0.05, 0.05),
    ("AILERON POSITION LEFT", 2, 3, 0.05, 0.05),
    ("AILERON POSITION RIGHT", 2, 3, 0.05, 0.05),
    ("RUDDER POSITION", 2, 3, 0.05, 0.05),
    ("THROTTLE LEVER POSITION 1", 1, 6, 0.1, 0.1),
    ("THROTTLE LEVER POSITION 2", 1, 6, 0.1, 0.1),
    ("TORQUE ENGINE 1", 1, 6, 0.1, 0.2),
    ("TORQUE ENGINE 2", 1, 6, 0.1, 0.2),
    ("PROPELLER SPEED ENGINE 1", 1, 6, 1.0, 2.0),
    ("PROPELLER SPEED ENGINE 2", 1, 6, 1.0, 2.0),
    ("NG ENGINE 1", 1, 6, 0.1, 0.1),
    ("NG ENGINE 2", 1, 6, 0.1, 0.1),
    ("FLAP POSITION", 1, 7, 0.1, 0.05),
    ("LANDING GEAR", 1, 7, 0.0, 0.0),
    ("AIR/GROUND", 1, 7, 0.0, 0.0),
    ("GROSS WEIGHT", 1, 3, 100.0, 0.0),
];

#[test]
fn csv_sample_counts_rates_and_spans_match_the_parameter_table() {
    let rec = import("recorded.csv");
    assert_eq!(rec.format, Format::Csv);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_eq!(rec.channels.len(), 32);
    for &(name, rate, slot, _, _) in TABLE {
        let c = rec
            .channels
            .iter()
            .find(|c| c.source == name)
            .unwrap_or_else(|| panic!("{name}"));
        let step = 8 / rate;
        // 601 rows r = 0..=600 at 8 Hz; filled where r % step == slot
        let expected = (600 - slot) / step + 1;
        assert_eq!(c.len() as u32, expected, "{name} samples");
        let (t0, t1) = c.span().unwrap();
        assert_eq!(t0, f64::from(slot) / 8.0, "{name} first sample");
        assert_eq!(
            t1,
            f64::from(slot + (expected - 1) * step) / 8.0,
            "{name} last sample"
        );
        // exact rate (times are multiples of 1/8 s, exact in binary)
        assert_eq!(c.rate_hz().unwrap(), f64::from(rate), "{name} rate");
        assert!(c.gaps(1.5).is_empty(), "{name} gaps");
    }
}

#[test]
fn both_mcaps_carry_bit_identical_channels_to_the_csv() {
    let csv = import("recorded.csv");
    for file in ["recorded_json.mcap", "recorded_ros2.mcap"] {
        let rec = import(file);
        assert_eq!(rec.format, Format::Mcap);
        assert!(rec.warnings.is_empty(), "{file}: {:?}", rec.warnings);
        assert_eq!(rec.channels.len(), csv.channels.len());
        for (a, b) in csv.channels.iter().zip(&rec.channels) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.times, b.times, "{file} {}", a.name);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.values), bits(&b.values), "{file} {}", a.name);
        }
    }
}

fn truth() -> (Vec<String>, Vec<Vec<f64>>) {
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

#[test]
fn recorded_values_agree_with_truth_within_5_sigma_plus_resolution() {
    let rec = import("recorded.csv");
    let (head, rows) = truth();
    let col: HashMap<&str, usize> = head
        .iter()
        .enumerate()
        .map(|(i, h)| (h.as_str(), i))
        .collect();
    // truth(display units of the recording) for a CSV parameter
    let truth_of = |name: &str, row: &[f64]| -> f64 {
        let g = |c: &str| row[col[c]];
        match name {
            "PRESSURE ALTITUDE" => g("pressure_alt_ft"),
            "COMPUTED AIRSPEED" => g("cas_kt"),
            "MACH" => g("mach"),
            "ANGLE OF ATTACK" => g("alpha_deg"),
            "STATIC AIR TEMPERATURE" => g("sat_degc"),
            "PITCH ATTITUDE" => g("theta_deg"),
            "ROLL ATTITUDE" => g("phi_deg"),
            "HEADING TRUE" => g("psi_deg"),
            "VERTICAL ACCELERATION" => g("nz_g"),
            "LONGITUDINAL ACCELERATION" => g("nx_g"),
            "LATERAL ACCELERATION" => g("ny_g"),
            "RADIO ALTITUDE" => g("h_agl_m") / 0.3048 - 7.12,
            "GROUND SPEED" => g("gs_kt"),
            "TRACK ANGLE TRUE" => g("track_deg"),
            "LATITUDE" => g("lat_deg"),
            "LONGITUDE" => g("lon_deg"),
            "ELEVATOR POSITION" => g("elevator_deg"),
            "AILERON POSITION LEFT" => g("aileron_l_deg"),
            "AILERON POSITION RIGHT" => g("aileron_r_deg"),
            "RUDDER POSITION" => g("rudder_deg"),
            "THROTTLE LEVER POSITION 1" => g("throttle_1") * 100.0,
            "THROTTLE LEVER POSITION 2" => g("throttle_2") * 100.0,
            "TORQUE ENGINE 1" => g("torque_1_pct"),
            "TORQUE ENGINE 2" => g("torque_2_pct"),
            "PROPELLER SPEED ENGINE 1" => g("prop_rpm_1"),
            "PROPELLER SPEED ENGINE 2" => g("prop_rpm_2"),
            "NG ENGINE 1" => g("ng_1_pct"),
            "NG ENGINE 2" => g("ng_2_pct"),
            "FLAP POSITION" => g("flap_deg"),
            "LANDING GEAR" => g("gear_pos_norm"),
            "AIR/GROUND" => g("wow_left").max(g("wow_right")).max(g("wow_nose")),
            "GROSS WEIGHT" => g("weight_lb"),
            other => panic!("{other}"),
        }
    };
    let resolved = map().resolve().unwrap();
    let mean_lat = 45.75_f64.to_radians();
    let mut checked = 0;
    for &(name, _, _, res, sigma) in TABLE {
        let c = rec.channels.iter().find(|c| c.source == name).unwrap();
        // compare in the recorder's own unit (lb, not the variable's kg)
        let unit = resolved
            .iter()
            .find(|r| r.spec.source.as_deref() == Some(name))
            .unwrap()
            .source_unit;
        let sigma = match name {
            "LATITUDE" => 2.0 / 111_132.0,
            "LONGITUDE" => 2.0 / (111_320.0 * mean_lat.cos()),
            _ => sigma,
        };
        // 5 sigma of noise plus half the resolution (rounding), plus 1e-9 for decimals
        let tol = 5.0 * sigma + 0.5 * res + 1e-9;
        let mut worst: f64 = 0.0;
        for (&t, &v) in c.times.iter().zip(&c.values) {
            let k = (t * 40.0).round() as usize; // truth row at 40 Hz
            let row = &rows[k];
            assert!((row[col["time_s"]] - t).abs() < 1e-9);
            let mut d = unit.from_si(v) - truth_of(name, row);
            if name == "HEADING TRUE" || name == "TRACK ANGLE TRUE" {
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
            }
            worst = worst.max(d.abs());
            checked += 1;
        }
        assert!(
            worst <= tol,
            "{name}: worst |recorded - truth| = {worst} > {tol}"
        );
    }
    assert!(checked > 5000, "{checked}");
}

#[test]
fn units_become_si_and_variables_are_mapped() {
    use recon::vars::Var;
    let rec = import("recorded.csv");
    let alt = rec.by_var(Var::PressureAlt).unwrap();
    assert_eq!(alt.values[0], 1860.0 * 0.3048);
    let nz = rec.by_var(Var::Nz).unwrap();
    assert!((nz.values[0] - 0.998 * 9.806_65).abs() < 1e-12);
    let gear = rec.by_var(Var::Gear).unwrap();
    assert!(gear.values.iter().all(|&v| v == 1.0), "gear DOWN = 1");
    let wow = rec.by_var(Var::OnGround).unwrap();
    assert!(wow.values.iter().all(|&v| v == 0.0), "AIR = 0");
    let sat = rec.by_var(Var::Temperature).unwrap();
    assert!((sat.values[0] - (11.25 + 273.15)).abs() < 1e-12);
    // unmapped parameters keep their name and source unit (SI inside: rpm -> rad/s)
    let np = rec.channel("prop_rpm_1").unwrap();
    assert_eq!(np.var, None);
    assert_eq!(np.unit.symbol, "rpm");
    assert!((np.display(np.values[0]) - 2080.0).abs() < 1e-9);
    assert!((np.values[0] - 2080.0 * std::f64::consts::TAU / 60.0).abs() < 1e-9);
}
