#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]
//! The `recon` command line. Each subcommand reads plain files and writes
//! plain files, so any stage can be rerun alone. Exit codes: 0 ok, 1 the run
//! found a problem (e.g. the simulation diverged), 2 bad input or usage.

use anyhow::Context;
use clap::{Parser, Subcommand};
use recon::aircraft::Aircraft;
use recon::scenario::Case;
use recon::simulate::{self, RunStatus};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

const EXIT_PROBLEM: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

#[derive(Parser)]
#[command(
    name = "recon",
    version,
    about = "Reconstruct flight accidents from flight-recorder logs and explore their what-if neighborhood",
    long_about = "recon flies a 6-DOF nonlinear model of an aircraft defined as data (cases/aircraft/*.toml), \
driven by a case file (cases/<name>/case.toml) that gives the initial condition, wind, runway and the \
scheduled controls, or by a scenario of events and processes flown by a silicon pilot. `recon import` reads \
flight recordings, `recon fit` reconstructs a recorded flight (wind and model corrections by inverse dynamics), \
`recon tree` grows and grades the what-if neighborhood. Quantities in files carry their unit (\"100 kt\", \
\"1500 ft\", \"-8 deg\").\n\n\
Exit codes: 0 ok; 1 the run found a problem (e.g. the simulation diverged); 2 bad input or usage."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Fly a case as written and record the flight (CSV) and a summary (JSON).
    ///
    /// Writes <out>/flight.csv (one column per variable, header `name [unit]`) and
    /// <out>/summary.json (status, real-time factor, initial trim, ranges of every variable).
    Simulate {
        /// The case file, e.g. cases/commuter-approach/case.toml
        case: PathBuf,
        /// Output folder (default: reports/<case name>/)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the case's duration, s
        #[arg(long)]
        duration: Option<f64>,
        /// Override the output rate, Hz
        #[arg(long)]
        rate: Option<f64>,
        /// Override the integration step, s (e.g. 0.001 for a reference run)
        #[arg(long)]
        dt: Option<f64>,
        /// Override the integration method: ab2 (the default: second-order
        /// Adams–Bashforth, one model evaluation a step clear of the runway, Heun's
        /// step near it), heun (second order, two evaluations) or rk4 (four)
        #[arg(long, value_enum)]
        integrator: Option<recon::dynamics::Integrator>,
    },
    /// Read a flight recording (FDR CSV export, MCAP log, ARINC 717 raw frames) through a recorder map.
    ///
    /// Prints a summary table (channel, unit, rate, samples, span, gaps, min/max) and the
    /// warnings about damaged parts; with --out, writes a normalized CSV other tools open.
    Import(recon::recording::cli::ImportArgs),
    /// Encode a simulated flight (flight.csv from `recon simulate`) as a recording.
    Export(recon::recording::cli::ExportArgs),
    /// Reconstruct a flight: identify the wind and tune the model so that simulated traces match the recording.
    ///
    /// The case's [recording] names the file, recorder map and window; [fit] names the recorded
    /// controls that drive the model, the compared channels with their accuracy σ, the wind
    /// nodes and the tuning parameters with bounds. Writes <out>/fit.json (cost history,
    /// termination, RMS per channel before and after, identified values with ±1σ, correlation),
    /// traces.csv (recorded and simulated) and s0.toml (the reconstructed scenario).
    Fit {
        /// The case file with [recording] and [fit] sections
        case: PathBuf,
        /// Output folder (default: reports/<case name>/)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not write the HTML report at the end (see `recon report`)
        #[arg(long)]
        no_report: bool,
    },
    /// Write the HTML report and plots of a case's results (after `recon fit` or `recon tree`).
    ///
    /// Reads reports/<case>/ (fit.json, traces.csv, s0.toml; summary.json and the forest
    /// store) and writes report.html with plots/ next to it, organised along seed 001's
    /// analysis steps. Exit code 2 with the step to run first when there are no results.
    Report(recon::report::ReportArgs),
    /// Validate case and aircraft files without running them.
    ///
    /// Each file is loaded and checked (units, ranges, tables, physical validity);
    /// a case is also trimmed at its initial condition. Errors name the file, line, column and key.
    Check {
        /// Case files (case.toml) or aircraft files (cases/aircraft/*.toml)
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Grow the situational trees of a forest file (seed 000) into an SQLite store.
    ///
    /// Writes the store (default reports/<forest>/forest.sqlite) and summary.json/summary.txt:
    /// counts per safety category, hazards and precursors, safety windows.
    Tree(recon::tree::TreeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<u8> {
    match cli.command {
        Command::Simulate {
            case,
            out,
            duration,
            rate,
            dt,
            integrator,
        } => simulate_cmd(&case, out, duration, rate, dt, integrator),
        Command::Check { files } => check_cmd(&files),
        Command::Fit {
            case,
            out,
            no_report,
        } => fit_cmd(&case, out, no_report),
        Command::Report(args) => recon::report::run_report(&args),
        Command::Import(args) => recon::recording::cli::run_import(&args),
        Command::Export(args) => recon::recording::cli::run_export(&args),
        Command::Tree(args) => recon::tree::run_tree(&args),
    }
}

fn simulate_cmd(
    path: &Path,
    out: Option<PathBuf>,
    duration: Option<f64>,
    rate: Option<f64>,
    dt: Option<f64>,
    integrator: Option<recon::dynamics::Integrator>,
) -> anyhow::Result<u8> {
    let mut case = Case::load(path)?;
    if let Some(dt) = dt {
        anyhow::ensure!(
            dt > 0.0 && dt <= 0.05,
            "--dt must be in (0, 0.05] s (the case check's range)"
        );
        case.dt_s = dt;
        case.output_rate_hz = case.output_rate_hz.min(1.0 / dt);
    }
    if let Some(i) = integrator {
        case.integrator = i;
    }
    if let Some(d) = duration {
        anyhow::ensure!(d.is_finite() && d > 0.0, "--duration must be positive");
        case.duration_s = d;
    }
    if let Some(r) = rate {
        anyhow::ensure!(
            r > 0.0 && r <= 1.0 / case.dt_s,
            "--rate must be in (0, {}] Hz",
            1.0 / case.dt_s
        );
        case.output_rate_hz = r;
    }
    let (flight, summary, log) =
        simulate::run(&case).with_context(|| format!("{}", path.display()))?;
    let dir = out.unwrap_or_else(|| PathBuf::from("reports").join(&case.name));
    simulate::write_outputs(&dir, &flight, &summary, &log)
        .with_context(|| format!("writing {}", dir.display()))?;
    let rrd = dir.join(format!("{}.rrd", case.name));
    recon::playback::write_simulation(&rrd, &case, &flight, &log)?;
    recon::sayln!(
        "{}: {:.1} s simulated in {:.3} s wall ({:.0}x real time), {} samples -> {}",
        case.name,
        summary.simulated_s,
        summary.wall_time_s,
        summary.real_time_factor,
        flight.rows.len(),
        dir.display()
    );
    recon::sayln!("  playback: rerun {}", rrd.display());
    for r in &log.events {
        recon::sayln!("  {:>8.2} s  {:<5} {}", r.time_s, r.event, r.name);
    }
    match &summary.status {
        RunStatus::Completed => Ok(0),
        RunStatus::Stopped { event, time_s } => {
            recon::sayln!("stopped at {event} ({time_s:.2} s)");
            Ok(0)
        }
        RunStatus::TimeLimit {
            time_s,
            waiting_for,
        } => {
            eprintln!(
                "the scenario did not complete: its stop event {waiting_for} was not recognised by the time limit ({time_s:.1} s)"
            );
            Ok(EXIT_PROBLEM)
        }
        RunStatus::Diverged { reason, .. } => {
            eprintln!("the run diverged: {reason}");
            Ok(EXIT_PROBLEM)
        }
    }
}

fn fit_cmd(path: &Path, out: Option<PathBuf>, no_report: bool) -> anyhow::Result<u8> {
    let case = Case::load(path)?;
    let outcome = recon::fit::run(path, &case)?;
    let dir = out.unwrap_or_else(|| PathBuf::from("reports").join(&case.name));
    let s0 = recon::fit::write(&dir, path, &outcome)
        .with_context(|| format!("writing {}", dir.display()))?;
    let rrd = dir.join(format!("{}.rrd", case.name));
    recon::playback::write_fit(&rrd, &case, &outcome)?;
    let r = &outcome.report;
    recon::sayln!(
        "{}: {} unknowns, {} residuals, {} iterations ({}), {:.1} s",
        case.name,
        r.parameters,
        r.residuals,
        r.iterations,
        r.termination,
        r.wall_time_s
    );
    if let Some(f) = &r.first_stage {
        recon::sayln!(
            "  first stage: {}, {} iterations ({}): remainder {:.2} -> {:.2} m/s RMS",
            f.solver,
            f.iterations,
            f.termination,
            f.rms_before_m_s,
            f.rms_after_m_s
        );
    }
    recon::sayln!(
        "  {:<18} {:>8} {:>12} {:>12}",
        "channel",
        "sigma",
        "rms before",
        "rms after"
    );
    for c in &r.channels {
        recon::sayln!(
            "  {:<18} {:>8.3} {:>12.3} {:>12.3}  {}",
            c.channel,
            c.sigma,
            c.rms_before,
            c.rms_after,
            c.unit
        );
    }
    for t in &r.tuning {
        recon::sayln!("  {} = {:.5} ± {:.5} {}", t.name, t.value, t.sigma, t.unit);
    }
    for d in &r.diagnostics {
        recon::sayln!("  note: {d}");
    }
    recon::sayln!(
        "-> {} (fit.json, traces.csv, {})",
        dir.display(),
        s0.display()
    );
    recon::sayln!("  playback: rerun {}", rrd.display());
    if !no_report {
        recon::report::report_after_fit(path, &dir)?;
    }
    Ok(if r.diagnostics.iter().any(|d| d.contains("diverged")) {
        EXIT_PROBLEM
    } else {
        0
    })
}

fn check_cmd(files: &[PathBuf]) -> anyhow::Result<u8> {
    let mut failed = 0;
    for f in files {
        match check_one(f) {
            Ok(msg) => recon::sayln!("ok  {}: {msg}", f.display()),
            Err(e) => {
                failed += 1;
                eprintln!("bad {e:#}");
            }
        }
    }
    Ok(if failed == 0 { 0 } else { EXIT_BAD_INPUT })
}

fn check_one(path: &Path) -> anyhow::Result<String> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let value: toml::Table = toml::from_str(&text).map_err(|e| {
        let (l, c) = e
            .span()
            .map(|s| recon::files::line_col(&text, s.start))
            .unwrap_or((0, 0));
        anyhow::anyhow!("{}:{l}:{c}: {}", path.display(), e.message().trim())
    })?;
    if value.contains_key("aircraft") && !value.contains_key("case") {
        let a = Aircraft::load(path)?;
        return Ok(format!(
            "aircraft '{}': {} engines, {} struts",
            a.name,
            a.engines.len(),
            a.gear.len()
        ));
    }
    let case = Case::load(path)?;
    let model = simulate::model_of(&case);
    let (_, _, init) =
        simulate::initial_state(&case, &model).with_context(|| format!("{}", path.display()))?;
    Ok(format!(
        "case '{}' on '{}': initial {} (alpha {:.2} deg, elevator {:.2} deg, throttle {:?} %)",
        case.name,
        case.aircraft.name,
        init.mode,
        init.alpha_deg,
        init.elevator_deg,
        init.throttle_pct
            .iter()
            .map(|x| (x * 10.0).round() / 10.0)
            .collect::<Vec<_>>()
    ))
}
