//! The sample recordings in recorders/samples/ (synthetic, see its README):
//! every shipped sample imports cleanly with its map and agrees with the
//! flight it was made from; regenerating them gives the same bytes
//! (determinism). `cargo test --test recording_samples -- --ignored` rewrites them.

mod recording_common;
use recording_common as common;

use recon::recording::arinc717::{self, WordFormat};
use recon::recording::export::{self, Flight, McapWriteOptions};
use recon::recording::{self, RecorderMap};
use std::path::{Path, PathBuf};

fn samples_dir() -> PathBuf {
    common::root().join("recorders/samples")
}

/// The source flight: the L410 truth, 0..20 s at 4 Hz, in the simulate format.
fn flight_text() -> String {
    let full = common::truth_flight_csv(10);
    full.lines()
        .take(1 + 81)
        .map(|l| format!("{l}\n"))
        .collect()
}

/// (file name, bytes) of every sample.
fn generate() -> Vec<(&'static str, Vec<u8>)> {
    let text = flight_text();
    let flight: Flight =
        export::read_flight(text.as_bytes(), Path::new("l410-flight.csv")).unwrap();
    let map = RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap();
    let map717 = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
    let layout = arinc717::load_layout(&map717).unwrap();
    let rec = export::flight_to_recording(&flight, &map).unwrap();
    let mut csv = Vec::new();
    export::write_fdr_csv(&rec, &map, &mut csv).unwrap();
    let mut mcap = std::io::Cursor::new(Vec::new());
    export::write_mcap_json(&rec, &map, &mut mcap, McapWriteOptions::default()).unwrap();
    let aligned = export::export_arinc717(&flight, &map717, &layout, WordFormat::Aligned16)
        .unwrap()
        .0;
    let packed = export::export_arinc717(&flight, &map717, &layout, WordFormat::Packed12)
        .unwrap()
        .0;
    vec![
        ("l410-flight.csv", text.into_bytes()),
        ("l410-fdr.csv", csv),
        ("l410-fdr.mcap", mcap.into_inner()),
        ("l410-717-aligned16.dat", aligned),
        ("l410-717-packed12.dat", packed),
    ]
}

#[test]
#[ignore = "rewrites recorders/samples/"]
fn write_samples() {
    for (name, bytes) in generate() {
        std::fs::write(samples_dir().join(name), bytes).unwrap();
    }
}

#[test]
fn samples_are_reproducible_byte_for_byte() {
    for (name, bytes) in generate() {
        let shipped = std::fs::read(samples_dir().join(name)).unwrap();
        assert!(shipped == bytes, "{name} differs from a fresh generation");
    }
}

#[test]
fn every_sample_imports_cleanly_and_matches_its_flight() {
    let flight = export::read_flight_csv(&samples_dir().join("l410-flight.csv")).unwrap();
    for (file, map) in [
        ("l410-fdr.csv", "l410-fdr.toml"),
        ("l410-fdr.mcap", "l410-fdr.toml"),
        ("l410-717-aligned16.dat", "l410-fdr-717.toml"),
        ("l410-717-packed12.dat", "l410-fdr-717.toml"),
    ] {
        let map = RecorderMap::load(&common::recorder(map)).unwrap();
        let rec = recording::import(&samples_dir().join(file), &map).unwrap();
        assert!(rec.warnings.is_empty(), "{file}: {:?}", rec.warnings);
        assert_eq!(rec.channels.len(), 32, "{file}");
        let resolved = map.resolve().unwrap();
        for (c, rc) in rec.channels.iter().zip(&resolved) {
            assert!(!c.is_empty(), "{file} {}", c.name);
            let col = flight.column(&c.name).unwrap();
            let mut src = recording::Channel::new(&c.name, "", None, col.unit);
            src.interpolation = c.interpolation;
            src.times = flight.times.clone();
            src.values = col.values.clone();
            // CSV: rounded to the map's resolution; MCAP: exact; ARINC: half a count
            let tol_src = match (file.ends_with(".dat"), rc.spec.resolution) {
                (true, _) => 0.5 * (rc.from_si(c.resolution_si.unwrap()) - rc.from_si(0.0)).abs(),
                (false, Some(r)) if file.ends_with(".csv") => 0.5 * r,
                _ => 0.0,
            };
            for (&t, &v) in c.times.iter().zip(&c.values) {
                let want = src.value_at(t.clamp(0.0, 20.0)).unwrap();
                let mut d = rc.from_si(v) - rc.from_si(want);
                if c.interpolation == recording::Interpolation::Angle {
                    d = (d + 180.0).rem_euclid(360.0) - 180.0;
                }
                let tol = if rc.is_discrete() {
                    0.0
                } else {
                    tol_src * (1.0 + 1e-6) + 1e-9
                };
                assert!(d.abs() <= tol, "{file} {} at {t}: {d} > {tol}", c.name);
            }
        }
    }
}
