//! Lookup tables of one to three arguments: linear interpolation between
//! breakpoints, clamped at the ends (DESIGN.md, "Aerodynamics as data").
//!
//! Breakpoints are stored in SI (the file states each argument's unit and the
//! loader converts). A lookup allocates nothing and costs a short scan per axis.

use serde::Deserialize;

/// A table as written in an aircraft file.
///
/// ```toml
/// table = { args = ["alpha"], units = ["rad"], breakpoints = [[-0.2, 0.0, 0.22, 0.6]],
///           values = [-0.72, 0.26, 1.4, 0.8] }
/// ```
/// For two and three arguments `values` is row-major: the last argument varies fastest.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableDef {
    pub args: Vec<String>,
    /// Unit of each argument's breakpoints (see `units`); default SI / "1".
    #[serde(default)]
    pub units: Vec<String>,
    pub breakpoints: Vec<Vec<f64>>,
    pub values: Vec<f64>,
}

/// Why a table is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("a table needs 1 to 3 arguments, found {0}")]
    Arity(usize),
    #[error("{args} arguments but {breakpoints} breakpoint lists")]
    BreakpointLists { args: usize, breakpoints: usize },
    #[error("{args} arguments but {units} units")]
    Units { args: usize, units: usize },
    #[error(
        "breakpoints of argument {arg} must be strictly increasing and finite (at index {index})"
    )]
    NotIncreasing { arg: usize, index: usize },
    #[error("breakpoints of argument {arg} are empty")]
    Empty { arg: usize },
    #[error("expected {expected} values (product of breakpoint counts), found {found}")]
    ValueCount { expected: usize, found: usize },
    #[error("value {index} is not finite")]
    NotFinite { index: usize },
}

/// A validated table with breakpoints in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    breakpoints: Vec<Vec<f64>>,
    values: Vec<f64>,
    /// Breakpoint counts per argument (0 for unused arguments).
    dims: [usize; 3],
}

impl Table {
    /// Builds a table from breakpoints (SI) and row-major values.
    pub fn new(breakpoints: Vec<Vec<f64>>, values: Vec<f64>) -> Result<Table, TableError> {
        let n = breakpoints.len();
        if !(1..=3).contains(&n) {
            return Err(TableError::Arity(n));
        }
        for (arg, bps) in breakpoints.iter().enumerate() {
            if bps.is_empty() {
                return Err(TableError::Empty { arg });
            }
            for (index, pair) in bps.windows(2).enumerate() {
                if pair[1].partial_cmp(&pair[0]) != Some(std::cmp::Ordering::Greater) {
                    return Err(TableError::NotIncreasing {
                        arg,
                        index: index + 1,
                    });
                }
            }
            if let Some(index) = bps.iter().position(|b| !b.is_finite()) {
                return Err(TableError::NotIncreasing { arg, index });
            }
        }
        let expected: usize = breakpoints.iter().map(Vec::len).product();
        if values.len() != expected {
            return Err(TableError::ValueCount {
                expected,
                found: values.len(),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(TableError::NotFinite { index });
        }
        let mut dims = [0; 3];
        for (k, b) in breakpoints.iter().enumerate() {
            dims[k] = b.len();
        }
        Ok(Table {
            breakpoints,
            values,
            dims,
        })
    }

    /// A one-argument table.
    pub fn new_1d(breakpoints: Vec<f64>, values: Vec<f64>) -> Result<Table, TableError> {
        Table::new(vec![breakpoints], values)
    }

    /// Number of arguments.
    pub fn arity(&self) -> usize {
        self.breakpoints.len()
    }

    /// Breakpoints of argument `i`.
    pub fn breakpoints(&self, i: usize) -> &[f64] {
        &self.breakpoints[i]
    }

    /// Interpolated value at `x` (only the first `arity()` entries are read).
    #[inline]
    pub fn eval(&self, x: &[f64; 3]) -> f64 {
        match self.breakpoints.len() {
            1 => self.eval_1d(x[0]),
            2 => {
                let n1 = self.breakpoints[1].len();
                let (i, fi) = locate(&self.breakpoints[0], x[0]);
                let (j, fj) = locate(&self.breakpoints[1], x[1]);
                let i1 = (i + 1).min(self.breakpoints[0].len() - 1);
                let j1 = (j + 1).min(n1 - 1);
                let v = |a: usize, b: usize| self.values[a * n1 + b];
                lerp(
                    lerp(v(i, j), v(i, j1), fj),
                    lerp(v(i1, j), v(i1, j1), fj),
                    fi,
                )
            }
            _ => {
                let n1 = self.breakpoints[1].len();
                let n2 = self.breakpoints[2].len();
                let (i, fi) = locate(&self.breakpoints[0], x[0]);
                let (j, fj) = locate(&self.breakpoints[1], x[1]);
                let (k, fk) = locate(&self.breakpoints[2], x[2]);
                let i1 = (i + 1).min(self.breakpoints[0].len() - 1);
                let j1 = (j + 1).min(n1 - 1);
                let k1 = (k + 1).min(n2 - 1);
                let v = |a: usize, b: usize, c: usize| self.values[(a * n1 + b) * n2 + c];
                let plane = |a: usize| {
                    lerp(
                        lerp(v(a, j, k), v(a, j, k1), fk),
                        lerp(v(a, j1, k), v(a, j1, k1), fk),
                        fj,
                    )
                };
                lerp(plane(i), plane(i1), fi)
            }
        }
    }

    /// Value and slope d(value)/dx of a one-argument table at `x` (slope 0 outside the breakpoints).
    pub fn eval_with_slope_1d(&self, x: f64) -> (f64, f64) {
        let bps = &self.breakpoints[0];
        if bps.len() == 1 {
            return (self.values[0], 0.0);
        }
        let (i, f) = locate(bps, x);
        let (a, b) = (self.values[i], self.values[i + 1]);
        let inside = x > bps[0] && x < bps[bps.len() - 1];
        let slope = if inside {
            (b - a) / (bps[i + 1] - bps[i])
        } else {
            0.0
        };
        (lerp(a, b, f), slope)
    }

    /// Value of a one-argument table (the common case: a fast path).
    #[inline]
    pub fn eval_1d(&self, x: f64) -> f64 {
        let bps = &self.breakpoints[0];
        if self.dims[0] == 1 {
            return self.values[0];
        }
        let (i, f) = locate(bps, x);
        lerp(self.values[i], self.values[i + 1], f)
    }
}

fn lerp(a: f64, b: f64, f: f64) -> f64 {
    a + (b - a) * f
}

/// Lower index and fraction for `x` in increasing `bps`, clamped to [0, 1].
#[inline(always)]
fn locate(bps: &[f64], x: f64) -> (usize, f64) {
    let n = bps.len();
    if n == 1 || x.is_nan() || x <= bps[0] {
        return (0, 0.0);
    }
    if x >= bps[n - 1] {
        return (n - 2, 1.0);
    }
    // small tables: a linear scan beats a binary search
    let i = if n <= 8 {
        let mut i = 0;
        while bps[i + 1] < x {
            i += 1;
        }
        i
    } else {
        bps.partition_point(|b| *b < x) - 1
    };
    (i, (x - bps[i]) / (bps[i + 1] - bps[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_d_interpolates_and_clamps() {
        // JSBSim L410 CLalpha table: value at 0.11 rad is the midpoint 0.83.
        let t = Table::new_1d(vec![-0.2, 0.0, 0.22, 0.6], vec![-0.72, 0.26, 1.4, 0.8]).unwrap();
        assert!((t.eval(&[0.11, 0.0, 0.0]) - 0.83).abs() < 1e-12);
        assert_eq!(t.eval(&[-1.0, 0.0, 0.0]), -0.72);
        assert_eq!(t.eval(&[1.0, 0.0, 0.0]), 0.8);
        assert_eq!(t.eval(&[0.22, 0.0, 0.0]), 1.4);
    }

    #[test]
    fn two_and_three_d_are_exact_for_multilinear_functions() {
        // f(x, y, z) = 1 + 2x + 3y + 4z + 5xy is reproduced exactly by multilinear interpolation.
        let f = |x: f64, y: f64, z: f64| 1.0 + 2.0 * x + 3.0 * y + 4.0 * z + 5.0 * x * y;
        let bx = vec![0.0, 1.0, 3.0];
        let by = vec![-1.0, 2.0];
        let bz = vec![0.0, 0.5, 1.0, 4.0];
        let mut vals = Vec::new();
        for &x in &bx {
            for &y in &by {
                for &z in &bz {
                    vals.push(f(x, y, z));
                }
            }
        }
        let t = Table::new(vec![bx.clone(), by.clone(), bz], vals).unwrap();
        for (x, y, z) in [(0.3, 0.1, 0.7), (2.5, -0.5, 3.0), (1.0, 2.0, 0.25)] {
            assert!((t.eval(&[x, y, z]) - f(x, y, z)).abs() < 1e-12);
        }
        let g = |x: f64, y: f64| 2.0 - x + 0.5 * y + x * y;
        let mut vals2 = Vec::new();
        for &x in &bx {
            for &y in &by {
                vals2.push(g(x, y));
            }
        }
        let t2 = Table::new(vec![bx, by], vals2).unwrap();
        assert!((t2.eval(&[1.7, 0.4, 0.0]) - g(1.7, 0.4)).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_rejected_with_the_reason() {
        assert_eq!(
            Table::new_1d(vec![0.0, 0.0], vec![1.0, 2.0]).unwrap_err(),
            TableError::NotIncreasing { arg: 0, index: 1 }
        );
        assert_eq!(
            Table::new_1d(vec![0.0, 1.0], vec![1.0]).unwrap_err(),
            TableError::ValueCount {
                expected: 2,
                found: 1
            }
        );
        assert!(Table::new(vec![], vec![]).is_err());
        assert!(Table::new_1d(vec![0.0, f64::NAN], vec![1.0, 2.0]).is_err());
    }
}
