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
///
/// Storage is flat (all breakpoints in one vector, values in another) so that a
/// lookup follows at most two pointers; each axis also keeps the inverse of its
/// mean breakpoint spacing, from which [`Table::locate`] guesses the interval
/// before a short exact correction (one or two compares on evenly spaced axes,
/// whatever the table size).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Breakpoints of all arguments, concatenated.
    bps: Vec<f64>,
    values: Vec<f64>,
    /// Breakpoint counts per argument (0 for unused arguments).
    dims: [usize; 3],
    /// Index of each argument's first breakpoint in `bps`.
    start: [usize; 3],
    /// (n − 1) / (last − first) per argument: intervals per unit of the argument;
    /// 0 for an unevenly spaced argument of at most [`SCAN_BREAKPOINTS`] breakpoints,
    /// which [`Table::locate`] scans from its first interval instead of guessing.
    inv_span: [f64; 3],
    arity: usize,
}

/// Where an argument falls in one axis of a table: lower breakpoint index and fraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Located {
    pub index: usize,
    pub fraction: f64,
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
        let mut start = [0; 3];
        let mut inv_span = [0.0; 3];
        let mut bps = Vec::with_capacity(breakpoints.iter().map(Vec::len).sum());
        for (k, b) in breakpoints.iter().enumerate() {
            dims[k] = b.len();
            start[k] = bps.len();
            if b.len() > 1 {
                inv_span[k] = (b.len() - 1) as f64 / (b[b.len() - 1] - b[0]);
                if !inv_span[k].is_finite() || (b.len() <= SCAN_BREAKPOINTS && !evenly_spaced(b)) {
                    inv_span[k] = 0.0;
                }
            }
            bps.extend_from_slice(b);
        }
        Ok(Table {
            bps,
            values,
            dims,
            start,
            inv_span,
            arity: n,
        })
    }

    /// A one-argument table.
    pub fn new_1d(breakpoints: Vec<f64>, values: Vec<f64>) -> Result<Table, TableError> {
        Table::new(vec![breakpoints], values)
    }

    /// Number of arguments.
    #[inline]
    pub fn arity(&self) -> usize {
        self.arity
    }

    /// Breakpoints of argument `i`.
    #[inline]
    pub fn breakpoints(&self, i: usize) -> &[f64] {
        &self.bps[self.start[i]..self.start[i] + self.dims[i]]
    }

    /// Values, row-major (the last argument varies fastest).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Whether argument `i` of `self` and argument `j` of `other` have the same
    /// breakpoints (then one [`Table::locate`] serves both).
    pub fn same_axis(&self, i: usize, other: &Table, j: usize) -> bool {
        i < self.arity && j < other.arity && self.breakpoints(i) == other.breakpoints(j)
    }

    /// Where `x` falls along argument `axis` (clamped: fraction 0 below, 1 above the breakpoints).
    #[inline]
    pub fn locate(&self, axis: usize, x: f64) -> Located {
        let (index, fraction) = locate(self.breakpoints(axis), self.inv_span[axis], x);
        Located { index, fraction }
    }

    /// Interpolated value at `x` (only the first `arity()` entries are read).
    #[inline]
    pub fn eval(&self, x: &[f64; 3]) -> f64 {
        match self.arity {
            1 => self.eval_1d(x[0]),
            2 => self.eval_located_2d(self.locate(0, x[0]), self.locate(1, x[1])),
            _ => self.eval_located_3d(
                self.locate(0, x[0]),
                self.locate(1, x[1]),
                self.locate(2, x[2]),
            ),
        }
    }

    /// Value of a two-argument table from located arguments.
    #[inline]
    pub fn eval_located_2d(&self, a: Located, b: Located) -> f64 {
        let n1 = self.dims[1];
        let (i, fi) = (a.index, a.fraction);
        let (j, fj) = (b.index, b.fraction);
        let i1 = (i + 1).min(self.dims[0] - 1);
        let j1 = (j + 1).min(n1 - 1);
        let v = |a: usize, b: usize| self.values.get(a * n1 + b).copied().unwrap_or(0.0);
        lerp(
            lerp(v(i, j), v(i, j1), fj),
            lerp(v(i1, j), v(i1, j1), fj),
            fi,
        )
    }

    /// Value of a three-argument table from located arguments.
    #[inline(always)]
    pub fn eval_located_3d(&self, a: Located, b: Located, c: Located) -> f64 {
        let n1 = self.dims[1];
        let n2 = self.dims[2];
        let (i, fi) = (a.index, a.fraction);
        let (j, fj) = (b.index, b.fraction);
        let (k, fk) = (c.index, c.fraction);
        let i1 = (i + 1).min(self.dims[0] - 1);
        let j1 = (j + 1).min(n1 - 1);
        let k1 = (k + 1).min(n2 - 1);
        // the four (j, k) corners of a plane are at base + {0, dk, dj, dj + dk}
        let dk = k1 - k;
        let dj = (j1 - j) * n2;
        let plane = |a: usize| self.plane((a * n1 + j) * n2 + k, dj, dk, fj, fk);
        lerp(plane(i), plane(i1), fi)
    }

    /// The bilinear interpolation of a three-argument table in one plane of its first
    /// argument, from the corner at `base` (see [`Table::eval_located_3d`]).
    #[inline(always)]
    fn plane(&self, base: usize, dj: usize, dk: usize, fj: f64, fk: f64) -> f64 {
        match self.values.get(base..=base + dj + dk) {
            Some(v) => lerp(lerp(v[0], v[dk], fk), lerp(v[dj], v[dj + dk], fk), fj),
            None => 0.0,
        }
    }

    /// Value and slope d(value)/dx of a one-argument table at `x` (slope 0 outside the breakpoints).
    pub fn eval_with_slope_1d(&self, x: f64) -> (f64, f64) {
        let bps = self.breakpoints(0);
        if bps.len() == 1 {
            return (self.values[0], 0.0);
        }
        let (i, f) = locate(bps, self.inv_span[0], x);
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
        if self.dims[0] == 1 {
            return self.values[0];
        }
        let (i, f) = locate(self.breakpoints(0), self.inv_span[0], x);
        lerp(self.values[i], self.values[i + 1], f)
    }
}

/// Most breakpoints of an unevenly spaced argument that [`Table::locate`] scans
/// from the first interval (a guess from the mean spacing would mostly miss).
const SCAN_BREAKPOINTS: usize = 8;

/// Whether every interval of `bps` is within 1e-9 of the mean interval (then the
/// guess from the mean spacing finds the interval, up to rounding at a breakpoint).
fn evenly_spaced(bps: &[f64]) -> bool {
    let n = bps.len();
    let mean = (bps[n - 1] - bps[0]) / (n - 1) as f64;
    bps.windows(2)
        .all(|w| ((w[1] - w[0]) - mean).abs() <= 1e-9 * mean.abs())
}

#[inline(always)]
fn lerp(a: f64, b: f64, f: f64) -> f64 {
    a + (b - a) * f
}

/// Lower index and fraction for `x` in increasing `bps`, clamped to [0, 1].
///
/// The index is the last `i` with `bps[i] < x` (so a breakpoint itself is
/// reached from below, fraction 1). It is guessed from the mean spacing
/// (`inv_span` = intervals per unit) and then corrected exactly, so the result
/// does not depend on the guess.
#[inline(always)]
fn locate(bps: &[f64], inv_span: f64, x: f64) -> (usize, f64) {
    let n = bps.len();
    if n < 2 || x.is_nan() || x <= bps[0] {
        return (0, 0.0);
    }
    if x >= bps[n - 1] {
        return (n - 2, 1.0);
    }
    // here bps[0] < x < bps[n - 1]; the guess is in [0, n - 2]
    let mut i = if n == 2 || inv_span == 0.0 {
        0
    } else {
        // (through i32: the cheaper conversion; the product is in [0, n − 1])
        ((((x - bps[0]) * inv_span) as i32).max(0) as usize).min(n - 2)
    };
    let (mut lo, mut hi) = (bps[i], bps[i + 1]);
    // on an evenly spaced axis the guess is the interval: one test confirms it
    if !(lo < x && x <= hi) {
        while i > 0 && bps[i] >= x {
            i -= 1;
        }
        while i + 2 < n && bps[i + 1] < x {
            i += 1;
        }
        (lo, hi) = (bps[i], bps[i + 1]);
    }
    (i, (x - lo) / (hi - lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `locate` (a guess from the mean spacing, one test, a correcting scan) against
    /// its definition by a plain scan: the last breakpoint below x, on an unevenly
    /// spaced axis where the guess is often wrong, at and between the breakpoints,
    /// beyond the ends and at NaN. Exact: the same interval and the same fraction.
    #[test]
    fn locate_is_the_scan_it_replaces() {
        // seven uneven breakpoints (scanned from the first interval), twelve uneven
        // (guessed and corrected) and nine even (guessed)
        let uneven_12 = vec![
            -3.0, -1.0, -0.5, 0.0, 0.1, 2.0, 2.5, 3.0, 4.5, 5.0, 7.0, 7.5,
        ];
        let even_9: Vec<f64> = (0..9).map(|k| -3.0 + 1.25 * f64::from(k)).collect();
        for bps in [
            vec![-3.0, -1.0, -0.5, 0.0, 0.1, 2.0, 7.5],
            uneven_12,
            even_9,
        ] {
            locate_matches_scan(bps);
        }
    }

    fn locate_matches_scan(bps: Vec<f64>) {
        let n = bps.len();
        let t = Table::new_1d(bps.clone(), vec![0.0; n]).unwrap();
        let reference = |x: f64| {
            if x.is_nan() || x <= bps[0] {
                (0, 0.0)
            } else if x >= bps[n - 1] {
                (n - 2, 1.0)
            } else {
                let i = (0..n - 1).rev().find(|&i| bps[i] < x).unwrap();
                (i, (x - bps[i]) / (bps[i + 1] - bps[i]))
            }
        };
        let xs = (0..=4000)
            .map(|k| -4.0 + 12.0 * f64::from(k) / 4000.0)
            .chain(bps.iter().copied())
            .chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        for x in xs {
            let l = t.locate(0, x);
            let (i, f) = reference(x);
            assert_eq!(l.index, i, "x = {x}");
            assert_eq!(l.fraction.to_bits(), f.to_bits(), "x = {x}");
        }
    }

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
