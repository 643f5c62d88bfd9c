//! Bounded memory of the binary importers (issue 4, "Speed": memory bounded
//! by the mapped channels, not the file size), checked deterministically:
//! on generated files tens of MB long, read from disk, the read buffer and
//! the decompressed-chunk buffer stay within their design bounds (a 1 MiB
//! block + a small margin + the largest record asked for), far below the
//! file size. The samples must still be all there (counted against the
//! subframes / messages written).

mod recording_common;
use recording_common as common;

use recon::recording::arinc717::{self, WordFormat};
use recon::recording::export::{self, McapWriteOptions};
use recon::recording::{self, RecorderMap, Recording};

const MIB: u64 = 1 << 20;

#[test]
fn arinc717_reads_a_large_file_through_a_bounded_buffer() {
    let map = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
    let layout = arinc717::load_layout(&map).unwrap();
    let flight = common::synthetic_flight(&map);
    let (one, _) = export::export_arinc717(&flight, &map, &layout, WordFormat::Aligned16).unwrap();
    let copies = 40_000_000 / one.len() + 1;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.717");
    {
        use std::io::Write;
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
        for _ in 0..copies {
            f.write_all(&one).unwrap();
        }
    }
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size >= 40_000_000, "{size}");
    let file = std::fs::File::open(&path).unwrap();
    let (rec, stats) = arinc717::import_reader(file, &path, &map, &layout).unwrap();
    // every subframe read, none damaged (the tiles join frame to frame)
    let wps = u64::from(layout.layout.words_per_second);
    assert_eq!(stats.subframes_read, size / (2 * wps), "{:?}", rec.warnings);
    assert_eq!(stats.subframes_damaged, 0);
    // 1 MiB block + 4 KiB margin + one subframe pair (128 words × 2 bytes × 2)
    assert!(
        stats.peak_buffer_bytes <= MIB + 4096 + 1024,
        "read buffer {} bytes for a {size}-byte file",
        stats.peak_buffer_bytes
    );
    // the same samples as reading the bytes from memory
    let bytes = std::fs::read(&path).unwrap();
    let (mem, _) = arinc717::import_bytes(&bytes, &path, &map, &layout).unwrap();
    assert_eq!(samples(&rec), samples(&mem));
    assert_eq!(rec.channels, mem.channels);
}

fn samples(r: &Recording) -> usize {
    r.channels.iter().map(|c| c.len()).sum()
}

#[test]
fn mcap_reads_a_large_file_chunk_by_chunk_indexed_and_linear() {
    let map = RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap();
    let rec = recording::import(&common::case("recorded.csv"), &map).unwrap();
    // the L410 recording tiled in time: 9 MB of zstd chunks of 64 KiB (18 MB with the indexes)
    let copies = 200;
    let big = common::tiled(&rec, copies);
    let dir = tempfile::tempdir().unwrap();
    for summary in [true, false] {
        let path = dir.path().join(format!("big-{summary}.mcap"));
        let f = std::fs::File::create(&path).unwrap();
        let opts = McapWriteOptions {
            summary,
            ..McapWriteOptions::default()
        };
        export::write_mcap_json(&big, &map, std::io::BufWriter::new(f), opts).unwrap();
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size >= 8_000_000, "{size}");
        let file = std::fs::File::open(&path).unwrap();
        let (back, stats) = recording::mcap::import_reader_stats(file, &path, &map).unwrap();
        assert_eq!(samples(&back), samples(&big), "summary {summary}");
        // a block (1 MiB) + the largest chunk record (64 KiB of records,
        // compressed smaller); the summary section is far below a block
        assert!(
            stats.peak_buffer_bytes <= MIB + 128 * 1024,
            "summary {summary}: read buffer {} bytes for a {size}-byte file",
            stats.peak_buffer_bytes
        );
        // one decompressed chunk: the writer's 64 KiB target + one message
        assert!(
            stats.peak_chunk_bytes <= 64 * 1024 + 4096,
            "summary {summary}: chunk buffer {} bytes",
            stats.peak_chunk_bytes
        );
    }
}
