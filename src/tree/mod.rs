//! Situational trees and forests (seed 000, sections "Operational factors",
//! "Operational hypotheses", "Situational tree as knowledge base",
//! "Experiment statistics"; formulas (3)–(4), Tables 9–11 and 13–15).
//!
//! ```text
//! forest.toml ──► Forest { TreePlan: factors Φ (sweeps), hypothesis Γ (× and +), rules, windows }
//!                   │ bind to the baseline case S (element.attribute checked)
//!                   ▼
//!               TreeRun ──grow (rayon)──► BranchRecord per branch ──► Store (SQLite, one txn each)
//!                                                                        │
//!                   summary: counts per category, hazards/precursors, safety windows ◄┘
//! ```
//!
//! - [`factor`]: factors and their sweeps, and the setters that apply a value to a case;
//! - [`hypothesis`]: formula (3), enumeration of combinations, growth rules;
//! - [`forest`]: the forest file and the planned trees;
//! - [`grow`]: flying and grading branches in parallel;
//! - [`share`]: flying once the prefixes branches fly alike;
//! - [`store`]: the SQLite forest store;
//! - [`summary`]: per-tree summaries (Tables 14–15 style) and safety windows;
//! - [`cli`]: `recon tree`.

#[cfg(feature = "playback")]
pub mod cli;
pub mod factor;
pub mod forest;
pub mod grow;
pub mod hypothesis;
pub mod share;
pub mod store;
pub mod summary;

#[cfg(feature = "playback")]
pub use cli::{TreeArgs, run_tree};
pub use factor::{Sweep, Target};
pub use forest::{Branch, FactorPlan, Forest, TreePlan};
pub use grow::{BranchRecord, BranchStatus, FactorValue, Grown, Metrics, TreeRun, grow};
pub use hypothesis::{Formula, FormulaError, Hypothesis, Rule};
pub use store::{Store, StoreError};
pub use summary::{Combination, TreeSummary, summarize};
