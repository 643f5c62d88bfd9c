//! `recon import` / `recon export` as the binary will call them
//! (`run_import`, `run_export`): exit codes, the summary, the normalized CSV,
//! and the whole chain import(CSV) → normalized CSV → export(ARINC 717) →
//! import, checked against the recorded values within the layout's resolution.

mod recording_common;
use recording_common as common;

use recon::recording::cli::{
    ExportArgs, FormatArg, ImportArgs, WordFormatArg, run_export, run_import,
};
use recon::recording::{self, RecorderMap, export};

fn import_args(file: std::path::PathBuf, map: &str) -> ImportArgs {
    ImportArgs {
        file,
        recorder: common::recorder(map),
        out: None,
        rate: None,
        format: None,
        max_warnings: 50,
    }
}

#[test]
fn exit_codes_clean_damaged_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(
        run_import(&import_args(common::case("recorded.csv"), "l410-fdr.toml")).unwrap(),
        0
    );
    assert_eq!(
        run_import(&import_args(
            common::case("recorded_ros2.mcap"),
            "l410-fdr.toml"
        ))
        .unwrap(),
        0
    );
    let text = std::fs::read_to_string(common::case("recorded.csv")).unwrap();
    let bad = common::write_temp(
        dir.path(),
        "bad.csv",
        text.replacen("0.998", "O.998", 1).as_bytes(),
    );
    assert_eq!(run_import(&import_args(bad, "l410-fdr.toml")).unwrap(), 1);
    let missing = dir.path().join("nope.csv");
    assert_eq!(
        run_import(&import_args(missing, "l410-fdr.toml")).unwrap(),
        2
    );
    let mut a = import_args(common::case("recorded.csv"), "l410-fdr.toml");
    a.format = Some(FormatArg::Mcap);
    assert_eq!(run_import(&a).unwrap(), 2, "a CSV is not an MCAP");
}

#[test]
fn import_out_export_import_chain_keeps_values_within_resolution() {
    let dir = tempfile::tempdir().unwrap();
    let norm = dir.path().join("normalized.csv");
    let mut a = import_args(common::case("recorded.csv"), "l410-fdr.toml");
    a.out = Some(norm.clone());
    assert_eq!(run_import(&a).unwrap(), 0);
    // the normalized CSV is the simulate format: it reads back as a flight
    let flight = export::read_flight_csv(&norm).unwrap();
    let rec = recording::import(
        &common::case("recorded.csv"),
        &RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap(),
    )
    .unwrap();
    for c in &rec.channels {
        let col = flight.column(&c.name).unwrap();
        let vals: Vec<(f64, f64)> = flight
            .times
            .iter()
            .zip(&col.values)
            .filter(|(_, v)| v.is_finite())
            .map(|(&t, &v)| (t, v))
            .collect();
        assert_eq!(vals.len(), c.len(), "{}", c.name);
        for ((t, v), (&ct, &cv)) in vals.iter().zip(c.times.iter().zip(&c.values)) {
            assert_eq!(*t, ct);
            assert!(
                (v - cv).abs() <= 1e-12 * cv.abs().max(1.0),
                "{} {v} {cv}",
                c.name
            );
        }
    }
    // export it as ARINC 717 and import that
    let raw = dir.path().join("l410.717");
    let e = ExportArgs {
        file: norm.clone(),
        recorder: common::recorder("l410-fdr-717.toml"),
        out: raw.clone(),
        word_format: WordFormatArg::Packed12,
        sensors: None,
    };
    assert_eq!(run_export(&e).unwrap(), 0);
    let map717 = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
    let back = recording::import(&raw, &map717).unwrap();
    assert!(back.warnings.is_empty(), "{:?}", back.warnings);
    // at each ARINC sample the value is the recording interpolated there, within half a count
    for c in &back.channels {
        let orig = rec.channel(&c.name).unwrap();
        let (t0, t1) = orig.span().unwrap();
        let res = c.resolution_si.unwrap();
        for (&t, &v) in c.times.iter().zip(&c.values) {
            let want = orig.value_at(t.clamp(t0, t1)).unwrap();
            let mut d = v - want;
            if c.interpolation == recording::Interpolation::Angle {
                d = (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            assert!(
                d.abs() <= 0.5 * res * (1.0 + 1e-6) + 1e-12,
                "{} at {t}: {d} > {}",
                c.name,
                0.5 * res
            );
        }
    }
    // exporting with a map whose columns the flight lacks: exit 1, words hold 0
    let mut flight_text = std::fs::read_to_string(&norm).unwrap();
    flight_text = flight_text.replacen("nz [g]", "nz_other [g]", 1);
    let partial = common::write_temp(dir.path(), "partial.csv", flight_text.as_bytes());
    let e2 = ExportArgs { file: partial, ..e };
    assert_eq!(run_export(&e2).unwrap(), 1);
}

#[test]
fn resampled_normalized_csv_has_a_regular_grid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid.csv");
    let mut a = import_args(common::case("recorded_json.mcap"), "l410-fdr.toml");
    a.out = Some(out.clone());
    a.rate = Some(2.0);
    assert_eq!(run_import(&a).unwrap(), 0);
    let flight = export::read_flight_csv(&out).unwrap();
    // span 0 .. 75 s at 2 Hz
    assert_eq!(flight.times.len(), 151);
    assert_eq!(flight.times[1], 0.5);
    // gear is held (discrete), pressure altitude interpolated: 1860 ft at 0 s
    let g = flight.column("gear").unwrap();
    assert!(g.values.iter().skip(2).all(|&v| v == 1.0));
    let pa = flight.column("pressure_altitude").unwrap();
    assert!((pa.values[0] - 1860.0 * 0.3048).abs() < 1e-9);
}
