//! The identified wind against the kinematic estimate (seed 001 step 7,
//! "identify operational conditions ... by inverse flight dynamics"): one
//! panel per NED axis, the identified wind nodes as a line with a ±1σ band
//! (σ from the fit's Jacobian, fit.json `wind_nodes`), and the wind-triangle
//! estimate from the record alone (fit.json `kinematic_wind`). Time runs from
//! the start of the fit window, as the nodes do.

use super::figure::{Figure, PlotResult, RECORDED_RGB, SIMULATED_RGB, finite_range, padded};
use crate::fit::FitReport;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Where the identified band of each axis landed (for checks).
#[derive(Debug, Clone, PartialEq)]
pub struct WindGeometry {
    /// Axes drawn, in panel order.
    pub axes: Vec<&'static str>,
}

/// The wind figure of one fit.
pub struct WindFigure<'a> {
    pub fit: &'a FitReport,
}

type AxisData = (&'static str, Vec<(f64, f64, f64)>, Vec<(f64, f64)>);

impl WindFigure<'_> {
    /// Per axis: (name, identified (t, value, σ), kinematic (t, value)); axes
    /// with neither an identified node nor a kinematic value are left out.
    fn axes(&self) -> Vec<AxisData> {
        let f = self.fit;
        let t0 = f.window_s[0];
        let k = &f.kinematic_wind;
        let mut out = Vec::new();
        for (name, pick, kin) in [
            (
                "north",
                (|n: &crate::fit::WindNode| (n.north_m_s, n.sigma_north_m_s))
                    as fn(&crate::fit::WindNode) -> (f64, f64),
                &k.north,
            ),
            ("east", |n| (n.east_m_s, n.sigma_east_m_s), &k.east),
            ("down", |n| (n.down_m_s, n.sigma_down_m_s), &k.down),
        ] {
            let ident: Vec<(f64, f64, f64)> = f
                .wind_nodes
                .iter()
                .map(|n| {
                    let (v, s) = pick(n);
                    (n.time_s, v, s)
                })
                .filter(|(_, v, _)| v.is_finite())
                .collect();
            let kinematic: Vec<(f64, f64)> = k
                .times_s
                .iter()
                .zip(kin)
                .filter(|(_, v)| v.is_finite())
                .map(|(t, v)| (t - t0, *v))
                .collect();
            if ident.len() >= 2 || kinematic.len() >= 2 {
                out.push((name, ident, kinematic));
            }
        }
        out
    }

    /// Whether there is anything to draw.
    pub fn has_data(&self) -> bool {
        !self.axes().is_empty()
    }
}

impl Figure for WindFigure<'_> {
    type Geometry = WindGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 260 * self.axes().len().max(1) as u32 + 40)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<WindGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let axes = self.axes();
        let titled = area
            .titled(
                &format!(
                    "{}: identified wind (±1σ) and kinematic estimate",
                    self.fit.case
                ),
                ("sans-serif", 20),
            )
            .plot_err()?;
        let panels = titled.split_evenly((axes.len().max(1), 1));
        let band_rgb = RGBColor(250, 190, 170);
        for ((name, ident, kin), panel) in axes.iter().zip(&panels) {
            let times = ident.iter().map(|p| p.0).chain(kin.iter().map(|p| p.0));
            let (t0, t1) = finite_range(times).unwrap_or((0.0, 1.0));
            let values = ident
                .iter()
                .flat_map(|(_, v, s)| {
                    let s = if s.is_finite() { *s } else { 0.0 };
                    [v - s, v + s]
                })
                .chain(kin.iter().map(|p| p.1));
            let range = finite_range(values).unwrap_or((-1.0, 1.0));
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(t0..t1.max(t0 + 1e-6), padded(range))
                .plot_err()?;
            chart
                .configure_mesh()
                .x_desc("time from the window start [s]")
                .y_desc(format!("wind {name} [m/s]"))
                .label_style(("sans-serif", 13))
                .draw()
                .plot_err()?;
            let sigma = |s: f64| if s.is_finite() { s } else { 0.0 };
            if ident.len() >= 2 {
                let band: Vec<(f64, f64)> = ident
                    .iter()
                    .map(|(t, v, s)| (*t, v + sigma(*s)))
                    .chain(ident.iter().rev().map(|(t, v, s)| (*t, v - sigma(*s))))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(band, band_rgb.filled())))
                    .plot_err()?
                    .label("identified ±1σ")
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 14, y + 5)], band_rgb.filled())
                    });
                chart
                    .draw_series(LineSeries::new(
                        ident.iter().map(|(t, v, _)| (*t, *v)),
                        SIMULATED_RGB.stroke_width(2),
                    ))
                    .plot_err()?
                    .label("identified (inverse dynamics)")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 14, y)], SIMULATED_RGB.stroke_width(2))
                    });
            }
            if kin.len() >= 2 {
                chart
                    .draw_series(LineSeries::new(
                        kin.iter().copied(),
                        RECORDED_RGB.stroke_width(1),
                    ))
                    .plot_err()?
                    .label("kinematic (wind triangle)")
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], RECORDED_RGB));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .plot_err()?;
        }
        Ok(WindGeometry {
            axes: axes.iter().map(|a| a.0).collect(),
        })
    }
}
