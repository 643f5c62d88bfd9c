//! Flight situation scenarios (seed 001, "FLIGHT SCENARIO DATA SYSTEM"): the
//! case file that names everything a run needs, and the scheduled controls
//! that drive the model. Events, processes and the silicon pilot extend it.

pub mod case;
pub mod criterion;
pub mod event;
pub mod executor;
pub mod graph;
pub mod process;
pub mod schedule;

pub use case::Case;
pub use graph::Scenario;
