//! What every plot of the report shares: the embedded fonts (DejaVu, so that
//! text does not depend on system font libraries), the colours of the safety
//! colours and categories (seed 000: green, yellow, red, black, grey), and
//! writing one figure as PNG and SVG from one drawing routine.

use crate::safety::{CellGrade, SafetyCategory, SafetyColor};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONTS: Once = Once::new();

/// Registers the embedded DejaVu fonts; plotters' ab_glyph needs them before any text.
pub fn register_fonts() {
    FONTS.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// What a set of plots produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotSet {
    pub files: Vec<PathBuf>,
    /// Plots not drawn, and why (said in the report, never an empty image).
    pub skipped: Vec<String>,
}

/// Why a plot could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing {path}: {message}")]
pub struct PlotError {
    pub path: String,
    pub message: String,
}

/// Plotters' errors as text (they are generic over the backend).
pub trait PlotResult<T> {
    fn plot_err(self) -> Result<T, String>;
}

impl<T, E: std::fmt::Display> PlotResult<T> for Result<T, E> {
    fn plot_err(self) -> Result<T, String> {
        self.map_err(|e| e.to_string())
    }
}

/// A figure drawn the same way on any backend. `Geometry` is what the
/// drawing says about where things landed (pixel ranges), for tests and
/// for checking a plot against its data.
pub trait Figure {
    type Geometry;
    /// Width and height, px.
    fn size_px(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Self::Geometry, String>
    where
        DB::ErrorType: 'static;
}

/// Writes `figure` as `<dir>/<stem>.png` and `<dir>/<stem>.svg`; returns the
/// two paths and the geometry of the PNG.
pub fn write_figure<F: Figure>(
    figure: &F,
    dir: &Path,
    stem: &str,
) -> Result<(Vec<PathBuf>, F::Geometry), PlotError> {
    register_fonts();
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let failed = |path: &Path| {
        let path = path.display().to_string();
        move |message| PlotError { path, message }
    };
    let geometry = {
        let area = BitMapBackend::new(&png, figure.size_px()).into_drawing_area();
        let g = figure.draw(&area).map_err(failed(&png))?;
        area.present().plot_err().map_err(failed(&png))?;
        g
    };
    {
        let area = SVGBackend::new(&svg, figure.size_px()).into_drawing_area();
        figure.draw(&area).map_err(failed(&svg))?;
        area.present().plot_err().map_err(failed(&svg))?;
    }
    Ok((vec![png, svg], geometry))
}

/// The RGB of a safety colour as the plots draw it.
pub const fn color_rgb(c: SafetyColor) -> RGBColor {
    match c {
        SafetyColor::Grey => RGBColor(170, 170, 170),
        SafetyColor::Green => RGBColor(30, 160, 60),
        SafetyColor::Yellow => RGBColor(240, 200, 0),
        SafetyColor::Red => RGBColor(220, 30, 30),
        SafetyColor::Black => RGBColor(0, 0, 0),
    }
}

/// The RGB of a safety category (seed 000 Table 1) as the plots draw it:
/// I and II-a greens, II-b yellow, III orange, IV red, V black; `None`
/// (uncertain) grey.
pub const fn category_rgb(c: Option<SafetyCategory>) -> RGBColor {
    match c {
        Some(SafetyCategory::I) => RGBColor(0, 110, 40),
        Some(SafetyCategory::IIa) => RGBColor(110, 190, 70),
        Some(SafetyCategory::IIb) => RGBColor(240, 200, 0),
        Some(SafetyCategory::III) => RGBColor(245, 130, 0),
        Some(SafetyCategory::IV) => RGBColor(220, 30, 30),
        Some(SafetyCategory::V) => RGBColor(0, 0, 0),
        None => RGBColor(170, 170, 170),
    }
}

/// The RGB of a safety-window cell; an empty cell (no flight) is white.
pub const fn cell_rgb(g: CellGrade) -> RGBColor {
    match g {
        CellGrade::Category(c) => category_rgb(Some(c)),
        CellGrade::Uncertain => category_rgb(None),
        CellGrade::Empty => RGBColor(255, 255, 255),
    }
}

/// The code shown for a category ("I" … "V", "grey").
pub fn category_code(c: Option<SafetyCategory>) -> &'static str {
    c.map_or("grey", |c| c.code())
}

/// Recorded samples (points) and simulated traces (lines), and event markers.
pub const RECORDED_RGB: RGBColor = RGBColor(30, 90, 200);
pub const SIMULATED_RGB: RGBColor = RGBColor(210, 60, 30);
pub const EVENT_RGB: RGBColor = RGBColor(130, 50, 170);

/// The smallest and largest finite values (`None` if there is none).
pub fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|x| x.is_finite())
        .fold(None, |acc, x| match acc {
            None => Some((x, x)),
            Some((a, b)) => Some((a.min(x), b.max(x))),
        })
}

/// A range padded by 8 % (and widened if it is a single value).
pub fn padded((lo, hi): (f64, f64)) -> std::ops::Range<f64> {
    let pad = ((hi - lo) * 0.08).max(1e-6 * (1.0 + lo.abs().max(hi.abs())));
    (lo - pad)..(hi + pad)
}
