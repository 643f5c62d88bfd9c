//! The wind field: air-mass velocity in earth axes (NED, the direction the air
//! moves *to*; `down > 0` is a downdraft) as a function of time and position,
//! with its spatial gradient and time derivative.
//!
//! The gradient enters the equations of motion twice: through dα/dt (the rate
//! of change of the air-relative velocity along the path) and as the
//! wind-induced rotation of the air mass relative to the airframe (Etkin,
//! *Dynamics of Atmospheric Flight*, §13: p_w = ∂w/∂y, q_w = −∂w/∂x,
//! r_w = ∂v/∂x in body axes), which the aerodynamic rate derivatives see.
//!
//! A field is a sum of components; the scenario's W processes (seed 001,
//! frames (13)–(16)) and the identified wind of `fit` become components.

use super::super::aircraft::Table;
use nalgebra::{Matrix3, Vector3};

/// What a profile component is tabulated against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileArgument {
    /// Time from the case start, s.
    Time,
    /// Height above the case origin (−down), m.
    Height,
    /// North position, m.
    North,
    /// East position, m.
    East,
    /// Distance along the runway heading from the case origin, m (gated components only).
    RunwayX,
    /// Time since the component's gate opened, s (gated components only).
    TimeSinceOpen,
}

/// The opening of a gated wind component (a W process of a scenario): active in
/// [open_s, close_s), scaled by `scale` (the intensity factor k_W).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindGate {
    pub open_s: f64,
    pub close_s: f64,
    pub scale: f64,
}

impl WindGate {
    /// A gate that has not opened.
    pub const CLOSED: WindGate = WindGate {
        open_s: f64::INFINITY,
        close_s: f64::INFINITY,
        scale: 1.0,
    };
}

/// Most gated wind components one scenario may have.
pub const MAX_WIND_GATES: usize = 8;

/// One component of the field.
// A field holds a few components, built once and read at every evaluation:
// keeping the tables inline (not boxed) saves an indirection on the hot path.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum WindComponent {
    /// Steady, uniform wind, NED m/s.
    Uniform(Vector3<f64>),
    /// Piecewise-linear profile of each NED component against one argument.
    Profile {
        argument: ProfileArgument,
        north: Table,
        east: Table,
        down: Table,
    },
    /// A profile that is only active while its gate (a W process) is open.
    Gated {
        gate: usize,
        argument: ProfileArgument,
        /// Unit vector of the runway heading (for `RunwayX`), NED.
        runway_along: Vector3<f64>,
        north: Table,
        east: Table,
        down: Table,
    },
}

/// The wind at one point and instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindSample {
    /// Air-mass velocity, NED, m/s.
    pub velocity_ned: Vector3<f64>,
    /// ∂W_i/∂x_j in NED (row i: wind component, column j: position coordinate), 1/s.
    pub gradient_ned: Matrix3<f64>,
    /// ∂W/∂t at a fixed point, m/s².
    pub time_rate_ned: Vector3<f64>,
}

impl WindSample {
    pub const CALM: WindSample = WindSample {
        velocity_ned: Vector3::new(0.0, 0.0, 0.0),
        gradient_ned: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        time_rate_ned: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// A sum of wind components.
#[derive(Debug, Clone, Default)]
pub struct WindField {
    pub components: Vec<WindComponent>,
}

impl WindField {
    pub fn calm() -> WindField {
        WindField::default()
    }

    pub fn uniform(velocity_ned: Vector3<f64>) -> WindField {
        WindField {
            components: vec![WindComponent::Uniform(velocity_ned)],
        }
    }

    /// Whether any component varies in space (else the gradient is zero).
    #[inline]
    pub fn has_spatial_gradient(&self) -> bool {
        self.components.iter().any(|c| match c {
            WindComponent::Uniform(_) => false,
            WindComponent::Profile { argument, .. } | WindComponent::Gated { argument, .. } => {
                !matches!(
                    argument,
                    ProfileArgument::Time | ProfileArgument::TimeSinceOpen
                )
            }
        })
    }

    /// The wind from a direction (true, deg) at a speed (m/s), as NED velocity: from 270° blows east.
    pub fn from_direction(from_deg: f64, speed_m_s: f64) -> Vector3<f64> {
        let d = from_deg.to_radians();
        Vector3::new(-speed_m_s * d.cos(), -speed_m_s * d.sin(), 0.0)
    }

    /// The wind at time `t_s` and NED position `pos_ned_m` (gated components off).
    #[inline]
    pub fn sample(&self, t_s: f64, pos_ned_m: &Vector3<f64>) -> WindSample {
        self.sample_gated(t_s, pos_ned_m, &[])
    }

    /// The wind with the gates of the scenario's W processes.
    #[inline]
    pub fn sample_gated(
        &self,
        t_s: f64,
        pos_ned_m: &Vector3<f64>,
        gates: &[WindGate],
    ) -> WindSample {
        let mut out = WindSample::CALM;
        for c in &self.components {
            match c {
                WindComponent::Uniform(v) => out.velocity_ned += v,
                WindComponent::Profile {
                    argument,
                    north,
                    east,
                    down,
                } => {
                    add_profile(
                        &mut out,
                        *argument,
                        t_s,
                        0.0,
                        pos_ned_m,
                        &Vector3::x(),
                        1.0,
                        [north, east, down],
                    );
                }
                WindComponent::Gated {
                    gate,
                    argument,
                    runway_along,
                    north,
                    east,
                    down,
                } => {
                    let Some(g) = gates.get(*gate) else { continue };
                    if t_s < g.open_s || t_s >= g.close_s {
                        continue;
                    }
                    add_profile(
                        &mut out,
                        *argument,
                        t_s,
                        g.open_s,
                        pos_ned_m,
                        runway_along,
                        g.scale,
                        [north, east, down],
                    );
                }
            }
        }
        out
    }
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn add_profile(
    out: &mut WindSample,
    argument: ProfileArgument,
    t_s: f64,
    open_s: f64,
    pos: &Vector3<f64>,
    along: &Vector3<f64>,
    scale: f64,
    [north, east, down]: [&Table; 3],
) {
    // the argument, and its gradient with respect to NED position (zero for time)
    let (x, grad) = match argument {
        ProfileArgument::Time => (t_s, None),
        ProfileArgument::TimeSinceOpen => (t_s - open_s, None),
        ProfileArgument::Height => (-pos.z, Some(Vector3::new(0.0, 0.0, -1.0))),
        ProfileArgument::North => (pos.x, Some(Vector3::x())),
        ProfileArgument::East => (pos.y, Some(Vector3::y())),
        ProfileArgument::RunwayX => (pos.dot(along), Some(*along)),
    };
    let (vn, sn) = north.eval_with_slope_1d(x);
    let (ve, se) = east.eval_with_slope_1d(x);
    let (vd, sd) = down.eval_with_slope_1d(x);
    out.velocity_ned += Vector3::new(vn, ve, vd) * scale;
    let slope = Vector3::new(sn, se, sd) * scale;
    match grad {
        None => out.time_rate_ned += slope,
        Some(g) => out.gradient_ned += slope * g.transpose(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn direction_convention_matches_the_data_readme() {
        // shared data README: a wind from 028° at 7 m/s is (n, e) = (-6.18, -3.29) m/s
        let v = WindField::from_direction(28.0, 7.0);
        assert!(
            (v.x + 6.18).abs() < 0.005 && (v.y + 3.29).abs() < 0.005,
            "{v}"
        );
    }

    #[test]
    fn height_profile_gives_the_vertical_gradient() {
        // headwind shear: north wind grows 0.1 m/s per metre of height
        let t = |vals: Vec<f64>| Table::new_1d(vec![0.0, 100.0], vals).unwrap();
        let f = WindField {
            components: vec![WindComponent::Profile {
                argument: ProfileArgument::Height,
                north: t(vec![0.0, 10.0]),
                east: t(vec![0.0, 0.0]),
                down: t(vec![0.0, 0.0]),
            }],
        };
        let s = f.sample(0.0, &Vector3::new(0.0, 0.0, -50.0));
        assert!((s.velocity_ned.x - 5.0).abs() < 1e-12);
        // ∂Wn/∂down = -0.1 1/s
        assert!((s.gradient_ned[(0, 2)] + 0.1).abs() < 1e-12);
    }
}
