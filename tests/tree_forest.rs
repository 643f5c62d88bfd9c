//! Situational trees (seed 000, formulas (3)–(4), Table 13): branch counts of
//! the seed forest, × and + combinations, bad input with file and line,
//! identical results whatever the thread count, kill/resume equivalence, and
//! the category ordering of an engine-out go-around sub-grid of tree 6.

use recon::dynamics::Integrator;
use recon::safety::{CategoryConfig, SafetyCategory, load_constraints};
use recon::scenario::Case;
use recon::tree::{BranchRecord, BranchStatus, Forest, Store, TreeRun, grow};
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
    first_tree_run(&Forest::parse(Path::new("small.toml"), &small_text()).unwrap())
}

/// The run of a forest's first tree, with the forest's constraints and categories.
fn first_tree_run(forest: &Forest) -> TreeRun {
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

/// Checked against: seed 000 Table 8, the W2 rows of trees 6, 7 and 8 (λ6, λ7, λ8):
/// each tree flies its own node times with the same W_xg, W_zg node values; t* = 80 s
/// (Table 13's ΔT). The along-runway wind (north: the S6 runway heads 000) and the
/// vertical wind of each tree's baseline, sampled between and on the nodes, are the
/// piecewise-linear function of its row to 1e-9 m/s.
#[test]
fn trees_6_to_8_fly_their_own_table_8_wind_shear_timing() {
    use recon::dynamics::wind::WindGate;
    let w_xg = [0.0, -7.0, -12.0, -8.0, -14.0, -12.0, 2.0, 6.0, 3.0, 2.5];
    let w_zg = [0.0, 0.0, 0.0, 0.0, -1.0, -1.0, -2.5, -3.0, -1.0, 0.0];
    let rows = [
        (
            "T6",
            [0.0, 10.0, 12.0, 16.0, 24.0, 32.0, 42.0, 47.0, 55.0, 80.0],
        ),
        (
            "T7",
            [0.0, 10.0, 12.0, 16.0, 24.0, 32.0, 38.0, 43.0, 50.0, 80.0],
        ),
        (
            "T8",
            [0.0, 10.0, 15.0, 25.0, 37.0, 45.0, 55.0, 60.0, 64.0, 80.0],
        ),
    ];
    let interp = |t_nodes: &[f64; 10], v: &[f64; 10], t: f64| {
        let i = t_nodes.iter().rposition(|x| *x <= t).unwrap().min(8);
        v[i] + (t - t_nodes[i]) / (t_nodes[i + 1] - t_nodes[i]) * (v[i + 1] - v[i])
    };
    let forest = Forest::load(&seed_dir().join("forest.toml")).unwrap();
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    let open = [WindGate {
        open_s: 0.0,
        close_s: f64::INFINITY,
        scale: 1.0,
    }; 8];
    for (id, t_nodes) in rows {
        let plan = forest.trees.iter().find(|t| t.id == id).unwrap();
        let case = Case::load(&plan.case_path).unwrap();
        let constraints = load_constraints(plan.constraints_path.as_ref().unwrap()).unwrap();
        let run = TreeRun::new(plan, &case, &constraints, &config).unwrap();
        let flown = run.case_of(&plan.branches()[0]);
        for k in 0..=160 {
            let t = k as f64 * 0.5;
            // the wind field the flight flies (the case's and its W processes')
            let w = recon::simulate::model_of(&flown)
                .env
                .wind
                .sample_gated(t, &nalgebra::Vector3::new(0.0, 0.0, -50.0), &open)
                .velocity_ned;
            let (along, up) = (interp(&t_nodes, &w_xg, t), interp(&t_nodes, &w_zg, t));
            assert!(
                (w.x - along).abs() < 1e-9 && (w.z + up).abs() < 1e-9 && w.y.abs() < 1e-9,
                "{id} at {t} s: {w:?}, Table 8: W_xg {along}, W_zg {up}"
            );
        }
    }
    // a setting with the wrong number of nodes names the forest file's line
    let text = std::fs::read_to_string(seed_dir().join("forest.toml")).unwrap();
    let bad_text = text.replacen("\"50 s\", \"80 s\"]", "\"80 s\"]", 1);
    assert_ne!(bad_text, text);
    let bad_forest = Forest::parse(&seed_dir().join("forest.toml"), &bad_text).unwrap();
    let plan = bad_forest.trees.iter().find(|t| t.id == "T7").unwrap();
    let case = Case::load(&plan.case_path).unwrap();
    let constraints = load_constraints(plan.constraints_path.as_ref().unwrap()).unwrap();
    let err = TreeRun::new(plan, &case, &constraints, &config)
        .err()
        .unwrap()
        .to_string();
    let line = bad_text
        .lines()
        .position(|l| l.contains("attribute = \"breakpoints\""))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!("forest.toml:{line}:")) && err.contains("has 10 nodes; 9 values"),
        "{err} (expected line {line})"
    );
}

/// Grows the whole seed forest (trees 1–9) with the CLI entry point and checks
/// every branch of Table 13's N(F) is stored. Slow (minutes on two cores):
/// `cargo test --test tree_forest -- --ignored`.
#[test]
#[ignore]
fn seed_forest_grows_all_nine_trees() {
    let out = tmp("seed");
    let _ = std::fs::remove_dir_all(&out);
    let ids = ["T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9"];
    let args = recon::tree::TreeArgs {
        forest: seed_dir().join("forest.toml"),
        trees: ids.iter().map(|s| s.to_string()).collect(),
        store: Some(out.join("forest.sqlite")),
        out: Some(out.clone()),
        quiet: true,
        ..Default::default()
    };
    // 1: some branches diverged (flew into the ground), which the summary reports
    let code = recon::tree::run_tree(&args).unwrap();
    assert!(code <= 1, "exit code {code}");
    let text = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    println!("{text}");
    assert!(!text.contains("skipped"), "{text}");
    let store = Store::open(&out.join("forest.sqlite")).unwrap();
    let counts: Vec<usize> = ids
        .iter()
        .map(|id| store.branches(id).unwrap().len())
        .collect();
    assert_eq!(counts, [225, 90, 260, 195, 234, 450, 264, 450, 147]);
}

/// A branch's place in the order safest → worst: the categories I … V (a
/// terrain impact is V), then a branch that diverged below the terrain.
fn severity(b: &BranchRecord) -> u8 {
    match (b.category, b.status) {
        (Some(c), _) => c as u8,
        (None, BranchStatus::Diverged) => {
            let below_terrain = b.metrics.min_height_agl_m.is_some_and(|h| h < 0.0);
            assert!(
                below_terrain,
                "branch {} diverged above ground: {:?}",
                b.branch, b.reason
            );
            SafetyCategory::V as u8 + 1
        }
        (None, s) => panic!("branch {} ungraded: {s:?} {:?}", b.branch, b.reason),
    }
}

/// A 3 × 3 sub-grid of tree 6 (S6·Γ4: go-around in the Table 8 wind shear, left
/// engine out at positive climb): k_W ∈ {0.25, 0.5, 0.75} × θ_G ∈ {1, 4, 7}°
/// (tests/fixtures/tree_s6_subgrid.toml), graded with the go-around constraints.
///
/// Checked against the one-engine climb capability, not against our own output:
/// with the left engine out, flaps 18 and full rudder the commuter holds about
/// 0.6° of flight path at ~205 km/h (S6 case header, flown). A commanded path γ_c
/// above the available γ_a costs airspeed at g·(γ_c − γ_a): for θ_G = 4° about
/// 0.58 m/s², so the ~70 km/h margin above the 72.8 kt (135 km/h) flaps-18 stall
/// is gone in about 35 s, and the airplane sinks. So (1) at every k_W a steeper
/// commanded path is never safer, and θ_G ≥ 4° ends near the stall (min IAS below
/// 1.05 V_S = 142 km/h) and into the ground; (2) θ_G = 1°, just above γ_a, keeps
/// the speed above 1.3 V_S (175 km/h) in the weakest shear and is strictly safer
/// than θ_G = 7°; (3) at θ_G = 1° a stronger shear (more energy taken) is never
/// safer. Runs in about a second.
#[test]
fn engine_out_go_around_steeper_path_is_worse() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tree_s6_subgrid.toml");
    let forest = Forest::load(&path).unwrap();
    let run = first_tree_run(&forest);
    let got = grow_into(&run, &tmp("s6-subgrid.sqlite"), 2, None);
    assert_eq!(got.len(), 9);
    // branch order: k_w slowest, theta_g fastest (the formula's order)
    let at = |k: usize, t: usize| &got[3 * k + t];
    for (k, k_w) in [0.25, 0.5, 0.75].iter().enumerate() {
        for (t, theta_deg) in [1.0_f64, 4.0, 7.0].iter().enumerate() {
            let b = at(k, t);
            assert!((b.values_si[1] - k_w).abs() < 1e-12, "{:?}", b.factors);
            assert!((b.values_si[2] - theta_deg.to_radians()).abs() < 1e-12);
        }
        // (1) steeper commanded path: never safer
        assert!(severity(at(k, 0)) <= severity(at(k, 1)), "k_w {k_w}");
        assert!(severity(at(k, 1)) <= severity(at(k, 2)), "k_w {k_w}");
        for t in 1..3 {
            let b = at(k, t);
            let m = &b.metrics;
            assert!(m.min_ias_km_h.unwrap() < 142.0, "k_w {k_w}: {m:?}");
            assert_eq!(b.status, BranchStatus::TerrainImpact, "k_w {k_w}: {m:?}");
            assert_eq!(b.category, Some(SafetyCategory::V));
        }
    }
    // (2) θ_G = 1° in the weakest shear keeps its speed and is strictly safer than 7°
    let gentle = at(0, 0);
    assert!(
        gentle.metrics.min_ias_km_h.unwrap() > 175.0,
        "{:?}",
        gentle.metrics
    );
    assert!(
        gentle.metrics.min_height_agl_m.unwrap() > 0.0,
        "{:?}",
        gentle.metrics
    );
    assert!(severity(gentle) < severity(at(0, 2)));
    // (3) at θ_G = 1° a stronger shear is never safer
    assert!(severity(at(0, 0)) <= severity(at(1, 0)));
    assert!(severity(at(1, 0)) <= severity(at(2, 0)));
}

/// The seed forest loads and every one of its nine trees binds to its baseline
/// case and constraints (tree 9: Φ14 Δδe names S7's P2 "elevator → up").
#[test]
fn seed_forest_binds_every_tree() {
    assert_eq!(seed_tree_runs().len(), 9);
}

/// The first time `x` falls through `level` between two samples (the later one
/// with `gate` true), linearly interpolated.
fn crossing_s(t: &[f64], x: &[f64], level: f64, gate: impl Fn(usize) -> bool) -> Option<f64> {
    (1..t.len()).find_map(|i| {
        (gate(i) && x[i - 1] > level && x[i] <= level)
            .then(|| t[i - 1] + (t[i] - t[i - 1]) * (x[i - 1] - level) / (x[i - 1] - x[i]))
    })
}

/// Terrain impact → category V. Checked against the untruncated flight of the
/// same branch (flown again with `recon::simulate::run`): a tree-6 branch with
/// θ_G = 7° (beyond one engine: it stalls and sinks, gear up from E12) ends at
/// the instant its retracted airframe reaches the terrain — the lowest gear
/// contact point (`radio_altitude`) crossing 0 with the gear up — to within one
/// output sample (0.1 s), and is V whatever its constraints said; a normal S7
/// landing on its gear (tree 9's branch nearest the baseline: Ḣ_G −3.5 m/s, flare
/// at 9 m with −10°, Ḣ_G1 −0.2 m/s) is not an impact: it stops at E99 after
/// touchdown and the roll, with the CG above the terrain throughout, and is
/// graded by its variables (its category is whatever they say: here nz at the
/// touchdown, see README "Situational trees").
#[test]
fn terrain_impact_is_category_v_but_a_landing_is_not() {
    // (1) into the ground
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tree_s6_subgrid.toml");
    let forest = Forest::load(&path).unwrap();
    let run = first_tree_run(&forest);
    let branches = forest.trees[0].branches();
    let steep = &branches[2]; // k_w 0.25, θ_G 7°
    assert!((steep.values_si[2] - 7f64.to_radians()).abs() < 1e-12);
    let rec = run.run_branch(steep, &mut run.grader(), false);
    assert_eq!(rec.status, BranchStatus::TerrainImpact, "{:?}", rec.reason);
    assert_eq!(rec.category, Some(SafetyCategory::V));
    let reason = rec.reason.clone().unwrap();
    let t_reason: f64 = reason
        .strip_prefix("terrain impact at t = ")
        .and_then(|r| r.strip_suffix(" s"))
        .unwrap_or_else(|| panic!("{reason}"))
        .parse()
        .unwrap();
    assert!(
        (rec.simulated_s - t_reason).abs() < 0.005,
        "{}",
        rec.simulated_s
    );
    let (flight, _, _) = recon::simulate::run(&run.case_of(steep)).unwrap();
    let t = flight.column(recon::vars::Var::Time).unwrap();
    let radio = flight.column(recon::vars::Var::RadioAlt).unwrap();
    let gear = flight.column(recon::vars::Var::Gear).unwrap();
    let t_cross =
        crossing_s(&t, &radio, 0.0, |i| gear[i] < 0.5).expect("never reached the terrain");
    assert!(
        t_reason >= t_cross - 1e-6 && t_reason <= t_cross + 0.1 + 0.005,
        "impact {t_reason} s, radio altitude crosses 0 at {t_cross} s"
    );
    assert!(
        rec.event_times
            .iter()
            .all(|(_, e)| e.is_none_or(|e| e <= t_reason))
    );
    assert!(
        rec.metrics.min_height_agl_m.unwrap() > -1.0,
        "{:?}",
        rec.metrics
    );

    // (2) a normal landing
    let seed = Forest::load(&seed_dir().join("forest.toml")).unwrap();
    let t9 = seed.trees.iter().find(|t| t.id == "T9").unwrap();
    let case = Case::load(&t9.case_path).unwrap();
    let constraints = load_constraints(t9.constraints_path.as_ref().unwrap()).unwrap();
    // graded with the categories of part (1)'s forest
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    let run = TreeRun::new(t9, &case, &constraints, &config).unwrap();
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let branch = t9
        .branches()
        .into_iter()
        .find(|b| {
            near(b.values_si[0], -3.5)
                && near(b.values_si[1], 9.0)
                && near(b.values_si[2], (-10f64).to_radians())
                && near(b.values_si[3], -0.2)
        })
        .unwrap();
    let rec = run.run_branch(&branch, &mut run.grader(), false);
    assert_eq!(rec.status, BranchStatus::Stopped, "{:?}", rec.reason);
    assert_eq!(rec.reason, None);
    assert!(rec.category.is_some());
    let event = |id: &str| rec.event_times.iter().find(|(e, _)| e == id).unwrap().1;
    let touchdown = event("E24").expect("no touchdown");
    assert!(event("E99").unwrap() > touchdown);
    assert!(
        rec.metrics.min_height_agl_m.unwrap() > 1.0,
        "{:?}",
        rec.metrics
    );
}

/// Checked against: the same 3 × 3 sub-grid of tree 6 (go-around in wind shear
/// with an engine out: four terrain impacts, the rest near the ground) flown with
/// RK4, a fourth-order method, as the reference. Heun's method at the same 100 Hz
/// (`integrator = "heun"` in a forest file, half the model evaluations) and AB2
/// (the default, one evaluation a step where the controls stand still in the air)
/// must give every branch the same ending and category, its metrics within 0.1 m,
/// 0.02°, 0.1° of bank, 0.05 km/h, 0.02 g and 0.1 m of energy height. (On the whole
/// seed forest, 2,315 branches, Heun's categories were all RK4's and the metrics'
/// 99th percentiles of difference 0.014 m, 0.003°, 0.03°, 0.005 km/h, 0.011 g, 0.006 m.)
#[test]
fn heun_and_ab2_branches_grade_as_rk4_branches() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tree_s6_subgrid.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let with = |integrator: &str| {
        let forest = Forest::parse(
            &path,
            &text.replace(
                "name = \"s6-subgrid\"",
                &format!("name = \"s6-subgrid\"\nintegrator = \"{integrator}\""),
            ),
        )
        .unwrap();
        first_tree_run(&forest)
    };
    let (rk4_run, heun_run, ab2_run) = (with("rk4"), with("heun"), with("ab2"));
    assert_eq!(rk4_run.baseline.integrator, Integrator::Rk4);
    assert_eq!(heun_run.baseline.integrator, Integrator::Heun);
    assert_eq!(ab2_run.baseline.integrator, Integrator::Ab2);
    // the case's own default is AB2
    assert_eq!(Forest::load(&path).unwrap().trees[0].integrator, None);
    assert_eq!(
        first_tree_run(&Forest::load(&path).unwrap())
            .baseline
            .integrator,
        Integrator::Ab2
    );
    let rk4 = grow_into(&rk4_run, &tmp("s6-rk4.sqlite"), 2, None);
    assert_eq!(rk4.len(), 9);
    for (name, run) in [("Heun", &heun_run), ("AB2", &ab2_run)] {
        let other = grow_into(run, &tmp(&format!("s6-{name}.sqlite")), 2, None);
        assert_eq!(other.len(), 9);
        let mut impacts = 0;
        for (a, b) in rk4.iter().zip(&other) {
            assert_eq!(a.factors, b.factors);
            assert_eq!(a.status, b.status, "{name}: {:?}", a.factors);
            assert_eq!(a.category, b.category, "{name}: {:?}", a.factors);
            impacts += usize::from(a.status == BranchStatus::TerrainImpact);
            let (m, n) = (&a.metrics, &b.metrics);
            let close = |x: Option<f64>, y: Option<f64>, tol: f64, what: &str| {
                let (x, y) = (x.unwrap(), y.unwrap());
                assert!(
                    (x - y).abs() <= tol,
                    "{:?}: {what} {x} (RK4) vs {y} ({name})",
                    a.factors
                );
            };
            close(m.min_height_agl_m, n.min_height_agl_m, 0.1, "min height");
            close(m.max_alpha_deg, n.max_alpha_deg, 0.02, "max alpha");
            close(m.max_abs_bank_deg, n.max_abs_bank_deg, 0.1, "max bank");
            close(m.min_ias_km_h, n.min_ias_km_h, 0.05, "min IAS");
            close(m.min_nz_g, n.min_nz_g, 0.02, "min nz");
            close(m.max_nz_g, n.max_nz_g, 0.02, "max nz");
            close(
                m.max_energy_height_m,
                n.max_energy_height_m,
                0.1,
                "energy height",
            );
        }
        assert!(
            impacts >= 4,
            "{impacts} impacts: the sub-grid lost its hard cases"
        );
    }
}

/// Branches of `plan` whose values are among the first two of each of its first
/// four factors and of its last, and the first of the others: a sub-grid in
/// which branches share prefixes at every factor's first read (and, in tree 7,
/// fly as one flight: its last factor, P4's delay, is not read in 70 s).
fn sub_grid(run: &TreeRun) -> Vec<recon::tree::Branch> {
    let last = run.plan.factors.len() - 1;
    let firsts: Vec<Vec<f64>> = run
        .plan
        .factors
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let n = if k < 4 || k == last { 2 } else { 1 };
            f.sweep.values_si.iter().take(n).copied().collect()
        })
        .collect();
    run.plan
        .branches()
        .into_iter()
        .filter(|b| {
            b.values_si
                .iter()
                .zip(&firsts)
                .all(|(v, fs)| fs.contains(v))
        })
        .collect()
}

/// The nine seed trees, each bound to its case, constraints and categories.
fn seed_tree_runs() -> Vec<TreeRun> {
    let forest = Forest::load(&seed_dir().join("forest.toml")).unwrap();
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    forest
        .trees
        .iter()
        .map(|plan| {
            let case = Case::load(&plan.case_path).unwrap();
            let path = plan
                .constraints_path
                .as_ref()
                .unwrap_or(&forest.constraints_path);
            let constraints = load_constraints(path).unwrap();
            TreeRun::new(plan, &case, &constraints, &config)
                .unwrap_or_else(|e| panic!("tree {}: {e}", plan.id))
        })
        .collect()
}

/// Grows `branches` of `run` (sharing prefixes) and flies each alone; asserts the
/// records are the same, value by value, and that sharing took fewer steps.
fn assert_shared_equals_alone(run: &TreeRun, branches: &[recon::tree::Branch]) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let mut shared = Vec::new();
    let grown = grow(run, branches, &pool, false, None, |r| {
        shared.push(r);
        Ok::<(), ()>(())
    })
    .unwrap();
    shared.sort_by_key(|r| r.branch);
    let alone: Vec<BranchRecord> = pool.install(|| {
        use rayon::prelude::*;
        branches
            .par_iter()
            .map(|b| run.run_branch(b, &mut run.grader(), false))
            .collect()
    });
    let id = &run.plan.id;
    assert_eq!(shared.len(), alone.len(), "tree {id}");
    for (s, a) in shared.iter().zip(&alone) {
        assert_eq!(s.results(), a.results(), "tree {id}, branch {}", a.branch);
    }
    let alone_steps: f64 = alone
        .iter()
        .map(|r| (r.simulated_s / run.baseline.dt_s).round())
        .sum();
    assert!(
        (grown.steps as f64) < alone_steps,
        "tree {id}: {} steps shared, {alone_steps:.0} alone",
        grown.steps
    );
    println!(
        "tree {id}: {} branches, {} steps shared, {alone_steps:.0} alone",
        branches.len(),
        grown.steps
    );
}

/// Checked against: each branch flown alone from the start
/// ([`TreeRun::run_branch`]). A tree flies the prefixes its branches share once
/// (`recon::tree::share`); over a sub-grid of each of the nine seed trees (every
/// kind of factor: observer goals, failures, W intensity, Y µ, process delays,
/// procedure goals and rates, an event threshold) every stored value must be
/// the same, bit for bit, and the shared run must take fewer steps.
#[test]
fn shared_prefixes_give_every_branch_its_own_flight() {
    for mut run in seed_tree_runs() {
        // long enough to pass every first read of the trees' factors
        run.baseline.duration_s = run.baseline.duration_s.min(70.0);
        let branches = sub_grid(&run);
        assert!(branches.len() >= 2, "tree {}", run.plan.id);
        assert_shared_equals_alone(&run, &branches);
    }
}

/// [`shared_prefixes_give_every_branch_its_own_flight`] over every branch of the
/// whole seed forest (2,315), at full length. Slow (minutes on two cores):
/// `cargo test --release --test tree_forest -- --ignored shared_prefixes`.
#[test]
#[ignore]
fn shared_prefixes_give_every_branch_of_the_forest_its_own_flight() {
    for run in seed_tree_runs() {
        assert_shared_equals_alone(&run, &run.plan.branches());
    }
}

/// Checked against: each branch flown alone. With a given initial state (as a
/// reconstruction's S0 has) the executor commands once at t = 0 to set the
/// controls, and that command may already read factors: here the threshold of
/// S4's decision point E9 (looked for from the start event on), which the
/// shared run must then fix before the start; O9's goal is read at E9.
#[test]
fn shared_prefixes_with_a_given_initial_state() {
    let dir = tmp("s4-state");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let aircraft = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/aircraft/commuter.toml");
    let text = std::fs::read_to_string(seed_dir().join("s4-level-then-climb/case.toml"))
        .unwrap()
        .replace(
            "aircraft = \"../../aircraft/commuter.toml\"",
            &format!("aircraft = {:?}", aircraft.display().to_string()),
        )
        .replace(
            "\nmode = \"trim\"\n",
            "\nmode = \"state\"\npitch = \"1.5 deg\"\nalpha = \"1.5 deg\"\n",
        )
        .replace("gamma = \"0 deg\"\n", "");
    let case_path = dir.join("case.toml");
    std::fs::write(&case_path, text).unwrap();
    let d = seed_dir();
    let forest_text = format!(
        r#"
constraints = {:?}
categories = {:?}
[[trees]]
id = "state"
case = {:?}
hypothesis = "t_dp x theta_g"
duration_s = 45.0
[[trees.factors]]
id = "t_dp"
element = "E9"
attribute = "threshold"
sweep = ["20 s", "30 s", "10 s"]
[[trees.factors]]
id = "theta_g"
element = "O9"
attribute = "goal"
variable = "gamma"
sweep = ["3 deg", "5 deg", "2 deg"]
"#,
        d.join("constraints-level-flight.toml")
            .display()
            .to_string(),
        d.join("categories.toml").display().to_string(),
        case_path.display().to_string(),
    );
    let run = first_tree_run(&Forest::parse(&dir.join("forest.toml"), &forest_text).unwrap());
    let branches = run.plan.branches();
    assert_eq!(branches.len(), 4);
    assert_shared_equals_alone(&run, &branches);
}
