//! Damaged MCAP and CSV inputs: the importers read what is intact and report
//! the damage at its position. References: the intact files of the L410 case
//! (whatever a damaged file yields must equal the intact file's samples).

mod recording_common;
use recording_common as common;

use recon::recording::{self, Channel, Position, RecorderMap, Recording, export};
use std::path::Path;

fn map() -> RecorderMap {
    RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap()
}

/// Every sample of `part` is a sample of `full` (same time, same bits).
fn is_subset(part: &Channel, full: &Channel) -> bool {
    part.times.iter().zip(&part.values).all(|(t, v)| {
        full.times
            .iter()
            .position(|x| x == t)
            .is_some_and(|i| full.values[i].to_bits() == v.to_bits())
    })
}

fn samples(r: &Recording) -> usize {
    r.channels.iter().map(Channel::len).sum()
}

fn close(a: &Channel, b: &Channel) -> bool {
    a.times == b.times
        && a.values.len() == b.values.len()
        && a.values
            .iter()
            .zip(&b.values)
            .all(|(x, y)| (x - y).abs() <= 1e-12 * y.abs().max(1.0))
}

/// The L410 CSV written back as a multi-chunk MCAP by recon's own writer.
fn l410_mcap(opts: export::McapWriteOptions) -> (Recording, Vec<u8>) {
    let map = map();
    let rec = recording::import(&common::case("recorded.csv"), &map).unwrap();
    let mut buf = std::io::Cursor::new(Vec::new());
    export::write_mcap_json(&rec, &map, &mut buf, opts).unwrap();
    (rec, buf.into_inner())
}

#[test]
fn mcap_written_with_zstd_lz4_or_no_compression_reads_back_indexed_and_linear() {
    let map = map();
    for compression in ["zstd", "lz4", ""] {
        for summary in [true, false] {
            let opts = export::McapWriteOptions {
                compression,
                chunk_size: 8 * 1024,
                summary,
            };
            let (rec, bytes) = l410_mcap(opts);
            let back = recording::mcap::import_bytes(&bytes, Path::new("w.mcap"), &map).unwrap();
            // without a summary the linear reader reads everything, silently
            assert!(
                back.warnings.is_empty(),
                "{compression} {summary}: {:?}",
                back.warnings
            );
            for (a, b) in back.channels.iter().zip(&rec.channels) {
                assert!(close(a, b), "{compression} {summary} {}", a.name);
            }
        }
    }
}

#[test]
fn truncated_mcap_recovers_the_messages_before_the_cut() {
    let map = map();
    for compression in ["zstd", "lz4", ""] {
        let (full, bytes) = l410_mcap(export::McapWriteOptions {
            compression,
            chunk_size: 8 * 1024,
            summary: true,
        });
        let mut last_fraction = 0.0;
        for percent in [30usize, 60, 90] {
            let cut = bytes.len() * percent / 100;
            let rec =
                recording::mcap::import_bytes(&bytes[..cut], Path::new("t.mcap"), &map).unwrap();
            assert!(
                rec.warnings[0]
                    .message
                    .contains("reading the file linearly"),
                "{:?}",
                rec.warnings
            );
            let got = samples(&rec) as f64 / samples(&full) as f64;
            if got < 1.0 {
                // cut inside the data section: the walk stops at the cut record, saying where
                let last = rec.warnings.last().unwrap();
                let Position::Byte { offset } = last.at else {
                    panic!("{compression} {percent}%: {:?}", rec.warnings)
                };
                assert!(
                    offset < cut as u64 && last.message.contains("truncated"),
                    "{last}"
                );
            } // else: cut in the summary section, after the data-end record
            for (a, b) in rec.channels.iter().zip(&full.channels) {
                let mut b = b.clone();
                b.times.truncate(a.len());
                b.values.truncate(a.len());
                assert!(close(a, &b), "{compression} {percent}% {}", a.name);
            }
            // messages are spread evenly over the file: about `percent` of them survive
            // (the summary at the end is ~10-25% of the file, so more than the cut fraction)
            assert!(
                got > last_fraction && got > percent as f64 / 100.0 - 0.1,
                "{compression} {percent}%: {got}"
            );
            last_fraction = got;
        }
    }
    // the given single-chunk file (Python mcap): cut in the middle of its only
    // chunk, the messages in the complete zstd blocks (128 KiB each,
    // uncompressed) before the cut are still recovered
    let bytes = std::fs::read(common::case("recorded_ros2.mcap")).unwrap();
    let full = recording::mcap::import_bytes(&bytes, Path::new("r.mcap"), &map).unwrap();
    let rec = recording::mcap::import_bytes(&bytes[..bytes.len() / 2], Path::new("r.mcap"), &map)
        .unwrap();
    let last = rec.warnings.last().unwrap();
    assert!(
        last.message
            .contains("messages recovered from the start of this chunk"),
        "{last}"
    );
    for (a, b) in rec.channels.iter().zip(&full.channels) {
        assert!(is_subset(a, b), "{}", a.name);
    }
    assert!(samples(&rec) > samples(&full) / 10, "{}", samples(&rec));
}

#[test]
fn corrupt_chunk_in_an_indexed_mcap_is_skipped_and_located() {
    let map = map();
    let (full, bytes) = l410_mcap(export::McapWriteOptions {
        compression: "zstd",
        chunk_size: 8 * 1024,
        summary: true,
    });
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let mut idx = summary.chunk_indexes.clone();
    idx.sort_by_key(|c| c.chunk_start_offset);
    assert!(idx.len() >= 5, "{} chunks", idx.len());
    let victim = &idx[idx.len() / 2];
    let mut damaged = bytes.clone();
    // scribble over the middle of its compressed payload
    let mid = (victim.chunk_start_offset + victim.chunk_length / 2) as usize;
    for b in &mut damaged[mid..mid + 64] {
        *b ^= 0xA5;
    }
    let rec = recording::mcap::import_bytes(&damaged, Path::new("x.mcap"), &map).unwrap();
    assert!(!rec.warnings.is_empty());
    assert!(
        rec.warnings.iter().all(|w| w.at
            == Position::Byte {
                offset: victim.chunk_start_offset
            }),
        "{:?}",
        rec.warnings
    );
    assert!(samples(&rec) < samples(&full));
    assert!(samples(&rec) as f64 > 0.8 * samples(&full) as f64);
}

#[test]
fn csv_with_bad_rows_reads_the_rest_and_names_row_and_column() {
    let text = std::fs::read_to_string(common::case("recorded.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // line 13 (data row r = 10, t = 1.25 s): PRESSURE ALTITUDE (column 2) garbled
    assert!(lines[12].starts_with("1.250,"));
    lines[12] = lines[12].replacen("1.250,", "1.250,18#4", 1);
    // line 20 (t = 2.125 s): a bad time
    assert!(lines[19].starts_with("2.125,"));
    lines[19] = lines[19].replacen("2.125,", "2.1.25,", 1);
    // line 30: a row cut short (fewer cells are fine: sparse)
    lines[29] = lines[29].split(',').take(3).collect::<Vec<_>>().join(",");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let rec = recording::import(&path, &map()).unwrap();
    let good = recording::import(&common::case("recorded.csv"), &map()).unwrap();
    let w: Vec<String> = rec.warnings.iter().map(ToString::to_string).collect();
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].contains("bad.csv: row 13, column 2 (PRESSURE ALTITUDE)"),
        "{w:?}"
    );
    assert!(
        w[0].contains("'18#41858'") || w[0].contains("18#4"),
        "{w:?}"
    );
    assert!(
        w[1].contains("row 20, column 1 (TIME)") && w[1].contains("row skipped"),
        "{w:?}"
    );
    let alt = rec.channel("pressure_altitude").unwrap();
    let alt_good = good.channel("pressure_altitude").unwrap();
    assert_eq!(alt.len(), alt_good.len() - 1);
    assert!(is_subset(alt, alt_good));
    // the row of t = 2.125 s is gone from every channel, and the cut-short
    // row (line 30) lost its nz cell; the others are intact
    let nz = rec.channel("nz").unwrap();
    assert_eq!(nz.len(), good.channel("nz").unwrap().len() - 2);
    assert!(is_subset(nz, good.channel("nz").unwrap()));
    assert!(!nz.times.contains(&2.125));
}

#[test]
fn not_a_recording_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = common::write_temp(dir.path(), "x.mcap", b"\x89MCAP0\r\n\x01\x05");
    let rec = recording::import(&p, &map()).unwrap();
    assert!(
        rec.warnings.iter().any(|w| w.message.contains("truncated")),
        "{:?}",
        rec.warnings
    );
    let p = common::write_temp(dir.path(), "y.csv", b"A,B\n1,2\n");
    let e = recording::import(&p, &map()).unwrap_err().to_string();
    assert!(
        e.contains("y.csv: row 1") && e.contains("expected a time column 'TIME'"),
        "{e}"
    );
}

#[test]
fn fuzz_regressions_are_read_without_huge_allocations() {
    // found by `cargo fuzz run fuzz_mcap`: a channel record whose topic length
    // says ~2 GiB made mcap's parser reserve it before reading
    let f = "mcap-oom-channel-string.bin";
    let bytes = std::fs::read(common::root().join("tests/fixtures/fuzz").join(f)).unwrap();
    let b = if bytes.starts_with(recording::mcap::MAGIC) {
        bytes
    } else {
        [recording::mcap::MAGIC, &bytes].concat()
    };
    let rec = recording::mcap::import_bytes(&b, Path::new(f), &map()).unwrap();
    assert!(!rec.warnings.is_empty());
}
