//! The flight path a tree keeps of every branch, and what the report draws
//! from it (seed 001 step 10, "construct (draw) a situational tree of the
//! accident's neighborhood ... analyze the vehicle's energy status"; seed 000
//! Figure 8):
//!
//! - [`Track`]: a branch's position and energy height every
//!   [`TRACK_STEP_S`] seconds, small enough to keep for all 2,315 branches of
//!   the seed forest in the store (the full flights are kept only with
//!   `recon tree --flights`);
//! - [`TreeProjection`]: the tree in plan (east, north) and profile
//!   (distance along the path, height) projections, branches coloured by
//!   category, the baseline (accident) flight S0 drawn black on top;
//! - [`EnergyFigure`]: energy height h_E = h + V²/(2g) and its rate dh_E/dt
//!   over time for the baseline and the branches of its neighbourhood.

use super::figure::{Figure, PlotResult, category_rgb, finite_range, padded};
use crate::safety::SafetyCategory;
use crate::simulate::Flight;
use crate::units::G0_M_S2;
use crate::vars::Var;
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Sampling step of a [`Track`], s.
pub const TRACK_STEP_S: f64 = 0.5;

/// A flight path decimated to [`TRACK_STEP_S`]: positions from the case
/// origin (NED), height above the terrain, height above the origin, energy
/// height. Empty when the flight did not record time, position, heights and
/// TAS. The report's tree drawings and the playback's tree both draw it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Track {
    pub times_s: Vec<f64>,
    pub north_m: Vec<f64>,
    pub east_m: Vec<f64>,
    pub height_agl_m: Vec<f64>,
    /// Altitude above the case origin's elevation (the playback's ENU up), m;
    /// empty in stores written before it was kept.
    #[serde(default)]
    pub up_m: Vec<f64>,
    /// h + V_tas²/(2 g0).
    pub energy_height_m: Vec<f64>,
}

/// The variables a flight must record for its [`Track`].
pub const TRACK_VARS: [Var; 6] = [
    Var::Time,
    Var::North,
    Var::East,
    Var::HeightAgl,
    Var::AltMsl,
    Var::Tas,
];

fn round_to(x: f64, step: f64) -> f64 {
    (x / step).round() * step
}

impl Track {
    /// Decimates `flight` (SI values) to one sample every [`TRACK_STEP_S`]
    /// plus the last sample; `origin_elevation_m` is the case origin's.
    pub fn from_flight(flight: &Flight, origin_elevation_m: f64) -> Track {
        let cols: Vec<Option<usize>> = TRACK_VARS
            .iter()
            .map(|v| flight.vars.iter().position(|x| x == v))
            .collect();
        let [Some(t), Some(n), Some(e), Some(h), Some(alt), Some(v)] = cols[..] else {
            return Track::default();
        };
        let mut track = Track::default();
        let mut next_t = f64::NEG_INFINITY;
        let last = flight.rows.len().saturating_sub(1);
        for (k, row) in flight.rows.iter().enumerate() {
            let time = row[t];
            if !(time >= next_t - 1e-9 || k == last) || !time.is_finite() {
                continue;
            }
            next_t = if next_t.is_finite() {
                next_t + TRACK_STEP_S
            } else {
                time + TRACK_STEP_S
            };
            while next_t <= time + 1e-9 {
                next_t += TRACK_STEP_S;
            }
            track.times_s.push(round_to(time, 1e-3));
            track.north_m.push(round_to(row[n], 0.1));
            track.east_m.push(round_to(row[e], 0.1));
            track.height_agl_m.push(round_to(row[h], 0.1));
            track
                .up_m
                .push(round_to(row[alt] - origin_elevation_m, 0.1));
            track
                .energy_height_m
                .push(round_to(row[h] + row[v] * row[v] / (2.0 * G0_M_S2), 0.1));
        }
        track
    }

    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// Horizontal distance flown from the first sample, m.
    pub fn path_distance_m(&self) -> Vec<f64> {
        let mut d = 0.0;
        let mut out = Vec::with_capacity(self.times_s.len());
        for k in 0..self.times_s.len() {
            if k > 0 {
                d += (self.north_m[k] - self.north_m[k - 1])
                    .hypot(self.east_m[k] - self.east_m[k - 1]);
            }
            out.push(d);
        }
        out
    }

    /// dh_E/dt by centred differences (one-sided at the ends), m/s.
    pub fn energy_rate_m_s(&self) -> Vec<f64> {
        let (t, e) = (&self.times_s, &self.energy_height_m);
        let n = t.len();
        (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n.saturating_sub(1)));
                let dt = t[b] - t[a];
                if dt > 0.0 { (e[b] - e[a]) / dt } else { 0.0 }
            })
            .collect()
    }
}

/// One flight of a tree drawing.
#[derive(Debug, Clone, Copy)]
pub struct TreeFlight<'a> {
    pub branch: usize,
    pub category: Option<SafetyCategory>,
    pub track: &'a Track,
}

/// Legend entries for the categories present.
fn categories_present(flights: &[TreeFlight<'_>]) -> Vec<Option<SafetyCategory>> {
    let mut cats: Vec<Option<SafetyCategory>> = flights.iter().map(|f| f.category).collect();
    cats.sort_by_key(|c| c.map_or(usize::MAX, |c| c as usize));
    cats.dedup();
    cats
}

/// Figure 8 as two projections: plan (east, north) and profile (distance
/// along the path, height above the terrain).
pub struct TreeProjection<'a> {
    pub title: String,
    pub flights: &'a [TreeFlight<'a>],
    /// The baseline (accident) flight, drawn black and thick.
    pub baseline: Option<&'a Track>,
}

/// What a tree drawing drew.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeGeometry {
    /// Branches drawn (with at least two track samples).
    pub drawn: usize,
}

fn line_style(category: Option<SafetyCategory>) -> ShapeStyle {
    category_rgb(category).stroke_width(1)
}

const BASELINE_RGB: RGBColor = RGBColor(40, 40, 40);

/// Width over height of the plan panel's plotting area (about 900 × 470 px).
const PLAN_ASPECT: f64 = 1.9;

/// Ranges of x and y with one metre as long on both axes of a plotting
/// area `aspect` times wider than high, centred on the data, padded 8 %.
fn equal_scale(x: (f64, f64), y: (f64, f64), aspect: f64) -> (Range<f64>, Range<f64>) {
    let half_y = ((x.1 - x.0) / aspect).max(y.1 - y.0).max(10.0) * 0.54;
    let half_x = half_y * aspect;
    let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
    ((cx - half_x)..(cx + half_x), (cy - half_y)..(cy + half_y))
}

impl Figure for TreeProjection<'_> {
    type Geometry = TreeGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 1000)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<TreeGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let titled = area.titled(&self.title, ("sans-serif", 20)).plot_err()?;
        let (plan, profile) = titled.split_vertically(560);
        let all: Vec<&Track> = self
            .flights
            .iter()
            .map(|f| f.track)
            .chain(self.baseline)
            .filter(|t| t.times_s.len() >= 2)
            .collect();
        let east = finite_range(all.iter().flat_map(|t| t.east_m.iter().copied()));
        let north = finite_range(all.iter().flat_map(|t| t.north_m.iter().copied()));
        let (east, north) = equal_scale(
            east.unwrap_or((0.0, 1.0)),
            north.unwrap_or((0.0, 1.0)),
            PLAN_ASPECT,
        );
        let mut chart = ChartBuilder::on(&plan)
            .caption("plan", ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(70)
            .build_cartesian_2d(east, north)
            .plot_err()?;
        chart
            .configure_mesh()
            .x_desc("east [m]")
            .y_desc("north [m]")
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        let mut drawn = 0;
        for f in self.flights.iter().filter(|f| f.track.times_s.len() >= 2) {
            drawn += 1;
            let t = f.track;
            chart
                .draw_series(LineSeries::new(
                    t.east_m.iter().zip(&t.north_m).map(|(e, n)| (*e, *n)),
                    line_style(f.category),
                ))
                .plot_err()?;
        }
        if let Some(b) = self.baseline.filter(|t| t.times_s.len() >= 2) {
            chart
                .draw_series(LineSeries::new(
                    b.east_m.iter().zip(&b.north_m).map(|(e, n)| (*e, *n)),
                    BASELINE_RGB.stroke_width(3),
                ))
                .plot_err()?;
        }
        let distances: Vec<Vec<f64>> = self
            .flights
            .iter()
            .map(|f| f.track.path_distance_m())
            .collect();
        let base_distance = self.baseline.map(|b| b.path_distance_m());
        let d = finite_range(
            distances
                .iter()
                .flatten()
                .chain(base_distance.iter().flatten())
                .copied(),
        )
        .unwrap_or((0.0, 1.0));
        let h = finite_range(all.iter().flat_map(|t| t.height_agl_m.iter().copied()))
            .unwrap_or((0.0, 1.0));
        let mut chart = ChartBuilder::on(&profile)
            .caption("profile", ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(70)
            .build_cartesian_2d(padded(d), padded(h))
            .plot_err()?;
        chart
            .configure_mesh()
            .x_desc("distance along the path [m]")
            .y_desc("height above terrain [m]")
            .label_style(("sans-serif", 13))
            .draw()
            .plot_err()?;
        for (f, dist) in self.flights.iter().zip(&distances) {
            if f.track.times_s.len() < 2 {
                continue;
            }
            chart
                .draw_series(LineSeries::new(
                    dist.iter()
                        .zip(&f.track.height_agl_m)
                        .map(|(x, y)| (*x, *y)),
                    line_style(f.category),
                ))
                .plot_err()?;
        }
        for c in categories_present(self.flights) {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .plot_err()?
                .label(format!("category {}", super::figure::category_code(c)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], category_rgb(c).stroke_width(3))
                });
        }
        if let (Some(b), Some(dist)) = (
            self.baseline.filter(|t| t.times_s.len() >= 2),
            &base_distance,
        ) {
            chart
                .draw_series(LineSeries::new(
                    dist.iter().zip(&b.height_agl_m).map(|(x, y)| (*x, *y)),
                    BASELINE_RGB.stroke_width(3),
                ))
                .plot_err()?
                .label("baseline S0")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], BASELINE_RGB.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .plot_err()?;
        Ok(TreeGeometry { drawn })
    }
}

/// Energy height and its rate for the baseline and its neighbourhood.
pub struct EnergyFigure<'a> {
    pub title: String,
    pub flights: &'a [TreeFlight<'a>],
    pub baseline: Option<&'a Track>,
}

impl Figure for EnergyFigure<'_> {
    type Geometry = TreeGeometry;

    fn size_px(&self) -> (u32, u32) {
        (1000, 800)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<TreeGeometry, String>
    where
        DB::ErrorType: 'static,
    {
        area.fill(&WHITE).plot_err()?;
        let titled = area.titled(&self.title, ("sans-serif", 20)).plot_err()?;
        let panels = titled.split_evenly((2, 1));
        let rates: Vec<Vec<f64>> = self
            .flights
            .iter()
            .map(|f| f.track.energy_rate_m_s())
            .collect();
        let base_rate = self.baseline.map(|b| b.energy_rate_m_s());
        let all: Vec<&Track> = self
            .flights
            .iter()
            .map(|f| f.track)
            .chain(self.baseline)
            .collect();
        let t =
            finite_range(all.iter().flat_map(|t| t.times_s.iter().copied())).unwrap_or((0.0, 1.0));
        let e = finite_range(all.iter().flat_map(|t| t.energy_height_m.iter().copied()))
            .unwrap_or((0.0, 1.0));
        let r = finite_range(
            rates
                .iter()
                .flatten()
                .chain(base_rate.iter().flatten())
                .copied(),
        )
        .unwrap_or((-1.0, 1.0));
        let mut drawn = 0;
        for (panel, (y_desc, range)) in panels.iter().zip([
            ("energy height h_E [m]", e),
            ("energy rate dh_E/dt [m/s]", r),
        ]) {
            let rate = y_desc.starts_with("energy rate");
            let mut chart = ChartBuilder::on(panel)
                .margin(10)
                .x_label_area_size(34)
                .y_label_area_size(70)
                .build_cartesian_2d(t.0..t.1.max(t.0 + 1e-6), padded(range))
                .plot_err()?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc(y_desc)
                .label_style(("sans-serif", 13))
                .draw()
                .plot_err()?;
            for (f, fr) in self.flights.iter().zip(&rates) {
                if f.track.times_s.len() < 2 {
                    continue;
                }
                if !rate {
                    drawn += 1;
                }
                let ys = if rate { fr } else { &f.track.energy_height_m };
                chart
                    .draw_series(LineSeries::new(
                        f.track.times_s.iter().zip(ys).map(|(x, y)| (*x, *y)),
                        line_style(f.category),
                    ))
                    .plot_err()?;
            }
            if let (Some(b), Some(br)) =
                (self.baseline.filter(|b| b.times_s.len() >= 2), &base_rate)
            {
                let ys = if rate { br } else { &b.energy_height_m };
                chart
                    .draw_series(LineSeries::new(
                        b.times_s.iter().zip(ys).map(|(x, y)| (*x, *y)),
                        BASELINE_RGB.stroke_width(3),
                    ))
                    .plot_err()?
                    .label("baseline S0")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 14, y)], BASELINE_RGB.stroke_width(3))
                    });
            }
            if !rate {
                for c in categories_present(self.flights) {
                    chart
                        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                        .plot_err()?
                        .label(format!("category {}", super::figure::category_code(c)))
                        .legend(move |(x, y)| {
                            PathElement::new(
                                vec![(x, y), (x + 14, y)],
                                category_rgb(c).stroke_width(3),
                            )
                        });
                }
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
        Ok(TreeGeometry { drawn })
    }
}
