//! Reports (seed 001 "Model based flight accident analysis process", steps
//! 8–15; seed 000 Figures 3 and 8–16): the plots and the HTML report people
//! put in an investigation file.
//!
//! - [`figure`]: fonts (embedded DejaVu, no system font libraries), colours,
//!   and writing one figure as PNG and SVG;
//! - [`comparison`]: recorded versus simulated per compared channel, residual
//!   panel below, event markers (step 8);
//! - [`facts`]: what the report reads back from the files `fit` and `tree`
//!   wrote (fit.json, summary.json);
//! - [`wind`]: the identified wind with ±1σ bands against the kinematic
//!   estimate (step 7);
//! - [`spectra`]: the safety spectra of one flight (Figure 3), families of
//!   integral spectra of a tree (Figures 9–15), safety windows (Figure 16)
//!   (steps 11–13);
//! - [`track`]: the decimated flight path a tree keeps of every branch, the
//!   plan and profile projections of a tree (Figure 8), energy height and its
//!   rate (step 10);
//! - [`chain`]: the chain of events, the scenario graph with the recognised
//!   times, as SVG (step 9; seed 000 Figures 1, 4–7);
//! - [`html`]: the self-contained HTML report (step 15);
//! - [`cli`]: `recon report`, and the report written at the end of `recon
//!   fit` and `recon tree`.

pub mod chain;
pub mod cli;
pub mod comparison;
pub mod facts;
pub mod figure;
pub mod html;
pub mod spectra;
pub mod track;
pub mod wind;

pub use cli::{ReportArgs, report_after_fit, report_after_tree, run_report};
pub use comparison::{EventMark, comparison_plots};
pub use figure::{PlotError, PlotSet};
pub use track::Track;
