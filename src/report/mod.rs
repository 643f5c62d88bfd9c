//! Reports (seed 001 steps 8–15): plots people put in a report. This first
//! part draws, for every compared channel of a reconstruction, the recorded
//! samples against the simulated trace with the residual on a shared time axis
//! below (PNG and SVG, axis labels with units, a legend), with fonts embedded
//! (DejaVu, no system font libraries). A channel with no data is skipped and
//! said so, not drawn as an empty image.

use crate::fit::Trace;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONTS: Once = Once::new();

fn register_fonts() {
    FONTS.call_once(|| {
        // the embedded DejaVu fonts: plotters' ab_glyph needs them before any text
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// What `comparison_plots` produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotSet {
    pub files: Vec<PathBuf>,
    /// Channels not drawn, and why.
    pub skipped: Vec<String>,
}

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing {path}: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

fn draw<DB: DrawingBackend>(
    area: DrawingArea<DB, plotters::coord::Shift>,
    t: &Trace,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (var, times, rec, sim) = t;
    let unit = var.spec().unit;
    area.fill(&WHITE).map_err(|e| e.to_string())?;
    let (upper, lower) = area.split_vertically((area.dim_in_pixel().1 as f64 * 0.68) as u32);
    let finite = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect::<Vec<_>>()
    };
    let all: Vec<f64> = finite(rec).into_iter().chain(finite(sim)).collect();
    let (lo, hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let pad = ((hi - lo) * 0.08).max(1e-6);
    let (t0, t1) = (
        times.first().copied().unwrap_or(0.0),
        times.last().copied().unwrap_or(1.0).max(1e-6),
    );
    let mut chart = ChartBuilder::on(&upper)
        .caption(title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .y_desc(format!("{} [{unit}]", var.name()))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(
            times
                .iter()
                .zip(rec)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| Circle::new((*t, *v), 2, RGBColor(30, 90, 200).filled())),
        )
        .map_err(|e| e.to_string())?
        .label("recorded")
        .legend(|(x, y)| Circle::new((x + 6, y), 3, RGBColor(30, 90, 200).filled()));
    chart
        .draw_series(LineSeries::new(
            times
                .iter()
                .zip(sim)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| (*t, *v)),
            RGBColor(210, 60, 30).stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label("simulated")
        .legend(|(x, y)| {
            PathElement::new(
                vec![(x, y), (x + 14, y)],
                RGBColor(210, 60, 30).stroke_width(2),
            )
        });
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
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
        .build_cartesian_2d(t0..t1, -m..m)
        .map_err(|e| e.to_string())?;
    res.configure_mesh()
        .x_desc("time [s]")
        .y_desc(format!("residual [{unit}]"))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    res.draw_series(LineSeries::new([(t0, 0.0), (t1, 0.0)], BLACK.mix(0.5)))
        .map_err(|e| e.to_string())?;
    res.draw_series(
        residual
            .iter()
            .map(|(t, d)| Circle::new((*t, *d), 2, RGBColor(90, 90, 90).filled())),
    )
    .map_err(|e| e.to_string())?;
    area.present().map_err(|e| e.to_string())
}

/// Recorded-versus-simulated plots with residual panels, one PNG and one SVG per channel.
pub fn comparison_plots(traces: &[Trace], dir: &Path, title: &str) -> Result<PlotSet, PlotError> {
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let mut set = PlotSet::default();
    for t in traces {
        let name = t.0.name();
        if t.2.iter().filter(|v| v.is_finite()).count() < 2 {
            set.skipped.push(format!(
                "{name}: fewer than two recorded samples in the window"
            ));
            continue;
        }
        let caption = format!("{title}: {name}");
        let png = dir.join(format!("{name}.png"));
        draw(
            BitMapBackend::new(&png, (1000, 600)).into_drawing_area(),
            t,
            &caption,
        )
        .map_err(|message| PlotError {
            path: png.display().to_string(),
            message,
        })?;
        let svg = dir.join(format!("{name}.svg"));
        draw(
            SVGBackend::new(&svg, (1000, 600)).into_drawing_area(),
            t,
            &caption,
        )
        .map_err(|message| PlotError {
            path: svg.display().to_string(),
            message,
        })?;
        set.files.push(png);
        set.files.push(svg);
    }
    Ok(set)
}
