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
//! frames (13)–(16)) and the identified wind of `fit` become components. A
//! microburst is the Oseguera–Bowles analytic downburst (NASA TM-100632, 1988),
//! an axisymmetric stagnation flow that satisfies mass continuity exactly.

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
    /// Time from the case start along the flight path: a steady field the
    /// aircraft flies through (Taylor's frozen-field hypothesis). The wind met
    /// at time t is the table's; its change is spatial, along the path: the
    /// model turns the rate into the gradient Ẇ·v̂ᵀ/|v| with the ground
    /// velocity v, so the air-mass rotation (q_w = −∂w/∂x, r_w = ∂v/∂x) of a
    /// microburst or a shear is felt, unlike with `Time` (uniform in space).
    PathTime,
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
    /// A steady axisymmetric downburst.
    Microburst(Microburst),
}

/// The Oseguera–Bowles downburst (NASA TM-100632, 1988): with r the distance
/// from the shaft axis and h the height above the case origin,
///
/// - radial outflow u = λR²/(2r) · (1 − e^{−(r/R)²}) · (e^{−h/z*} − e^{−h/ε}),
/// - vertical (up) w = −λ e^{−(r/R)²} · [z*(1 − e^{−h/z*}) − ε(1 − e^{−h/ε})],
///
/// which satisfies ∇·W = 0 and vanishes at the ground. The outflow peaks at
/// r ≈ 1.121 R and h = z*ε ln(z*/ε)/(z* − ε); the downdraft tends to
/// λ(z* − ε) aloft on the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Microburst {
    /// Shaft axis, NED north and east of the case origin, m.
    pub centre_north_m: f64,
    pub centre_east_m: f64,
    /// Radius R of the downdraft shaft, m.
    pub radius_m: f64,
    /// z*: the depth of the outflow (height scale out of the boundary layer), m.
    pub outflow_depth_m: f64,
    /// ε: the height scale into the boundary layer, m (ε < z*).
    pub boundary_layer_m: f64,
    /// λ: the intensity, 1/s.
    pub lambda_per_s: f64,
}

/// max over ρ of (1 − e^{−ρ²})/ρ, reached at ρ = 1.1209 (the radius of peak outflow / R).
const OUTFLOW_SHAPE_MAX: f64 = 0.638_172_686_338_951;
/// ρ of the peak outflow.
pub const PEAK_OUTFLOW_RADIUS_RATIO: f64 = 1.120_906_420_373_259;

impl Microburst {
    /// A downburst whose strongest radial outflow is `peak_outflow_m_s`.
    pub fn with_peak_outflow(
        centre_north_m: f64,
        centre_east_m: f64,
        radius_m: f64,
        outflow_depth_m: f64,
        boundary_layer_m: f64,
        peak_outflow_m_s: f64,
    ) -> Microburst {
        let mut m = Microburst {
            centre_north_m,
            centre_east_m,
            radius_m,
            outflow_depth_m,
            boundary_layer_m,
            lambda_per_s: 1.0,
        };
        let g_max = m.vertical_shape(m.peak_outflow_height_m()).0;
        m.lambda_per_s = 2.0 * peak_outflow_m_s / (radius_m * OUTFLOW_SHAPE_MAX * g_max);
        m
    }

    /// The height of the strongest outflow, m.
    pub fn peak_outflow_height_m(&self) -> f64 {
        let (zs, e) = (self.outflow_depth_m, self.boundary_layer_m);
        zs * e * (zs / e).ln() / (zs - e)
    }

    /// The strongest radial outflow, m/s.
    pub fn peak_outflow_m_s(&self) -> f64 {
        let g = self.vertical_shape(self.peak_outflow_height_m()).0;
        0.5 * self.lambda_per_s * self.radius_m * OUTFLOW_SHAPE_MAX * g
    }

    /// The downdraft on the axis far above the outflow, m/s.
    pub fn downdraft_aloft_m_s(&self) -> f64 {
        self.lambda_per_s * (self.outflow_depth_m - self.boundary_layer_m)
    }

    /// g(h) = e^{−h/z*} − e^{−h/ε}, its integral I(h) = ∫₀ʰ g, and g'(h).
    #[inline]
    fn vertical_shape(&self, h: f64) -> (f64, f64, f64) {
        let (zs, e) = (self.outflow_depth_m, self.boundary_layer_m);
        let a = (-h / zs).exp();
        let b = (-h / e).exp();
        (a - b, zs * (1.0 - a) - e * (1.0 - b), -a / zs + b / e)
    }

    /// Adds the velocity and gradient at NED position `pos` (m) to `out`.
    #[inline]
    fn add_to(&self, out: &mut WindSample, pos: &Vector3<f64>) {
        let h = -pos.z;
        if h <= 0.0 {
            return;
        }
        let (x, y) = (pos.x - self.centre_north_m, pos.y - self.centre_east_m);
        let r2 = x * x + y * y;
        let big_r2 = self.radius_m * self.radius_m;
        let rho2 = r2 / big_r2;
        let lambda = self.lambda_per_s;
        let e = (-rho2).exp();
        // F(r) = λR²(1 − e^{−ρ²})/(2r²) (W_h = F·g·(x, y)), G = F'(r)/r; series near the axis
        let (f, g_r) = if rho2 < 1e-6 {
            (
                0.5 * lambda * (1.0 - 0.5 * rho2),
                lambda / big_r2 * (-0.5 + rho2 / 3.0),
            )
        } else {
            let a = -(-rho2).exp_m1();
            (
                0.5 * lambda * a / rho2,
                lambda / big_r2 * (e / rho2 - a / (rho2 * rho2)),
            )
        };
        let (g, integral, g_prime) = self.vertical_shape(h);
        out.velocity_ned += Vector3::new(x * f * g, y * f * g, lambda * e * integral);
        // ∂/∂down = −∂/∂h
        let d_down_dx = -2.0 * x / big_r2 * lambda * e * integral;
        let d_down_dy = -2.0 * y / big_r2 * lambda * e * integral;
        out.gradient_ned += Matrix3::new(
            g * (f + x * x * g_r),
            g * x * y * g_r,
            -x * f * g_prime,
            g * x * y * g_r,
            g * (f + y * y * g_r),
            -y * f * g_prime,
            d_down_dx,
            d_down_dy,
            -lambda * e * g,
        );
    }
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
    /// dW/dt along the flight path of `PathTime` components, m/s² (the model
    /// makes it a spatial gradient with the ground velocity: [`WindSample::with_path_gradient`]).
    pub path_rate_ned: Vector3<f64>,
}

impl WindSample {
    pub const CALM: WindSample = WindSample {
        velocity_ned: Vector3::new(0.0, 0.0, 0.0),
        gradient_ned: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        time_rate_ned: Vector3::new(0.0, 0.0, 0.0),
        path_rate_ned: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Adds the gradient of the along-path rate: ∇W += Ẇ_path · vᵀ/|v|², which
    /// reproduces Ẇ_path along the ground velocity `vel_ned` (m/s) and is zero
    /// across it. Below 1 m/s ground speed the path direction is undefined and
    /// the rate is kept as a time rate.
    #[inline]
    pub fn with_path_gradient(mut self, vel_ned: &Vector3<f64>) -> WindSample {
        if self.path_rate_ned == Vector3::zeros() {
            return self;
        }
        let v2 = vel_ned.norm_squared();
        if v2 < 1.0 {
            self.time_rate_ned += self.path_rate_ned;
        } else {
            self.gradient_ned += self.path_rate_ned * vel_ned.transpose() / v2;
        }
        self.path_rate_ned = Vector3::zeros();
        self
    }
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
            WindComponent::Microburst(_) => true,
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
        // calm or one uniform component (the common cases): the loop's sum, written at once
        match self.components.as_slice() {
            [] => return WindSample::CALM,
            [WindComponent::Uniform(v)] => {
                return WindSample {
                    velocity_ned: WindSample::CALM.velocity_ned + v,
                    gradient_ned: Matrix3::zeros(),
                    time_rate_ned: Vector3::zeros(),
                    path_rate_ned: Vector3::zeros(),
                };
            }
            _ => {}
        }
        let mut out = WindSample::CALM;
        for c in &self.components {
            match c {
                WindComponent::Uniform(v) => out.velocity_ned += v,
                WindComponent::Microburst(m) => m.add_to(&mut out, pos_ned_m),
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
        ProfileArgument::PathTime => {
            let (vn, sn) = north.eval_with_slope_1d(t_s);
            let (ve, se) = east.eval_with_slope_1d(t_s);
            let (vd, sd) = down.eval_with_slope_1d(t_s);
            out.velocity_ned += Vector3::new(vn, ve, vd) * scale;
            out.path_rate_ned += Vector3::new(sn, se, sd) * scale;
            return;
        }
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

    fn microburst() -> Microburst {
        // a Delta-191-sized downburst: R = 1000 m, z* = 400 m, ε = 30 m, 15 m/s peak outflow
        Microburst::with_peak_outflow(2000.0, -500.0, 1000.0, 400.0, 30.0, 15.0)
    }

    #[test]
    fn microburst_peak_outflow_where_the_analytic_maximum_is() {
        let m = microburst();
        let f = WindField {
            components: vec![WindComponent::Microburst(m)],
        };
        let h = m.peak_outflow_height_m();
        // z*ε ln(z*/ε)/(z* − ε) = 400·30·ln(13.33)/370 = 84.0 m
        assert!((h - 84.01).abs() < 0.05, "{h}");
        let r = PEAK_OUTFLOW_RADIUS_RATIO * 1000.0;
        let s = f.sample(0.0, &Vector3::new(2000.0 + r, -500.0, -h));
        assert!((s.velocity_ned.x - 15.0).abs() < 1e-6, "{}", s.velocity_ned);
        assert!(s.velocity_ned.y.abs() < 1e-9);
        // a search over r and h finds nothing stronger
        let mut best: f64 = 0.0;
        for i in 1..200 {
            for j in 1..200 {
                let p = Vector3::new(2000.0, -500.0 + 15.0 * i as f64, -2.0 * j as f64);
                best = best.max(f.sample(0.0, &p).velocity_ned.y);
            }
        }
        assert!(best <= 15.0 + 1e-9 && best > 14.9, "{best}");
        // on the axis: no outflow, the downdraft λ·I(h) → λ(z* − ε) aloft
        let axis = f.sample(0.0, &Vector3::new(2000.0, -500.0, -8000.0));
        assert!((axis.velocity_ned.z - m.downdraft_aloft_m_s()).abs() < 1e-3);
        assert!(axis.velocity_ned.xy().norm() < 1e-12);
        // nothing at or below the ground
        assert_eq!(
            f.sample(0.0, &Vector3::new(2500.0, 0.0, 0.0)).velocity_ned,
            Vector3::zeros()
        );
    }

    #[test]
    fn microburst_gradient_is_the_derivative_and_divergence_free() {
        let f = WindField {
            components: vec![WindComponent::Microburst(microburst())],
        };
        let pts = [
            Vector3::new(2000.0, -500.0, -150.0), // on the axis (series branch)
            Vector3::new(2000.3, -500.2, -60.0),  // next to it
            Vector3::new(3100.0, -200.0, -84.0),  // in the outflow
            Vector3::new(900.0, -1500.0, -400.0), // aloft, off axis
        ];
        for p in pts {
            let s = f.sample(0.0, &p);
            let div = s.gradient_ned.trace();
            assert!(div.abs() < 1e-12, "∇·W = {div} at {p}");
            for j in 0..3 {
                let mut d = Vector3::zeros();
                d[j] = 1e-3;
                let fd = (f.sample(0.0, &(p + d)).velocity_ned
                    - f.sample(0.0, &(p - d)).velocity_ned)
                    / 2e-3;
                for i in 0..3 {
                    assert!(
                        (fd[i] - s.gradient_ned[(i, j)]).abs() < 1e-7,
                        "∂W{i}/∂x{j} at {p}: analytic {} vs difference {}",
                        s.gradient_ned[(i, j)],
                        fd[i]
                    );
                }
            }
        }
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
