//! Safety windows W(Φa, Φb) (seed 000, "Safety Window", formulas (6)–(7),
//! Figure 16).
//!
//! A safety window maps the branches of a tree onto the plane of two of its
//! operational factors: an m×n matrix whose rows are the values of Φa in
//! decreasing order top to bottom (Φa(1) > … > Φa(m)) and whose columns are
//! the values of Φb in increasing order left to right (Φb(1) < … < Φb(n));
//! cell w_ij holds (Φa(i), Φb(j)) and the category of the flight F(i),(j)
//! (formula (7)).
//!
//! With more than two factors varied a cell stands for several flights.
//! [`OthersMode::PerValue`] draws one window per combination of the other
//! factors' values that occurs in the tree (dependent factors, varied
//! together, give only the combinations that occur), ordered by those values
//! ascending; [`OthersMode::WorstCase`] draws one window whose cells hold
//! the worst category over all the flights that share (Φa(i), Φb(j)).
//! Every window of one call has the same rows and columns (all the values
//! the tree has), so windows can be compared cell by cell; a cell no flight
//! falls in is [`CellGrade::Empty`].
//!
//! Factor values are matched with a relative tolerance of 1e-9 so a sweep
//! computed as x_min + k·Δx and one computed by repeated addition meet.
//! A flight without a category (diverged, or all grey) is
//! [`CellGrade::Uncertain`] unless another flight in the cell has one.

use super::category::SafetyCategory;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One branch as the window sees it: its factor values, in the order of
/// the factor names given to [`safety_windows`], and its category.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchGrade {
    pub factors: Vec<f64>,
    pub category: Option<SafetyCategory>,
}

/// How to treat factors other than the window's two.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OthersMode {
    /// One window per combination of the other factors' values.
    #[default]
    PerValue,
    /// One window, each cell the worst category across the other factors.
    WorstCase,
}

/// Which window to draw: `rows` is Φa (vertical), `columns` is Φb.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowSpec {
    pub rows: String,
    pub columns: String,
    #[serde(default)]
    pub others: OthersMode,
}

/// What a cell shows. Ordered so that `max` is the worst case: a known
/// category beats "uncertain", which beats "no flight".
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellGrade {
    /// No flight of the tree has these values.
    Empty,
    /// Only flights without a category (diverged or all grey).
    Uncertain,
    Category(SafetyCategory),
}

/// w_ij: the grade and how many flights it summarises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowCell {
    pub grade: CellGrade,
    /// Flights in the cell.
    pub flights: usize,
    /// Of which without a category.
    pub uncertain: usize,
}

impl WindowCell {
    const EMPTY: WindowCell = WindowCell {
        grade: CellGrade::Empty,
        flights: 0,
        uncertain: 0,
    };

    fn add(&mut self, category: Option<SafetyCategory>) {
        self.flights += 1;
        let grade = match category {
            Some(c) => CellGrade::Category(c),
            None => {
                self.uncertain += 1;
                CellGrade::Uncertain
            }
        };
        self.grade = self.grade.max(grade);
    }
}

/// A safety window W(Φa, Φb).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SafetyWindow {
    pub rows_factor: String,
    pub columns_factor: String,
    /// Φa(1) > … > Φa(m), top to bottom.
    pub row_values: Vec<f64>,
    /// Φb(1) < … < Φb(n), left to right.
    pub column_values: Vec<f64>,
    /// The other factors' values this window is drawn for (per-value mode;
    /// empty in worst-case mode or when only two factors exist).
    pub fixed: Vec<(String, f64)>,
    /// `cells[i][j]` = w_ij, m rows of n cells.
    pub cells: Vec<Vec<WindowCell>>,
}

impl SafetyWindow {
    /// The cell at (Φa = a, Φb = b), matched with the module's tolerance.
    pub fn cell(&self, a: f64, b: f64) -> Option<&WindowCell> {
        let i = self.row_values.iter().position(|&v| same(v, a))?;
        let j = self.column_values.iter().position(|&v| same(v, b))?;
        self.cells.get(i)?.get(j)
    }
}

/// A window that cannot be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WindowError {
    #[error(
        "the window names factor '{name}', which the tree does not vary (its factors: {known})"
    )]
    UnknownFactor { name: String, known: String },
    #[error(
        "factor '{name}' takes only one value ({value}) in the tree: a window needs a factor that is varied"
    )]
    NotVaried { name: String, value: f64 },
    #[error("factor '{name}' has no values: the tree has no branches")]
    NoBranches { name: String },
    #[error("the window's rows and columns are both factor '{name}'")]
    SameFactor { name: String },
    #[error("branch {branch} has {found} factor values, the tree has {expected} factors")]
    BranchLength {
        branch: usize,
        found: usize,
        expected: usize,
    },
    #[error("branch {branch}: factor '{name}' is not a finite number ({value})")]
    BadValue {
        branch: usize,
        name: String,
        value: f64,
    },
}

fn same(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0)
}

/// Sorted distinct values (ascending), merged within the tolerance.
fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|x, kept| same(*x, *kept));
    v
}

/// Index of `x` in a `distinct` list (ascending).
fn index_in(sorted: &[f64], x: f64) -> Option<usize> {
    let k = sorted.partition_point(|&v| v < x);
    [k.checked_sub(1), Some(k)]
        .into_iter()
        .flatten()
        .find(|&i| sorted.get(i).is_some_and(|&v| same(v, x)))
}

/// Draws the safety windows of `spec` for branches whose factor values are
/// in the order of `factor_names`.
pub fn safety_windows<S: AsRef<str>>(
    factor_names: &[S],
    branches: &[BranchGrade],
    spec: &WindowSpec,
) -> Result<Vec<SafetyWindow>, WindowError> {
    let names: Vec<&str> = factor_names.iter().map(AsRef::as_ref).collect();
    let find = |name: &str| {
        names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| WindowError::UnknownFactor {
                name: name.to_string(),
                known: names.join(", "),
            })
    };
    let ia = find(&spec.rows)?;
    let ib = find(&spec.columns)?;
    if ia == ib {
        return Err(WindowError::SameFactor {
            name: spec.rows.clone(),
        });
    }
    for (branch, b) in branches.iter().enumerate() {
        if b.factors.len() != names.len() {
            return Err(WindowError::BranchLength {
                branch,
                found: b.factors.len(),
                expected: names.len(),
            });
        }
        if let Some((k, &value)) = b.factors.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(WindowError::BadValue {
                branch,
                name: names[k].to_string(),
                value,
            });
        }
    }
    // distinct values of every factor (ascending)
    let values: Vec<Vec<f64>> = (0..names.len())
        .map(|k| distinct(branches.iter().map(|b| b.factors[k])))
        .collect();
    for k in [ia, ib] {
        match values[k].as_slice() {
            [] => {
                return Err(WindowError::NoBranches {
                    name: names[k].to_string(),
                });
            }
            [only] => {
                return Err(WindowError::NotVaried {
                    name: names[k].to_string(),
                    value: *only,
                });
            }
            _ => {}
        }
    }
    let rows_desc: Vec<f64> = values[ia].iter().rev().copied().collect();
    let m = rows_desc.len();
    let n = values[ib].len();
    let others: Vec<usize> = (0..names.len()).filter(|&k| k != ia && k != ib).collect();

    // group branches by the other factors' value indices (BTreeMap: sorted)
    let mut groups: BTreeMap<Vec<usize>, Vec<usize>> = BTreeMap::new();
    for (i, b) in branches.iter().enumerate() {
        let key = match spec.others {
            OthersMode::WorstCase => Vec::new(),
            OthersMode::PerValue => others
                .iter()
                .map(|&k| index_in(&values[k], b.factors[k]).unwrap_or(0))
                .collect(),
        };
        groups.entry(key).or_default().push(i);
    }

    let mut windows = Vec::with_capacity(groups.len());
    for (key, members) in groups {
        let mut cells = vec![vec![WindowCell::EMPTY; n]; m];
        for &i in &members {
            let b = &branches[i];
            let (Some(ra), Some(cb)) = (
                index_in(&values[ia], b.factors[ia]),
                index_in(&values[ib], b.factors[ib]),
            ) else {
                continue; // cannot happen: values come from these branches
            };
            if let Some(cell) = cells.get_mut(m - 1 - ra).and_then(|r| r.get_mut(cb)) {
                cell.add(b.category);
            }
        }
        let fixed = key
            .iter()
            .zip(&others)
            .map(|(&vi, &k)| {
                (
                    names[k].to_string(),
                    values[k].get(vi).copied().unwrap_or(f64::NAN),
                )
            })
            .collect();
        windows.push(SafetyWindow {
            rows_factor: spec.rows.clone(),
            columns_factor: spec.columns.clone(),
            row_values: rows_desc.clone(),
            column_values: values[ib].clone(),
            fixed,
            cells,
        });
    }
    Ok(windows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerant_value_matching() {
        // 0.1 + 0.2 vs 0.3: differ by 5.6e-17, within 1e-9
        let v = distinct([0.3, 0.1 + 0.2, 0.1].into_iter());
        assert_eq!(v.len(), 2);
        assert_eq!(index_in(&v, 0.3000001), None);
        assert_eq!(index_in(&v, 0.1 + 0.2), Some(1));
        assert_eq!(index_in(&v, 0.1), Some(0));
    }
}
