//! ARINC 717 round trips and damage: the L410 truth (JSBSim, independent of
//! recon) is exported with recorders/l410-717.toml and imported back; every
//! parameter must come back within half its resolution (the layout's count
//! step) of the exported flight at the word's instant. Damaged files (flipped
//! sync bits, inserted garbage, bit slips, truncation) must report the damage
//! at its frame/subframe/byte and read the rest.

mod recording_common;
use recording_common as common;

use recon::recording::arinc717::{self, Layout, WordFormat};
use recon::recording::export::{self, Flight};
use recon::recording::{Channel, Position, RecorderMap, Recording};

fn setup() -> (Flight, RecorderMap, Layout) {
    let text = common::truth_flight_csv(1);
    let flight =
        export::read_flight(text.as_bytes(), std::path::Path::new("truth-flight.csv")).unwrap();
    let map = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
    let layout = arinc717::load_layout(&map).unwrap();
    (flight, map, layout)
}

fn read(bytes: &[u8], map: &RecorderMap, layout: &Layout) -> (Recording, arinc717::FrameStats) {
    arinc717::import_bytes(bytes, std::path::Path::new("x.717"), map, layout).unwrap()
}

/// Largest |imported - exported| over a channel, in units of its resolution.
fn worst_in_resolutions(flight: &Flight, map: &RecorderMap, c: &Channel) -> f64 {
    let rc = map
        .resolve()
        .unwrap()
        .into_iter()
        .find(|r| r.name == c.name)
        .unwrap();
    let col = flight.column(&c.name).unwrap();
    let mut src = Channel::new(&c.name, "", None, col.unit);
    src.interpolation = c.interpolation;
    src.times = flight.times.clone();
    src.values = col.values.clone();
    let (t0, t1) = src.span().unwrap();
    let res = c.resolution_si.unwrap();
    let mut worst: f64 = 0.0;
    for (&t, &v) in c.times.iter().zip(&c.values) {
        let expected = src.value_at(t.clamp(t0, t1)).unwrap();
        let mut d = rc.from_si(v) - rc.from_si(expected);
        if c.interpolation == recon::recording::Interpolation::Angle {
            d = (d + 180.0).rem_euclid(360.0) - 180.0;
        }
        let res_src = (rc.from_si(res) - rc.from_si(0.0)).abs();
        worst = worst.max(d.abs() / res_src);
    }
    worst
}

#[test]
fn round_trip_recovers_every_parameter_within_half_its_resolution() {
    let (flight, map, layout) = setup();
    for format in [WordFormat::Aligned16, WordFormat::Packed12] {
        let (bytes, report) = export::export_arinc717(&flight, &map, &layout, format).unwrap();
        assert!(report.missing.is_empty(), "{:?}", report.missing);
        assert_eq!(report.clamped, 0);
        // 75 s of truth -> 76 subframes = 19 frames of 128 words
        assert_eq!(report.subframes, 76);
        let expected_len = match format {
            WordFormat::Aligned16 => 76 * 128 * 2,
            WordFormat::Packed12 => 76 * 128 * 3 / 2,
        };
        assert_eq!(bytes.len(), expected_len);
        let (rec, stats) = read(&bytes, &map, &layout);
        assert!(rec.warnings.is_empty(), "{format:?}: {:?}", rec.warnings);
        assert_eq!(stats.subframes_read, 76);
        assert_eq!(rec.channels.len(), 32);
        for c in &rec.channels {
            let w = worst_in_resolutions(&flight, &map, c);
            // half a count, plus 1e-6 count for floating point
            assert!(
                w <= 0.5 + 1e-6,
                "{format:?} {}: worst error {w} resolutions",
                c.name
            );
        }
        let n = |name: &str| rec.channel(name).unwrap().len();
        assert_eq!(n("nz"), 8 * 76);
        assert_eq!(n("pressure_altitude"), 4 * 76);
        assert_eq!(n("cas"), 2 * 76);
        assert_eq!(n("latitude"), 76);
        // superframe parameter: frame 1 of every 4 -> frames 1, 5, 9, 13, 17
        assert_eq!(n("mass"), 5);
        let t: Vec<f64> = rec.channel("mass").unwrap().times.clone();
        assert_eq!(
            t[0],
            4.0 + 1.0
                + (1.0 / 128.0)
                    * f64::from(
                        layout
                            .parameters
                            .iter()
                            .find(|p| p.name == "GROSS WEIGHT")
                            .unwrap()
                            .words[0]
                            - 1
                    )
        );
    }
}

fn word_byte(frame: usize, subframe: usize, word: usize) -> usize {
    (((frame - 1) * 4 + (subframe - 1)) * 128 + (word - 1)) * 2
}

#[test]
fn flipped_sync_bits_skip_one_subframe_and_say_where() {
    let (flight, map, layout) = setup();
    let (mut bytes, _) =
        export::export_arinc717(&flight, &map, &layout, WordFormat::Aligned16).unwrap();
    let at = word_byte(3, 2, 1);
    bytes[at] ^= 0x10; // 0x5B8 -> 0x5A8
    let (rec, stats) = read(&bytes, &map, &layout);
    assert_eq!(stats.subframes_damaged, 1);
    assert_eq!(stats.subframes_read, 75);
    let w = &rec.warnings[0];
    assert_eq!(
        w.at,
        Position::Frame {
            frame: 3,
            subframe: 2,
            word: Some(1),
            byte_offset: at as u64
        }
    );
    assert!(
        w.message.contains("0x5A8") && w.message.contains("0x5B8"),
        "{w}"
    );
    assert_eq!(rec.channel("nz").unwrap().len(), 8 * 75);
    // the rest still within resolution
    for c in &rec.channels {
        assert!(
            worst_in_resolutions(&flight, &map, c) <= 0.5 + 1e-6,
            "{}",
            c.name
        );
    }
}

#[test]
fn inserted_garbage_loses_sync_and_reacquires_with_times_kept() {
    let (flight, map, layout) = setup();
    let (bytes, _) =
        export::export_arinc717(&flight, &map, &layout, WordFormat::Aligned16).unwrap();
    // 37 bytes of noise in the middle of frame 5, subframe 3
    let at = word_byte(5, 3, 40);
    let mut damaged = bytes[..at].to_vec();
    damaged.extend((0..37u8).map(|i| i.wrapping_mul(97).wrapping_add(13)));
    damaged.extend(&bytes[at..]);
    let (rec, stats) = read(&damaged, &map, &layout);
    assert_eq!(stats.sync_losses, 1, "{:?}", rec.warnings);
    let lost = rec
        .warnings
        .iter()
        .find(|w| w.message.contains("sync lost"))
        .unwrap();
    // lost where subframe (5,4) should start; found again 37 bytes later: the
    // same subframe, so nothing is skipped
    assert_eq!(
        lost.at,
        Position::Frame {
            frame: 5,
            subframe: 4,
            word: Some(1),
            byte_offset: word_byte(5, 4, 1) as u64
        }
    );
    let again = format!(
        "re-acquired at byte {} (frame 5, subframe 4), 0 subframes skipped",
        word_byte(5, 4, 1) + 37
    );
    assert!(lost.message.contains(&again), "{lost}");
    // subframe (5,3) is read with garbage in its tail (raw frames carry no checksum)
    assert_eq!(stats.subframes_read, 76);
    // times after re-acquisition are still right: values match the flight
    for c in &rec.channels {
        if c.name == "nz" || c.name == "pressure_altitude" || c.name == "latitude" {
            let after: Vec<f64> = c.times.iter().copied().filter(|&t| t >= 20.0).collect();
            assert!(!after.is_empty());
            let mut cut = c.clone();
            cut.times.retain(|&t| t >= 20.0);
            cut.values = c.values[c.values.len() - cut.times.len()..].to_vec();
            assert!(
                worst_in_resolutions(&flight, &map, &cut) <= 0.5 + 1e-6,
                "{}",
                c.name
            );
        }
    }
}

#[test]
fn packed_bitstream_bit_slip_reacquires_at_bit_level() {
    let (flight, map, layout) = setup();
    let (bytes, _) = export::export_arinc717(&flight, &map, &layout, WordFormat::Packed12).unwrap();
    // drop 5 bits at the start of frame 10, subframe 1, word 30
    let bit = (((9 * 4) * 128) + 29) * 12;
    let total = bytes.len() * 8;
    let get = |b: usize| (bytes[b / 8] >> (b % 8)) & 1;
    let kept: Vec<u8> = (0..total)
        .filter(|&b| !(bit..bit + 5).contains(&b))
        .map(get)
        .collect();
    let mut out = vec![0u8; kept.len().div_ceil(8)];
    for (i, &b) in kept.iter().enumerate() {
        out[i / 8] |= b << (i % 8);
    }
    let (rec, stats) = read(&out, &map, &layout);
    assert_eq!(stats.sync_losses, 1, "{:?}", rec.warnings);
    let lost = rec
        .warnings
        .iter()
        .find(|w| w.message.contains("sync lost"))
        .unwrap();
    // (10,2) starts 5 bits early: found again at the same subframe, nothing skipped
    assert!(
        lost.message
            .contains("(frame 10, subframe 2), 0 subframes skipped"),
        "{lost}"
    );
    assert_eq!(stats.subframes_read, 76, "{:?}", rec.warnings);
    let nz = rec.channel("nz").unwrap();
    assert_eq!(nz.len(), 8 * 76);
    let late: Vec<f64> = nz.times.iter().copied().filter(|&t| t >= 40.0).collect();
    assert_eq!(
        late.len(),
        8 * 36,
        "samples of subframes 40..75 keep their times"
    );
    assert_eq!(late[0], 40.0 + 1.0 / 128.0);
}

#[test]
fn truncated_and_random_damage_never_panic_and_keep_reading() {
    let (flight, map, layout) = setup();
    let (bytes, _) =
        export::export_arinc717(&flight, &map, &layout, WordFormat::Aligned16).unwrap();
    let cut = &bytes[..word_byte(19, 2, 77)];
    let (rec, stats) = read(cut, &map, &layout);
    assert_eq!(stats.subframes_read, 73);
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.message.contains("less than a subframe"))
    );
    // flip one bit in every 97th byte: the reader keeps going
    let mut flipped = bytes.clone();
    for i in (5..flipped.len()).step_by(97) {
        flipped[i] ^= 1 << (i % 8);
    }
    let (rec, stats) = read(&flipped, &map, &layout);
    assert!(stats.subframes_read >= 60, "{stats:?}");
    assert!(rec.channel("nz").unwrap().len() >= 8 * 60);
    // garbage only: an error naming the byte and the sync words expected
    let e = arinc717::import_bytes(
        &[0x55u8; 5000],
        std::path::Path::new("junk.bin"),
        &map,
        &layout,
    )
    .unwrap_err();
    let s = e.to_string();
    assert!(s.contains("junk.bin: byte 0") && s.contains("0x247"), "{s}");
}

/// The decode a batch of subframes at a time (channels whose slots are all
/// plain and whose parameter has no range: every channel of the L410 map
/// but the two-part, table and superframe ones) against the slot-by-slot
/// loop, which every channel takes once its parameter has a range: the
/// same times and values bit for bit and the same warnings, on a file of
/// six copies of the flight (450 subframes, across batches of 64) with a
/// damaged subframe, a sync loss, a bit slip (packed) and a cut at the end.
#[test]
fn batch_decode_gives_the_slot_loops_samples_bit_for_bit_through_damage() {
    let (flight, map, layout) = setup();
    let mut general = layout.clone();
    for p in &mut general.parameters {
        p.range.get_or_insert([f64::MIN, f64::MAX]);
    }
    for format in [WordFormat::Aligned16, WordFormat::Packed12] {
        let (one, _) = export::export_arinc717(&flight, &map, &layout, format).unwrap();
        let mut bytes: Vec<u8> = (0..6).flat_map(|_| one.iter().copied()).collect();
        let sub_bytes = match format {
            WordFormat::Aligned16 => 256,
            WordFormat::Packed12 => 192,
        };
        bytes[70 * sub_bytes] ^= 0x10; // subframe 71's sync word
        let garbage: Vec<u8> = (0..37u8).map(|i| i.wrapping_mul(97) ^ 0x5A).collect();
        bytes.splice(150 * sub_bytes + 9..150 * sub_bytes + 9, garbage);
        if format == WordFormat::Packed12 {
            // drop one bit from subframe 300 on: shift the rest left by one
            let at = 300 * sub_bytes;
            for i in at..bytes.len() - 1 {
                bytes[i] = (bytes[i] >> 1) | (bytes[i + 1] << 7);
            }
        }
        bytes.truncate(bytes.len() - sub_bytes / 2);
        let (block, stats) = read(&bytes, &map, &layout);
        let (slots, _) = read(&bytes, &map, &general);
        assert!(stats.subframes_read > 400, "{format:?} {stats:?}");
        assert!(
            stats.subframes_damaged >= 1 && stats.sync_losses >= 1,
            "{format:?} {stats:?}"
        );
        assert_eq!(block.warnings, slots.warnings, "{format:?}");
        assert_eq!(block.channels.len(), 32);
        for (b, s) in block.channels.iter().zip(&slots.channels) {
            assert!(!b.is_empty(), "{format:?} {}", b.name);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&b.times),
                bits(&s.times),
                "{format:?} {} times",
                b.name
            );
            assert_eq!(
                bits(&b.values),
                bits(&s.values),
                "{format:?} {} values",
                b.name
            );
        }
    }
}
