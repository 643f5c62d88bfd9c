//! Speed of `recon fit` (issue 5, "Speed"): the whole reconstruction of the
//! demo case `cases/microburst-takeoff` (70 s window, wind nodes every 2 s in
//! three axes, 20 model, downburst and initial-state unknowns: 128 in all),
//! first stage, Levenberg–Marquardt with the parallel Jacobian, covariance and
//! report assembly, as `recon fit` runs it (without writing files). Target:
//! ≤ 30 s wall on the 2-core machine.
//!
//! `cargo bench --bench fit` (10 samples of one fit each: about 2 minutes)

use criterion::{Criterion, criterion_group, criterion_main};
use recon::scenario::Case;
use std::path::Path;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/microburst-takeoff/case.toml");
    let case = Case::load(&path).expect("the demo case loads");
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(60));
    g.bench_function("microburst_takeoff_demo", |b| {
        b.iter(|| {
            let out = recon::fit::run(&path, &case).expect("the demo fit runs");
            assert_eq!(out.report.termination, "Solver converged");
            out.report.iterations
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
