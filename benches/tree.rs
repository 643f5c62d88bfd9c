//! Tree growth speed (seed 000, issue "Speed"): the per-branch cost of S1
//! (fly + grade + metrics) and the real-time factor of a small tree grown on
//! all cores (store writes included).
//!
//! `cargo bench --bench tree`

use criterion::{Criterion, criterion_group, criterion_main};
use recon::safety::{CategoryConfig, load_constraints};
use recon::scenario::Case;
use recon::tree::{Forest, Store, TreeRun, grow};
use std::path::Path;
use std::time::Instant;

fn small_run() -> TreeRun {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000");
    let forest = Forest::load(&d.join("forest.toml")).unwrap();
    let mut plan = forest.trees[0].clone();
    // 2 x 2 branches of tree 1 (θ_G 8, 9 deg x γ_G -6, 0 deg), whole S1 flights
    plan.hypothesis.combinations = vec![vec![6, 6], vec![6, 7], vec![7, 6], vec![7, 7]];
    let case = Case::load(&plan.case_path).unwrap();
    let constraints = load_constraints(&forest.constraints_path).unwrap();
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    TreeRun::new(&plan, &case, &constraints, &config).unwrap()
}

fn bench(c: &mut Criterion) {
    let run = small_run();
    let branches = run.plan.branches();
    let mut grader = run.grader();
    let mut g = c.benchmark_group("tree");
    g.sample_size(10);
    g.bench_function("s1_branch_fly_grade", |b| {
        b.iter(|| run.run_branch(&branches[0], &mut grader, false))
    });
    g.finish();
    // real-time factor of the 4-branch tree on the default pool, store included
    let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
    let path = std::env::temp_dir().join(format!("recon-bench-{}.sqlite", std::process::id()));
    let mut simulated = 0.0;
    let started = Instant::now();
    for _ in 0..3 {
        let _ = std::fs::remove_file(&path);
        let mut store = Store::open(&path).unwrap();
        store.register_tree(&run.plan).unwrap();
        grow(&run, &branches, &pool, false, None, |r| {
            simulated += r.simulated_s;
            store.put(&r)
        })
        .unwrap();
    }
    let wall = started.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&path);
    println!(
        "small tree: {} branches x 3, {:.0} s of flight in {:.2} s wall on {} threads: {:.0}x real time, {:.1} ms per branch",
        branches.len(),
        simulated,
        wall,
        pool.current_num_threads(),
        simulated / wall,
        wall * 1000.0 / (3 * branches.len()) as f64
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
