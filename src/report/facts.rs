//! What the report reads back from the files the other steps wrote: the fit
//! report (`fit.json`, written by `recon fit`, read as the
//! [`crate::fit::FitReport`] it was written from; JSON `null`, how serde_json
//! writes NaN, reads back as NaN) and the tree summary (`summary.json`,
//! written by `recon tree`; only the fields the report shows are read).

use serde::Deserialize;
use std::path::{Path, PathBuf};

/// summary.json of `recon tree`, as far as the report needs it.
#[derive(Debug, Clone, Deserialize)]
pub struct ForestFacts {
    pub tool: String,
    pub forest: PathBuf,
    pub store: PathBuf,
    pub skipped: Vec<(String, String)>,
    pub flown: usize,
    pub wall_s: f64,
    pub simulated_s: f64,
}

/// Why a results file could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FactsError {
    pub path: String,
    pub message: String,
}

/// Reads a JSON results file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, FactsError> {
    let err = |message: String| FactsError {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| err(format!("line {}: {e}", e.line())))
}
