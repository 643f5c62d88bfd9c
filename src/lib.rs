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

/// Writes to standard output like `print!`, but a reader that has gone (`recon … |
/// head`, a closed pipe) is not a failure: the job goes on and writes its files.
/// Another write error is reported on standard error, once per write.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = write!(std::io::stdout().lock(), $($arg)*)
            && e.kind() != std::io::ErrorKind::BrokenPipe
        {
            eprintln!("warning: standard output: {e}");
        }
    }};
}

/// [`say!`] with a newline, like `println!`.
#[macro_export]
macro_rules! sayln {
    () => {
        $crate::say!("\n")
    };
    ($($arg:tt)*) => {
        $crate::say!("{}\n", format_args!($($arg)*))
    };
}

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
