//! Playback speed (issue 7, "Speed"): the `.rrd` of a 2-hour recording at
//! 8 Hz with 50 channels (target ≤ 5 s) and of a tree of 2,315 branches
//! (the size of the seed forest) of 120 s each.
//!
//! `cargo bench --bench playback`

use criterion::{Criterion, criterion_group, criterion_main};
use recon::safety::{SafetyCategory, Spectrum};
use recon::scenario::Case;
use recon::scenario::case::DEFAULT_OUTPUTS;
use recon::simulate::{Flight, RunLog};
use recon::tree::{BranchRecord, BranchStatus, Metrics};
use recon::vars::Var;
use std::path::Path;

/// A smooth 2-hour flight at 8 Hz: time plus 49 variables (the default
/// outputs first, so position, attitude and wind are among them), values of
/// the right order of magnitude for a circling aircraft.
fn long_flight() -> Flight {
    let mut vars = vec![Var::Time];
    vars.extend(
        DEFAULT_OUTPUTS
            .iter()
            .chain(recon::vars::ALL)
            .filter(|v| **v != Var::Time),
    );
    vars.dedup();
    let mut seen = Vec::new();
    vars.retain(|v| {
        let fresh = !seen.contains(v);
        seen.push(*v);
        fresh
    });
    vars.truncate(50);
    let n = 2 * 3600 * 8 + 1;
    let rows = (0..n)
        .map(|k| {
            let t = k as f64 / 8.0;
            let a = t / 120.0;
            vars.iter()
                .map(|v| match v {
                    Var::Time => t,
                    Var::North => 3000.0 * a.cos(),
                    Var::East => 3000.0 * a.sin(),
                    Var::AltMsl => 900.0 + 100.0 * (a / 7.0).sin(),
                    Var::Phi => 0.3,
                    Var::Theta => 0.03 * a.sin(),
                    Var::Psi => (a + std::f64::consts::FRAC_PI_2) % std::f64::consts::TAU,
                    _ => (t / 10.0 + v.spec().code as f64).sin(),
                })
                .collect()
        })
        .collect();
    Flight { vars, rows }
}

fn branch(k: usize) -> BranchRecord {
    // 120 s at the tree's 0.5 s track step, with two recognised events
    let times_s: Vec<f64> = (0..241).map(|j| j as f64 * 0.5).collect();
    let track = recon::report::Track {
        north_m: times_s.iter().map(|t| (k as f64) * 0.5 * t).collect(),
        east_m: times_s.iter().map(|t| 70.0 * t).collect(),
        height_agl_m: times_s.iter().map(|t| 10.0 * t).collect(),
        up_m: times_s.iter().map(|t| 10.0 * t).collect(),
        energy_height_m: times_s.iter().map(|t| 10.0 * t + 250.0).collect(),
        times_s,
    };
    BranchRecord {
        tree: format!("T{}", k % 9 + 1),
        branch: k,
        factors: Vec::new(),
        values_si: Vec::new(),
        status: BranchStatus::Completed,
        reason: None,
        category: SafetyCategory::ALL.get(k % 7).copied(),
        integral: Spectrum::default(),
        partial: Vec::new(),
        event_times: vec![("E5".into(), Some(12.5)), ("E99".into(), Some(120.0))],
        metrics: Metrics::default(),
        simulated_s: 120.0,
        wall_s: 0.0,
        flight_csv: None,
        track,
    }
}

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let case = Case::load(&root.join("cases/commuter-engine-failure/case.toml")).unwrap();
    let flight = long_flight();
    assert_eq!(flight.vars.len(), 50);
    let dir = std::env::temp_dir().join(format!("recon-bench-playback-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = c.benchmark_group("playback");
    g.sample_size(10);
    let path = dir.join("long.rrd");
    g.bench_function("rrd_2h_8hz_50_channels", |b| {
        b.iter(|| {
            recon::playback::write_simulation(&path, &case, &flight, &RunLog::default()).unwrap()
        })
    });
    eprintln!(
        "2-hour flight: {} rows x {} channels, .rrd {:.1} MB",
        flight.rows.len(),
        flight.vars.len(),
        std::fs::metadata(&path).map_or(0.0, |m| m.len() as f64 / 1e6)
    );
    let records: Vec<BranchRecord> = (1..=2315).map(branch).collect();
    let tree_path = dir.join("tree.rrd");
    g.bench_function("rrd_tree_2315_branches", |b| {
        b.iter(|| {
            let mut p = recon::playback::TreePlayback::create(&tree_path).unwrap();
            for r in &records {
                p.add_branch(r).unwrap();
            }
            p.finish().unwrap()
        })
    });
    eprintln!(
        "tree: 2315 branches x 241 points, .rrd {:.1} MB",
        std::fs::metadata(&tree_path).map_or(0.0, |m| m.len() as f64 / 1e6)
    );
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
