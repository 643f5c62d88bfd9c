//! `recon tree forest.toml`: grow the trees of a forest file into its store,
//! with a progress bar, and write a summary (JSON and text).
//!
//! Exit codes as the rest of `recon`: 0 ok; 1 some branch diverged or could
//! not be flown (they are stored grey, the trees are complete); 2 bad input.

use super::forest::Forest;
use super::grow::{TreeRun, grow};
use super::store::Store;
use super::summary::{TreeSummary, summarize};
use crate::safety::{CategoryConfig, load_constraints};
use crate::scenario::Case;
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `recon tree`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct TreeArgs {
    /// The forest file, e.g. cases/seed-000/forest.toml
    pub forest: PathBuf,
    /// Grow only these trees (ids; repeatable). Default: all.
    #[arg(long = "tree")]
    pub trees: Vec<String>,
    /// The SQLite store (default: reports/<forest name>/forest.sqlite)
    #[arg(long)]
    pub store: Option<PathBuf>,
    /// Folder for summary.json and summary.txt (default: the store's folder)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue an interrupted run: skip branches already in the store
    #[arg(long, conflicts_with = "fresh")]
    pub resume: bool,
    /// Delete an existing store first
    #[arg(long)]
    pub fresh: bool,
    /// Worker threads (default: rayon's choice, RAYON_NUM_THREADS or the core count)
    #[arg(long)]
    pub threads: Option<usize>,
    /// Stop after this many new branches (the rest can be grown with --resume)
    #[arg(long)]
    pub limit: Option<usize>,
    /// Also store every branch's flight (CSV) in the store
    #[arg(long)]
    pub flights: bool,
    /// Only print the trees and their branch counts N(F); fly nothing
    #[arg(long)]
    pub count: bool,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
    /// Do not write the HTML report and plots at the end (see `recon report`)
    #[arg(long)]
    pub no_report: bool,
    /// Fly every branch with this integration method, overriding the forest file's
    /// and the cases' (ab2: one model evaluation a step clear of the runway; heun:
    /// two; rk4: four)
    #[arg(long, value_enum)]
    pub integrator: Option<crate::dynamics::Integrator>,
}

const EXIT_PROBLEM: u8 = 1;
const EXIT_BAD_INPUT: u8 = 2;

/// The summary written by `recon tree`.
#[derive(Debug, Serialize)]
pub struct ForestSummary {
    pub tool: String,
    pub forest: String,
    pub store: String,
    pub trees: Vec<TreeSummary>,
    /// Trees not grown, with the reason (e.g. the case file does not exist yet).
    pub skipped: Vec<(String, String)>,
    /// Branches flown by this invocation, the wall time and the real-time factor.
    pub flown: usize,
    pub wall_s: f64,
    pub simulated_s: f64,
    /// The flight time integrated to fly them: a prefix that branches fly alike
    /// is flown once for all of them (`recon::tree::share`).
    pub integrated_s: f64,
    pub real_time_factor: f64,
}

/// Runs `recon tree`; returns the exit code.
pub fn run_tree(args: &TreeArgs) -> anyhow::Result<u8> {
    let mut forest = match Forest::load(&args.forest) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_BAD_INPUT);
        }
    };
    if let Some(i) = args.integrator {
        for t in &mut forest.trees {
            t.integrator = Some(i);
        }
    }
    for id in &args.trees {
        if !forest.trees.iter().any(|t| t.id == *id) {
            let ids: Vec<&str> = forest.trees.iter().map(|t| t.id.as_str()).collect();
            eprintln!(
                "error: {}: no tree '{id}' (trees: {})",
                forest.path.display(),
                ids.join(", ")
            );
            return Ok(EXIT_BAD_INPUT);
        }
    }
    let selected: Vec<_> = forest
        .trees
        .iter()
        .filter(|t| args.trees.is_empty() || args.trees.contains(&t.id))
        .collect();
    if args.count {
        let mut total = 0;
        for t in &selected {
            total += t.branch_count();
            crate::sayln!(
                "{:<4} N(F) = {:>5}  {}  [{}]{}",
                t.id,
                t.branch_count(),
                t.hypothesis_text,
                t.case_path.display(),
                if t.case_path.exists() {
                    ""
                } else {
                    "  (case missing)"
                }
            );
        }
        crate::sayln!("total N(F) = {total}");
        return Ok(0);
    }
    let constraints = match load_constraints(&forest.constraints_path) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return Ok(EXIT_BAD_INPUT);
        }
    };
    let config = match &forest.categories_path {
        Some(p) => match CategoryConfig::load(p) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_BAD_INPUT);
            }
        },
        None => CategoryConfig::default(),
    };
    let store_path = args.store.clone().unwrap_or_else(|| {
        PathBuf::from("reports")
            .join(&forest.name)
            .join("forest.sqlite")
    });
    if store_path.exists() {
        if args.fresh {
            for suffix in ["", "-wal", "-shm"] {
                let mut p = store_path.clone().into_os_string();
                p.push(suffix);
                let p = PathBuf::from(p);
                if p.exists() {
                    std::fs::remove_file(&p)
                        .with_context(|| format!("cannot remove {}", p.display()))?;
                }
            }
        } else if !args.resume {
            eprintln!(
                "error: {} exists: add --resume to continue it or --fresh to start over",
                store_path.display()
            );
            return Ok(EXIT_BAD_INPUT);
        }
    }
    let mut store = Store::open(&store_path)?;
    let out = args.out.clone().unwrap_or_else(|| {
        store_path
            .parent()
            .map_or(PathBuf::from("."), |p| p.to_path_buf())
    });
    let rrd_path = out.join(format!("{}.rrd", forest.name));
    let mut playback = crate::playback::TreePlayback::create(&rrd_path)?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().context("cannot start the worker threads")?;
    let started = Instant::now();
    let mut summaries = Vec::new();
    let mut skipped = Vec::new();
    let mut flown = 0usize;
    let mut simulated_s = 0.0;
    let mut integrated_s = 0.0;
    let mut budget = args.limit;
    for plan in selected {
        if !plan.case_path.exists() {
            let why = format!(
                "case file {} does not exist yet; tree {} (N(F) = {}) not grown",
                plan.case_path.display(),
                plan.id,
                plan.branch_count()
            );
            eprintln!("skipped: {why}");
            skipped.push((plan.id.clone(), why));
            continue;
        }
        let case = match Case::load(&plan.case_path) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_BAD_INPUT);
            }
        };
        let own;
        let constraints = match &plan.constraints_path {
            None => &constraints,
            Some(p) => match load_constraints(p) {
                Ok(c) => {
                    own = c;
                    &own
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return Ok(EXIT_BAD_INPUT);
                }
            },
        };
        let run = match TreeRun::new(plan, &case, constraints, &config) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e}");
                return Ok(EXIT_BAD_INPUT);
            }
        };
        store.register_tree(plan)?;
        let done = store.finished(&plan.id)?;
        let todo: Vec<_> = plan
            .branches()
            .into_iter()
            .filter(|b| !done.contains(&b.id))
            .collect();
        let n = budget.map_or(todo.len(), |b| b.min(todo.len()));
        let bar = if args.quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(n as u64)
        };
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} branches {elapsed_precise} eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(plan.id.clone());
        if !done.is_empty() {
            bar.println(format!(
                "tree {}: {} of {} branches already stored, growing {n}",
                plan.id,
                done.len(),
                plan.branch_count()
            ));
        }
        let grown = grow(&run, &todo, &pool, args.flights, Some(n), |record| {
            simulated_s += record.simulated_s;
            flown += 1;
            playback.add_branch(&record)?;
            store.put(&record)?;
            bar.inc(1);
            Ok::<(), anyhow::Error>(())
        })?;
        integrated_s += grown.steps as f64 * run.baseline.dt_s;
        bar.finish_and_clear();
        if let Some(b) = budget.as_mut() {
            *b -= n;
        }
        let records = store.branches(&plan.id)?;
        summaries.push(summarize(plan, &records));
    }
    let wall_s = started.elapsed().as_secs_f64();
    let summary = ForestSummary {
        tool: format!("recon {}", env!("CARGO_PKG_VERSION")),
        forest: forest.path.display().to_string(),
        store: store_path.display().to_string(),
        trees: summaries,
        skipped,
        flown,
        wall_s,
        simulated_s,
        integrated_s,
        real_time_factor: if wall_s > 0.0 {
            simulated_s / wall_s
        } else {
            0.0
        },
    };
    let drawn = playback.branches;
    let rrd = playback.finish()?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut text = String::new();
    for t in &summary.trees {
        text.push_str(&t.text());
    }
    for (_, why) in &summary.skipped {
        text.push_str(&format!("skipped: {why}\n"));
    }
    text.push_str(&format!(
        "flown {} branches, {:.2} h of flight ({:.2} h integrated: shared prefixes flown once) in {:.1} s wall ({:.0}x real time)\n",
        summary.flown,
        summary.simulated_s / 3600.0,
        summary.integrated_s / 3600.0,
        summary.wall_s,
        summary.real_time_factor
    ));
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )
    .with_context(|| format!("cannot write {}", out.join("summary.json").display()))?;
    std::fs::write(out.join("summary.txt"), &text)
        .with_context(|| format!("cannot write {}", out.join("summary.txt").display()))?;
    crate::say!("{text}");
    crate::sayln!(
        "playback: rerun {} ({drawn} branches flown by this run)",
        rrd.path.display(),
    );
    drop(store);
    if !args.no_report
        && let Err(e) = crate::report::report_after_tree(&args.forest, &store_path, &out)
    {
        eprintln!("error: report: {e:#}");
        return Ok(EXIT_PROBLEM);
    }
    let problems = summary.trees.iter().any(|t| t.diverged > 0 || t.failed > 0);
    Ok(if problems { EXIT_PROBLEM } else { 0 })
}
