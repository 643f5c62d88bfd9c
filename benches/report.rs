//! Report speed (issue 7, "Speed"): the whole report of a grown tree — the
//! store read back, summaries, the baseline flown again, the chain of
//! events, safety windows, the family of integral spectra, the baseline's
//! spectra, the plan/profile drawing and the energy plot, each as PNG and
//! SVG, and report.html. Measured on tree T1 of the seed forest (225
//! branches); the seed forest (2,315 branches) scales with the branch count.
//!
//! `cargo bench --bench report` (grows T1 into target/bench-report/ once).

use criterion::{Criterion, criterion_group, criterion_main};
use recon::report::cli::{ReportInputs, build_report};
use recon::tree::{TreeArgs, run_tree};
use std::path::{Path, PathBuf};

fn grown_t1() -> (PathBuf, PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let forest = root.join("cases/seed-000/forest.toml");
    let dir = root.join("target/bench-report");
    let store = dir.join("forest.sqlite");
    let args = TreeArgs {
        forest: forest.clone(),
        trees: vec!["T1".into()],
        store: Some(store.clone()),
        out: Some(dir.clone()),
        resume: store.exists(),
        quiet: true,
        no_report: true,
        ..Default::default()
    };
    let code = run_tree(&args).unwrap();
    assert!(code <= 1, "recon tree exit code {code}");
    (forest, store, dir)
}

fn bench(c: &mut Criterion) {
    let (forest, store, dir) = grown_t1();
    let inputs = ReportInputs {
        dir,
        forest: Some(forest),
        store: Some(store),
        command_line: "cargo bench --bench report".into(),
        ..Default::default()
    };
    let mut g = c.benchmark_group("report");
    g.sample_size(10);
    g.bench_function("tree_t1_225_branches", |b| {
        b.iter(|| build_report(&inputs).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
