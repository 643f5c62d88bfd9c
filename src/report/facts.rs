//! What the report reads back from the files the other steps wrote: the fit
//! report (`fit.json`, written by `recon fit`, see [`crate::fit::FitReport`])
//! and the tree summary (`summary.json`, written by `recon tree`). Only the
//! fields the report shows are read; JSON `null` (how serde_json writes NaN,
//! e.g. a σ that could not be computed) reads back as NaN.

use serde::{Deserialize, Deserializer};
use std::path::{Path, PathBuf};

fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nans_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|x| x.unwrap_or(f64::NAN))
        .collect())
}

/// One compared channel of the fit.
#[derive(Debug, Clone, Deserialize)]
pub struct ChannelFacts {
    pub channel: String,
    pub unit: String,
    pub samples: usize,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_before: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_after: f64,
}

/// One identified tuning parameter.
#[derive(Debug, Clone, Deserialize)]
pub struct IdentifiedFacts {
    pub name: String,
    pub unit: String,
    #[serde(deserialize_with = "nan_if_null")]
    pub value: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma: f64,
    pub at_bound: bool,
}

/// One identified wind node with ±1σ (NED, m/s).
#[derive(Debug, Clone, Deserialize)]
pub struct WindNodeFacts {
    pub time_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub north_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub east_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub down_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_north_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_east_m_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub sigma_down_m_s: f64,
}

/// The kinematic (wind-triangle) estimate, NaN where not observable.
#[derive(Debug, Clone, Deserialize)]
pub struct KinematicFacts {
    pub times_s: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub north: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub east: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub down: Vec<f64>,
    pub horizontal: bool,
    pub method: String,
}

/// fit.json, as far as the report shows it.
#[derive(Debug, Clone, Deserialize)]
pub struct FitFacts {
    pub tool: String,
    pub case: String,
    pub recording: String,
    pub window_s: [f64; 2],
    pub solver: String,
    pub termination: String,
    pub iterations: u64,
    #[serde(deserialize_with = "nans_if_null")]
    pub cost_history: Vec<f64>,
    pub wall_time_s: f64,
    pub parameters: usize,
    pub residuals: usize,
    pub jacobian_rank: usize,
    pub diagnostics: Vec<String>,
    pub channels: Vec<ChannelFacts>,
    pub tuning: Vec<IdentifiedFacts>,
    pub wind_nodes: Vec<WindNodeFacts>,
    pub kinematic_wind: KinematicFacts,
}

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
