//! The [`Recording`]: named, time-tagged channels in SI units, plus the
//! warnings collected while reading the file they came from.
//!
//! A recording is what seed 001 calls the recorded data behind an H-type
//! (time-history) process: each [`Channel`] is one recorded flight variable
//! (or a source parameter the model has no variable for, kept under its source
//! name), sampled at its own instants. [`Channel::value_at`] is the process's
//! value at any time: linear interpolation for continuous signals, shortest-arc
//! interpolation for headings and tracks, and zero-order hold for discretes.
//! Resampling onto a common grid, gap detection and windowing live here too,
//! so the fit and report stages never touch the file formats.

use crate::units::Unit;
use crate::vars::Var;
use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// How a channel is evaluated between its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Straight line between neighbouring samples (continuous signals).
    Linear,
    /// Linear along the shorter arc, for angles that wrap (heading, track):
    /// 359° and 1° interpolate through 0°, not through 180°.
    Angle,
    /// Zero-order hold: the last sample holds until the next (discretes).
    Hold,
}

/// Where in a file something was found. Rows, columns, frames and subframes
/// are 1-based (as people count them); byte offsets are 0-based.
#[derive(Debug, Clone, PartialEq)]
pub enum Position {
    /// The file as a whole.
    File,
    /// A text row (1-based line of the file), optionally a column (1-based) and its name.
    Row {
        row: u64,
        column: Option<usize>,
        name: Option<String>,
    },
    /// A byte offset in the file.
    Byte { offset: u64 },
    /// An MCAP message or record: topic (if known) and the byte offset of the
    /// record (or of the chunk holding it).
    Record {
        topic: Option<String>,
        offset: u64,
        log_time_ns: Option<u64>,
    },
    /// An ARINC 717 frame position.
    Frame {
        frame: u64,
        subframe: u8,
        word: Option<u32>,
        byte_offset: u64,
    },
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Position::File => Ok(()),
            Position::Row { row, column, name } => {
                write!(f, "row {row}")?;
                if let Some(c) = column {
                    write!(f, ", column {c}")?;
                }
                if let Some(n) = name {
                    write!(f, " ({n})")?;
                }
                Ok(())
            }
            Position::Byte { offset } => write!(f, "byte {offset}"),
            Position::Record {
                topic,
                offset,
                log_time_ns,
            } => {
                write!(f, "byte {offset}")?;
                if let Some(t) = topic {
                    write!(f, ", topic {t}")?;
                }
                if let Some(ns) = log_time_ns {
                    write!(f, ", log time {ns} ns")?;
                }
                Ok(())
            }
            Position::Frame {
                frame,
                subframe,
                word,
                byte_offset,
            } => {
                write!(f, "frame {frame}, subframe {subframe}")?;
                if let Some(w) = word {
                    write!(f, ", word {w}")?;
                }
                write!(f, " (byte {byte_offset})")
            }
        }
    }
}

/// Damage found while reading that did not stop the import.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub file: PathBuf,
    pub at: Position,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.at {
            Position::File => write!(f, "{}: {}", self.file.display(), self.message),
            at => write!(f, "{}: {at}: {}", self.file.display(), self.message),
        }
    }
}

/// Collects warnings, keeping the first `limit` in full and counting the rest
/// (a badly damaged multi-GB file must not fill memory with warnings).
#[derive(Debug, Clone)]
pub struct Warnings {
    file: PathBuf,
    kept: Vec<Warning>,
    dropped: u64,
    limit: usize,
}

impl Warnings {
    pub const DEFAULT_LIMIT: usize = 1000;

    pub fn new(file: &Path) -> Self {
        Warnings {
            file: file.to_path_buf(),
            kept: Vec::new(),
            dropped: 0,
            limit: Self::DEFAULT_LIMIT,
        }
    }

    pub fn push(&mut self, at: Position, message: impl Into<String>) {
        if self.kept.len() < self.limit {
            self.kept.push(Warning {
                file: self.file.clone(),
                at,
                message: message.into(),
            });
        } else {
            self.dropped += 1;
        }
    }

    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    pub fn finish(mut self) -> Vec<Warning> {
        if self.dropped > 0 {
            let n = self.dropped;
            self.kept.push(Warning {
                file: self.file.clone(),
                at: Position::File,
                message: format!("{n} further warnings not shown"),
            });
        }
        self.kept
    }
}

/// One recorded series: samples at increasing times, values in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// The name reports and the normalized CSV use: the variable's name for a
    /// mapped variable, otherwise the map's name for the source parameter.
    pub name: String,
    /// Where it came from: CSV column, `topic.field` or ARINC parameter name.
    pub source: String,
    /// The model variable, if the channel is one.
    pub var: Option<Var>,
    /// The display unit (the variable's unit, or the source unit).
    /// `values` are SI: `unit.to_si(display)`.
    pub unit: Unit,
    pub interpolation: Interpolation,
    /// Discrete-state labels and their values (display unit), if a discrete.
    pub states: Vec<(String, f64)>,
    /// Resolution of the source, in SI, if the map or layout states it.
    pub resolution_si: Option<f64>,
    /// Sample times, s, in the recording's own time base; non-decreasing.
    pub times: Vec<f64>,
    /// Sample values, SI; `NaN` is "no computed data" at that instant.
    pub values: Vec<f64>,
}

/// A gap: two consecutive valid samples further apart than expected, or a
/// run of "no computed data" samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Last valid sample before the gap.
    pub start_s: f64,
    /// First valid sample after it (or the last sample time if none follows).
    pub end_s: f64,
}

impl Channel {
    /// Reserves room for `n` more samples. On Linux a reservation of several
    /// MiB is also marked for transparent huge pages (`madvise`, where the
    /// system allows them: `/sys/kernel/mm/transparent_hugepage/enabled`), so
    /// the first writes into it fault in 2 MiB pages instead of 4 KiB ones:
    /// the page faults of a 300 MB ARINC 717 file's 1.4 GB of samples were a
    /// third of its import's CPU time.
    pub fn reserve_samples(&mut self, n: usize) {
        self.times.reserve(n);
        self.values.reserve(n);
        advise_huge_pages(&self.times);
        advise_huge_pages(&self.values);
    }

    /// An empty channel.
    pub fn new(name: &str, source: &str, var: Option<Var>, unit: Unit) -> Channel {
        Channel {
            name: name.to_string(),
            source: source.to_string(),
            var,
            unit,
            interpolation: Interpolation::Linear,
            states: Vec::new(),
            resolution_si: None,
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// First and last sample time.
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((*self.times.first()?, *self.times.last()?))
    }

    /// Nominal sample period: the median spacing of consecutive samples
    /// (the element at index n/2 of the sorted positive spacings).
    pub fn period_s(&self) -> Option<f64> {
        median_spacing_s(&self.times)
    }

    /// Nominal rate, Hz (1 / median spacing).
    pub fn rate_hz(&self) -> Option<f64> {
        self.period_s().map(|p| 1.0 / p)
    }

    /// Smallest and largest valid value (SI).
    pub fn min_max(&self) -> Option<(f64, f64)> {
        let mut it = self.values.iter().copied().filter(|v| v.is_finite());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }

    /// Number of valid (non-NaN) samples.
    pub fn valid_samples(&self) -> usize {
        self.values.iter().filter(|v| v.is_finite()).count()
    }

    /// Gaps: spacing between valid samples larger than `factor` times the
    /// nominal period (1.5 is a good default: one missed sample is a gap).
    pub fn gaps(&self, factor: f64) -> Vec<Gap> {
        match self.period_s() {
            Some(period) => self.gaps_for_period(period, factor),
            None => Vec::new(),
        }
    }

    /// [`gaps`](Self::gaps) with the nominal period already known.
    pub fn gaps_for_period(&self, period: f64, factor: f64) -> Vec<Gap> {
        let mut gaps = Vec::new();
        self.scan_samples(period * factor, |g| gaps.push(g));
        gaps
    }

    /// One pass over the samples: the number of valid samples and their
    /// smallest and largest value (SI, as [`valid_samples`](Self::valid_samples)
    /// and [`min_max`](Self::min_max)), and each gap — valid samples more
    /// than `limit_s` apart, or a run of "no computed data" — given to `on_gap`.
    fn scan_samples(
        &self,
        limit_s: f64,
        mut on_gap: impl FnMut(Gap),
    ) -> (usize, Option<(f64, f64)>) {
        let mut valid = 0usize;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut last_valid: Option<f64> = None;
        let mut in_invalid = false;
        // blocks of samples all valid (the common case) in a tight loop:
        // the same counts, range and gaps as the sample-by-sample one below
        const BLOCK: usize = 256;
        for (times, values) in self.times.chunks(BLOCK).zip(self.values.chunks(BLOCK)) {
            if let (Some(&t0), Some(&t_end)) = (times.first(), times.last())
                && values.iter().fold(true, |all, v| all & v.is_finite())
            {
                if let Some(prev) = last_valid
                    && (in_invalid || t0 - prev > limit_s)
                {
                    on_gap(Gap {
                        start_s: prev,
                        end_s: t0,
                    });
                }
                let later = times.get(1..).unwrap_or_default();
                let over = |(t1, t0): (&f64, &f64)| t1 - t0 > limit_s;
                if later.iter().zip(times).fold(false, |any, p| any | over(p)) {
                    for (t1, t0) in later.iter().zip(times) {
                        if t1 - t0 > limit_s {
                            on_gap(Gap {
                                start_s: *t0,
                                end_s: *t1,
                            });
                        }
                    }
                }
                // finite values: plain comparisons give min and max, four
                // lanes at a time
                let mut lanes_lo = [lo; 4];
                let mut lanes_hi = [hi; 4];
                let (quads, rest) = values.as_chunks::<4>();
                for q in quads {
                    for j in 0..4 {
                        lanes_lo[j] = if q[j] < lanes_lo[j] {
                            q[j]
                        } else {
                            lanes_lo[j]
                        };
                        lanes_hi[j] = if q[j] > lanes_hi[j] {
                            q[j]
                        } else {
                            lanes_hi[j]
                        };
                    }
                }
                for &v in rest.iter().chain(&lanes_lo) {
                    lo = if v < lo { v } else { lo };
                }
                for &v in rest.iter().chain(&lanes_hi) {
                    hi = if v > hi { v } else { hi };
                }
                valid += values.len();
                in_invalid = false;
                last_valid = Some(t_end);
                continue;
            }
            for (&t, &v) in times.iter().zip(values) {
                if !v.is_finite() {
                    in_invalid = true;
                    continue;
                }
                valid += 1;
                lo = if v < lo { v } else { lo };
                hi = if v > hi { v } else { hi };
                if let Some(prev) = last_valid
                    && (in_invalid || t - prev > limit_s)
                {
                    on_gap(Gap {
                        start_s: prev,
                        end_s: t,
                    });
                }
                in_invalid = false;
                last_valid = Some(t);
            }
        }
        if in_invalid && let (Some(prev), Some(&end)) = (last_valid, self.times.last()) {
            on_gap(Gap {
                start_s: prev,
                end_s: end,
            });
        }
        (valid, (valid > 0).then_some((lo, hi)))
    }

    /// The channel's value at time `t` (SI), or `None` outside its span or
    /// where the neighbouring sample needed is "no computed data".
    pub fn value_at(&self, t: f64) -> Option<f64> {
        let n = self.times.len();
        if n == 0 || !t.is_finite() {
            return None;
        }
        // index of the first sample with time > t
        let i = self.times.partition_point(|&x| x <= t);
        if i == 0 {
            return None;
        }
        let (t0, v0) = (self.times[i - 1], self.values[i - 1]);
        if self.interpolation == Interpolation::Hold || t == t0 {
            return v0.is_finite().then_some(v0);
        }
        if i == n {
            return None;
        }
        let (t1, v1) = (self.times[i], self.values[i]);
        if !v0.is_finite() || !v1.is_finite() {
            return None;
        }
        let f = (t - t0) / (t1 - t0);
        Some(match self.interpolation {
            Interpolation::Angle => interpolate_angle(v0, v1, f),
            _ => v0 + f * (v1 - v0),
        })
    }

    /// Values at the given times (SI; `NaN` where [`value_at`](Self::value_at) has none).
    pub fn resample(&self, times: &[f64]) -> Vec<f64> {
        times
            .iter()
            .map(|&t| self.value_at(t).unwrap_or(f64::NAN))
            .collect()
    }

    /// The samples with `t0 <= t <= t1`.
    pub fn window(&self, t0: f64, t1: f64) -> Channel {
        let a = self.times.partition_point(|&x| x < t0);
        let b = self.times.partition_point(|&x| x <= t1);
        let (a, b) = (a.min(b), b);
        Channel {
            times: self.times[a..b].to_vec(),
            values: self.values[a..b].to_vec(),
            ..self.clone_meta()
        }
    }

    /// Everything but the samples.
    pub fn clone_meta(&self) -> Channel {
        Channel {
            name: self.name.clone(),
            source: self.source.clone(),
            var: self.var,
            unit: self.unit,
            interpolation: self.interpolation,
            states: self.states.clone(),
            resolution_si: self.resolution_si,
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    /// The value in the display unit.
    pub fn display(&self, value_si: f64) -> f64 {
        self.unit.from_si(value_si)
    }

    /// Sorts the samples by time (stable: equal times keep file order).
    pub fn sort_by_time(&mut self) {
        // every pair checked, without an early exit: a loop that vectorizes
        let later = self.times.get(1..).unwrap_or_default();
        if later
            .iter()
            .zip(&self.times)
            .fold(true, |sorted, (t1, t0)| sorted & (t0 <= t1))
        {
            return;
        }
        let mut idx: Vec<usize> = (0..self.times.len()).collect();
        idx.sort_by(|&a, &b| self.times[a].total_cmp(&self.times[b]));
        self.times = idx.iter().map(|&i| self.times[i]).collect();
        self.values = idx.iter().map(|&i| self.values[i]).collect();
    }
}

/// A channel's samples as the table of an H-type (time-history) process
/// (seed 001, frames (17)–(18)): the variable's name, the display unit, and
/// the values in that unit — what a scenario's time-history definition holds.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryTable {
    /// The variable's vocabulary name, or the channel's name if it has none.
    pub variable: String,
    /// Display unit symbol of `values`.
    pub unit: String,
    /// Sample times, s: from `t0` of the window (so 0 at the window start).
    pub time_s: Vec<f64>,
    pub values: Vec<f64>,
}

impl Channel {
    /// The valid samples with `t0 <= t <= t1` as an H-process table, times from `t0`.
    pub fn history(&self, t0: f64, t1: f64) -> HistoryTable {
        let w = self.window(t0, t1);
        let (time_s, values) = w
            .times
            .iter()
            .zip(&w.values)
            .filter(|(_, v)| v.is_finite())
            .map(|(&t, &v)| (t - t0, self.display(v)))
            .unzip();
        HistoryTable {
            variable: self
                .var
                .map(|v| v.name().to_string())
                .unwrap_or_else(|| self.name.clone()),
            unit: self.unit.symbol.to_string(),
            time_s,
            values,
        }
    }
}

/// Positive spacings looked at to bracket the median before the whole pass.
const MEDIAN_SUBSAMPLE: usize = 1024;

/// The median positive spacing of `times`: the element at index n/2 of the
/// n positive differences of consecutive times, sorted.
///
/// A large series is first bracketed from a strided subsample (its 45 % and
/// 55 % quantiles), then one pass counts the spacings below and at the
/// bracket's ends and keeps only those strictly inside it; the median is
/// then a bracket end or found among the kept ones. For regular sampling
/// (the ends equal) nothing is kept. The result is the same element a full
/// selection gives; when the subsample misled the bracket, the full
/// selection is done.
fn median_spacing_s(times: &[f64]) -> Option<f64> {
    if times.len() > 16 * MEDIAN_SUBSAMPLE
        && let Some(m) = median_spacing_bracketed(times)
    {
        return Some(m);
    }
    let mut dts: Vec<f64> = times
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|dt| *dt > 0.0)
        .collect();
    if dts.is_empty() {
        return None;
    }
    let mid = dts.len() / 2;
    Some(*dts.select_nth_unstable_by(mid, f64::total_cmp).1)
}

/// [`median_spacing_s`] through a bracket; `None` when the median is
/// outside it (or the subsample has too few positive spacings).
fn median_spacing_bracketed(times: &[f64]) -> Option<f64> {
    let stride = (times.len() - 1) / MEDIAN_SUBSAMPLE;
    let mut sub: Vec<f64> = (0..MEDIAN_SUBSAMPLE)
        .filter_map(|i| Some(times.get(i * stride + 1)? - times.get(i * stride)?))
        .filter(|dt| *dt > 0.0)
        .collect();
    if sub.len() < MEDIAN_SUBSAMPLE / 2 {
        return None;
    }
    sub.sort_unstable_by(f64::total_cmp);
    let quantile = |f: f64| {
        sub.get(((sub.len() - 1) as f64 * f).round() as usize)
            .copied()
    };
    let (lo, hi) = (quantile(0.45)?, quantile(0.55)?);
    let (mut n, mut below, mut at_lo, mut at_hi) = (0usize, 0usize, 0usize, 0usize);
    let mut inside = Vec::new();
    let later = times.get(1..).unwrap_or_default();
    if lo == hi {
        // regular sampling: nothing is strictly inside; counted without
        // branches (lo > 0, so dt == lo implies dt > 0)
        for (t1, t0) in later.iter().zip(times) {
            let dt = t1 - t0;
            let positive = dt > 0.0;
            n += usize::from(positive);
            below += usize::from(positive & (dt < lo));
            at_lo += usize::from(dt == lo);
        }
    } else {
        for (t1, t0) in later.iter().zip(times) {
            let dt = t1 - t0;
            if dt > 0.0 {
                n += 1;
                if dt < lo {
                    below += 1;
                } else if dt == lo {
                    at_lo += 1;
                } else if dt < hi {
                    inside.push(dt);
                } else if dt == hi {
                    at_hi += 1;
                }
            }
        }
    }
    let mut k = (n / 2).checked_sub(below)?;
    if k < at_lo {
        return Some(lo);
    }
    k -= at_lo;
    if k < inside.len() {
        return Some(*inside.select_nth_unstable_by(k, f64::total_cmp).1);
    }
    k -= inside.len();
    (k < at_hi).then_some(hi)
}

/// Interpolates angles (rad) along the shorter arc; the result is wrapped
/// into [0, 2π) when both ends are in that range, else into (-π, π].
pub fn interpolate_angle(a: f64, b: f64, f: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut d = (b - a).rem_euclid(TAU);
    if d > PI {
        d -= TAU;
    }
    let v = a + f * d;
    if (0.0..TAU).contains(&a) && (0.0..TAU).contains(&b) {
        v.rem_euclid(TAU)
    } else {
        let w = (v + PI).rem_euclid(TAU) - PI;
        if w == -PI { PI } else { w }
    }
}

/// The file format a recording was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    Csv,
    Mcap,
    Arinc717,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Csv => "csv",
            Format::Mcap => "mcap",
            Format::Arinc717 => "arinc717",
        })
    }
}

/// A whole imported recording.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub source: PathBuf,
    pub format: Format,
    pub channels: Vec<Channel>,
    pub warnings: Vec<Warning>,
}

/// One line of the `recon import` summary table.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSummary {
    pub name: String,
    pub source: String,
    pub var: Option<Var>,
    pub unit: String,
    pub rate_hz: Option<f64>,
    pub samples: usize,
    pub span_s: Option<(f64, f64)>,
    pub gaps: usize,
    /// Display-unit minimum and maximum.
    pub min_max: Option<(f64, f64)>,
}

impl Recording {
    /// The channel named `name` (variable name or source-derived name).
    pub fn channel(&self, name: &str) -> Option<&Channel> {
        self.channels.iter().find(|c| c.name == name)
    }

    /// The channel recording variable `var`.
    pub fn by_var(&self, var: Var) -> Option<&Channel> {
        self.channels.iter().find(|c| c.var == Some(var))
    }

    /// Earliest and latest sample over all channels.
    pub fn span(&self) -> Option<(f64, f64)> {
        self.channels
            .iter()
            .filter_map(Channel::span)
            .reduce(|(a0, a1), (b0, b1)| (a0.min(b0), a1.max(b1)))
    }

    /// The part of the recording with `t0 <= t <= t1` (warnings are kept).
    pub fn window(&self, t0: f64, t1: f64) -> Recording {
        Recording {
            source: self.source.clone(),
            format: self.format,
            channels: self.channels.iter().map(|c| c.window(t0, t1)).collect(),
            warnings: self.warnings.clone(),
        }
    }

    /// A regular grid over the recording's span at `rate_hz`.
    pub fn grid(&self, rate_hz: f64) -> Vec<f64> {
        let Some((t0, t1)) = self.span() else {
            return Vec::new();
        };
        if rate_hz.is_nan() || rate_hz <= 0.0 || !rate_hz.is_finite() {
            return Vec::new();
        }
        let n = ((t1 - t0) * rate_hz + 1e-9).floor() as usize + 1;
        (0..n).map(|i| t0 + i as f64 / rate_hz).collect()
    }

    /// Every channel resampled onto `times` (SI; `NaN` where a channel has no value).
    pub fn resample(&self, times: &[f64]) -> Vec<Vec<f64>> {
        self.channels.iter().map(|c| c.resample(times)).collect()
    }

    /// The summary table of `recon import`.
    pub fn summary(&self) -> Vec<ChannelSummary> {
        self.channels
            .iter()
            .map(|c| {
                // the median spacing once, then one pass for the count,
                // range and gaps (a large channel's whole cost)
                let period = c.period_s();
                let mut gaps = 0;
                let (samples, min_max) = match period {
                    Some(p) => c.scan_samples(p * 1.5, |_| gaps += 1),
                    None => c.scan_samples(f64::INFINITY, |_| {}),
                };
                ChannelSummary {
                    name: c.name.clone(),
                    source: c.source.clone(),
                    var: c.var,
                    unit: c.unit.symbol.to_string(),
                    rate_hz: period.map(|p| 1.0 / p),
                    samples,
                    span_s: c.span(),
                    gaps,
                    min_max: min_max.map(|(lo, hi)| (c.display(lo), c.display(hi))),
                }
            })
            .collect()
    }

    /// Writes the normalized CSV: header `time [s],<name> [<unit>],…` (the
    /// format `recon simulate` writes), values in display units. With
    /// `times = None` the rows are the union of all sample instants and a cell
    /// is filled only where its channel has a sample (lossless); with a grid
    /// every cell holds the interpolated value (empty outside a channel's span).
    pub fn write_normalized_csv<W: std::io::Write>(
        &self,
        out: W,
        times: Option<&[f64]>,
    ) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(out);
        write!(w, "time [s]")?;
        for c in &self.channels {
            write!(w, ",{} [{}]", c.name, c.unit.symbol)?;
        }
        writeln!(w)?;
        let fmt_value = |c: &Channel, v: f64| -> String {
            if v.is_finite() {
                format_number(c.display(v))
            } else {
                String::new()
            }
        };
        match times {
            Some(grid) => {
                for &t in grid {
                    write!(w, "{}", format_number(t))?;
                    for c in &self.channels {
                        let v = c.value_at(t).unwrap_or(f64::NAN);
                        write!(w, ",{}", fmt_value(c, v))?;
                    }
                    writeln!(w)?;
                }
            }
            None => {
                let mut all: Vec<f64> = self
                    .channels
                    .iter()
                    .flat_map(|c| c.times.iter().copied())
                    .collect();
                all.sort_by(f64::total_cmp);
                all.dedup();
                let mut cursor = vec![0usize; self.channels.len()];
                for &t in &all {
                    write!(w, "{}", format_number(t))?;
                    for (c, k) in self.channels.iter().zip(cursor.iter_mut()) {
                        // advance past earlier samples (duplicates keep the last)
                        let mut cell = None;
                        while *k < c.times.len() && c.times[*k] <= t {
                            if c.times[*k] == t {
                                cell = Some(c.values[*k]);
                            }
                            *k += 1;
                        }
                        match cell {
                            Some(v) => write!(w, ",{}", fmt_value(c, v))?,
                            None => write!(w, ",")?,
                        }
                    }
                    writeln!(w)?;
                }
            }
        }
        w.flush()
    }
}

/// Shortest decimal text that reads back as the same `f64`.
pub fn format_number(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e15 {
        format!("{v:.1}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{v}")
    }
}

/// Marks the whole 2 MiB pages inside `v`'s allocation for transparent huge
/// pages (a hint: contents and behaviour are unchanged; an error is ignored).
#[cfg(target_os = "linux")]
fn advise_huge_pages(v: &Vec<f64>) {
    const HUGE_PAGE_BYTES: usize = 2 << 20;
    let start = v.as_ptr() as usize;
    let end = start + v.capacity() * std::mem::size_of::<f64>();
    let first = start.next_multiple_of(HUGE_PAGE_BYTES);
    if end >= first + HUGE_PAGE_BYTES {
        let len = (end - first) / HUGE_PAGE_BYTES * HUGE_PAGE_BYTES;
        // SAFETY: [first, first + len) lies inside the vector's own allocation,
        // and MADV_HUGEPAGE changes neither its contents nor its mapping, only
        // how the kernel backs it.
        unsafe {
            libc::madvise(first as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_v: &Vec<f64>) {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::unit;

    /// The kernel's own account of the mapping that holds `addr`: its
    /// `VmFlags` line in /proc/self/smaps ("hg" = MADV_HUGEPAGE).
    #[cfg(target_os = "linux")]
    fn vm_flags_at(addr: usize) -> Option<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            let range = line.split_whitespace().next().unwrap_or("");
            if let Some((a, b)) = range.split_once('-')
                && let (Ok(a), Ok(b)) = (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
            {
                inside = (a..b).contains(&addr);
                continue;
            }
            if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                return Some(flags.trim().to_string());
            }
        }
        None
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn large_sample_reservations_are_marked_for_huge_pages() {
        if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists() {
            eprintln!("no transparent huge pages on this kernel: skipped");
            return;
        }
        let mut c = Channel::new("x", "X", None, unit("m").unwrap());
        // 8 Mi samples: 64 MiB a vector, whole 2 MiB pages inside each
        c.reserve_samples(8 << 20);
        assert!(c.times.capacity() >= 8 << 20 && c.values.capacity() >= 8 << 20);
        for v in [&c.times, &c.values] {
            let middle = v.as_ptr() as usize + v.capacity() * 4;
            let flags = vm_flags_at(middle).expect("the vector's mapping in smaps");
            assert!(
                flags.split_whitespace().any(|f| f == "hg"),
                "VmFlags {flags}"
            );
        }
    }

    fn ch(times: &[f64], values: &[f64], interp: Interpolation) -> Channel {
        let mut c = Channel::new("x", "X", None, unit("m").unwrap());
        c.times = times.to_vec();
        c.values = values.to_vec();
        c.interpolation = interp;
        c
    }

    #[test]
    fn linear_and_hold_interpolation() {
        let c = ch(&[0.0, 1.0, 2.0], &[0.0, 10.0, 30.0], Interpolation::Linear);
        assert_eq!(c.value_at(0.5), Some(5.0));
        assert_eq!(c.value_at(1.5), Some(20.0));
        assert_eq!(c.value_at(2.0), Some(30.0));
        assert_eq!(c.value_at(-0.1), None);
        assert_eq!(c.value_at(2.1), None);
        let h = ch(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0], Interpolation::Hold);
        assert_eq!(h.value_at(0.99), Some(0.0));
        assert_eq!(h.value_at(1.0), Some(1.0));
        // hold extends past the last sample
        assert_eq!(h.value_at(5.0), Some(0.0));
    }

    /// The median spacing by a full selection (the definition).
    fn median_by_selection(times: &[f64]) -> Option<f64> {
        let mut d: Vec<f64> = times
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|x| *x > 0.0)
            .collect();
        let mid = d.len() / 2;
        (!d.is_empty()).then(|| *d.select_nth_unstable_by(mid, f64::total_cmp).1)
    }

    #[test]
    fn median_spacing_equals_the_full_selection() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut uniform = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 40_000;
        let mut series: Vec<(&str, Vec<f64>)> = Vec::new();
        // regular, exact binary fractions (ARINC, CSV at 8 Hz)
        series.push(("regular", (0..n).map(|i| 5.0 + i as f64 * 0.125).collect()));
        // nanosecond log times in seconds: the spacings differ in the last bits
        series.push((
            "ns",
            (0..n)
                .map(|i| (1_700_000_000_000_000_000u64 + i as u64 * 40_000_000) as f64 / 1e9)
                .collect(),
        ));
        // jittered, with duplicated times and a long gap
        let mut t = 0.0;
        series.push((
            "jitter",
            (0..n)
                .map(|i| {
                    let u = uniform();
                    if u > 0.2 {
                        t += 0.1 + 0.01 * uniform();
                    }
                    if i == n / 3 {
                        t += 500.0;
                    }
                    t
                })
                .collect(),
        ));
        // bimodal spacings in a pattern the strided subsample sees only one
        // side of: the bracket misses and the full selection decides
        let stride = (n - 1) / MEDIAN_SUBSAMPLE;
        let mut t = 0.0;
        series.push((
            "aliased",
            (0..n)
                .map(|i| {
                    t += if i % stride == 1 { 0.25 } else { 0.5 };
                    t
                })
                .collect(),
        ));
        // mostly repeated instants (few positive spacings)
        series.push(("repeats", (0..n).map(|i| (i / 50) as f64 * 0.3).collect()));
        for (name, times) in &series {
            let c = ch(times, &vec![0.0; times.len()], Interpolation::Linear);
            let want = median_by_selection(times);
            assert!(want.is_some(), "{name}");
            assert_eq!(
                c.period_s().map(f64::to_bits),
                want.map(f64::to_bits),
                "{name}"
            );
            // the bracket answers, and rightly, except where it is misled
            let bracketed = median_spacing_bracketed(times);
            match *name {
                "aliased" | "repeats" => assert_eq!(bracketed, None, "{name}"),
                _ => assert_eq!(
                    bracketed.map(f64::to_bits),
                    want.map(f64::to_bits),
                    "{name}"
                ),
            }
        }
    }

    #[test]
    fn summary_counts_range_and_gaps_as_the_separate_functions() {
        let mut times: Vec<f64> = (0..20_000).map(|i| i as f64 * 0.25).collect();
        times.drain(5_000..5_003); // one gap
        let values: Vec<f64> = (0..times.len())
            .map(|i| match i % 997 {
                0 => f64::NAN, // runs of no computed data
                _ => (i as f64 * 0.01).sin() * 30.0,
            })
            .collect();
        let c = ch(&times, &values, Interpolation::Linear);
        let r = Recording {
            source: PathBuf::from("x"),
            format: Format::Csv,
            channels: vec![c.clone()],
            warnings: vec![],
        };
        let s = &r.summary()[0];
        assert_eq!(s.samples, c.valid_samples());
        assert_eq!(s.min_max, c.min_max());
        assert_eq!(s.gaps, c.gaps(1.5).len());
        // 20 runs of no computed data after a valid sample (i = 997k, k = 1..20)
        // and the three missing samples
        assert_eq!(s.gaps, 21);
        assert_eq!(s.rate_hz, Some(4.0));
    }

    #[test]
    fn angle_interpolation_takes_the_short_arc() {
        let a = 359f64.to_radians();
        let b = 1f64.to_radians();
        let m = interpolate_angle(a, b, 0.5);
        assert!(
            m.abs() < 1e-12 || (m - std::f64::consts::TAU).abs() < 1e-12,
            "{m}"
        );
        let q = interpolate_angle(a, b, 0.25).to_degrees();
        assert!((q - 359.5).abs() < 1e-9, "{q}");
    }

    #[test]
    fn gaps_are_missed_samples_and_no_computed_data() {
        let c = ch(
            &[0.0, 1.0, 2.0, 5.0, 6.0, 7.0, 8.0],
            &[0.0, 1.0, 2.0, 5.0, f64::NAN, f64::NAN, 8.0],
            Interpolation::Linear,
        );
        let g = c.gaps(1.5);
        assert_eq!(
            g,
            vec![
                Gap {
                    start_s: 2.0,
                    end_s: 5.0
                },
                Gap {
                    start_s: 5.0,
                    end_s: 8.0
                }
            ]
        );
        assert_eq!(c.value_at(5.5), None);
        assert_eq!(c.valid_samples(), 5);
    }

    #[test]
    fn history_table_is_in_display_units_from_the_window_start() {
        let mut c = Channel::new("cas", "CAS", Some(Var::Cas), unit("kt").unwrap());
        c.times = vec![0.0, 1.0, 2.0, 3.0];
        c.values = vec![50.0, 51.0, f64::NAN, 52.0];
        let h = c.history(1.0, 3.0);
        assert_eq!(h.variable, "cas");
        assert_eq!(h.unit, "kt");
        assert_eq!(h.time_s, vec![0.0, 2.0]);
        assert!((h.values[0] - 51.0 * 3600.0 / 1852.0).abs() < 1e-9);
    }

    #[test]
    fn normalized_csv_union_of_times() {
        let mut r = Recording {
            source: PathBuf::from("x"),
            format: Format::Csv,
            channels: vec![
                ch(&[0.0, 1.0], &[1.0, 2.0], Interpolation::Linear),
                ch(&[0.5], &[3.0], Interpolation::Linear),
            ],
            warnings: vec![],
        };
        r.channels[1].name = "y".into();
        let mut out = Vec::new();
        r.write_normalized_csv(&mut out, None).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text, "time [s],x [m],y [m]\n0,1,\n0.5,,3\n1,2,\n");
    }
}
