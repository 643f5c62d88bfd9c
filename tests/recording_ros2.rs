//! ROS 2 CDR decoding against an MCAP written by the Python `mcap` +
//! `mcap-ros2-support` packages (tests/fixtures/ros2_nested.mcap, made by
//! tests/fixtures/make_ros2_nested.py): nested types, fixed / bounded /
//! unbounded arrays, strings, std_msgs/Header stamps, int16/int64/float32/bool.
//! Reference: the formulas in the generator script.

use recon::recording::{self, Position, RecorderMap};
use std::path::Path;

fn fixture(f: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(f)
}

#[test]
fn nested_cdr_fields_decode_to_the_generator_values() {
    let map = RecorderMap::load(&fixture("ros2_nested.toml")).unwrap();
    let rec = recording::import(&fixture("ros2_nested.mcap"), &map).unwrap();
    let ch = |n: &str| rec.channel(n).unwrap();
    let all: Vec<f64> = (0..50).map(|i| f64::from(i) * 0.25).collect();
    // header stamps (4 Hz from 0), not log times (epoch 1000 s + 3 ms)
    for n in ["pos_x", "pos_z", "gain", "counter", "mode", "valid", "big"] {
        assert_eq!(ch(n).times, all, "{n}");
    }
    for i in 0..50usize {
        let x = i as f64;
        assert_eq!(ch("pos_x").values[i], x * 0.5);
        assert_eq!(ch("pos_z").values[i], (x / 10.0).sin());
        assert_eq!(ch("gain").values[i], f64::from((0.1 * x) as f32));
        assert_eq!(ch("counter").values[i], -7.0 * x);
        assert_eq!(ch("mode").values[i], (i % 3) as f64);
        assert_eq!(ch("valid").values[i], if i % 3 == 0 { 1.0 } else { 0.0 });
        assert_eq!(ch("big").values[i], -(2f64.powi(40)) + x);
    }
    // wheels[1] exists when i % 4 >= 2; flags[1] when i % 5 >= 2
    let w = ch("wheel_1_speed");
    let expect: Vec<(f64, f64)> = (0..50)
        .filter(|i| i % 4 >= 2)
        .map(|i| (f64::from(i) * 0.25, 10.0 * f64::from(i) + 1.0))
        .collect();
    assert_eq!(w.times, expect.iter().map(|e| e.0).collect::<Vec<_>>());
    assert_eq!(w.values, expect.iter().map(|e| e.1).collect::<Vec<_>>());
    let f = ch("flag_1");
    assert_eq!(f.len(), (0..50).filter(|i| i % 5 >= 2).count());
    assert!(f.values.iter().all(|&v| v == 1.0));
    // absent elements are one warning per channel, at the first such message
    assert_eq!(rec.warnings.len(), 2, "{:?}", rec.warnings);
    assert!(
        rec.warnings[0].message.contains("'wheels[1].speed'")
            && rec.warnings[0].message.contains("26 messages")
    );
    assert!(
        matches!(
            rec.warnings[0].at,
            Position::Record {
                log_time_ns: Some(1_000_003_000_000),
                ..
            }
        ),
        "{:?}",
        rec.warnings[0]
    );
}

#[test]
fn log_time_is_the_default_time() {
    let text = std::fs::read_to_string(fixture("ros2_nested.toml")).unwrap();
    let text = text.replace("time = \"header_stamp\"", "time = \"log_time\"");
    let map = RecorderMap::parse(&text, &fixture("ros2_nested.toml")).unwrap();
    let rec = recording::import(&fixture("ros2_nested.mcap"), &map).unwrap();
    let t = &rec.channel("pos_x").unwrap().times;
    assert_eq!(t[0], 1000.003);
    assert_eq!(
        t[49],
        (1_000_000_000_000u64 + 49 * 250_000_000 + 3_000_000) as f64 / 1e9
    );
}
