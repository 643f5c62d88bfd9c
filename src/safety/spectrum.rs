//! Partial and integral safety spectra (seed 000, "Safety spectra", formula (5)).
//!
//! For every recorded instant t and every monitored variable x_k the fuzzy
//! constraints give a colour ξ(x_k(t)); the partial spectrum Σ_k is that
//! colour's time history, and the integral spectrum Σ takes at each instant
//! the hottest colour over all variables, ξ(t) = max_k ξ(x_k(t)), with
//! black > red > yellow > green > grey.
//!
//! # Time extent of a sample
//!
//! Formula (5) concatenates one colour bar per record, ξ(t*) ‖ ξ(t*+Δ) ‖ … ‖
//! ξ(t^*): each sample is a bar that lasts until the next sample (zero-order
//! hold), and the last one lasts as long as the step before it, so a flight
//! of n samples at a step Δ has a spectrum nΔ long and every sample weighs
//! the same. (A one-sample flight has a zero-length spectrum; its colour is
//! still there, so "at least one black" still counts it.)
//!
//! # Storage
//!
//! Spectra are run-length encoded as [`Run`]s `(colour, start, end)`, sorted
//! by time and not overlapping. A partial spectrum may have gaps where none
//! of its variable's constraints is valid (unless the constraint set asks
//! for grey there, [`OutsideValidity::Grey`]); the integral spectrum has no
//! gaps: an instant at which no variable is monitored is grey, "uncertain".
//! A variable the flight does not contain is grey wherever its constraints
//! are valid, and is listed in [`Grading::missing`].
//!
//! # Speed
//!
//! [`Grader`] keeps its per-sample scratch buffers between flights; each
//! constraint touches only the samples inside its validity interval (found
//! by binary search on the times), so grading costs one comparison chain per
//! sample and constraint plus one pass per spectrum.

use super::category::{CategoryConfig, SafetyCategory, categorize};
pub use super::fuzzy::SafetyColor;
use super::fuzzy::{OutsideValidity, TimedConstraint};
use crate::simulate::Flight;
use crate::vars::Var;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// One run of a colour: `start_s ≤ t < end_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Run {
    pub color: SafetyColor,
    pub start_s: f64,
    pub end_s: f64,
}

impl Run {
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }
}

/// A run-length encoded safety spectrum.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Spectrum {
    /// Sorted by time, not overlapping; adjacent runs differ in colour
    /// unless a gap separates them.
    pub runs: Vec<Run>,
}

impl Spectrum {
    /// Builds a spectrum from per-sample colours (`None`: not monitored, a
    /// gap). `times` must be finite and non-decreasing (checked by the
    /// [`Grader`]; here a shorter of the two slices bounds the length).
    pub fn from_samples(times: &[f64], colors: &[Option<SafetyColor>]) -> Spectrum {
        let codes: Vec<u8> = colors.iter().map(|c| c.map_or(0, |c| c.code())).collect();
        let n = times.len().min(codes.len());
        let mut spectrum = Spectrum::default();
        spectrum.fill_from_codes(&times[..n], &codes[..n]);
        spectrum
    }

    /// Run-length encodes codes 0..=5 (0 = gap) at `times`.
    fn fill_from_codes(&mut self, times: &[f64], codes: &[u8]) {
        self.runs.clear();
        let n = times.len().min(codes.len());
        if n == 0 {
            return;
        }
        let end_of = |i: usize| -> f64 {
            if i + 1 < n {
                times[i + 1]
            } else if n >= 2 {
                times[n - 1] + (times[n - 1] - times[n - 2])
            } else {
                times[0]
            }
        };
        let mut start = 0;
        for i in 1..=n {
            if i == n || codes[i] != codes[start] {
                if let Some(color) = SafetyColor::from_code(codes[start]) {
                    self.runs.push(Run {
                        color,
                        start_s: times[start],
                        end_s: end_of(i - 1),
                    });
                }
                start = i;
            }
        }
    }

    /// From the first run's start to the last run's end (0 if empty).
    pub fn duration_s(&self) -> f64 {
        match (self.runs.first(), self.runs.last()) {
            (Some(first), Some(last)) => last.end_s - first.start_s,
            _ => 0.0,
        }
    }

    /// Total time spent in `color`.
    pub fn residence_s(&self, color: SafetyColor) -> f64 {
        self.runs
            .iter()
            .filter(|r| r.color == color)
            .map(Run::duration_s)
            .sum()
    }

    /// The longest single stay in `color` (0 if never).
    pub fn longest_s(&self, color: SafetyColor) -> f64 {
        self.runs
            .iter()
            .filter(|r| r.color == color)
            .map(Run::duration_s)
            .fold(0.0, f64::max)
    }

    /// Whether `color` occurs at all (even in a zero-length run).
    pub fn contains(&self, color: SafetyColor) -> bool {
        self.runs.iter().any(|r| r.color == color)
    }

    /// The hottest colour present.
    pub fn hottest(&self) -> Option<SafetyColor> {
        self.runs.iter().map(|r| r.color).max()
    }

    /// The colour at time `t` (`None` outside the runs or in a gap). At a
    /// run boundary the later run's colour applies; the last run includes
    /// its end.
    pub fn color_at(&self, t: f64) -> Option<SafetyColor> {
        let k = self.runs.partition_point(|r| r.start_s <= t);
        let run = self.runs.get(k.checked_sub(1)?)?;
        let is_last = k == self.runs.len();
        (t < run.end_s || (is_last && t <= run.end_s)).then_some(run.color)
    }
}

/// The partial spectrum Σ_k of one monitored variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartialSpectrum {
    pub var: Var,
    pub spectrum: Spectrum,
}

/// A flight (simulated or recorded) as the grader reads it: one time base
/// and SI columns of equal length.
pub trait SampledFlight {
    /// Sample times, s; finite and non-decreasing.
    fn times_s(&self) -> &[f64];
    /// The column of `var` (SI), if the flight has it.
    fn values(&self, var: Var) -> Option<&[f64]>;
}

/// Columns over one time base, borrowed (from a recording) or owned (taken
/// out of a row-major [`Flight`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series<'a> {
    times_s: Cow<'a, [f64]>,
    columns: Vec<(Var, Cow<'a, [f64]>)>,
}

impl<'a> Series<'a> {
    /// A series on the time base `times_s`.
    pub fn new(times_s: &'a [f64]) -> Series<'a> {
        Series {
            times_s: Cow::Borrowed(times_s),
            columns: Vec::new(),
        }
    }

    /// Adds (or replaces) the column of `var`.
    pub fn with(mut self, var: Var, values: &'a [f64]) -> Series<'a> {
        self.columns.retain(|(v, _)| *v != var);
        self.columns.push((var, Cow::Borrowed(values)));
        self
    }

    /// Takes the time column and the columns of `vars` out of a flight
    /// (variables the flight lacks are left out).
    pub fn from_flight(flight: &Flight, vars: &[Var]) -> Result<Series<'static>, GradeError> {
        let column = |var: Var| -> Result<Option<Vec<f64>>, GradeError> {
            let Some(j) = flight.vars.iter().position(|v| *v == var) else {
                return Ok(None);
            };
            flight
                .rows
                .iter()
                .enumerate()
                .map(|(i, row)| row.get(j).copied().ok_or(GradeError::ShortRow { row: i }))
                .collect::<Result<Vec<f64>, GradeError>>()
                .map(Some)
        };
        let times = column(Var::Time)?.ok_or(GradeError::NoTime)?;
        let mut columns = Vec::with_capacity(vars.len());
        for &var in vars {
            if columns.iter().any(|(v, _)| *v == var) {
                continue;
            }
            if let Some(values) = column(var)? {
                columns.push((var, Cow::Owned(values)));
            }
        }
        Ok(Series {
            times_s: Cow::Owned(times),
            columns,
        })
    }
}

impl SampledFlight for Series<'_> {
    fn times_s(&self) -> &[f64] {
        &self.times_s
    }
    fn values(&self, var: Var) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(v, _)| *v == var)
            .map(|(_, c)| c.as_ref())
    }
}

/// A flight that cannot be graded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GradeError {
    #[error("the flight has no time column")]
    NoTime,
    #[error("row {row} of the flight is shorter than its variable list")]
    ShortRow { row: usize },
    #[error("sample {index}: time {time_s} s is not a finite number")]
    BadTime { index: usize, time_s: f64 },
    #[error("sample {index}: time goes back from {previous_s} s to {time_s} s")]
    TimeBackwards {
        index: usize,
        previous_s: f64,
        time_s: f64,
    },
    #[error("variable '{var}' has {values} samples but the time base has {times}")]
    LengthMismatch {
        var: Var,
        values: usize,
        times: usize,
    },
}

/// The safety grade of one flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grading {
    /// One per monitored variable, in first-mention order of the
    /// constraints (empty when the grader was told not to keep them).
    pub partial: Vec<PartialSpectrum>,
    pub integral: Spectrum,
    /// `None` when the integral spectrum holds no basic colour (all grey or empty).
    pub category: Option<SafetyCategory>,
    /// Monitored variables the flight does not contain (grey while monitored).
    pub missing: Vec<Var>,
}

/// Grades flights against time-resolved constraints; keeps scratch
/// buffers between flights (one grader per worker thread).
#[derive(Debug, Clone, Default)]
pub struct Grader {
    pub config: CategoryConfig,
    pub outside_validity: OutsideValidity,
    /// Keep the partial spectra in the result (default true).
    pub keep_partial: bool,
    partial_codes: Vec<u8>,
    integral_codes: Vec<u8>,
    vars: Vec<Var>,
}

impl Grader {
    pub fn new(config: CategoryConfig, outside_validity: OutsideValidity) -> Grader {
        Grader {
            config,
            outside_validity,
            keep_partial: true,
            ..Grader::default()
        }
    }

    /// Grades `flight` against `constraints` (formula (5), then Table 1).
    pub fn grade<F: SampledFlight + ?Sized>(
        &mut self,
        flight: &F,
        constraints: &[TimedConstraint],
    ) -> Result<Grading, GradeError> {
        let times = flight.times_s();
        check_times(times)?;
        let n = times.len();
        self.integral_codes.clear();
        self.integral_codes.resize(n, 0);
        self.vars.clear();
        for c in constraints {
            if !self.vars.contains(&c.var) {
                self.vars.push(c.var);
            }
        }
        let mut partial = Vec::with_capacity(if self.keep_partial {
            self.vars.len()
        } else {
            0
        });
        let mut missing = Vec::new();
        for &var in &self.vars {
            let values = flight.values(var);
            if let Some(v) = values
                && v.len() != n
            {
                return Err(GradeError::LengthMismatch {
                    var,
                    values: v.len(),
                    times: n,
                });
            }
            if values.is_none() {
                missing.push(var);
            }
            self.partial_codes.clear();
            self.partial_codes.resize(n, 0);
            for c in constraints.iter().filter(|c| c.var == var) {
                let lo = times.partition_point(|&t| t < c.start_s);
                let hi = times.partition_point(|&t| t < c.stop_s);
                if lo >= hi {
                    continue;
                }
                let codes = &mut self.partial_codes[lo..hi];
                match values {
                    Some(v) => {
                        for (code, &x) in codes.iter_mut().zip(&v[lo..hi]) {
                            *code = (*code).max(c.points.color(x).code());
                        }
                    }
                    None => {
                        for code in codes.iter_mut() {
                            *code = (*code).max(SafetyColor::Grey.code());
                        }
                    }
                }
            }
            if self.outside_validity == OutsideValidity::Grey {
                for code in self.partial_codes.iter_mut() {
                    *code = (*code).max(SafetyColor::Grey.code());
                }
            }
            for (i, &code) in self.integral_codes.iter_mut().zip(&self.partial_codes) {
                *i = (*i).max(code);
            }
            if self.keep_partial {
                let mut spectrum = Spectrum::default();
                spectrum.fill_from_codes(times, &self.partial_codes);
                partial.push(PartialSpectrum { var, spectrum });
            }
        }
        for code in self.integral_codes.iter_mut() {
            *code = (*code).max(SafetyColor::Grey.code());
        }
        let mut integral = Spectrum::default();
        integral.fill_from_codes(times, &self.integral_codes);
        let category = categorize(&integral, &self.config);
        Ok(Grading {
            partial,
            integral,
            category,
            missing,
        })
    }
}

fn check_times(times: &[f64]) -> Result<(), GradeError> {
    let mut previous = f64::NEG_INFINITY;
    for (index, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(GradeError::BadTime { index, time_s: t });
        }
        if t < previous {
            return Err(GradeError::TimeBackwards {
                index,
                previous_s: previous,
                time_s: t,
            });
        }
        previous = t;
    }
    Ok(())
}

/// Grades a simulated [`Flight`] (convenience: takes its columns out, then
/// runs a fresh [`Grader`]).
pub fn grade_flight(
    flight: &Flight,
    constraints: &[TimedConstraint],
    outside_validity: OutsideValidity,
    config: &CategoryConfig,
) -> Result<Grading, GradeError> {
    let vars: Vec<Var> = constraints.iter().map(|c| c.var).collect();
    let series = Series::from_flight(flight, &vars)?;
    Grader::new(config.clone(), outside_validity).grade(&series, constraints)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::safety::fuzzy::FuzzyPoints;
    use SafetyColor::*;

    fn pts(s: &str) -> FuzzyPoints {
        FuzzyPoints::parse(s).unwrap().0
    }

    #[test]
    fn run_length_encoding_and_sample_extent() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let c = [Some(Green), Some(Green), None, Some(Red), Some(Red)];
        let s = Spectrum::from_samples(&t, &c);
        assert_eq!(
            s.runs,
            vec![
                Run {
                    color: Green,
                    start_s: 0.0,
                    end_s: 2.0
                },
                Run {
                    color: Red,
                    start_s: 3.0,
                    end_s: 5.0
                },
            ]
        );
        // exact: sums of small integers
        assert_eq!(s.duration_s(), 5.0);
        assert_eq!(s.residence_s(Red), 2.0);
        assert_eq!(s.color_at(2.5), None);
        assert_eq!(s.color_at(5.0), Some(Red));
        assert_eq!(s.color_at(5.1), None);
        assert_eq!(s.color_at(-0.1), None);
        let one = Spectrum::from_samples(&[7.0], &[Some(Black)]);
        assert_eq!(
            one.runs,
            vec![Run {
                color: Black,
                start_s: 7.0,
                end_s: 7.0
            }]
        );
        assert!(one.contains(Black));
        assert!(Spectrum::from_samples(&[], &[]).runs.is_empty());
    }

    #[test]
    fn hottest_colour_wins_and_switches_are_half_open() {
        let t: Vec<f64> = (0..6).map(f64::from).collect();
        let x = [5.0, 5.0, 5.0, 5.0, f64::NAN, 5.0];
        let y = [0.0, 0.0, 15.0, 0.0, 0.0, 30.0];
        let series = Series::new(&t).with(Var::Alpha, &x).with(Var::Beta, &y);
        let before = pts("- 0 1 4 6 - 1"); // 5 is yellow
        let after = pts("- 0 1 9 10 - 1"); // 5 is green
        let beta = pts("-20 -10 -1 1 10 20 1"); // 0 green, 15 red, 30 black
        let constraints = [
            TimedConstraint::between(Var::Alpha, before, 0.0, 2.0),
            TimedConstraint::between(Var::Alpha, after, 2.0, f64::INFINITY),
            TimedConstraint::always(Var::Beta, beta),
        ];
        let g = Grader::new(CategoryConfig::default(), OutsideValidity::None)
            .grade(&series, &constraints)
            .unwrap();
        let colors = |s: &Spectrum| -> Vec<Option<SafetyColor>> {
            t.iter().map(|&ti| s.color_at(ti)).collect()
        };
        assert_eq!(
            colors(&g.partial[0].spectrum),
            [
                Some(Yellow),
                Some(Yellow),
                Some(Green),
                Some(Green),
                Some(Grey),
                Some(Green)
            ]
        );
        assert_eq!(
            colors(&g.integral),
            [
                Some(Yellow),
                Some(Yellow),
                Some(Red),
                Some(Green),
                Some(Green),
                Some(Black)
            ]
        );
        assert!(g.missing.is_empty());
    }

    #[test]
    fn bad_time_bases_are_errors() {
        let g = &mut Grader::new(CategoryConfig::default(), OutsideValidity::None);
        let c = [TimedConstraint::always(Var::Alpha, pts("- 0 1 2 3 - 1"))];
        let x = [0.0; 3];
        for (t, want) in [
            ([0.0, f64::NAN, 1.0], "not a finite"),
            ([0.0, 2.0, 1.0], "goes back"),
        ] {
            let e = g
                .grade(&Series::new(&t).with(Var::Alpha, &x), &c)
                .unwrap_err();
            assert!(e.to_string().contains(want), "{e}");
        }
        let e = g
            .grade(&Series::new(&[0.0, 1.0]).with(Var::Alpha, &x), &c)
            .unwrap_err();
        assert!(matches!(e, GradeError::LengthMismatch { .. }));
    }
}
