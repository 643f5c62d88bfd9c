//! Import speed by CPU time (robust on a shared machine, unlike wall time):
//! `cargo test --test recording_speed -- --ignored --nocapture` (with
//! `RECON_BENCH_DIR=<dir>`: the inputs the import bench kept there). Prints MB/s
//! of input per CPU second (user + system, from /proc/self/stat) and wall.
//! Not a pass/fail test: the targets are recorded in recorders/README.md.

mod recording_common;
use recording_common as common;

use recon::recording::arinc717::{self, WordFormat};
use recon::recording::export::{self, McapWriteOptions};
use recon::recording::{self, RecorderMap};
use std::fmt::Write as _;
use std::path::Path;

fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // fields after the ")" of the command name: utime is field 14, stime 15 (1-based)
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn measure(name: &str, path: &Path, map: &RecorderMap) {
    let bytes = std::fs::metadata(path).unwrap().len() as f64;
    let _ = std::fs::read(path); // page cache
    let (c0, w0) = (cpu_seconds(), std::time::Instant::now());
    let rec = recording::import(path, map).unwrap();
    let (cpu, wall) = (cpu_seconds() - c0, w0.elapsed().as_secs_f64());
    let samples: usize = rec.channels.iter().map(|c| c.len()).sum();
    println!(
        "{name}: {:.0} MB, {samples} samples, {} warnings: {:.0} MB/s per CPU s ({cpu:.2} s), {:.0} MB/s wall ({wall:.2} s)",
        bytes / 1e6,
        rec.warnings.len(),
        bytes / 1e6 / cpu.max(0.01),
        bytes / 1e6 / wall
    );
}

#[test]
#[ignore = "speed measurement, prints numbers"]
fn import_speed() {
    // inputs kept by the import bench (`RECON_BENCH_DIR=<dir> cargo bench
    // --bench import`): measure those instead of generating new ones
    if let Some(dir) = std::env::var_os("RECON_BENCH_DIR").map(std::path::PathBuf::from) {
        for (name, file, map) in [
            ("csv", "big.csv", "l410-fdr.toml"),
            ("arinc717 aligned16", "big.717", "l410-fdr-717.toml"),
            ("arinc717 packed12", "big12.717", "l410-fdr-717.toml"),
            ("mcap (json, zstd)", "big.mcap", "l410-fdr.toml"),
            ("mcap (ros2 cdr, zstd)", "big_cdr.mcap", "l410-fdr.toml"),
        ] {
            let p = dir.join(file);
            if p.exists() {
                let m = RecorderMap::load(&common::recorder(map)).unwrap();
                measure(name, &p, &m);
            }
        }
        return;
    }
    let target: usize = std::env::var("RECON_BENCH_MB")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200)
        * 1_000_000;
    let dir = tempfile::tempdir().unwrap();
    let map = RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap();

    // CSV: recorded.csv repeated with shifted times
    let text = std::fs::read_to_string(common::case("recorded.csv")).unwrap();
    let mut lines = text.lines();
    let mut out = format!("{}\n{}\n", lines.next().unwrap(), lines.next().unwrap());
    let rows: Vec<(f64, &str)> = lines
        .map(|l| {
            let (t, r) = l.split_once(',').unwrap();
            (t.parse().unwrap(), r)
        })
        .collect();
    let mut k = 0;
    while out.len() < target {
        for (t, r) in &rows {
            let _ = writeln!(out, "{:.3},{r}", t + f64::from(k) * 75.125);
        }
        k += 1;
    }
    let csv = dir.path().join("big.csv");
    std::fs::write(&csv, &out).unwrap();
    drop(out);
    measure("csv", &csv, &map);

    // MCAP: the same samples, JSON messages, zstd chunks
    let rec = recording::import(&common::case("recorded.csv"), &map).unwrap();
    let copies = target / 500_000;
    let big = common::tiled(&rec, copies);
    let mcap = dir.path().join("big.mcap");
    let f = std::fs::File::create(&mcap).unwrap();
    export::write_mcap_json(
        &big,
        &map,
        std::io::BufWriter::new(f),
        McapWriteOptions::default(),
    )
    .unwrap();
    drop(big);
    measure("mcap (json, zstd)", &mcap, &map);

    // ARINC 717: an 80 s synthetic flight (5 superframes) tiled
    let m717 = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
    let layout = arinc717::load_layout(&m717).unwrap();
    let flight = common::synthetic_flight(&m717);
    for (name, format) in [
        ("arinc717 aligned16", WordFormat::Aligned16),
        ("arinc717 packed12", WordFormat::Packed12),
    ] {
        let (one, _) = export::export_arinc717(&flight, &m717, &layout, format).unwrap();
        let mut bytes = Vec::with_capacity(target + one.len());
        while bytes.len() < target {
            bytes.extend_from_slice(&one);
        }
        let raw = dir.path().join("big.717");
        std::fs::write(&raw, &bytes).unwrap();
        drop(bytes);
        measure(name, &raw, &m717);
    }
}
