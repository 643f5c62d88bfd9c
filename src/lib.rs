#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
//! `recon`: reconstruct flight accidents from flight-recorder logs and explore
//! the "what-if" neighborhood around them.
//!
//! The method comes from two papers (see `README.md`): seed 001 defines the
//! scenario data system (variables, events, processes, the silicon pilot) and
//! the analysis process; seed 000 defines situational trees, fuzzy constraints,
//! safety spectra, categories and windows. Each module implements one concept
//! and says which seed section it follows.

pub mod aircraft;
pub mod dynamics;
pub mod files;
pub mod fit;
pub mod pilot;
#[cfg(feature = "playback")]
pub mod playback;
pub mod recording;
pub mod report;
pub mod safety;
pub mod scenario;
pub mod simulate;
pub mod tree;
pub mod units;
pub mod vars;
