//! Flight recordings: importers for FDR CSV exports, MCAP logs and ARINC 717
//! raw frames, and the [`Recording`] they all produce.
//!
//! Seed 001 reconstructs an accident from "flight recorder data" turned into
//! H-type processes (time histories) of the scenario. This module is the
//! boundary where those data enter `recon`: whatever the format, an importer
//! yields one [`Recording`] — channels in SI units named by the vocabulary
//! ([`crate::vars::Var`]) — plus the [`Warning`]s collected on the way
//! (damaged frames, bad rows, truncated chunks). Damage is never fatal unless
//! nothing can be read: the rest of the file is still imported and the
//! warnings say where the damage was (row/column, byte offset, frame and
//! subframe). What the file means is data, not code: a [`RecorderMap`]
//! (`recorders/*.toml`) maps source fields to variables, and an ARINC 717
//! [`arinc717::Layout`] describes raw frames.
//!
//! Entry points: [`import`] (format detected) or an [`Importer`]
//! ([`csv::CsvImporter`], [`mcap::McapImporter`], [`arinc717::Arinc717Importer`]);
//! [`export::export_arinc717`] writes raw frames from a simulated flight;
//! [`cli`] holds `recon import` / `recon export`.

pub mod arinc717;
pub mod cdr;
pub mod channel_map;
pub mod cli;
pub mod csv;
pub mod csv_records;
pub mod export;
pub mod json_fields;
pub mod mcap;
#[allow(clippy::module_inception)]
pub mod recording;
pub mod ros2msg;
pub mod sensors;
pub mod window;

pub use channel_map::{RecorderMap, ResolvedChannel};
pub use recording::{
    Channel, ChannelSummary, Format, Gap, HistoryTable, Interpolation, Position, Recording,
    Warning, Warnings,
};

use std::path::{Path, PathBuf};

/// Why an import (or export) could not be done at all.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    #[error("{}: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A channel map or frame layout that is not valid.
    #[error("{}{}: {message}", file.display(), at_suffix(at))]
    Map {
        file: PathBuf,
        at: Position,
        message: String,
    },
    /// The recording itself cannot be read (the message says what was expected).
    #[error("{}{}: {message}", file.display(), at_suffix(at))]
    Format {
        file: PathBuf,
        at: Position,
        message: String,
    },
    /// The file is not of the format the importer reads (fast refusal).
    #[error("{}: not a {format} file: {reason}", file.display())]
    Incompatible {
        file: PathBuf,
        format: Format,
        reason: String,
    },
}

fn at_suffix(at: &Position) -> String {
    match at {
        Position::File => String::new(),
        p => format!(": {p}"),
    }
}

impl ImportError {
    pub(crate) fn format(file: &Path, at: Position, message: impl Into<String>) -> ImportError {
        ImportError::Format {
            file: file.to_path_buf(),
            at,
            message: message.into(),
        }
    }
    pub(crate) fn io(file: &Path, source: std::io::Error) -> ImportError {
        ImportError::Io {
            file: file.to_path_buf(),
            source,
        }
    }
}

/// One importer per format (rerun's `Importer` idea): it says quickly when a
/// file is not its format, and otherwise reads it into a [`Recording`].
pub trait Importer {
    fn format(&self) -> Format;
    /// Whether the first bytes of the file look like this format.
    fn probe(&self, head: &[u8]) -> bool;
    fn import(&self, path: &Path, map: &RecorderMap) -> Result<Recording, ImportError>;
}

/// Reads the first bytes of a file (for format detection).
fn read_head(path: &Path, n: usize) -> Result<Vec<u8>, ImportError> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| ImportError::io(path, e))?;
    let mut buf = vec![0u8; n];
    let mut len = 0;
    while len < n {
        let k = f
            .read(&mut buf[len..])
            .map_err(|e| ImportError::io(path, e))?;
        if k == 0 {
            break;
        }
        len += k;
    }
    buf.truncate(len);
    Ok(buf)
}

/// Detects the format of `path`: MCAP by its magic; ARINC 717 when the map
/// has an `[arinc717]` section and the file is not text; CSV otherwise.
pub fn detect_format(path: &Path, map: &RecorderMap) -> Result<Format, ImportError> {
    let head = read_head(path, 4096)?;
    if mcap::McapImporter.probe(&head) {
        return Ok(Format::Mcap);
    }
    let text_like = csv::CsvImporter.probe(&head);
    if map.arinc717.is_some() && (!text_like || map.csv.is_none()) {
        return Ok(Format::Arinc717);
    }
    if text_like && map.csv.is_some() {
        return Ok(Format::Csv);
    }
    Err(ImportError::Incompatible {
        file: path.to_path_buf(),
        format: if text_like {
            Format::Csv
        } else {
            Format::Arinc717
        },
        reason: format!(
            "the file is {}, but the map {} has no {} section",
            if text_like {
                "text"
            } else {
                "binary (not MCAP)"
            },
            map.path.display(),
            if text_like { "[csv]" } else { "[arinc717]" }
        ),
    })
}

/// Imports `path` with `map`, detecting the format.
pub fn import(path: &Path, map: &RecorderMap) -> Result<Recording, ImportError> {
    import_as(path, map, detect_format(path, map)?)
}

/// Imports `path` as the given format.
pub fn import_as(path: &Path, map: &RecorderMap, format: Format) -> Result<Recording, ImportError> {
    match format {
        Format::Csv => csv::CsvImporter.import(path, map),
        Format::Mcap => mcap::McapImporter.import(path, map),
        Format::Arinc717 => arinc717::Arinc717Importer.import(path, map),
    }
}
