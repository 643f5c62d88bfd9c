//! ros2msg schema parsing and CDR decoding: the first byte picks a split,
//! the text before it is a schema, the bytes after it a message; the
//! message is also decoded with a fixed schema using every field kind, both
//! whole and through a `cdr::Selector` of some of its paths: the two must
//! agree (the same values, or the same error at the same byte), else the
//! target panics and libFuzzer keeps the input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use recon::recording::{
    cdr,
    ros2msg::{MsgSchema, Step},
};
use std::sync::OnceLock;

const FIXED: &str = "std_msgs/Header header\nfloat64[3] v\nInner[] items\nstring<=8 tag\nuint8[<=4] raw\nwstring w\nbool b\nint64 i\n\
================================================================================\n\
MSG: p/Inner\nstring name\nfloat32 x\nint16[2] pair\n";

fn fixed() -> &'static MsgSchema {
    static S: OnceLock<MsgSchema> = OnceLock::new();
    S.get_or_init(|| MsgSchema::parse("p/msg/Outer", FIXED).expect("fixed schema parses"))
}

const PATHS: [&str; 8] = [
    "header.stamp",
    "header.frame_id",
    "v[2]",
    "items[1].x",
    "items[0]",
    "raw[3]",
    "b",
    "i",
];

fn selected() -> &'static (Vec<Vec<Step>>, cdr::Selector) {
    static S: OnceLock<(Vec<Vec<Step>>, cdr::Selector)> = OnceLock::new();
    S.get_or_init(|| {
        let steps: Vec<Vec<Step>> = PATHS
            .iter()
            .map(|p| fixed().compile_path(p).expect("fixed path compiles"))
            .collect();
        let sel = cdr::Selector::new(fixed(), &steps);
        (steps, sel)
    })
}

fuzz_target!(|data: &[u8]| {
    let whole = cdr::decode(fixed(), data);
    let (steps, sel) = selected();
    let mut out = vec![None; steps.len()];
    match (&whole, sel.decode(data, &mut out)) {
        (Ok(v), Ok(())) => {
            for (k, path) in steps.iter().enumerate() {
                // compared as text: NaN equals NaN there, as it should here
                assert_eq!(
                    format!("{:?}", out[k].as_ref()),
                    format!("{:?}", v.get(path)),
                    "{}",
                    PATHS[k]
                );
            }
        }
        (Err(a), Err(b)) => assert_eq!(a, &b),
        (a, b) => panic!("whole decode {a:?}, selector {b:?}"),
    }
    if let Some((&k, rest)) = data.split_first() {
        let split = (k as usize).min(rest.len());
        let (text, msg) = rest.split_at(split);
        if let Ok(s) = MsgSchema::parse("p/msg/T", &String::from_utf8_lossy(text)) {
            for f in ["a", "a.b", "a[0]", "a[1].b"] {
                let _ = s.compile_path(f);
            }
            let _ = cdr::decode(&s, msg);
        }
    }
});
