//! What a grown tree says (seed 000, Tables 14–15, Figure 16): how many
//! branches fell in each safety category, which factor combinations are
//! hazards (IV, V: "dangerous", "catastrophic") and accident precursors
//! (III), and the safety windows W(Φa, Φb) (formulas (6)–(7)) the tree
//! file asks for.

use super::forest::TreePlan;
use super::grow::{BranchRecord, BranchStatus, FactorValue};
use crate::safety::{BranchGrade, SafetyCategory, SafetyWindow, safety_windows};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// One factor combination with its category.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Combination {
    pub branch: usize,
    pub factors: Vec<FactorValue>,
    pub category: Option<SafetyCategory>,
}

/// The summary of one tree.
#[derive(Debug, Clone, Serialize)]
pub struct TreeSummary {
    pub tree: String,
    pub name: String,
    pub case: String,
    pub hypothesis: String,
    pub factors: Vec<String>,
    /// N(F) planned.
    pub branches: usize,
    /// Branches in the store.
    pub stored: usize,
    /// Branches per category code ("I", "II-a", …, "grey").
    pub counts: BTreeMap<String, usize>,
    pub diverged: usize,
    /// Branches that ended in a terrain impact (all category V).
    pub terrain_impacts: usize,
    pub failed: usize,
    /// Categories IV and V.
    pub hazards: Vec<Combination>,
    /// Category III.
    pub precursors: Vec<Combination>,
    pub windows: Vec<SafetyWindow>,
    /// Windows that could not be drawn (e.g. a partly grown tree).
    pub notes: Vec<String>,
    /// Simulated flight time in the store, h.
    pub flight_hours: f64,
    /// Sum of the branches' wall times, s (CPU time of the runs).
    pub run_s: f64,
}

/// Summarizes the stored `records` of `plan`.
pub fn summarize(plan: &TreePlan, records: &[BranchRecord]) -> TreeSummary {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for c in SafetyCategory::ALL {
        counts.insert(c.code().to_string(), 0);
    }
    counts.insert("grey".into(), 0);
    let mut hazards = Vec::new();
    let mut precursors = Vec::new();
    for r in records {
        let key = r
            .category
            .map_or("grey".to_string(), |c| c.code().to_string());
        *counts.entry(key).or_insert(0) += 1;
        let combo = || Combination {
            branch: r.branch,
            factors: r.factors.clone(),
            category: r.category,
        };
        match r.category {
            Some(SafetyCategory::IV | SafetyCategory::V) => hazards.push(combo()),
            Some(SafetyCategory::III) => precursors.push(combo()),
            _ => {}
        }
    }
    let names: Vec<&str> = plan.factors.iter().map(|f| f.id.as_str()).collect();
    let grades: Vec<BranchGrade> = records
        .iter()
        .map(|r| BranchGrade {
            factors: r.factors.iter().map(|f| f.value).collect(),
            category: r.category,
        })
        .collect();
    let mut windows = Vec::new();
    let mut notes = Vec::new();
    for spec in &plan.windows {
        // a partly grown tree may not yet vary a window's factor: a note, not an error
        match safety_windows(&names, &grades, spec) {
            Ok(w) => windows.extend(w),
            Err(e) => notes.push(format!("window {} x {}: {e}", spec.rows, spec.columns)),
        }
    }
    TreeSummary {
        tree: plan.id.clone(),
        name: plan.name.clone(),
        case: plan.case_path.display().to_string(),
        hypothesis: plan.hypothesis_text.clone(),
        factors: names.iter().map(|s| s.to_string()).collect(),
        branches: plan.branch_count(),
        stored: records.len(),
        counts,
        diverged: records
            .iter()
            .filter(|r| r.status == BranchStatus::Diverged)
            .count(),
        terrain_impacts: records
            .iter()
            .filter(|r| r.status == BranchStatus::TerrainImpact)
            .count(),
        failed: records
            .iter()
            .filter(|r| r.status == BranchStatus::Failed)
            .count(),
        hazards,
        precursors,
        windows,
        notes,
        flight_hours: records.iter().map(|r| r.simulated_s).sum::<f64>() / 3600.0,
        run_s: records.iter().map(|r| r.wall_s).sum(),
    }
}

/// Groups combinations by the value of their first factor: "θ_G = 16: γ_G
/// -42 … 42 (15)" style lines, as Tables 14–15 list them.
fn grouped(list: &[Combination]) -> Vec<String> {
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for c in list {
        let Some(first) = c.factors.first() else {
            continue;
        };
        let head = format!("{} = {} {}", first.factor, first.value, first.unit);
        let rest: Vec<String> = c.factors[1..]
            .iter()
            .map(|f| format!("{}={}", f.factor, f.value))
            .collect();
        let item = if rest.is_empty() {
            c.category.map_or("grey".into(), |k| k.code().to_string())
        } else {
            format!(
                "{} ({})",
                rest.join(" "),
                c.category.map_or("grey", |k| k.code())
            )
        };
        match groups.iter_mut().find(|(h, _)| *h == head) {
            Some((_, v)) => v.push(item),
            None => groups.push((head, vec![item])),
        }
    }
    groups
        .into_iter()
        .map(|(h, v)| format!("{h}: {}", v.join(", ")))
        .collect()
}

impl TreeSummary {
    /// A plain-text rendering.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "tree {}: {}", self.tree, self.name);
        let _ = writeln!(s, "  case {}  hypothesis {}", self.case, self.hypothesis);
        let _ = writeln!(
            s,
            "  branches {} planned, {} stored; {:.2} h of flight; {} terrain impacts, {} diverged, {} failed",
            self.branches,
            self.stored,
            self.flight_hours,
            self.terrain_impacts,
            self.diverged,
            self.failed
        );
        let counts: Vec<String> = SafetyCategory::ALL
            .iter()
            .map(|c| format!("{} {}", c.code(), self.counts.get(c.code()).unwrap_or(&0)))
            .chain(std::iter::once(format!(
                "grey {}",
                self.counts.get("grey").unwrap_or(&0)
            )))
            .collect();
        let _ = writeln!(s, "  categories: {}", counts.join(", "));
        for (title, list) in [
            ("hazards (IV, V)", &self.hazards),
            ("accident precursors (III)", &self.precursors),
        ] {
            let _ = writeln!(s, "  {title}: {}", list.len());
            for line in grouped(list) {
                let _ = writeln!(s, "    {line}");
            }
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        for w in &self.windows {
            let fixed: Vec<String> = w.fixed.iter().map(|(k, v)| format!("{k}={v}")).collect();
            let _ = writeln!(
                s,
                "  safety window rows {} x columns {}{}",
                w.rows_factor,
                w.columns_factor,
                if fixed.is_empty() {
                    String::new()
                } else {
                    format!(" at {}", fixed.join(" "))
                }
            );
            let header: Vec<String> = w.column_values.iter().map(|v| format!("{v:>5}")).collect();
            let _ = writeln!(s, "    {:>7} {}", "", header.join(" "));
            for (v, row) in w.row_values.iter().zip(&w.cells) {
                let cells: Vec<String> = row
                    .iter()
                    .map(|c| format!("{:>5}", cell_code(&c.grade)))
                    .collect();
                let _ = writeln!(s, "    {v:>7} {}", cells.join(" "));
            }
        }
        s
    }
}

fn cell_code(g: &crate::safety::CellGrade) -> String {
    use crate::safety::CellGrade;
    match g {
        CellGrade::Category(c) => c.code().to_string(),
        CellGrade::Uncertain => "grey".into(),
        CellGrade::Empty => ".".into(),
    }
}
