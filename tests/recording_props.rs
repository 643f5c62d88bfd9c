//! Property tests of the importers: no input panics any importer, damage is
//! reported rather than fatal, and the encoders invert exactly (CSV) or within
//! half a count (ARINC 717) on arbitrary values.

mod recording_common;
use recording_common as common;

use proptest::prelude::*;
use recon::recording::arinc717::{self, WordFormat};
use recon::recording::cdr::{self, Value};
use recon::recording::ros2msg::MsgSchema;
use recon::recording::{self, Channel, Interpolation, RecorderMap, export};
use std::path::Path;
use std::sync::OnceLock;

fn l410_map() -> &'static RecorderMap {
    static M: OnceLock<RecorderMap> = OnceLock::new();
    M.get_or_init(|| RecorderMap::load(&common::recorder("l410-fdr.toml")).unwrap())
}

fn map717() -> &'static (RecorderMap, arinc717::Layout) {
    static M: OnceLock<(RecorderMap, arinc717::Layout)> = OnceLock::new();
    M.get_or_init(|| {
        let m = RecorderMap::load(&common::recorder("l410-fdr-717.toml")).unwrap();
        let l = arinc717::load_layout(&m).unwrap();
        (m, l)
    })
}

fn mcap_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| std::fs::read(common::case("recorded_ros2.mcap")).unwrap())
}

fn arinc_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let text = common::truth_flight_csv(8);
        let flight = export::read_flight(text.as_bytes(), Path::new("f.csv")).unwrap();
        let (m, l) = map717();
        export::export_arinc717(&flight, m, l, WordFormat::Packed12)
            .unwrap()
            .0
    })
}

fn csv_prefix() -> &'static str {
    static B: OnceLock<String> = OnceLock::new();
    B.get_or_init(|| {
        let t = std::fs::read_to_string(common::case("recorded.csv")).unwrap();
        t.lines().take(40).collect::<Vec<_>>().join("\n")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn csv_never_panics_on_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let _ = recording::csv::import_reader(bytes.as_slice(), Path::new("f.csv"), l410_map());
    }

    #[test]
    fn csv_never_panics_on_mutated_exports(pos in 0usize..4000, junk in "[0-9a-zA-Z,;.:\\- \"\n]{0,20}") {
        let base = csv_prefix();
        let p = pos.min(base.len());
        let p = (0..=p).rev().find(|&i| base.is_char_boundary(i)).unwrap_or(0);
        let text = format!("{}{}{}", &base[..p], junk, &base[p..]);
        if let Ok(rec) = recording::csv::import_reader(text.as_bytes(), Path::new("f.csv"), l410_map()) {
            // whatever was read has increasing times
            for c in &rec.channels {
                prop_assert!(c.times.windows(2).all(|w| w[0] < w[1]), "{}", c.name);
            }
        }
    }

    #[test]
    fn csv_values_read_back_exactly(rows in proptest::collection::vec((proptest::option::of(-1e6f64..1e6), proptest::option::of(0u8..2)), 1..60)) {
        let text = "[recorder]\nname = \"p\"\n[csv]\ntime_column = \"T\"\n\
                    [[channel]]\nsource = \"X\"\nunit = \"m\"\nname = \"x\"\n\
                    [[channel]]\nsource = \"D\"\nunit = \"1\"\nname = \"d\"\nstates = { OFF = 0, ON = 1 }\n";
        let map = RecorderMap::parse(text, Path::new("p.toml")).unwrap();
        let mut csv = String::from("T;X;D\n");
        for (i, (x, d)) in rows.iter().enumerate() {
            csv.push_str(&format!("{};{};{}\n", i, x.map(|v| format!("{v:?}")).unwrap_or_default(),
                d.map(|v| if v == 1 { "ON" } else { "OFF" }).unwrap_or("")));
        }
        let rec = recording::csv::import_reader(csv.as_bytes(), Path::new("p.csv"), &map).unwrap();
        prop_assert!(rec.warnings.is_empty());
        let xs: Vec<f64> = rows.iter().filter_map(|r| r.0).collect();
        prop_assert_eq!(&rec.channel("x").unwrap().values, &xs);
        let ds: Vec<f64> = rows.iter().filter_map(|r| r.1.map(f64::from)).collect();
        prop_assert_eq!(&rec.channel("d").unwrap().values, &ds);
    }

    #[test]
    fn mcap_never_panics_on_arbitrary_or_mutated_bytes(
        cut in 0usize..200_000,
        flips in proptest::collection::vec((0usize..200_000, any::<u8>()), 0..8),
        garbage in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let mut b = mcap_bytes().to_vec();
        for (i, x) in flips {
            let n = b.len();
            b[i % n] ^= x;
        }
        b.truncate(cut.min(b.len()));
        let _ = recording::mcap::import_bytes(&b, Path::new("m.mcap"), l410_map());
        let mut g = recording::mcap::MAGIC.to_vec();
        g.extend(garbage);
        let _ = recording::mcap::import_bytes(&g, Path::new("g.mcap"), l410_map());
    }

    #[test]
    fn arinc_never_panics_on_arbitrary_or_mutated_bytes(
        flips in proptest::collection::vec((0usize..100_000, any::<u8>()), 0..40),
        cut in 0usize..100_000,
        garbage in proptest::collection::vec(any::<u8>(), 0..3000),
    ) {
        let (m, l) = map717();
        let mut b = arinc_bytes().to_vec();
        for (i, x) in flips {
            let n = b.len();
            b[i % n] ^= x;
        }
        b.truncate(cut.min(b.len()));
        let _ = arinc717::import_bytes(&b, Path::new("a.717"), m, l);
        let _ = arinc717::import_bytes(&garbage, Path::new("g.717"), m, l);
    }

    #[test]
    fn arinc_round_trip_of_random_flights_is_within_half_a_count(
        seed in proptest::collection::vec(-1.0f64..1.0, 32),
        slope in proptest::collection::vec(-1.0f64..1.0, 32),
    ) {
        // a random flight of 12 s, each column a line through a random point of its layout range
        let (m, l) = map717();
        let resolved = m.resolve().unwrap();
        let mut csv = String::from("time [s]");
        for rc in &resolved {
            csv.push_str(&format!(",{} [{}]", rc.name, rc.spec.unit));
        }
        csv.push('\n');
        let ranges: Vec<(f64, f64)> = resolved.iter().map(|rc| {
            let p = l.parameters.iter().find(|p| Some(&p.name) == rc.spec.source.as_ref()).unwrap();
            let bits = l.compile().unwrap().into_iter().find(|c| l.parameters[c.index].name == p.name).unwrap().total_bits;
            let (lo, hi) = p.count_range(bits);
            let (a, b) = (p.calibrate(lo), p.calibrate(hi));
            (a.min(b), a.max(b))
        }).collect();
        for k in 0..=48 {
            let t = f64::from(k) * 0.25;
            csv.push_str(&format!("{t}"));
            for (i, (lo, hi)) in ranges.iter().enumerate() {
                let mid = 0.5 * (lo + hi) + 0.4 * (hi - lo) * seed[i];
                let v = (mid + slope[i] * (hi - lo) * 0.008 * t).clamp(*lo, *hi);
                csv.push_str(&format!(",{v:?}"));
            }
            csv.push('\n');
        }
        let flight = export::read_flight(csv.as_bytes(), Path::new("r.csv")).unwrap();
        for format in [WordFormat::Aligned16, WordFormat::Packed12] {
            let (bytes, report) = export::export_arinc717(&flight, m, l, format).unwrap();
            prop_assert!(report.missing.is_empty());
            let (rec, _) = arinc717::import_bytes(&bytes, Path::new("r.717"), m, l).unwrap();
            prop_assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
            for (c, rc) in rec.channels.iter().zip(&resolved) {
                let col = flight.column(&c.name).unwrap();
                let mut src = Channel::new(&c.name, "", None, col.unit);
                src.interpolation = c.interpolation;
                src.times = flight.times.clone();
                src.values = col.values.clone();
                let res = rc.from_si(c.resolution_si.unwrap()) - rc.from_si(0.0);
                for (&t, &v) in c.times.iter().zip(&c.values) {
                    let want = src.value_at(t.clamp(0.0, 12.0)).unwrap();
                    let mut d = rc.from_si(v) - rc.from_si(want);
                    if c.interpolation == Interpolation::Angle {
                        d = (d + 180.0).rem_euclid(360.0) - 180.0;
                    }
                    prop_assert!(d.abs() <= 0.5 * res.abs() * (1.0 + 1e-6) + 1e-9, "{} {:?}: {} > {}", c.name, format, d, res);
                }
            }
        }
    }

    #[test]
    fn cdr_decoder_never_panics_and_inverts_the_encoder(
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
        x in any::<f64>(), n in any::<i32>(), s in "[a-z]{0,12}", seq in proptest::collection::vec(any::<i16>(), 0..10),
        little in any::<bool>(),
    ) {
        let schema = MsgSchema::parse("t/M", "builtin_interfaces/Time stamp\nfloat64 x\nint32 n\nstring s\nint16[] seq\nuint8[2] pair\n").unwrap();
        let _ = cdr::decode(&schema, &bytes);
        let v = Value::Struct(vec![
            Value::Struct(vec![Value::Int(i64::from(n)), Value::UInt(7)]),
            Value::Float(x),
            Value::Int(i64::from(n)),
            Value::Str(s),
            Value::Array(seq.iter().map(|&k| Value::Int(i64::from(k))).collect()),
            Value::Array(vec![Value::UInt(1), Value::UInt(2)]),
        ]);
        let enc = cdr::encode(&schema, &v, little).unwrap();
        let dec = cdr::decode(&schema, &enc).unwrap();
        // NaN != NaN: compare the bits of x, the rest directly
        if let (Value::Struct(a), Value::Struct(b)) = (&dec, &v) {
            prop_assert_eq!(a[1].as_f64().map(f64::to_bits), b[1].as_f64().map(f64::to_bits));
            prop_assert_eq!(&a[2..], &b[2..]);
            prop_assert_eq!(&a[0], &b[0]);
        }
    }

    #[test]
    fn ros2msg_parser_never_panics(text in "[a-z0-9_/\\[\\]<=#= \n]{0,200}") {
        let _ = MsgSchema::parse("p/T", &text);
    }

    #[test]
    fn interpolation_stays_between_neighbours_and_hits_samples(
        vals in proptest::collection::vec(-1e3f64..1e3, 2..30),
        f in 0.0f64..1.0,
    ) {
        let mut c = Channel::new("x", "x", None, recon::units::unit("m").unwrap());
        c.times = (0..vals.len()).map(|i| i as f64 * 0.5).collect();
        c.values = vals.clone();
        for (i, &v) in vals.iter().enumerate() {
            prop_assert_eq!(c.value_at(i as f64 * 0.5), Some(v));
        }
        for i in 0..vals.len() - 1 {
            let y = c.value_at((i as f64 + f) * 0.5).unwrap();
            let (lo, hi) = (vals[i].min(vals[i + 1]), vals[i].max(vals[i + 1]));
            prop_assert!(y >= lo - 1e-9 && y <= hi + 1e-9);
        }
    }
}
