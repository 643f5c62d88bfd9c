//! Safety grading of a flight (seed 000, sections "Safety palette. Fuzzy
//! flight constraints", "Safety spectra", "Safety Classification Categories"
//! and "Safety Window"; formulas (5)–(7), Figure 2, Tables 1 and 12).
//!
//! The chain is
//!
//! ```text
//! fuzzy constraints C(x) ──► partial spectra Σ_k ──► integral spectrum Σ ──► category I…V
//!   (fuzzy.rs)                 (spectrum.rs, formula (5))                    (category.rs, Table 1)
//!
//! many branches (factor values, category) ──► safety windows W(Φa, Φb)   (window.rs, (6)–(7))
//! ```
//!
//! Why this shape: a situational tree grades thousands of flights, so the
//! grading of one flight is a couple of linear passes over the samples with
//! reusable scratch buffers ([`spectrum::Grader`]), and its result is small
//! (run-length encoded spectra plus one category) so the tree store can keep
//! it for every branch.
//!
//! Events are not resolved here: a constraint file names its start and stop
//! events (`from = "E1"`, `to = "E8"`), and the caller, which knows the event
//! times of the flight, turns them into a validity interval with
//! [`fuzzy::ConstraintSet::resolve`].

pub mod category;
pub mod fuzzy;
pub mod spectrum;
pub mod window;

pub use category::{
    CategoryConfig, Residence, Residences, SafetyCategory, Threshold, categorize, residences,
};
pub use fuzzy::{
    ConstraintSet, FuzzyConstraint, FuzzyError, FuzzyPoints, OutsideValidity, SafetyColor,
    TimedConstraint, load_constraints, parse_constraints,
};
pub use spectrum::{
    GradeError, Grader, Grading, PartialSpectrum, Run, SampledFlight, Series, Spectrum,
    grade_flight,
};
pub use window::{
    BranchGrade, CellGrade, OthersMode, SafetyWindow, WindowCell, WindowError, WindowSpec,
    safety_windows,
};
