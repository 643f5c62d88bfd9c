//! Recorded versus simulated (seed 001 step 8, "graphically compare simulated
//! and real data"): for every compared channel of a reconstruction, the
//! recorded samples against the simulated trace, the residual on a shared
//! time axis below, and the events of the reconstructed flight as vertical
//! lines labelled with the event, at their recognised times. A channel with
//! fewer than two recorded samples is skipped and said so, not drawn as an
//! empty image.

use super::figure::{
    EVENT_RGB, Figure, PlotError, PlotResult, PlotSet, RECORDED_RGB, SIMULATED_RGB, finite_range,
    padded, write_figure,
};
use crate::fit::Trace;
use crate::vars::Var;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// An event marker: a recognised event of the reconstructed flight.
#[derive(Debug, Clone, PartialEq)]
pub struct EventMark {
    /// Time on the traces' time axis, s.
    pub time_s: f64,
    /// The event id and name, e.g. "E3 VR achieved".
    pub label: String,
}

/// Where the comparison plot put its time axis (pixels of the PNG).
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonGeometry {
    /// x pixels of the plotting area (both panels share them).
    pub x_px: Range<i32>,
    /// y pixels of the residual panel's plotting area.
    pub residual_y_px: Range<i32>,
    pub time_s: Range<f64>,
}

impl ComparisonGeometry {
    /// The x pixel of time `t`.
    pub fn x_of(&self, t: f64) -> i32 {
        let f = (t - self.time_s.start) / (self.time_s.end - self.time_s.start);
        self.x_px.start + (f * f64::from(self.x_px.end - self.x_px.start)).round() as i32
    }
}

/// One channel's comparison figure.
pub struct Comparison<'a> {
    pub trace: &'a Trace,
    pub events: &'a [EventMark],
    pub title: String,
}

impl Figure for Comparison<'_> {
    type Geometry = ComparisonGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<ComparisonGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        let (var, times, rec, sim) = self.trace;
        let unit = var.spec().unit;
        area.fill(&WHITE).plot_err()?;
        let (upper, lower) =
            area.split_vertically((f64::from(area.dim_in_pixel().1) * 0.68) as u32);
        let values = finite_range(rec.iter().chain(sim.iter()).copied()).unwrap_or((0.0, 1.0));
        let t_range = finite_range(times.iter().copied()).unwrap_or((0.0, 1.0));
        let t_axis = t_range.0..t_range.1.max(t_range.0 + 1e-6);
        let mut chart = ChartBuilder::on(&upper)
            .caption(&self.title, ("sans-serif", 20))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(70)
            .build_cartesian_2d(t_axis.clone(), padded(values))
            .plot_err()?;
        chart
            .configure_mesh()
            .y_desc(format!("{} [{unit}]", var.name()))
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        let y_range = chart.y_range();
        let events: Vec<&EventMark> = self
            .events
            .iter()
            .filter(|e| e.time_s >= t_axis.start && e.time_s <= t_axis.end)
            .collect();
        for (k, e) in events.iter().enumerate() {
            chart
                .draw_series(LineSeries::new(
                    [(e.time_s, y_range.start), (e.time_s, y_range.end)],
                    EVENT_RGB.stroke_width(1),
                ))
                .plot_err()?;
            // labels staggered in three rows so that close events stay readable
            let y = y_range.end - (y_range.end - y_range.start) * (0.04 + 0.07 * (k % 3) as f64);
            chart
                .draw_series(std::iter::once(Text::new(
                    e.label.clone(),
                    (e.time_s, y),
                    ("sans-serif", 12).into_font().color(&EVENT_RGB),
                )))
                .plot_err()?;
        }
        chart
            .draw_series(
                times
                    .iter()
                    .zip(rec)
                    .filter(|(_, v)| v.is_finite())
                    .map(|(t, v)| Circle::new((*t, *v), 2, RECORDED_RGB.filled())),
            )
            .plot_err()?
            .label("recorded")
            .legend(|(x, y)| Circle::new((x + 6, y), 3, RECORDED_RGB.filled()));
        chart
            .draw_series(LineSeries::new(
                times
                    .iter()
                    .zip(sim)
                    .filter(|(_, v)| v.is_finite())
                    .map(|(t, v)| (*t, *v)),
                SIMULATED_RGB.stroke_width(2),
            ))
            .plot_err()?
            .label("simulated")
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], SIMULATED_RGB.stroke_width(2))
            });
        if !events.is_empty() {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .plot_err()?
                .label("event (recognised)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], EVENT_RGB));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .plot_err()?;
        let residual: Vec<(f64, f64)> = times
            .iter()
            .zip(rec.iter().zip(sim))
            .map(|(t, (r, s))| (*t, r - s))
            .filter(|(_, d)| d.is_finite())
            .collect();
        let m = residual
            .iter()
            .fold(0.0_f64, |a, (_, d)| a.max(d.abs()))
            .max(1e-9)
            * 1.1;
        let mut res = ChartBuilder::on(&lower)
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(70)
            .build_cartesian_2d(t_axis.clone(), -m..m)
            .plot_err()?;
        res.configure_mesh()
            .x_desc("time [s]")
            .y_desc(format!("residual [{unit}]"))
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        for e in &events {
            res.draw_series(LineSeries::new(
                [(e.time_s, -m), (e.time_s, m)],
                EVENT_RGB.stroke_width(1),
            ))
            .plot_err()?;
        }
        res.draw_series(LineSeries::new(
            [(t_axis.start, 0.0), (t_axis.end, 0.0)],
            BLACK.mix(0.5),
        ))
        .plot_err()?;
        res.draw_series(
            residual
                .iter()
                .map(|(t, d)| Circle::new((*t, *d), 2, RGBColor(90, 90, 90).filled())),
        )
        .plot_err()?;
        let (x_px, residual_y_px) = res.plotting_area().get_pixel_range();
        Ok(ComparisonGeometry {
            x_px,
            residual_y_px,
            time_s: t_axis,
        })
    }
}

/// Recorded-versus-simulated plots with residual panels and event markers,
/// one PNG and one SVG per channel (`<dir>/<channel>.png|svg`).
pub fn comparison_plots(
    traces: &[Trace],
    events: &[EventMark],
    dir: &Path,
    title: &str,
) -> Result<PlotSet, PlotError> {
    let mut set = PlotSet::default();
    for t in traces {
        let name = t.0.name();
        if t.2.iter().filter(|v| v.is_finite()).count() < 2 {
            set.skipped.push(format!(
                "{name}: fewer than two recorded samples in the window"
            ));
            continue;
        }
        let figure = Comparison {
            trace: t,
            events,
            title: format!("{title}: {name}"),
        };
        let (files, _) = write_figure(&figure, dir, name)?;
        set.files.extend(files);
    }
    Ok(set)
}

/// Why traces.csv could not be read.
#[derive(Debug, thiserror::Error)]
#[error("{path}:{line}: {message}")]
pub struct TracesError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

/// Reads the traces `recon fit` wrote (traces.csv: channel, unit, time,
/// recorded, simulated; display units), in the order of first appearance.
pub fn read_traces(path: &Path) -> Result<Vec<Trace>, TracesError> {
    let err = |line: usize, message: String| TracesError {
        path: path.display().to_string(),
        line,
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(0, e.to_string()))?;
    let mut traces: Vec<Trace> = Vec::new();
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h.starts_with("channel,unit,") => {}
        _ => {
            return Err(err(
                1,
                "expected the header `channel,unit,time [s],recorded,simulated`".into(),
            ));
        }
    }
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != 5 {
            return Err(err(
                i + 1,
                format!("expected 5 cells, found {}", cells.len()),
            ));
        }
        let var = Var::from_name(cells[0])
            .ok_or_else(|| err(i + 1, format!("unknown channel '{}'", cells[0])))?;
        let num = |k: usize| -> Result<f64, TracesError> {
            cells[k]
                .trim()
                .parse::<f64>()
                .map_err(|_| err(i + 1, format!("'{}' is not a number", cells[k])))
        };
        let (t, r, s) = (num(2)?, num(3)?, num(4)?);
        let k = match traces.iter().position(|tr| tr.0 == var) {
            Some(k) => k,
            None => {
                traces.push((var, Vec::new(), Vec::new(), Vec::new()));
                traces.len() - 1
            }
        };
        traces[k].1.push(t);
        traces[k].2.push(r);
        traces[k].3.push(s);
    }
    Ok(traces)
}
