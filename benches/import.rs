//! Import throughput on generated multi-hundred-MB files (issue targets: CSV
//! ≥ 150 MB/s, ARINC 717 ≥ 100 MB/s, MCAP ≥ 100 MB/s of input, one core).
//!
//! The inputs are made from the L410 case: recorded.csv repeated with shifted
//! times (CSV), the same rows as a multi-chunk zstd MCAP of JSON messages,
//! the case's ROS 2 CDR log tiled in time (`big_cdr.mcap`), and an 80 s
//! synthetic flight exported with the demo layout and tiled (ARINC 717, as
//! 16-bit-aligned words `big.717` and as a packed 12-bit bitstream
//! `big12.717`).
//! Size with `RECON_BENCH_MB` (default 200); choose formats with
//! `RECON_BENCH_ONLY=csv,mcap,cdr,arinc717` (default all). With
//! `RECON_BENCH_DIR=<dir>` the inputs are written there and kept (reused by
//! the next run if present), e.g. to profile `recon import` on them.
//!
//! `cargo bench --bench import` (release), or cheaper on a shared machine:
//! `cargo bench --bench import --profile test`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use recon::recording::arinc717::{self, WordFormat};
use recon::recording::export::{self, McapWriteOptions};
use recon::recording::{self, RecorderMap, Recording};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn target_bytes() -> usize {
    std::env::var("RECON_BENCH_MB")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .unwrap_or(200)
        * 1_000_000
}

fn wanted(format: &str) -> bool {
    std::env::var("RECON_BENCH_ONLY").map_or(true, |v| v.split(',').any(|f| f.trim() == format))
}

fn map(name: &str) -> RecorderMap {
    RecorderMap::load(&root().join("recorders").join(name)).expect("map")
}

fn big_csv(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("cases/l410-approach-crosswind/recorded.csv"))
        .expect("csv");
    let mut lines = text.lines();
    let head = format!(
        "{}\n{}\n",
        lines.next().unwrap_or(""),
        lines.next().unwrap_or("")
    );
    let rows: Vec<(f64, &str)> = lines
        .filter_map(|l| {
            let (t, rest) = l.split_once(',')?;
            Some((t.parse().ok()?, rest))
        })
        .collect();
    let mut out = head;
    let mut k = 0u64;
    while out.len() < target_bytes() {
        let offset = k as f64 * 75.125;
        for (t, rest) in &rows {
            let _ = writeln!(out, "{:.3},{rest}", t + offset);
        }
        k += 1;
    }
    let p = dir.join("big.csv");
    std::fs::write(&p, out).expect("write");
    p
}

fn big_mcap(dir: &Path) -> PathBuf {
    let m = map("l410-fdr.toml");
    let rec = recording::import(
        &root().join("cases/l410-approach-crosswind/recorded.csv"),
        &m,
    )
    .expect("import");
    // ~16 bytes of zstd output per sample (measured: 1223 MB for 75 M): tile in time to the target size
    let samples: usize = rec.channels.iter().map(|c| c.len()).sum();
    let copies = (target_bytes() / (samples * 16)).max(1);
    let mut big = Recording {
        channels: rec.channels.iter().map(|c| c.clone_meta()).collect(),
        ..rec.clone()
    };
    for k in 0..copies {
        let off = k as f64 * 75.125;
        for (b, c) in big.channels.iter_mut().zip(&rec.channels) {
            b.times.extend(c.times.iter().map(|t| t + off));
            b.values.extend(&c.values);
        }
    }
    let p = dir.join("big.mcap");
    let f = std::fs::File::create(&p).expect("create");
    export::write_mcap_json(
        &big,
        &m,
        std::io::BufWriter::new(f),
        McapWriteOptions::default(),
    )
    .expect("mcap");
    p
}

/// The case's ROS 2 CDR log (written by the Python `mcap-ros2-support`
/// writer) tiled in time: its messages repeated with shifted log times,
/// zstd chunks of 64 KiB like the JSON file.
fn big_mcap_cdr(dir: &Path) -> PathBuf {
    let src = std::fs::read(root().join("cases/l410-approach-crosswind/recorded_ros2.mcap"))
        .expect("ros2 mcap");
    let messages: Vec<mcap::Message> = mcap::MessageStream::new(&src)
        .expect("stream")
        .collect::<Result<_, _>>()
        .expect("messages");
    let bytes_per_copy: usize = messages.iter().map(|m| m.data.len() + 31).sum();
    // zstd shrinks CDR about 3-fold: aim at the target size of output
    let copies = (3 * target_bytes() / bytes_per_copy).max(1);
    let p = dir.join("big_cdr.mcap");
    let f = std::fs::File::create(&p).expect("create");
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(64 * 1024))
        .create(std::io::BufWriter::new(f))
        .expect("writer");
    let span_ns = 75_125_000_000u64;
    for k in 0..copies as u64 {
        for m in &messages {
            let mut m = m.clone();
            m.log_time += k * span_ns;
            m.publish_time += k * span_ns;
            w.write(&m).expect("write");
        }
    }
    w.finish().expect("finish");
    p
}

fn big_arinc(dir: &Path) -> PathBuf {
    big_arinc_as(dir, WordFormat::Aligned16, "big.717")
}

fn big_arinc12(dir: &Path) -> PathBuf {
    big_arinc_as(dir, WordFormat::Packed12, "big12.717")
}

fn big_arinc_as(dir: &Path, format: WordFormat, name: &str) -> PathBuf {
    let m = map("l410-fdr-717.toml");
    let layout = arinc717::load_layout(&m).expect("layout");
    let resolved = m.resolve().expect("resolve");
    // 80 s (= 20 frames, 5 superframes) of a smooth synthetic flight
    let mut csv = String::from("time [s]");
    for rc in &resolved {
        let _ = write!(csv, ",{} [{}]", rc.name, rc.spec.unit);
    }
    csv.push('\n');
    for i in 0..=319 {
        let t = f64::from(i) * 0.25;
        let _ = write!(csv, "{t}");
        for (k, _) in resolved.iter().enumerate() {
            let _ = write!(csv, ",{}", 1.0 + 0.5 * (t * 0.1 + k as f64).sin());
        }
        csv.push('\n');
    }
    let flight = export::read_flight(csv.as_bytes(), Path::new("bench.csv")).expect("flight");
    let (one, _) = export::export_arinc717(&flight, &m, &layout, format).expect("export");
    let mut bytes = Vec::with_capacity(target_bytes() + one.len());
    while bytes.len() < target_bytes() {
        bytes.extend_from_slice(&one);
    }
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write");
    p
}

/// Writes `name` in `dir` with `make` unless a kept input is already there.
fn input(dir: &Path, name: &str, make: impl FnOnce(&Path) -> PathBuf) -> PathBuf {
    let p = dir.join(name);
    if std::env::var_os("RECON_BENCH_DIR").is_some() && p.exists() {
        return p;
    }
    make(dir)
}

fn bench(c: &mut Criterion) {
    let temp = tempfile::tempdir().expect("tempdir");
    let kept = std::env::var_os("RECON_BENCH_DIR").map(PathBuf::from);
    if let Some(k) = &kept {
        std::fs::create_dir_all(k).expect("RECON_BENCH_DIR");
    }
    let dir = kept.as_deref().unwrap_or(temp.path());
    let mut g = c.benchmark_group("import");
    g.sample_size(10);
    let size = |p: &Path| std::fs::metadata(p).map(|x| x.len()).unwrap_or(0);
    let m = map("l410-fdr.toml");
    if wanted("csv") {
        let csv = input(dir, "big.csv", big_csv);
        g.throughput(Throughput::Bytes(size(&csv)));
        g.bench_function("csv", |b| {
            b.iter(|| recording::import(&csv, &m).expect("csv import"))
        });
    }
    if wanted("mcap") {
        let mcap = input(dir, "big.mcap", big_mcap);
        g.throughput(Throughput::Bytes(size(&mcap)));
        g.bench_function("mcap_json_zstd", |b| {
            b.iter(|| recording::import(&mcap, &m).expect("mcap import"))
        });
    }
    if wanted("cdr") {
        let mcap = input(dir, "big_cdr.mcap", big_mcap_cdr);
        g.throughput(Throughput::Bytes(size(&mcap)));
        g.bench_function("mcap_cdr_zstd", |b| {
            b.iter(|| recording::import(&mcap, &m).expect("mcap import"))
        });
    }
    if wanted("arinc717") {
        let raw = input(dir, "big.717", big_arinc);
        let m717 = map("l410-fdr-717.toml");
        g.throughput(Throughput::Bytes(size(&raw)));
        g.bench_function("arinc717_aligned16", |b| {
            b.iter(|| recording::import(&raw, &m717).expect("717 import"))
        });
        let raw12 = input(dir, "big12.717", big_arinc12);
        g.throughput(Throughput::Bytes(size(&raw12)));
        g.bench_function("arinc717_packed12", |b| {
            b.iter(|| recording::import(&raw12, &m717).expect("717 import"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
