//! The CSV importer on arbitrary bytes, with the L410 channel map.
#![no_main]

use libfuzzer_sys::fuzz_target;
use recon::recording::{RecorderMap, csv};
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
    let _ = csv::import_reader(data, Path::new("fuzz.csv"), map());
});
