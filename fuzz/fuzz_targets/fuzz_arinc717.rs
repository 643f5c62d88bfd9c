//! The ARINC 717 reader on arbitrary bytes, with the L410 demo layout.
#![no_main]

use libfuzzer_sys::fuzz_target;
use recon::recording::RecorderMap;
use recon::recording::arinc717::{self, Layout};
use std::path::Path;
use std::sync::OnceLock;

fn setup() -> &'static (RecorderMap, Layout) {
    static M: OnceLock<(RecorderMap, Layout)> = OnceLock::new();
    M.get_or_init(|| {
        let map = RecorderMap::parse(
            include_str!("../../recorders/l410-fdr-717.toml"),
            Path::new("recorders/l410-fdr-717.toml"),
        )
        .expect("the shipped map loads");
        let layout = Layout::parse(
            include_str!("../../recorders/l410-717.toml"),
            Path::new("recorders/l410-717.toml"),
        )
        .expect("the shipped layout loads");
        (map, layout)
    })
}

fuzz_target!(|data: &[u8]| {
    let (map, layout) = setup();
    let _ = arinc717::import_bytes(data, Path::new("fuzz.717"), map, layout);
});
