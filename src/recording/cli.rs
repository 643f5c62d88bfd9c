//! `recon import` and `recon export`: argument structs (clap derive) and the
//! functions `main` calls. Each returns the process exit code: 0 all good,
//! 1 the run found a problem in the input but finished (damaged frames, bad
//! rows — listed as warnings), 2 bad input (the file or map could not be
//! read at all; the error is printed to stderr with its file and position).

use super::{Format, ImportError, RecorderMap, Recording, export};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `recon import`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    about = "Read a flight recording (FDR CSV export, MCAP log or ARINC 717 raw frames) and show what is in it",
    long_about = "Read a flight recording with a recorder definition (channel map, and for ARINC 717 \
                  a frame layout) and print a summary table: channel, unit, rate, samples, time span, \
                  gaps and min/max, followed by the warnings (damaged frames, bad rows, truncated \
                  chunks, each with its position in the file). With --out, also write a normalized \
                  CSV (`time [s],<variable> [<unit>],…`, display units) that other tools open.\n\n\
                  Exit code: 0 clean, 1 read with warnings, 2 could not be read."
)]
pub struct ImportArgs {
    /// The recording: .csv, .mcap, or raw ARINC 717 frames (format detected from the content).
    pub file: PathBuf,
    /// The recorder definition (channel map TOML in recorders/).
    #[arg(long, short = 'r', value_name = "MAP")]
    pub recorder: PathBuf,
    /// Write the normalized CSV here.
    #[arg(long, short = 'o', value_name = "CSV")]
    pub out: Option<PathBuf>,
    /// Resample the normalized CSV onto a common grid at this rate (Hz), interpolating
    /// each channel (linear, shortest arc for angles, hold for discretes). Default: one
    /// row per recorded instant, a cell filled only where its channel has a sample.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Force the format instead of detecting it.
    #[arg(long, value_enum)]
    pub format: Option<FormatArg>,
    /// Print at most this many warnings (all are counted).
    #[arg(long, default_value_t = 50, value_name = "N")]
    pub max_warnings: usize,
}

/// `--format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    Csv,
    Mcap,
    Arinc717,
}

impl From<FormatArg> for Format {
    fn from(f: FormatArg) -> Format {
        match f {
            FormatArg::Csv => Format::Csv,
            FormatArg::Mcap => Format::Mcap,
            FormatArg::Arinc717 => Format::Arinc717,
        }
    }
}

/// Arguments of `recon export`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    about = "Encode a simulated flight as ARINC 717 raw frames (to make test recordings)",
    long_about = "Encode a flight written by `recon simulate` (CSV with header \
                  `time [s],<variable> [<unit>],…`, one row per sample) as ARINC 717 raw frames, \
                  using a channel map whose [arinc717] layout gives words per second, sync words, \
                  superframe counter and each parameter's words, bits, format and calibration. \
                  Each parameter takes the value of its mapped variable, interpolated linearly at \
                  the instant of its word, quantised to the parameter's resolution. \
                  `recon import` of the result recovers every parameter within its resolution.\n\n\
                  Exit code: 0 written, 1 written but some mapped variables were missing from the \
                  input (those words hold 0), 2 bad input."
)]
pub struct ExportArgs {
    /// The simulated flight (CSV from `recon simulate`, or a normalized CSV from `recon import --out`).
    pub file: PathBuf,
    /// The recorder definition: a channel map with an [arinc717] layout.
    #[arg(long, short = 'r', value_name = "MAP")]
    pub recorder: PathBuf,
    /// The raw frame file to write.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub out: PathBuf,
    /// Word packing: `aligned16` (one word per 16-bit little-endian unit) or `packed12`
    /// (a continuous 12-bit bitstream, two words in three bytes).
    #[arg(long, value_enum, default_value_t = WordFormatArg::Aligned16)]
    pub word_format: WordFormatArg,
    /// Sensor errors to add before quantising (a TOML file: seed, then per channel
    /// `noise` 1σ and `bias` with units), to make a twin-experiment recording.
    #[arg(long, value_name = "SENSORS")]
    pub sensors: Option<PathBuf>,
}

/// `--word-format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WordFormatArg {
    Aligned16,
    Packed12,
}

/// Prints the summary table of a recording.
pub fn print_summary<W: Write>(out: &mut W, rec: &Recording) -> std::io::Result<()> {
    writeln!(
        out,
        "{} ({}): {} channels{}",
        rec.source.display(),
        rec.format,
        rec.channels.len(),
        rec.span()
            .map(|(a, b)| format!(", {a:.3} s to {b:.3} s"))
            .unwrap_or_default()
    )?;
    let rows: Vec<[String; 9]> = rec
        .summary()
        .into_iter()
        .map(|s| {
            [
                s.name,
                s.var.map(|v| v.name().to_string()).unwrap_or("-".into()),
                s.unit,
                s.rate_hz.map(|r| format!("{r:.3}")).unwrap_or("-".into()),
                s.samples.to_string(),
                s.span_s
                    .map(|(a, b)| format!("{a:.3}..{b:.3}"))
                    .unwrap_or("-".into()),
                s.gaps.to_string(),
                s.min_max.map(|(a, _)| fmt_g(a)).unwrap_or("-".into()),
                s.min_max.map(|(_, b)| fmt_g(b)).unwrap_or("-".into()),
            ]
        })
        .collect();
    let head = [
        "channel", "variable", "unit", "rate_hz", "samples", "span_s", "gaps", "min", "max",
    ];
    let mut width: Vec<usize> = head.iter().map(|h| h.len()).collect();
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: Vec<&str>| -> String {
        cells
            .iter()
            .zip(&width)
            .enumerate()
            .map(|(i, (c, w))| {
                if i < 3 {
                    format!("{c:<w$}")
                } else {
                    format!("{c:>w$}")
                }
            })
            .collect::<Vec<_>>()
            .join("  ")
            .trim_end()
            .to_string()
    };
    writeln!(out, "{}", line(head.to_vec()))?;
    for r in &rows {
        writeln!(out, "{}", line(r.iter().map(String::as_str).collect()))?;
    }
    Ok(())
}

/// A number with seven significant digits, trailing zeros trimmed (the summary table's format).
pub fn fmt_g(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e7) {
        format!("{v:.4e}")
    } else {
        // seven significant digits (lat/lon keep 1e-5 deg), trailing zeros trimmed
        let mag = if v == 0.0 {
            0
        } else {
            v.abs().log10().floor() as i32
        };
        let decimals = (6 - mag).clamp(0, 9) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// Upper bound on the rows of a resampled normalized CSV.
const MAX_GRID_ROWS: f64 = 1.0e8;

fn report_error(e: &ImportError) -> u8 {
    eprintln!("error: {e}");
    2
}

/// `recon import`.
pub fn run_import(args: &ImportArgs) -> anyhow::Result<u8> {
    let map = match RecorderMap::load(&args.recorder) {
        Ok(m) => m,
        Err(e) => return Ok(report_error(&e)),
    };
    let result = match args.format {
        Some(f) => super::import_as(&args.file, &map, f.into()),
        None => super::import(&args.file, &map),
    };
    let rec = match result {
        Ok(r) => r,
        Err(e) => return Ok(report_error(&e)),
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    print_summary(&mut out, &rec)?;
    if !rec.warnings.is_empty() {
        writeln!(out, "\n{} warnings:", rec.warnings.len())?;
        for w in rec.warnings.iter().take(args.max_warnings) {
            writeln!(out, "  {w}")?;
        }
        if rec.warnings.len() > args.max_warnings {
            writeln!(
                out,
                "  … {} more (--max-warnings)",
                rec.warnings.len() - args.max_warnings
            )?;
        }
    }
    if let Some(path) = &args.out {
        let grid = match args.rate {
            Some(r)
                if r > 0.0
                    && r.is_finite()
                    && rec.span().is_none_or(|(a, b)| (b - a) * r < MAX_GRID_ROWS) =>
            {
                Some(rec.grid(r))
            }
            Some(r) => {
                eprintln!(
                    "error: --rate must be a positive number of Hz giving fewer than {MAX_GRID_ROWS} rows, found {r}"
                );
                return Ok(2);
            }
            None => None,
        };
        let file = std::fs::File::create(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot create: {e}", path.display()))?;
        rec.write_normalized_csv(file, grid.as_deref())
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
        writeln!(out, "\nwrote {}", path.display())?;
    }
    Ok(if rec.warnings.is_empty() { 0 } else { 1 })
}

/// `recon export`.
pub fn run_export(args: &ExportArgs) -> anyhow::Result<u8> {
    let map = match RecorderMap::load(&args.recorder) {
        Ok(m) => m,
        Err(e) => return Ok(report_error(&e)),
    };
    let word_format = match args.word_format {
        WordFormatArg::Aligned16 => super::arinc717::WordFormat::Aligned16,
        WordFormatArg::Packed12 => super::arinc717::WordFormat::Packed12,
    };
    let flight = match export::read_flight_csv(&args.file) {
        Ok(f) => f,
        Err(e) => return Ok(report_error(&e)),
    };
    let sensors = match &args.sensors {
        None => super::sensors::SensorModel::default(),
        Some(path) => {
            let channels = match map.resolve() {
                Ok(c) => c,
                Err(e) => return Ok(report_error(&e)),
            };
            match super::sensors::SensorModel::load(path, &channels) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(2);
                }
            }
        }
    };
    let report = match export::export_arinc717_file(&flight, &map, word_format, &sensors, &args.out)
    {
        Ok(r) => r,
        Err(e) => return Ok(report_error(&e)),
    };
    crate::sayln!(
        "wrote {}: {} frames ({} subframes, {} bytes), {} parameters",
        args.out.display(),
        report.frames,
        report.subframes,
        report.bytes,
        report.parameters
    );
    for m in &report.missing {
        crate::sayln!("  warning: {m}");
    }
    Ok(if report.missing.is_empty() { 0 } else { 1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser, Subcommand};

    /// The way `main` wires the commands.
    #[derive(Parser)]
    struct Cli {
        #[command(subcommand)]
        command: Command,
    }

    #[derive(Subcommand)]
    enum Command {
        Import(ImportArgs),
        Export(ExportArgs),
    }

    #[test]
    fn args_parse_as_subcommands_with_help() {
        let cli = Cli::try_parse_from([
            "recon",
            "import",
            "rec.csv",
            "--recorder",
            "m.toml",
            "--out",
            "n.csv",
            "--rate",
            "8",
        ])
        .unwrap();
        let Command::Import(a) = cli.command else {
            panic!("not import")
        };
        assert_eq!(a.file, PathBuf::from("rec.csv"));
        assert_eq!(a.rate, Some(8.0));
        let cli = Cli::try_parse_from([
            "recon",
            "export",
            "f.csv",
            "-r",
            "m.toml",
            "-o",
            "x.717",
            "--word-format",
            "packed12",
        ])
        .unwrap();
        let Command::Export(e) = cli.command else {
            panic!("not export")
        };
        assert_eq!(e.word_format, WordFormatArg::Packed12);
        let mut cmd = Cli::command();
        let help = cmd
            .find_subcommand_mut("import")
            .unwrap()
            .render_long_help()
            .to_string();
        assert!(
            help.contains("--recorder") && help.contains("Exit code"),
            "{help}"
        );
        assert!(
            Cli::try_parse_from(["recon", "import", "x.csv"]).is_err(),
            "--recorder is required"
        );
    }

    #[test]
    fn numbers_in_the_table_keep_seven_digits() {
        assert_eq!(fmt_g(4_445.205_23), "4445.205");
        assert_eq!(fmt_g(45.741_45), "45.74145");
        assert_eq!(fmt_g(0.0), "0");
        assert_eq!(fmt_g(1860.0), "1860");
        assert_eq!(fmt_g(-0.006), "-0.006");
    }
}
