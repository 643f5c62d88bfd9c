//! Safety windows (formulas (6)–(7)) on hand-made trees: layout (rows Φa
//! descending, columns Φb ascending), cell contents against the category
//! function the branches were made with, per-value and worst-case windows,
//! and errors.

use SafetyCategory::*;
use recon::safety::{
    BranchGrade, CellGrade, OthersMode, SafetyCategory, WindowError, WindowSpec, safety_windows,
};

/// A made-up category of (θ_G, γ_G[, k_W]) so every cell is predictable.
fn rule(theta: f64, gamma: f64, kw: f64) -> SafetyCategory {
    let worse = (gamma.abs() / 12.0).floor() as usize
        + if theta >= 16.0 { 5 } else { 0 }
        + (kw > 1.0) as usize;
    SafetyCategory::ALL[worse.min(5)]
}

/// Tree 1 sweeps (Table 13): θ_G 2..16 step 1, γ_G -42..42 step 6 → 225 branches.
fn tree1() -> Vec<BranchGrade> {
    let mut b = Vec::new();
    for i in 0..15 {
        for j in 0..15 {
            let (theta, gamma) = (2.0 + i as f64, -42.0 + 6.0 * j as f64);
            b.push(BranchGrade {
                factors: vec![theta, gamma],
                category: Some(rule(theta, gamma, 1.0)),
            });
        }
    }
    b
}

fn spec(rows: &str, columns: &str, others: OthersMode) -> WindowSpec {
    WindowSpec {
        rows: rows.into(),
        columns: columns.into(),
        others,
    }
}

#[test]
fn two_factor_window_layout_and_cells() {
    let names = ["theta_g", "gamma_g"];
    let w = safety_windows(
        &names,
        &tree1(),
        &spec("theta_g", "gamma_g", OthersMode::PerValue),
    )
    .unwrap();
    assert_eq!(w.len(), 1);
    let w = &w[0];
    assert_eq!((w.row_values.len(), w.column_values.len()), (15, 15));
    // exact: integers
    assert_eq!((w.row_values[0], w.row_values[14]), (16.0, 2.0));
    assert_eq!((w.column_values[0], w.column_values[14]), (-42.0, 42.0));
    assert!(w.fixed.is_empty());
    for (i, &theta) in w.row_values.iter().enumerate() {
        for (j, &gamma) in w.column_values.iter().enumerate() {
            let cell = w.cells[i][j];
            assert_eq!(
                cell.grade,
                CellGrade::Category(rule(theta, gamma, 1.0)),
                "θ {theta} γ {gamma}"
            );
            assert_eq!(cell.flights, 1);
        }
    }
    assert_eq!(
        w.cell(16.0, 0.0).map(|c| c.grade),
        Some(CellGrade::Category(V))
    );
    assert_eq!(
        w.cell(8.0, -6.0).map(|c| c.grade),
        Some(CellGrade::Category(I))
    );
    // swapping the axes transposes the window
    let t = safety_windows(
        &names,
        &tree1(),
        &spec("gamma_g", "theta_g", OthersMode::PerValue),
    )
    .unwrap();
    assert_eq!(t[0].row_values[0], 42.0);
    assert_eq!(t[0].cells[0][0].grade, w.cells[14][14].grade);
}

#[test]
fn third_factor_per_value_and_worst_case() {
    // tree 6-like: k_W ∈ {0.25, …, 1.5} (computed by repeated addition), θ_G, γ_G
    let names = ["k_w", "theta_g", "gamma_g"];
    let mut branches = Vec::new();
    let mut kw = 0.25;
    for _ in 0..6 {
        for theta in [1.0, 2.5, 4.0] {
            for gamma in [-12.0, 0.0, 12.0] {
                branches.push(BranchGrade {
                    factors: vec![kw, theta, gamma],
                    category: Some(rule(theta, gamma, kw)),
                });
            }
        }
        kw += 0.25;
    }
    branches[0].category = None; // one diverged branch: k_W 0.25, θ 1, γ -12
    let per = safety_windows(
        &names,
        &branches,
        &spec("theta_g", "gamma_g", OthersMode::PerValue),
    )
    .unwrap();
    assert_eq!(per.len(), 6);
    // tolerance 1e-12: sweep values by repeated addition of 0.25 are exact anyway
    for (k, w) in per.iter().enumerate() {
        assert_eq!(w.fixed.len(), 1);
        assert_eq!(w.fixed[0].0, "k_w");
        assert!((w.fixed[0].1 - (0.25 + 0.25 * k as f64)).abs() < 1e-12);
        assert_eq!(w.row_values, vec![4.0, 2.5, 1.0]);
    }
    assert_eq!(
        per[0].cell(1.0, -12.0).map(|c| c.grade),
        Some(CellGrade::Uncertain)
    );
    assert_eq!(
        per[5].cell(1.0, 12.0).map(|c| c.grade),
        Some(CellGrade::Category(IIb))
    );
    let worst = safety_windows(
        &names,
        &branches,
        &spec("theta_g", "gamma_g", OthersMode::WorstCase),
    )
    .unwrap();
    assert_eq!(worst.len(), 1);
    let cell = worst[0].cell(1.0, -12.0).copied().unwrap();
    // k_W > 1 makes γ = ±12 II-b; the uncertain branch does not hide it
    assert_eq!(
        (cell.grade, cell.flights, cell.uncertain),
        (CellGrade::Category(IIb), 6, 1)
    );
    assert_eq!(
        worst[0].cell(4.0, 0.0).map(|c| c.grade),
        Some(CellGrade::Category(IIa))
    );
}

#[test]
fn dependent_factors_give_only_the_combinations_that_occur() {
    // tree 9-like: H_FL and Δδe varied together (+), crossed with Ḣ_G
    let names = ["hdot_g", "h_fl", "d_elev"];
    let mut branches = Vec::new();
    for hdot in [-6.0, -5.0, -4.0] {
        for k in 0..3 {
            let (h, de) = (7.0 + k as f64, -12.0 + k as f64);
            branches.push(BranchGrade {
                factors: vec![hdot, h, de],
                category: Some(I),
            });
        }
    }
    branches.pop(); // a missing branch leaves an empty cell
    let w = safety_windows(
        &names,
        &branches,
        &spec("hdot_g", "h_fl", OthersMode::PerValue),
    )
    .unwrap();
    assert_eq!(w.len(), 3); // not 3 × 3: Δδe takes one value per H_FL
    let last = &w[2];
    assert_eq!(last.fixed, vec![("d_elev".to_string(), -10.0)]);
    assert_eq!(
        last.cell(-4.0, 9.0).map(|c| c.grade),
        Some(CellGrade::Empty)
    );
    assert_eq!(
        last.cell(-4.0, 7.0).map(|c| c.grade),
        Some(CellGrade::Empty)
    ); // other H_FL: other window
    assert_eq!(
        last.cell(-5.0, 9.0).map(|c| c.grade),
        Some(CellGrade::Category(I))
    );
}

#[test]
fn windows_on_factors_not_varied_are_errors() {
    let names = ["k_w", "theta_g", "gamma_g"];
    let branches: Vec<BranchGrade> = (0..4)
        .map(|i| BranchGrade {
            factors: vec![1.0, i as f64, -(i as f64)],
            category: Some(I),
        })
        .collect();
    let err = |s: WindowSpec, b: &[BranchGrade]| safety_windows(&names, b, &s).unwrap_err();
    let e = err(spec("theta", "gamma_g", OthersMode::PerValue), &branches);
    assert!(matches!(e, WindowError::UnknownFactor { .. }));
    assert!(e.to_string().contains("k_w, theta_g, gamma_g"), "{e}");
    let e = err(spec("k_w", "gamma_g", OthersMode::PerValue), &branches);
    assert_eq!(
        e,
        WindowError::NotVaried {
            name: "k_w".into(),
            value: 1.0
        }
    );
    let e = err(spec("gamma_g", "gamma_g", OthersMode::PerValue), &branches);
    assert!(matches!(e, WindowError::SameFactor { .. }));
    let e = err(spec("theta_g", "gamma_g", OthersMode::PerValue), &[]);
    assert!(matches!(e, WindowError::NoBranches { .. }));
    let mut bad = branches.clone();
    bad[2].factors.pop();
    let e = err(spec("theta_g", "gamma_g", OthersMode::PerValue), &bad);
    assert_eq!(
        e,
        WindowError::BranchLength {
            branch: 2,
            found: 2,
            expected: 3
        }
    );
    let mut bad = branches.clone();
    bad[1].factors[1] = f64::NAN;
    assert!(matches!(
        err(spec("theta_g", "gamma_g", OthersMode::PerValue), &bad),
        WindowError::BadValue { branch: 1, .. }
    ));
}

#[test]
fn window_spec_from_toml() {
    let s: WindowSpec =
        toml::from_str("rows = \"theta_g\"\ncolumns = \"gamma_g\"\nothers = \"worst_case\"\n")
            .unwrap();
    assert_eq!(s, spec("theta_g", "gamma_g", OthersMode::WorstCase));
    assert!(
        toml::from_str::<WindowSpec>("rows = \"a\"\ncolumns = \"b\"\nother = \"worst_case\"\n")
            .is_err()
    );
}
