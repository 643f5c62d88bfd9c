//! ros2msg schema parsing and CDR decoding: the first byte picks a split,
//! the text before it is a schema, the bytes after it a message; the
//! message is also decoded with a fixed schema using every field kind.
#![no_main]

use libfuzzer_sys::fuzz_target;
use recon::recording::{cdr, ros2msg::MsgSchema};
use std::sync::OnceLock;

const FIXED: &str = "std_msgs/Header header\nfloat64[3] v\nInner[] items\nstring<=8 tag\nuint8[<=4] raw\nwstring w\nbool b\nint64 i\n\
================================================================================\n\
MSG: p/Inner\nstring name\nfloat32 x\nint16[2] pair\n";

fn fixed() -> &'static MsgSchema {
    static S: OnceLock<MsgSchema> = OnceLock::new();
    S.get_or_init(|| MsgSchema::parse("p/msg/Outer", FIXED).expect("fixed schema parses"))
}

fuzz_target!(|data: &[u8]| {
    let _ = cdr::decode(fixed(), data);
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
