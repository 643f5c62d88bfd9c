//! Safety maps (seed 000, "Safety spectra" and "Safety window"; seed 001
//! steps 11–13):
//!
//! - [`FlightSpectra`]: the partial spectra of one flight stacked above its
//!   integral spectrum (Figure 3), time along x;
//! - [`SpectrumFamily`]: the integral spectra of a tree, one bar per branch,
//!   sorted by category, then by time spent yellow, red and black, then by
//!   branch id (Figures 9–15), with the branch's category in a strip at the
//!   left;
//! - [`WindowFigure`]: a safety window W(Φa, Φb), the m × n grid of two
//!   factors coloured by category (Figure 16, formulas (6)–(7)).
//!
//! The bars are drawn straight from the run-length encoded spectra
//! ([`crate::safety::Spectrum`]), so a colour's width in pixels is its
//! residence time times the time scale; the geometry each figure returns
//! says where the bars and cells are.

use super::figure::{Figure, PlotResult, category_code, category_rgb, cell_rgb, color_rgb};
use crate::safety::{
    CellGrade, PartialSpectrum, SafetyCategory, SafetyColor, SafetyWindow, Spectrum,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// Where a spectrum figure put its bars.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectraGeometry {
    /// x pixels of the time axis.
    pub x_px: Range<i32>,
    pub time_s: Range<f64>,
    /// (row label, y pixel of the row's centre), top to bottom.
    pub rows: Vec<(String, i32)>,
}

impl SpectraGeometry {
    /// Pixels per second along x.
    pub fn px_per_s(&self) -> f64 {
        f64::from(self.x_px.end - self.x_px.start) / (self.time_s.end - self.time_s.start)
    }
}

fn time_extent<'a>(spectra: impl IntoIterator<Item = &'a Spectrum>) -> Range<f64> {
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in spectra {
        if let (Some(a), Some(b)) = (s.runs.first(), s.runs.last()) {
            t0 = t0.min(a.start_s);
            t1 = t1.max(b.end_s);
        }
    }
    if t0.is_finite() && t1 > t0 {
        t0..t1
    } else {
        0.0..1.0
    }
}

fn legend_colors<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    y_px: i32,
    x0_px: i32,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let names = [
        (SafetyColor::Green, "green"),
        (SafetyColor::Yellow, "yellow"),
        (SafetyColor::Red, "red"),
        (SafetyColor::Black, "black"),
        (SafetyColor::Grey, "grey (uncertain)"),
    ];
    let mut x = x0_px;
    for (c, name) in names {
        area.draw(&Rectangle::new(
            [(x, y_px - 6), (x + 14, y_px + 6)],
            color_rgb(c).filled(),
        ))
        .plot_err()?;
        area.draw(&Text::new(
            name,
            (x + 18, y_px),
            ("sans-serif", 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .plot_err()?;
        x += 30 + 8 * name.len() as i32;
    }
    Ok(())
}

/// Draws `spectrum` as a bar between `y0` and `y1` (chart coordinates).
fn bar<DB: DrawingBackend>(
    chart: &mut ChartContext<
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    spectrum: &Spectrum,
    y0: f64,
    y1: f64,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    chart
        .draw_series(
            spectrum
                .runs
                .iter()
                .filter(|r| r.end_s > r.start_s)
                .map(|r| {
                    Rectangle::new(
                        [(r.start_s, y0), (r.end_s, y1)],
                        color_rgb(r.color).filled(),
                    )
                }),
        )
        .plot_err()?;
    Ok(())
}

/// Figure 3: the partial spectra of one flight above its integral spectrum.
pub struct FlightSpectra<'a> {
    pub title: String,
    pub partial: &'a [PartialSpectrum],
    pub integral: &'a Spectrum,
    pub category: Option<SafetyCategory>,
}

impl Figure for FlightSpectra<'_> {
    type Geometry = SpectraGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 150 + 34 * (self.partial.len() as u32 + 2))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<SpectraGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let n = self.partial.len() as f64;
        // integral row [0, 1.4); partial row k (0 = top) at [1.8 + (n-1-k), +0.8)
        let top = 1.8 + n;
        let times = time_extent(
            self.partial
                .iter()
                .map(|p| &p.spectrum)
                .chain(std::iter::once(self.integral)),
        );
        let (w, h) = area.dim_in_pixel();
        let (body, foot) = area.split_vertically(h.saturating_sub(34));
        let mut chart = ChartBuilder::on(&body)
            .caption(
                format!("{} — category {}", self.title, category_code(self.category)),
                ("sans-serif", 20),
            )
            .margin(10)
            .margin_left(150)
            .x_label_area_size(36)
            .build_cartesian_2d(times.clone(), 0.0..top)
            .plot_err()?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .x_desc("time [s]")
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        let mut labels = Vec::new();
        for (k, p) in self.partial.iter().enumerate() {
            let y0 = 1.8 + (n - 1.0 - k as f64);
            bar(&mut chart, &p.spectrum, y0, y0 + 0.8)?;
            labels.push((format!("Σ {}", p.var.name()), y0 + 0.4));
        }
        bar(&mut chart, self.integral, 0.0, 1.4)?;
        labels.push(("integral Σ".to_string(), 0.7));
        let mut rows = Vec::new();
        for (text, y) in labels {
            let (x_px, y_px) = chart.backend_coord(&(times.start, y));
            body.draw(&Text::new(
                text.clone(),
                (x_px - 8, y_px),
                ("sans-serif", 13)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .plot_err()?;
            rows.push((text, y_px));
        }
        legend_colors(&foot, 12, (w / 2).saturating_sub(300) as i32)?;
        let (x_px, _) = chart.plotting_area().get_pixel_range();
        Ok(SpectraGeometry {
            x_px,
            time_s: times,
            rows,
        })
    }
}

/// One branch in a family of integral spectra.
#[derive(Debug, Clone, Copy)]
pub struct FamilyBar<'a> {
    pub branch: usize,
    pub category: Option<SafetyCategory>,
    pub integral: &'a Spectrum,
}

/// Time spent in yellow, red or black.
fn hot_s(s: &Spectrum) -> f64 {
    [SafetyColor::Yellow, SafetyColor::Red, SafetyColor::Black]
        .iter()
        .map(|c| s.residence_s(*c))
        .sum()
}

/// The order of Figures 9–15: by category (safest first, grey last), then
/// by time spent yellow, red and black, then by branch id.
pub fn sort_family(bars: &mut [FamilyBar<'_>]) {
    bars.sort_by(|a, b| {
        let key = |c: Option<SafetyCategory>| c.map_or(usize::MAX, |c| c as usize);
        key(a.category)
            .cmp(&key(b.category))
            .then(hot_s(a.integral).total_cmp(&hot_s(b.integral)))
            .then(a.branch.cmp(&b.branch))
    });
}

/// Figures 9–15: a tree's integral spectra, one bar per branch (in the
/// order given; see [`sort_family`]).
pub struct SpectrumFamily<'a> {
    pub title: String,
    pub bars: &'a [FamilyBar<'a>],
}

impl SpectrumFamily<'_> {
    fn row_px(&self) -> u32 {
        (640 / self.bars.len().max(1) as u32).clamp(2, 16)
    }
}

impl Figure for SpectrumFamily<'_> {
    type Geometry = SpectraGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 160 + self.row_px() * self.bars.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<SpectraGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let n = self.bars.len().max(1) as f64;
        let times = time_extent(self.bars.iter().map(|b| b.integral));
        let (w, h) = area.dim_in_pixel();
        let (body, foot) = area.split_vertically(h.saturating_sub(34));
        let mut chart = ChartBuilder::on(&body)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .margin_left(110)
            .x_label_area_size(36)
            .build_cartesian_2d(times.clone(), 0.0..n)
            .plot_err()?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .disable_y_axis()
            .x_desc("time [s]")
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        let label_every = (self.bars.len() / 40).max(1);
        let strip_px = 14;
        let mut rows = Vec::new();
        for (k, b) in self.bars.iter().enumerate() {
            let y1 = n - k as f64;
            let y0 = y1 - if self.row_px() > 3 { 0.85 } else { 1.0 };
            bar(&mut chart, b.integral, y0, y1)?;
            let (x_px, y_top) = chart.backend_coord(&(times.start, y1));
            let (_, y_bottom) = chart.backend_coord(&(times.start, y0));
            let y_mid = (y_top + y_bottom) / 2;
            rows.push((format!("F{}", b.branch), y_mid));
            body.draw(&Rectangle::new(
                [
                    (x_px - strip_px - 4, y_top),
                    (x_px - 4, y_bottom.max(y_top + 1)),
                ],
                category_rgb(b.category).filled(),
            ))
            .plot_err()?;
            if k % label_every == 0 {
                body.draw(&Text::new(
                    format!("F{} {}", b.branch, category_code(b.category)),
                    (x_px - strip_px - 8, y_mid),
                    ("sans-serif", 11)
                        .into_font()
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Right, VPos::Center)),
                ))
                .plot_err()?;
            }
        }
        legend_colors(&foot, 12, (w / 2).saturating_sub(300) as i32)?;
        let (x_px, _) = chart.plotting_area().get_pixel_range();
        Ok(SpectraGeometry {
            x_px,
            time_s: times,
            rows,
        })
    }
}

/// Where a window figure put its cells: `centers_px[i][j]` for w_ij.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowGeometry {
    pub centers_px: Vec<Vec<(i32, i32)>>,
}

/// Figure 16: a safety window.
pub struct WindowFigure<'a> {
    pub title: String,
    pub window: &'a SafetyWindow,
}

fn short(v: f64) -> String {
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

impl Figure for WindowFigure<'_> {
    type Geometry = WindowGeometry;

    fn size_px(&self) -> (u32, u32) {
        let n = self.window.column_values.len().max(1) as u32;
        let m = self.window.row_values.len().max(1) as u32;
        let cell = (720 / n.max(m)).clamp(24, 60);
        (220 + cell * n, 200 + cell * m)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<WindowGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let win = self.window;
        let n = win.column_values.len().max(1);
        let m = win.row_values.len().max(1);
        let (_, h) = area.dim_in_pixel();
        let (body, foot) = area.split_vertically(h.saturating_sub(40));
        let mut chart = ChartBuilder::on(&body)
            .caption(&self.title, ("sans-serif", 18))
            .margin(10)
            .margin_left(60)
            .margin_bottom(50)
            .build_cartesian_2d(0.0..n as f64, 0.0..m as f64)
            .plot_err()?;
        let mut centers = Vec::new();
        for (i, row) in win.cells.iter().enumerate() {
            let mut line = Vec::new();
            for (j, cell) in row.iter().enumerate() {
                // row i = Φa(i), top to bottom
                let (x0, y1) = (j as f64, (m - i) as f64);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y1 - 1.0), (x0 + 1.0, y1)],
                        cell_rgb(cell.grade).filled(),
                    )))
                    .plot_err()?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y1 - 1.0), (x0 + 1.0, y1)],
                        WHITE.stroke_width(1),
                    )))
                    .plot_err()?;
                let c = chart.backend_coord(&(x0 + 0.5, y1 - 0.5));
                line.push(c);
                let text = match cell.grade {
                    CellGrade::Category(k) => k.code(),
                    CellGrade::Uncertain => "?",
                    CellGrade::Empty => "",
                };
                let ink = match cell.grade {
                    CellGrade::Category(SafetyCategory::V | SafetyCategory::I) => WHITE,
                    _ => BLACK,
                };
                // the code sits below the centre, so the centre's upper half shows the colour alone
                body.draw(&Text::new(
                    text,
                    (c.0, c.1 + 2),
                    ("sans-serif", 11)
                        .into_font()
                        .color(&ink)
                        .pos(Pos::new(HPos::Center, VPos::Top)),
                ))
                .plot_err()?;
            }
            centers.push(line);
        }
        let font = ("sans-serif", 12).into_font().color(&BLACK);
        for (j, v) in win.column_values.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(j as f64 + 0.5, 0.0));
            body.draw(&Text::new(
                short(*v),
                (x, y + 6),
                font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
            ))
            .plot_err()?;
        }
        for (i, v) in win.row_values.iter().enumerate() {
            let (x, y) = chart.backend_coord(&(0.0, (m - i) as f64 - 0.5));
            body.draw(&Text::new(
                short(*v),
                (x - 6, y),
                font.clone().pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .plot_err()?;
        }
        let (x_mid, y_bottom) = chart.backend_coord(&(n as f64 / 2.0, 0.0));
        body.draw(&Text::new(
            format!("{} (columns)", win.columns_factor),
            (x_mid, y_bottom + 26),
            font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .plot_err()?;
        let (x_left, y_top) = chart.backend_coord(&(0.0, m as f64));
        body.draw(&Text::new(
            format!("{} (rows)", win.rows_factor),
            (x_left.saturating_sub(50).max(2), y_top - 14),
            font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .plot_err()?;
        // category legend
        let mut x = 10;
        for c in SafetyCategory::ALL
            .iter()
            .map(|c| Some(*c))
            .chain(std::iter::once(None))
        {
            foot.draw(&Rectangle::new(
                [(x, 12), (x + 14, 26)],
                category_rgb(c).filled(),
            ))
            .plot_err()?;
            foot.draw(&Text::new(
                category_code(c),
                (x + 18, 19),
                font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
            ))
            .plot_err()?;
            x += 60;
        }
        Ok(WindowGeometry {
            centers_px: centers,
        })
    }
}
