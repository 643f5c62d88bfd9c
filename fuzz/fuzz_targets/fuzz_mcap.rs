//! The MCAP importer on arbitrary bytes (after the magic), with the L410 map.
#![no_main]

use libfuzzer_sys::fuzz_target;
use recon::recording::{RecorderMap, mcap};
use std::path::Path;
use std::sync::OnceLock;

fn map() -> &'static RecorderMap {
    static M: OnceLock<RecorderMap> = OnceLock::new();
    M.get_or_init(|| {
        RecorderMap::parse(
            include_str!("../../recorders/l410-fdr.toml"),
            Path::new("recorders/l410-fdr.toml"),
        )
        .expect("the shipped map loads")
    })
}

fuzz_target!(|data: &[u8]| {
    // seeds are whole MCAP files; inputs without the magic get it prepended
    if data.starts_with(mcap::MAGIC) {
        let _ = mcap::import_bytes(data, Path::new("fuzz.mcap"), map());
    } else {
        let mut b = mcap::MAGIC.to_vec();
        b.extend_from_slice(data);
        let _ = mcap::import_bytes(&b, Path::new("fuzz.mcap"), map());
    }
});
