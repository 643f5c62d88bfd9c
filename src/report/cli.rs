//! `recon report <reports/<case>/ | case.toml | forest.toml>`: the HTML
//! report of whatever the earlier steps left in a report folder, organised
//! along seed 001's analysis process (steps 1–3 source data, 2 work
//! hypotheses, 7–8 reconstruction, 9 chain of events, 10–13 neighbourhood
//! tree, provenance). `recon fit` and `recon tree` run it at their end
//! unless `--no-report`.
//!
//! It reads only files the runs wrote — fit.json, traces.csv and s0.toml of
//! `recon fit`; summary.json and the forest store of `recon tree` — plus the
//! input files they name (the case, its recording and recorder map, the
//! forest and its constraints). What it must fly again is cheap: S0 once
//! for its event times, and each tree's baseline once for its spectra and
//! its path (the branches' paths are in the store). A section without data
//! says which command produces it.
//!
//! Exit codes: 0 written; 2 bad input, or a folder with no results (the
//! message says which step to run first).

use super::chain::chain_svg;
use super::comparison::{EventMark, comparison_plots, read_traces};
use super::facts::{ForestFacts, read_json};
use super::figure::{PlotSet, category_code, write_figure};
use super::html::{Page, num};
use super::spectra::{FamilyBar, FlightSpectra, SpectrumFamily, WindowFigure, sort_family};
use super::track::{EnergyFigure, Track, TreeFlight, TreeProjection};
use super::wind::WindFigure;
use crate::fit::FitReport;
use crate::recording::cli::fmt_g;
use crate::safety::{CategoryConfig, SafetyCategory, load_constraints};
use crate::scenario::Case;
use crate::tree::{Branch, BranchRecord, Combination, Forest, Store, TreePlan, TreeRun, summarize};
use anyhow::Context;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const EXIT_BAD_INPUT: u8 = 2;

/// Arguments of `recon report`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReportArgs {
    /// A report folder (reports/<case>/), or the case file or forest file whose
    /// results are in reports/<name>/
    pub target: PathBuf,
}

/// The inputs a report is built from.
#[derive(Debug, Clone, Default)]
pub struct ReportInputs {
    /// The report folder.
    pub dir: PathBuf,
    /// The fit case (from the command, or the header of s0.toml).
    pub case: Option<PathBuf>,
    /// The forest file and its store (from the command, or summary.json).
    pub forest: Option<PathBuf>,
    pub store: Option<PathBuf>,
    /// The command line that asked for the report.
    pub command_line: String,
}

/// What a report run wrote.
#[derive(Debug, Clone, Default)]
pub struct ReportOutcome {
    pub html: PathBuf,
    /// Figure files written (PNG and SVG).
    pub files: Vec<PathBuf>,
    /// Plots not drawn and sections without data, as said in the report.
    pub notes: Vec<String>,
}

/// The command line of this process, for the provenance section.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// `recon report`; returns the exit code.
pub fn run_report(args: &ReportArgs) -> anyhow::Result<u8> {
    let target = &args.target;
    let mut inputs = ReportInputs {
        command_line: command_line(),
        ..ReportInputs::default()
    };
    let mut first_step = String::from(
        "run `recon fit CASE.toml` (reconstruction) or `recon tree FOREST.toml` (situational trees) first",
    );
    if target.is_dir() {
        inputs.dir = target.clone();
    } else if target.is_file() {
        let text = std::fs::read_to_string(target)
            .with_context(|| format!("{}: cannot read", target.display()))?;
        let table: toml::Table = match toml::from_str(&text) {
            Ok(t) => t,
            Err(e) => {
                eprintln!(
                    "error: {}: not a case, forest or report folder: {}",
                    target.display(),
                    e.message().trim()
                );
                return Ok(EXIT_BAD_INPUT);
            }
        };
        if table.contains_key("trees") {
            let forest = match Forest::load(target) {
                Ok(f) => f,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(EXIT_BAD_INPUT);
                }
            };
            inputs.dir = PathBuf::from("reports").join(&forest.name);
            inputs.forest = Some(target.clone());
            first_step = format!("run `recon tree {}` first", target.display());
        } else {
            let case = match Case::load(target) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(EXIT_BAD_INPUT);
                }
            };
            inputs.dir = PathBuf::from("reports").join(&case.name);
            inputs.case = Some(target.clone());
            first_step = if table.contains_key("fit") {
                format!("run `recon fit {}` first", target.display())
            } else {
                format!(
                    "this case has no [fit] section; run `recon fit` on a case with [recording] and [fit], or `recon tree` on a forest that uses {}, first",
                    target.display()
                )
            };
        }
    } else {
        eprintln!(
            "error: {}: no such report folder, case file or forest file",
            target.display()
        );
        return Ok(EXIT_BAD_INPUT);
    }
    let has_fit = inputs.dir.join("fit.json").is_file();
    let has_tree = inputs.dir.join("summary.json").is_file();
    if !has_fit && !has_tree {
        eprintln!(
            "error: {} holds no results (no fit.json from `recon fit`, no summary.json from `recon tree`): {first_step}",
            inputs.dir.display()
        );
        return Ok(EXIT_BAD_INPUT);
    }
    let outcome = build_report(&inputs)?;
    print_outcome(&outcome);
    Ok(0)
}

fn print_outcome(outcome: &ReportOutcome) {
    for n in &outcome.notes {
        crate::sayln!("  report note: {n}");
    }
    crate::sayln!(
        "report -> {} ({} figure files)",
        outcome.html.display(),
        outcome.files.len()
    );
}

/// The report at the end of `recon fit`.
pub fn report_after_fit(case: &Path, dir: &Path) -> anyhow::Result<ReportOutcome> {
    let outcome = build_report(&ReportInputs {
        dir: dir.to_path_buf(),
        case: Some(case.to_path_buf()),
        command_line: command_line(),
        ..ReportInputs::default()
    })?;
    print_outcome(&outcome);
    Ok(outcome)
}

/// The report at the end of `recon tree`.
pub fn report_after_tree(forest: &Path, store: &Path, dir: &Path) -> anyhow::Result<ReportOutcome> {
    let outcome = build_report(&ReportInputs {
        dir: dir.to_path_buf(),
        forest: Some(forest.to_path_buf()),
        store: Some(store.to_path_buf()),
        command_line: command_line(),
        ..ReportInputs::default()
    })?;
    print_outcome(&outcome);
    Ok(outcome)
}

/// The case file S0 was made from, as `recon fit` wrote it in s0.toml's header.
fn case_from_s0(s0: &Path) -> Option<PathBuf> {
    let text = std::fs::read_to_string(s0).ok()?;
    let first = text.lines().next()?;
    let path = first.split("`recon fit` from ").nth(1)?;
    Some(PathBuf::from(path.trim()))
}

/// A file's SHA-256 in hex, or why not.
fn sha256_hex(path: &Path) -> String {
    match std::fs::read(path) {
        Ok(bytes) => {
            let digest = Sha256::digest(&bytes);
            digest.iter().map(|b| format!("{b:02x}")).collect()
        }
        Err(e) => format!("(cannot read: {e})"),
    }
}

/// A path relative to the report folder for links (figures live below it).
fn rel(dir: &Path, path: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .to_string_lossy()
        .replace('\\', "/")
}

/// The files the report was built from, with their role.
struct Provenance {
    inputs: Vec<(String, PathBuf)>,
}

impl Provenance {
    fn add(&mut self, role: &str, path: &Path) {
        if !self.inputs.iter().any(|(_, p)| p == path) {
            self.inputs.push((role.to_string(), path.to_path_buf()));
        }
    }
}

/// Builds the report in `inputs.dir`: figures under plots/, report.html.
pub fn build_report(inputs: &ReportInputs) -> anyhow::Result<ReportOutcome> {
    let dir = &inputs.dir;
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)
        .with_context(|| format!("cannot create {}", plots.display()))?;
    let mut out = ReportOutcome {
        html: dir.join("report.html"),
        ..ReportOutcome::default()
    };
    let mut prov = Provenance { inputs: Vec::new() };
    let mut page = Page::default();

    // ---- what the runs left ----
    let fit_path = dir.join("fit.json");
    let fit: Option<FitReport> = if fit_path.is_file() {
        prov.add("fit report (recon fit)", &fit_path);
        Some(read_json(&fit_path)?)
    } else {
        None
    };
    let s0_path = dir.join("s0.toml");
    let case_path = inputs
        .case
        .clone()
        .or_else(|| fit.as_ref().and_then(|_| case_from_s0(&s0_path)));
    let summary_path = dir.join("summary.json");
    let forest_facts: Option<ForestFacts> = if summary_path.is_file() {
        prov.add("tree summary (recon tree)", &summary_path);
        Some(read_json(&summary_path)?)
    } else {
        None
    };
    let forest_path = inputs
        .forest
        .clone()
        .or_else(|| forest_facts.as_ref().map(|f| f.forest.clone()));
    let store_path = inputs
        .store
        .clone()
        .or_else(|| forest_facts.as_ref().map(|f| f.store.clone()));
    let case = match &case_path {
        Some(p) if p.is_file() => {
            prov.add("case", p);
            let case = Case::load(p)?;
            prov.add("aircraft", &case.aircraft_path);
            Some(case)
        }
        _ => None,
    };
    let forest = match &forest_path {
        Some(p) if forest_facts.is_some() || inputs.forest.is_some() => {
            prov.add("forest", p);
            Some(Forest::load(p)?)
        }
        _ => None,
    };
    let title = match (&case, &forest) {
        (Some(c), _) => format!("recon report: {}", c.name),
        (None, Some(f)) => format!("recon report: {}", f.name),
        (None, None) => format!("recon report: {}", dir.display()),
    };

    // ---- 1. source data ----
    page.section("source", "1. Source data (seed 001 steps 1 and 3)");
    source_section(
        &mut page,
        case_path.as_deref(),
        &mut prov,
        &forest,
        &mut out,
    );

    // ---- 2. work hypotheses ----
    page.section("hypotheses", "2. Work hypotheses (step 2)");
    if let (Some(c), Some(p)) = (&case, &case_path) {
        page.para(&format!(
            "Case {} on aircraft {} ({}).",
            c.name,
            c.aircraft.name,
            c.aircraft_path.display()
        ));
        if !c.description.is_empty() {
            page.para(&c.description);
        }
        if let Ok(text) = std::fs::read_to_string(p) {
            page.heading(&format!("The case file {}", p.display()));
            page.pre(&text);
        }
    }
    if let Some(f) = &forest {
        page.heading(&format!("Forest {}: {}", f.name, f.description));
        let rows: Vec<Vec<String>> = f
            .trees
            .iter()
            .map(|t| {
                vec![
                    t.id.clone(),
                    t.name.clone(),
                    t.hypothesis_text.clone(),
                    t.factors
                        .iter()
                        .map(factor_text)
                        .collect::<Vec<_>>()
                        .join("; "),
                    t.branch_count().to_string(),
                ]
            })
            .collect();
        page.table(
            &["tree", "name", "hypothesis Γ", "factors Φ (sweeps)", "N(F)"],
            &rows,
        );
    }
    if case.is_none() && forest.is_none() {
        let note = "neither the case nor the forest file could be found; run `recon report CASE.toml` or `recon report FOREST.toml` to name it".to_string();
        page.missing(&note);
        out.notes.push(note);
    }

    // ---- 3. reconstruction ----
    page.section("reconstruction", "3. Reconstruction (steps 7 and 8)");
    let mut s0_events: Vec<(String, Option<f64>)> = Vec::new();
    let mut s0_case: Option<Case> = None;
    if let Some(fit) = &fit {
        if s0_path.is_file() {
            prov.add("reconstructed scenario S0 (recon fit)", &s0_path);
            match Case::load(&s0_path) {
                Ok(c) => {
                    if !c.scenario.is_empty() {
                        match crate::simulate::run(&c) {
                            Ok((_, summary, _)) => s0_events = summary.event_times.clone(),
                            Err(e) => out
                                .notes
                                .push(format!("S0 could not be flown for its event times: {e}")),
                        }
                    }
                    s0_case = Some(c);
                }
                Err(e) => out.notes.push(format!("s0.toml does not load: {e}")),
            }
        }
        reconstruction_section(&mut page, fit, dir, &plots, &s0_events, &mut out, &mut prov)?;
    } else {
        let note = match &case_path {
            Some(p) => format!("no reconstruction in this folder: run `recon fit {}`", p.display()),
            None => "no reconstruction in this folder: run `recon fit CASE.toml` on a case with [recording] and [fit] sections".to_string(),
        };
        page.missing(&note);
        out.notes.push(note);
    }

    // ---- 4. chain of events ----
    page.section("chain", "4. Chain of events (step 9)");
    let mut chains = 0;
    if let Some(c) = &s0_case {
        if c.scenario.events.is_empty() {
            let note = "the reconstructed scenario S0 defines no events, so there is no chain of events to draw; add [[scenario.events]] and processes to the case and run `recon fit` again".to_string();
            page.missing(&note);
            out.notes.push(note);
        } else {
            let (svg, summary) = chain_svg(
                &c.scenario,
                &s0_events,
                &format!("{}: chain of events of S0", c.name),
            );
            let path = plots.join("chain-s0.svg");
            std::fs::write(&path, svg)
                .with_context(|| format!("cannot write {}", path.display()))?;
            out.files.push(path.clone());
            page.figure(&rel(dir, &path), &chain_caption("S0", &summary));
            chains += 1;
        }
    }

    // ---- 5. neighbourhood tree ----
    let mut tree_page = Page::default();
    if let (Some(forest), Some(store_path)) = (&forest, &store_path) {
        if store_path.is_file() {
            prov.add("forest store (recon tree)", store_path);
            let store = Store::open(store_path)?;
            tree_sections(
                forest,
                &store,
                dir,
                &plots,
                &mut page,
                &mut tree_page,
                &mut out,
                &mut prov,
                &mut chains,
            )?;
        } else {
            let note = format!(
                "the forest store {} does not exist: run `recon tree {}`",
                store_path.display(),
                forest.path.display()
            );
            tree_page.missing(&note);
            out.notes.push(note);
        }
    } else {
        let note = "no situational tree in this folder: run `recon tree FOREST.toml` (a forest file whose trees start from the reconstructed S0 or any scenario)".to_string();
        tree_page.missing(&note);
        out.notes.push(note);
    }
    if chains == 0 && s0_case.is_none() {
        let note = "no scenario to draw: run `recon fit` (S0) or `recon tree` (the trees' baseline scenarios)".to_string();
        page.missing(&note);
        out.notes.push(note);
    }
    page.section("tree", "5. Neighbourhood tree (steps 10 to 13)");
    page.append(tree_page);

    // ---- 6. provenance ----
    page.section("provenance", "6. Provenance");
    page.para(&format!("Written by recon {}.", env!("CARGO_PKG_VERSION")));
    page.para(&format!("Command line: {}", inputs.command_line));
    if let Some(f) = &fit {
        page.para(&format!("Fit report written by {}.", f.tool));
    }
    if let Some(f) = &forest_facts {
        page.para(&format!(
            "Tree summary written by {}: {} branches flown in {:.1} s wall ({:.2} h of flight).",
            f.tool,
            f.flown,
            f.wall_s,
            f.simulated_s / 3600.0
        ));
    }
    let rows: Vec<Vec<String>> = prov
        .inputs
        .iter()
        .map(|(role, p)| vec![role.clone(), p.display().to_string(), sha256_hex(p)])
        .collect();
    page.table(&["input", "file", "SHA-256"], &rows);
    page.write(&out.html, &title)
        .with_context(|| format!("cannot write {}", out.html.display()))?;
    Ok(out)
}

fn factor_text(f: &crate::tree::FactorPlan) -> String {
    let values: Vec<String> = f
        .sweep
        .values_si
        .iter()
        .map(|v| format!("{}", (f.sweep.display(*v) * 1e6).round() / 1e6))
        .collect();
    format!(
        "{} {} = {}.{} ∈ {{{}}} {}",
        f.id,
        f.symbol,
        f.element,
        f.attribute,
        values.join(", "),
        f.sweep.unit
    )
}

fn chain_caption(what: &str, s: &super::chain::ChainSummary) -> String {
    let recognised: Vec<String> = s
        .order
        .iter()
        .filter_map(|(id, t)| t.map(|t| format!("{id} {t:.2} s")))
        .collect();
    let missed: Vec<&str> = s
        .order
        .iter()
        .filter(|(_, t)| t.is_none())
        .map(|(id, _)| id.as_str())
        .collect();
    format!(
        "Chain of events of {what}: {} events, {} processes, {} if-event links. Recognised: {}.{}",
        s.order.len(),
        s.processes,
        s.if_links,
        if recognised.is_empty() {
            "none".to_string()
        } else {
            recognised.join(", ")
        },
        if missed.is_empty() {
            String::new()
        } else {
            format!(" Not recognised: {}.", missed.join(", "))
        }
    )
}

fn source_section(
    page: &mut Page,
    case_path: Option<&Path>,
    prov: &mut Provenance,
    forest: &Option<Forest>,
    out: &mut ReportOutcome,
) {
    let recording = case_path.and_then(|p| {
        let text = std::fs::read_to_string(p).ok()?;
        let table: toml::Table = toml::from_str(&text).ok()?;
        let rec = table.get("recording")?.as_table()?;
        let dir = p.parent().unwrap_or(Path::new("."));
        Some((
            dir.join(rec.get("file")?.as_str()?),
            dir.join(rec.get("recorder")?.as_str()?),
        ))
    });
    let Some((file, recorder)) = recording else {
        let note = match forest {
            Some(f) => format!(
                "no recording: the trees of forest {} start from scenarios, not from a flight record; run `recon fit CASE.toml` on a case with a [recording] section for a source-data summary",
                f.name
            ),
            None => {
                "no recording named: run `recon fit CASE.toml` on a case with a [recording] section"
                    .to_string()
            }
        };
        page.missing(&note);
        out.notes.push(note);
        return;
    };
    prov.add("recording", &file);
    prov.add("recorder map", &recorder);
    let rec = crate::recording::RecorderMap::load(&recorder)
        .map_err(|e| e.to_string())
        .and_then(|m| crate::recording::import(&file, &m).map_err(|e| e.to_string()));
    match rec {
        Ok(rec) => {
            page.para(&format!(
                "{} ({}), read through the recorder map {}: {} channels{}.",
                rec.source.display(),
                rec.format,
                recorder.display(),
                rec.channels.len(),
                rec.span()
                    .map(|(a, b)| format!(", {a:.3} s to {b:.3} s"))
                    .unwrap_or_default()
            ));
            let rows: Vec<Vec<String>> = rec
                .summary()
                .into_iter()
                .map(|s| {
                    vec![
                        s.name,
                        s.var.map_or("-".into(), |v| v.name().to_string()),
                        s.unit,
                        s.rate_hz.map_or("-".into(), |r| format!("{r:.3}")),
                        s.samples.to_string(),
                        s.span_s
                            .map_or("-".into(), |(a, b)| format!("{a:.3} … {b:.3}")),
                        s.gaps.to_string(),
                        s.min_max.map_or("-".into(), |(a, _)| fmt_g(a)),
                        s.min_max.map_or("-".into(), |(_, b)| fmt_g(b)),
                    ]
                })
                .collect();
            page.table(
                &[
                    "channel",
                    "variable",
                    "unit",
                    "rate [Hz]",
                    "samples",
                    "span [s]",
                    "gaps",
                    "min",
                    "max",
                ],
                &rows,
            );
            if rec.warnings.is_empty() {
                page.para("The importer reported no warnings.");
            } else {
                page.heading(&format!("{} import warnings", rec.warnings.len()));
                let shown: Vec<String> = rec
                    .warnings
                    .iter()
                    .take(100)
                    .map(|w| w.to_string())
                    .collect();
                page.list(&shown);
                if rec.warnings.len() > 100 {
                    page.para(&format!(
                        "… {} more (recon import shows them all).",
                        rec.warnings.len() - 100
                    ));
                }
            }
        }
        Err(e) => {
            let note = format!("the recording could not be read again: {e}");
            page.missing(&note);
            out.notes.push(note);
        }
    }
}

fn reconstruction_section(
    page: &mut Page,
    fit: &FitReport,
    dir: &Path,
    plots: &Path,
    s0_events: &[(String, Option<f64>)],
    out: &mut ReportOutcome,
    prov: &mut Provenance,
) -> anyhow::Result<()> {
    let first = fit.cost_history.first().copied().unwrap_or(f64::NAN);
    let last = fit.cost_history.last().copied().unwrap_or(f64::NAN);
    page.table(
        &["quantity", "value"],
        &[
            vec!["solver".to_string(), fit.solver.clone()],
            vec!["termination".into(), fit.termination.clone()],
            vec!["iterations".into(), fit.iterations.to_string()],
            vec!["unknowns".into(), fit.parameters.to_string()],
            vec!["residuals".into(), fit.residuals.to_string()],
            vec!["rank of the Jacobian".into(), fit.jacobian_rank.to_string()],
            vec![
                "cost first → last".into(),
                format!("{} → {}", num(first, 3), num(last, 3)),
            ],
            vec!["wall time [s]".into(), num(fit.wall_time_s, 2)],
            vec![
                "window [s]".into(),
                format!("{} … {}", num(fit.window_s[0], 2), num(fit.window_s[1], 2)),
            ],
            vec!["recording".into(), fit.recording.clone()],
        ],
    );
    page.heading("Compared channels: RMS of recorded minus simulated");
    let rows: Vec<Vec<String>> = fit
        .channels
        .iter()
        .map(|c| {
            vec![
                c.channel.clone(),
                c.unit.clone(),
                c.samples.to_string(),
                num(c.sigma, 4),
                num(c.rms_before, 4),
                num(c.rms_after, 4),
            ]
        })
        .collect();
    page.table(
        &[
            "channel",
            "unit",
            "samples",
            "σ (accuracy)",
            "RMS before",
            "RMS after",
        ],
        &rows,
    );
    page.heading("Identified parameters (±1σ from the Jacobian)");
    if fit.tuning.is_empty() {
        page.para("The case declares no tuning parameters.");
    } else {
        let rows: Vec<Vec<String>> = fit
            .tuning
            .iter()
            .map(|t| {
                vec![
                    t.name.clone(),
                    num(t.value, 6),
                    num(t.sigma, 6),
                    t.unit.clone(),
                    if t.at_bound { "yes" } else { "no" }.to_string(),
                ]
            })
            .collect();
        page.table(&["parameter", "value", "σ", "unit", "at a bound"], &rows);
    }
    if !fit.diagnostics.is_empty() {
        page.heading("Diagnostics");
        page.list(&fit.diagnostics);
    }
    page.heading("Identified wind");
    let wind = WindFigure { fit };
    if wind.has_data() {
        let (files, _) = write_figure(&wind, plots, "wind")?;
        page.figure(
            &rel(dir, &files[0]),
            &format!(
                "Identified wind at {} nodes (±1σ band) against the kinematic estimate ({}).",
                fit.wind_nodes.len(),
                fit.kinematic_wind.method
            ),
        );
        out.files.extend(files);
    } else {
        let note =
            "no wind plot: fit.json has neither identified wind nodes nor a kinematic estimate"
                .to_string();
        page.missing(&note);
        out.notes.push(note);
    }
    page.heading("Recorded versus simulated");
    let traces_path = dir.join("traces.csv");
    if !traces_path.is_file() {
        let note = "no traces.csv: run `recon fit` again to write the traces".to_string();
        page.missing(&note);
        out.notes.push(note);
        return Ok(());
    }
    prov.add("traces (recon fit)", &traces_path);
    let traces = read_traces(&traces_path)?;
    let marks: Vec<EventMark> = s0_events
        .iter()
        .filter_map(|(id, t)| t.map(|t| (id, t)))
        .map(|(id, t)| EventMark {
            time_s: t,
            label: id.clone(),
        })
        .collect();
    if marks.is_empty() {
        page.para("No event markers: the reconstructed flight S0 recognised no events.");
    } else {
        page.para(&format!(
            "Vertical lines mark the events S0 recognised: {}.",
            marks
                .iter()
                .map(|m| format!("{} at {:.2} s", m.label, m.time_s))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let set: PlotSet = comparison_plots(&traces, &marks, plots, &fit.case)?;
    for f in set
        .files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let channel = f
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        page.figure(
            &rel(dir, f),
            &format!("{channel}: recorded (points) and simulated (line), residual below."),
        );
    }
    for s in &set.skipped {
        let note = format!("no plot for {s}");
        page.missing(&note);
        out.notes.push(note);
    }
    out.files.extend(set.files);
    Ok(())
}

fn combination_rows(list: &[Combination], limit: usize) -> Vec<Vec<String>> {
    list.iter()
        .take(limit)
        .map(|c| {
            vec![
                format!("F{}", c.branch),
                c.factors
                    .iter()
                    .map(|f| format!("{} = {} {}", f.factor, f.value, f.unit))
                    .collect::<Vec<_>>()
                    .join(", "),
                category_code(c.category).to_string(),
            ]
        })
        .collect()
}

#[allow(clippy::too_many_arguments)]
fn tree_sections(
    forest: &Forest,
    store: &Store,
    dir: &Path,
    plots: &Path,
    chain_page: &mut Page,
    page: &mut Page,
    out: &mut ReportOutcome,
    prov: &mut Provenance,
    chains: &mut usize,
) -> anyhow::Result<()> {
    prov.add("fuzzy constraints", &forest.constraints_path);
    let constraints = load_constraints(&forest.constraints_path)?;
    let config = match &forest.categories_path {
        Some(p) => {
            prov.add("category thresholds", p);
            CategoryConfig::load(p)?
        }
        None => CategoryConfig::default(),
    };
    let mut any = false;
    for plan in &forest.trees {
        let records = store.branches(&plan.id)?;
        if records.is_empty() {
            continue;
        }
        any = true;
        prov.add(&format!("baseline case of {}", plan.id), &plan.case_path);
        tree_section(
            plan,
            &records,
            &constraints,
            &config,
            dir,
            plots,
            chain_page,
            page,
            out,
            chains,
            prov,
        )?;
    }
    if !any {
        let note = format!(
            "the store {} holds no branches: run `recon tree {}`",
            store.path().display(),
            forest.path.display()
        );
        page.missing(&note);
        out.notes.push(note);
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn tree_section(
    plan: &TreePlan,
    records: &[BranchRecord],
    constraints: &crate::safety::ConstraintSet,
    config: &CategoryConfig,
    dir: &Path,
    plots: &Path,
    chain_page: &mut Page,
    page: &mut Page,
    out: &mut ReportOutcome,
    chains: &mut usize,
    prov: &mut Provenance,
) -> anyhow::Result<()> {
    let summary = summarize(plan, records);
    page.heading(&format!("Tree {}: {}", plan.id, plan.name));
    page.para(&format!(
        "Baseline {}; hypothesis {}; {} of {} branches stored, {:.2} h of flight; {} ended in a terrain impact (category V), {} diverged, {} could not be flown.",
        plan.case_path.display(),
        plan.hypothesis_text,
        summary.stored,
        summary.branches,
        summary.flight_hours,
        summary.terrain_impacts,
        summary.diverged,
        summary.failed
    ));
    let mut count_rows: Vec<Vec<String>> = SafetyCategory::ALL
        .iter()
        .map(|c| {
            vec![
                c.code().to_string(),
                c.name().to_string(),
                summary
                    .counts
                    .get(c.code())
                    .copied()
                    .unwrap_or(0)
                    .to_string(),
            ]
        })
        .collect();
    count_rows.push(vec![
        "grey".into(),
        "uncertain (diverged, or not graded)".into(),
        summary.counts.get("grey").copied().unwrap_or(0).to_string(),
    ]);
    page.table(
        &["category", "meaning (seed 000 Table 1)", "branches"],
        &count_rows,
    );
    const LIMIT: usize = 60;
    for (title, list) in [
        ("Hazards (categories IV and V)", &summary.hazards),
        ("Accident precursors (category III)", &summary.precursors),
    ] {
        page.para(&format!("{title}: {} combinations.", list.len()));
        if !list.is_empty() {
            page.table(
                &["branch", "factors", "category"],
                &combination_rows(list, LIMIT),
            );
            if list.len() > LIMIT {
                page.para(&format!(
                    "… {} more (query the store: SELECT branch, factors, category FROM branches WHERE tree = '{}').",
                    list.len() - LIMIT,
                    plan.id
                ));
            }
        }
    }
    // the baseline flown again: its spectra, event times and path
    let baseline = match Case::load(&plan.case_path)
        .map_err(|e| e.to_string())
        .and_then(|case| TreeRun::new(plan, &case, constraints, config).map_err(|e| e.to_string()))
    {
        Ok(run) => {
            prov.add(
                &format!("aircraft of {}", plan.id),
                &run.baseline.aircraft_path,
            );
            let mut grader = run.grader();
            let record = run.run_branch(
                &Branch {
                    id: 0,
                    values_si: Vec::new(),
                },
                &mut grader,
                false,
            );
            Some((run, record))
        }
        Err(e) => {
            let note = format!(
                "tree {}: the baseline could not be flown again: {e}",
                plan.id
            );
            page.missing(&note);
            out.notes.push(note);
            None
        }
    };
    let stem = plan.id.to_lowercase();
    // chain of events of the baseline
    if let Some((run, record)) = &baseline {
        if run.baseline.scenario.events.is_empty() {
            chain_page.missing(&format!(
                "tree {}: the baseline scenario has no events",
                plan.id
            ));
        } else {
            let (svg, s) = chain_svg(
                &run.baseline.scenario,
                &record.event_times,
                &format!(
                    "{}: chain of events of the baseline {}",
                    plan.id, run.baseline.name
                ),
            );
            let path = plots.join(format!("{stem}-chain.svg"));
            std::fs::write(&path, svg)
                .with_context(|| format!("cannot write {}", path.display()))?;
            out.files.push(path.clone());
            chain_page.figure(
                &rel(dir, &path),
                &chain_caption(&format!("tree {} baseline", plan.id), &s),
            );
            *chains += 1;
        }
    }
    // safety windows
    for n in &summary.notes {
        page.missing(n);
        out.notes.push(format!("tree {}: {n}", plan.id));
    }
    for (k, w) in summary.windows.iter().enumerate() {
        let fixed: Vec<String> = w.fixed.iter().map(|(f, v)| format!("{f} = {v}")).collect();
        let title = format!(
            "{}: W({}, {}){}",
            plan.id,
            w.rows_factor,
            w.columns_factor,
            if fixed.is_empty() {
                String::new()
            } else {
                format!(" at {}", fixed.join(", "))
            }
        );
        let (files, _) = write_figure(
            &WindowFigure {
                title: title.clone(),
                window: w,
            },
            plots,
            &format!("{stem}-window-{}", k + 1),
        )?;
        page.figure(&rel(dir, &files[0]), &format!("Safety window {title} (seed 000 Figure 16): cells coloured by category, worst case of the flights in a cell."));
        out.files.extend(files);
    }
    // family of integral spectra
    let mut bars: Vec<FamilyBar> = records
        .iter()
        .map(|r| FamilyBar {
            branch: r.branch,
            category: r.category,
            integral: &r.integral,
        })
        .collect();
    sort_family(&mut bars);
    let (files, _) = write_figure(
        &SpectrumFamily {
            title: format!(
                "{}: integral safety spectra of {} branches",
                plan.id,
                bars.len()
            ),
            bars: &bars,
        },
        plots,
        &format!("{stem}-spectra"),
    )?;
    page.figure(&rel(dir, &files[0]), &format!("Integral safety spectra of tree {} (seed 000 Figures 9–15), one bar per branch, sorted by category, then by time in yellow, red and black; the strip at the left is the category.", plan.id));
    out.files.extend(files);
    // spectra of the baseline flight
    if let Some((run, record)) = &baseline {
        if record.integral.runs.is_empty() {
            let note = format!(
                "tree {}: the baseline flight has no safety spectrum ({})",
                plan.id,
                record.reason.clone().unwrap_or_default()
            );
            page.missing(&note);
            out.notes.push(note);
        } else {
            let (files, _) = write_figure(
                &FlightSpectra {
                    title: format!(
                        "{}: safety spectra of the baseline {}",
                        plan.id, run.baseline.name
                    ),
                    partial: &record.partial,
                    integral: &record.integral,
                    category: record.category,
                },
                plots,
                &format!("{stem}-baseline-spectra"),
            )?;
            page.figure(&rel(dir, &files[0]), &format!("Partial safety spectra of the baseline flight above its integral spectrum (seed 000 Figure 3); category {}.", category_code(record.category)));
            out.files.extend(files);
        }
    }
    // tree drawings and energy
    let flights: Vec<TreeFlight> = records
        .iter()
        .map(|r| TreeFlight {
            branch: r.branch,
            category: r.category,
            track: &r.track,
        })
        .collect();
    let with_track = flights
        .iter()
        .filter(|f| f.track.times_s.len() >= 2)
        .count();
    let base_track: Option<&Track> = baseline
        .as_ref()
        .map(|(_, r)| &r.track)
        .filter(|t| !t.is_empty());
    if with_track == 0 {
        let note = format!(
            "tree {}: the stored branches carry no flight path (grown by an older recon); run `recon tree {} --fresh` to draw the tree and its energy",
            plan.id,
            plan.case_path.display()
        );
        page.missing(&note);
        out.notes.push(note);
        return Ok(());
    }
    let (files, _) = write_figure(
        &TreeProjection {
            title: format!(
                "{}: situational tree, {} branches coloured by category",
                plan.id, with_track
            ),
            flights: &flights,
            baseline: base_track,
        },
        plots,
        &format!("{stem}-tree"),
    )?;
    page.figure(&rel(dir, &files[0]), &format!("Tree {} in plan and profile (seed 000 Figure 8), branches coloured by category, the baseline in black.", plan.id));
    out.files.extend(files);
    let (files, _) = write_figure(
        &EnergyFigure {
            title: format!(
                "{}: energy height and its rate, baseline and neighbourhood",
                plan.id
            ),
            flights: &flights,
            baseline: base_track,
        },
        plots,
        &format!("{stem}-energy"),
    )?;
    page.figure(&rel(dir, &files[0]), &format!("Energy height h + V²/(2g) and its rate for the baseline of tree {} (black) and its {} branches (seed 001 step 10).", plan.id, with_track));
    out.files.extend(files);
    Ok(())
}
