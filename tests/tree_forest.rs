//! Situational trees (seed 000, formulas (3)–(4), Table 13): branch counts of
//! the seed forest, × and + combinations, bad input with file and line,
//! identical results whatever the thread count, and kill/resume equivalence.

use recon::safety::{CategoryConfig, load_constraints};
use recon::scenario::Case;
use recon::tree::{BranchRecord, Forest, Store, TreeRun, grow};
use std::path::{Path, PathBuf};

fn seed_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/seed-000")
}

/// Checked against: Table 13 of seed 000, column N(F).
#[test]
fn seed_forest_branch_counts_match_table_13() {
    let forest = Forest::load(&seed_dir().join("forest.toml")).unwrap();
    let counts: Vec<usize> = forest.trees.iter().map(|t| t.branch_count()).collect();
    assert_eq!(counts, [225, 90, 260, 195, 234, 450, 264, 450, 147]);
    assert_eq!(counts.iter().sum::<usize>(), 2315);
    // tree 9: h_fl and d_elev vary together (+), by index
    let t9 = &forest.trees[8];
    let b = t9.branches();
    assert_eq!(t9.factors.len(), 4);
    for br in &b {
        let h_fl = br.values_si[1];
        let d_elev = br.values_si[2].to_degrees();
        assert!(
            (h_fl - 7.0 - (d_elev + 12.0)).abs() < 1e-9,
            "{h_fl} {d_elev}"
        );
    }
    // tree 2: the one-value factor f10 is in every branch
    assert!(
        forest.trees[1]
            .branches()
            .iter()
            .all(|b| (b.values_si[0] + 0.05).abs() < 1e-12)
    );
}

const SMALL: &str = r#"
constraints = "CONSTRAINTS"
categories = "CATEGORIES"
[[trees]]
id = "small"
case = "CASE"
hypothesis = "theta_g x gamma_g"
duration_s = 40.0
windows = [{ rows = "theta_g", columns = "gamma_g" }]
[[trees.factors]]
id = "theta_g"
element = "O2"
attribute = "goal"
variable = "gamma"
sweep = ["6 deg", "8 deg", "2 deg"]
[[trees.factors]]
id = "gamma_g"
element = "O3"
attribute = "goal"
variable = "phi"
sweep = ["-10 deg", "10 deg", "10 deg"]
"#;

fn small_text() -> String {
    let d = seed_dir();
    SMALL
        .replace(
            "CONSTRAINTS",
            &d.join("constraints.toml").display().to_string(),
        )
        .replace(
            "CATEGORIES",
            &d.join("categories.toml").display().to_string(),
        )
        .replace(
            "CASE",
            &d.join("s1-normal-takeoff/case.toml").display().to_string(),
        )
}

fn small_run() -> TreeRun {
    let forest = Forest::parse(Path::new("small.toml"), &small_text()).unwrap();
    let plan = &forest.trees[0];
    let case = Case::load(&plan.case_path).unwrap();
    let constraints = load_constraints(&forest.constraints_path).unwrap();
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    TreeRun::new(plan, &case, &constraints, &config).unwrap()
}

/// Grows `run` into a fresh store at `path` (resuming if asked) and returns its records.
fn grow_into(
    run: &TreeRun,
    path: &Path,
    threads: usize,
    limit: Option<usize>,
) -> Vec<BranchRecord> {
    let mut store = Store::open(path).unwrap();
    store.register_tree(&run.plan).unwrap();
    let done = store.finished(&run.plan.id).unwrap();
    let todo: Vec<_> = run
        .plan
        .branches()
        .into_iter()
        .filter(|b| !done.contains(&b.id))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    grow(run, &todo, &pool, false, limit, |r| store.put(&r)).unwrap();
    store.branches(&run.plan.id).unwrap()
}

fn results(v: &[BranchRecord]) -> Vec<BranchRecord> {
    v.iter().map(BranchRecord::results).collect()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("recon-tree-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// Checked against: the same tree grown on 1 and 2 threads, and grown half
/// then resumed; every stored value (wall time excepted) compared by branch id.
#[test]
fn results_identical_across_threads_and_after_resume() {
    let run = small_run();
    assert_eq!(run.plan.branch_count(), 6);
    let one = grow_into(&run, &tmp("one.sqlite"), 1, None);
    let two = grow_into(&run, &tmp("two.sqlite"), 2, None);
    assert_eq!(one.len(), 6);
    assert_eq!(results(&one), results(&two));
    // killed after 3 branches, then resumed
    let path = tmp("resumed.sqlite");
    let half = grow_into(&run, &path, 2, Some(3));
    assert_eq!(half.len(), 3);
    let resumed = grow_into(&run, &path, 2, None);
    assert_eq!(results(&resumed), results(&one));
    // every branch flew and was graded; ids 1..=6 in order
    for (k, r) in one.iter().enumerate() {
        assert_eq!(r.branch, k + 1);
        assert!(
            !r.integral.runs.is_empty(),
            "branch {} has no spectrum: {:?}",
            r.branch,
            r.reason
        );
        assert!(r.metrics.max_abs_bank_deg.is_some());
        assert!(
            r.simulated_s > 30.0 && r.simulated_s <= 40.0 + 1e-9,
            "{}",
            r.simulated_s
        );
    }
    // the goals reached the pilot: a larger commanded bank gives a larger bank
    let bank = |b: usize| one[b - 1].metrics.max_abs_bank_deg.unwrap();
    assert!(bank(3) > bank(2) + 3.0, "{} vs {}", bank(3), bank(2));
}

fn bad(text: &str) -> String {
    match Forest::parse(Path::new("bad.toml"), text) {
        Ok(forest) => {
            let plan = &forest.trees[0];
            let case = Case::load(&plan.case_path).unwrap();
            plan.bind(&case).map(|_| ()).unwrap_err().to_string()
        }
        Err(e) => e.to_string(),
    }
}

/// Line of the first line containing `needle` (1-based).
fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn bad_input_names_file_and_line() {
    let good = small_text();
    let cases = [
        (
            "element = \"O2\"",
            "element = \"O42\"",
            "unknown element 'O42'",
        ),
        (
            "attribute = \"goal\"",
            "attribute = \"gaol\"",
            "unknown attribute 'gaol'",
        ),
        (
            "sweep = [\"6 deg\", \"8 deg\", \"2 deg\"]",
            "sweep = []",
            "empty sweep",
        ),
        (
            "sweep = [\"6 deg\", \"8 deg\", \"2 deg\"]",
            "sweep = [\"6 deg\", \"8 deg\", \"-2 deg\"]",
            "wrong sign",
        ),
        (
            "columns = \"gamma_g\"",
            "columns = \"mu_d\"",
            "does not vary",
        ),
        (
            "hypothesis = \"theta_g x gamma_g\"",
            "hypothesis = \"theta_g x (gamma_g\"",
            "expected ')'",
        ),
    ];
    for (from, to, message) in cases {
        let text = good.replacen(from, to, 1);
        assert_ne!(text, good, "{from}");
        let err = bad(&text);
        let line = line_of(&text, to);
        assert!(
            err.starts_with(&format!("bad.toml:{line}:")),
            "{err} (expected line {line})"
        );
        assert!(err.contains(message), "{err}");
    }
    // a window on a factor with one value
    let text = good.replacen("[\"6 deg\", \"8 deg\", \"2 deg\"]", "[\"6 deg\"]", 1);
    let err = bad(&text);
    assert!(err.contains("does not vary"), "{err}");
    // a unit that does not fit the attribute
    let text = good.replacen(
        "\"-10 deg\", \"10 deg\", \"10 deg\"",
        "\"-10 m\", \"10 m\", \"10 m\"",
        1,
    );
    let err = bad(&text);
    assert!(err.contains("dimension"), "{err}");
    // a wrong branch count
    let text = good.replacen("duration_s = 40.0", "branches = 7", 1);
    assert!(bad(&text).contains("gives 6 branches"), "{}", bad(&text));
}

/// Grows the seed trees whose cases exist (T1 on S1, T4 on S4) with the CLI
/// entry point. Slow (about a minute on two cores): `cargo test --test
/// tree_forest -- --ignored`.
#[test]
#[ignore]
fn seed_forest_grows_existing_trees() {
    let out = tmp("seed");
    let _ = std::fs::remove_dir_all(&out);
    let args = recon::tree::TreeArgs {
        forest: seed_dir().join("forest.toml"),
        store: Some(out.join("forest.sqlite")),
        out: Some(out.clone()),
        quiet: true,
        ..Default::default()
    };
    let code = recon::tree::run_tree(&args).unwrap();
    assert!(code <= 1, "exit code {code}");
    let text = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    println!("{text}");
    assert!(text.contains("skipped: case file"), "{text}");
    let store = Store::open(&out.join("forest.sqlite")).unwrap();
    assert_eq!(store.branches("T1").unwrap().len(), 225);
    assert_eq!(store.branches("T4").unwrap().len(), 195);
}
