//! Ground contact: the runway plane (elevation at the case origin, slope along
//! the runway heading, adhesion factor µ of the Y process of seed 001) and the
//! landing-gear struts normal to it, with tyre rolling, braking and cornering
//! friction (seed 001, "the mathematical model of flight": landing gear).
//!
//! Each strut is an oleo spring–damper (k_s, c_s) in series with its tyre, a
//! spring (k_t) with optional damping (c_t); the strut's unsprung mass is
//! neglected (a massless strut), so its stroke s is a first-order state:
//! the tyre and the strut carry the same force,
//!
//! ```text
//! F = k_s·s + c_s·ṡ = k_t·(δ − s) + c_t·(δ̇ − ṡ)
//! ṡ = (k_t·(δ − s) + c_t·δ̇ − k_s·s) / (c_s + c_t)
//! ```
//!
//! with δ the compression of the whole gear (the contact point's depth below
//! the runway, along its normal). The tyre cannot pull: where that force would
//! be negative, or the tyre is clear of the runway (δ ≤ s), the force is zero
//! and the strut extends on its own damper, ṡ = −k_s·s / c_s. At first contact
//! (δ = s = 0) the force is c_s·c_t/(c_s + c_t)·δ̇ — zero without tyre damping —
//! and grows at k_t·δ̇: it builds up over the contact instead of stepping to
//! c_s·δ̇ as a lone spring–damper's does. At rest s = k_t·δ/(k_s + k_t) and
//! δ = F·(1/k_s + 1/k_t) ([`static_stroke_m`]).
//!
//! The stroke's time constant, (c_s + c_t)/(k_s + k_t) in contact and c_s/k_s
//! free, must stay well above the integration step (Heun's method is stable on
//! a decay for dt below 2 time constants, RK4 below 2.785): [`stroke_time_constant_s`].
//! No preload, stroke limit or orifice (quadratic) damping: the sourced strut
//! data ([J] in the aircraft file) are linear.
//!
//! Friction is regularised near zero slip speed (a linear region), so a
//! braked aircraft at rest creeps at well under a millimetre per second rather
//! than switching between stick and slip; cornering force saturates at a slip
//! angle of [`SLIP_SATURATION_RAD`].

use crate::aircraft::{BrakeGroup, Strut};
use nalgebra::Vector3;

/// Slip speed below which longitudinal friction grows linearly, m/s.
pub const ROLL_SLIP_REF_M_S: f64 = 0.1;
/// Tyre slip angle at which cornering force saturates, rad (≈ 6°, typical bias-ply aircraft tyres).
pub const SLIP_SATURATION_RAD: f64 = 0.1;

/// The runway surface.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Runway {
    /// True heading of the runway, deg.
    #[serde(default)]
    pub heading_deg: f64,
    /// Slope along the heading, rise over run (+ uphill).
    #[serde(default)]
    pub slope: f64,
    /// Adhesion factor scaling tyre friction (1 dry; about 0.5 wet, 0.2 icy).
    #[serde(default = "one")]
    pub mu: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for Runway {
    fn default() -> Self {
        Runway {
            heading_deg: 0.0,
            slope: 0.0,
            mu: 1.0,
        }
    }
}

/// The runway plane, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    pub runway: Runway,
    /// Unit vector along the runway (NED, horizontal).
    pub along: Vector3<f64>,
    /// Unit normal pointing up out of the ground (NED).
    pub up: Vector3<f64>,
}

impl Ground {
    pub fn new(runway: Runway) -> Ground {
        let h = runway.heading_deg.to_radians();
        let along = Vector3::new(h.cos(), h.sin(), 0.0);
        // surface z = -slope * (p · along); f = z + slope (p · along) = 0; ∇f = slope·along + e_z
        let grad = along * runway.slope + Vector3::z();
        Ground {
            runway,
            along,
            up: -grad.normalize(),
        }
    }

    /// Height of a NED point above the runway plane, measured along the normal, m.
    #[inline]
    pub fn height_m(&self, p: &Vector3<f64>) -> f64 {
        p.dot(&self.up)
    }

    /// Distance along the runway and to the right of its centreline, m.
    pub fn runway_xy(&self, p: &Vector3<f64>) -> (f64, f64) {
        let right = Vector3::new(-self.along.y, self.along.x, 0.0);
        (p.dot(&self.along), p.dot(&right))
    }
}

/// Force of one strut on the airframe, NED, N; its normal load; and the rate
/// of its stroke state.
pub struct StrutForce {
    pub force_ned: Vector3<f64>,
    pub normal_load_n: f64,
    pub stroke_rate_m_s: f64,
}

/// Brake and steering inputs to the gear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearInputs {
    pub brake_left: f64,
    pub brake_right: f64,
    pub steering_rad: f64,
    /// Runway adhesion factor now.
    pub mu: f64,
}

/// The normal force of a strut and its tyre and the rate of the stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrutNormal {
    pub normal_n: f64,
    pub stroke_rate_m_s: f64,
}

/// Stroke rate of a strut whose tyre carries nothing: it extends on its damper, m/s.
#[inline]
pub fn free_stroke_rate_m_s(strut: &Strut, stroke_m: f64) -> f64 {
    -strut.spring_n_m * stroke_m.max(0.0) / strut.damping_n_s_m
}

/// The normal force of strut and tyre in series at total compression
/// `compression_m` (δ, the contact point's depth below the runway) changing at
/// `compression_rate_m_s`, with the strut at stroke `stroke_m`; and the stroke rate.
#[inline]
pub fn strut_normal(
    strut: &Strut,
    compression_m: f64,
    compression_rate_m_s: f64,
    stroke_m: f64,
) -> StrutNormal {
    let s = stroke_m.max(0.0);
    let free = StrutNormal {
        normal_n: 0.0,
        stroke_rate_m_s: free_stroke_rate_m_s(strut, s),
    };
    let tyre_deflection = compression_m - s;
    if tyre_deflection <= 0.0 {
        return free;
    }
    let (k_s, c_s) = (strut.spring_n_m, strut.damping_n_s_m);
    let (k_t, c_t) = (strut.tyre_spring_n_m, strut.tyre_damping_n_s_m);
    let stroke_rate = (k_t * tyre_deflection + c_t * compression_rate_m_s - k_s * s) / (c_s + c_t);
    let normal = k_s * s + c_s * stroke_rate;
    if normal <= 0.0 {
        return free;
    }
    StrutNormal {
        normal_n: normal,
        stroke_rate_m_s: stroke_rate,
    }
}

/// The stroke of a strut at rest at total compression `compression_m`: the
/// strut and the tyre carry the same spring force, s = k_t·δ/(k_s + k_t), m.
pub fn static_stroke_m(strut: &Strut, compression_m: f64) -> f64 {
    let (k_s, k_t) = (strut.spring_n_m, strut.tyre_spring_n_m);
    k_t * compression_m.max(0.0) / (k_s + k_t)
}

/// The stiffness of strut and tyre in series, N/m: the static load over the
/// total compression.
pub fn series_spring_n_m(strut: &Strut) -> f64 {
    let (k_s, k_t) = (strut.spring_n_m, strut.tyre_spring_n_m);
    k_s * k_t / (k_s + k_t)
}

/// The time constant of a free stroke's extension (the tyre off the runway),
/// c_s/k_s, s.
pub fn free_stroke_time_constant_s(strut: &Strut) -> f64 {
    strut.damping_n_s_m / strut.spring_n_m
}

/// The shortest time constant of a strut's stroke, s: (c_s + c_t)/(k_s + k_t)
/// with the tyre on the runway (shorter than the free c_s/k_s).
pub fn stroke_time_constant_s(strut: &Strut) -> f64 {
    let free = free_stroke_time_constant_s(strut);
    let contact = (strut.damping_n_s_m + strut.tyre_damping_n_s_m)
        / (strut.spring_n_m + strut.tyre_spring_n_m);
    free.min(contact)
}

/// The force of a strut whose contact point is at `contact_ned` moving at
/// `contact_vel_ned`, with the airframe's body x axis along `body_x_ned` and the
/// strut at stroke `stroke_m` (zero force, and the stroke extending, when it
/// does not touch).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn strut_force(
    strut: &Strut,
    ground: &Ground,
    contact_ned: &Vector3<f64>,
    contact_vel_ned: &Vector3<f64>,
    body_x_ned: &Vector3<f64>,
    body_y_ned: &Vector3<f64>,
    inputs: &GearInputs,
    stroke_m: f64,
) -> StrutForce {
    let compression = -ground.height_m(contact_ned);
    let compression_rate = -contact_vel_ned.dot(&ground.up);
    let StrutNormal {
        normal_n: normal,
        stroke_rate_m_s,
    } = strut_normal(strut, compression, compression_rate, stroke_m);
    if normal <= 0.0 {
        return StrutForce {
            force_ned: Vector3::zeros(),
            normal_load_n: 0.0,
            stroke_rate_m_s,
        };
    }
    // wheel rolling direction: body x turned by the steering angle, projected on the ground
    let steer = if strut.max_steer_rad > 0.0 {
        inputs
            .steering_rad
            .clamp(-strut.max_steer_rad, strut.max_steer_rad)
    } else {
        0.0
    };
    let (s, c) = steer.sin_cos();
    let heading = body_x_ned * c + body_y_ned * s;
    let mut roll_dir = heading - ground.up * heading.dot(&ground.up);
    let norm = roll_dir.norm();
    if norm < 1e-9 {
        return StrutForce {
            force_ned: ground.up * normal,
            normal_load_n: normal,
            stroke_rate_m_s,
        };
    }
    roll_dir /= norm;
    let side_dir = ground.up.cross(&roll_dir) * -1.0; // right of the rolling direction
    let v_roll = contact_vel_ned.dot(&roll_dir);
    let v_side = contact_vel_ned.dot(&side_dir);
    let brake = match strut.brake {
        BrakeGroup::None => 0.0,
        BrakeGroup::Left => inputs.brake_left,
        BrakeGroup::Right => inputs.brake_right,
    }
    .clamp(0.0, 1.0);
    let mu = inputs.mu;
    let mu_long = strut.rolling_friction + brake * strut.static_friction * mu;
    let f_roll = -mu_long * normal * (v_roll / ROLL_SLIP_REF_M_S).clamp(-1.0, 1.0);
    let slip = v_side.atan2(v_roll.abs().max(1.0));
    let f_side =
        -strut.dynamic_friction * mu * normal * (slip / SLIP_SATURATION_RAD).clamp(-1.0, 1.0);
    StrutForce {
        force_ned: ground.up * normal + roll_dir * f_roll + side_dir * f_side,
        normal_load_n: normal,
        stroke_rate_m_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The commuter's main strut (cases/aircraft/commuter.toml), with a given tyre damping.
    fn main_strut(tyre_damping_n_s_m: f64) -> Strut {
        Strut {
            name: "left main".into(),
            position_m: Vector3::zeros(),
            spring_n_m: 1_029_745.791_249_281,
            damping_n_s_m: 41_189.831_649_971_2,
            tyre_spring_n_m: 280_000.0,
            tyre_damping_n_s_m,
            static_friction: 0.8,
            dynamic_friction: 0.5,
            rolling_friction: 0.02,
            max_steer_rad: 0.0,
            brake: BrakeGroup::Left,
            retractable: true,
        }
    }

    #[test]
    fn first_contact_force_is_the_series_dampers_share_of_the_sink() {
        // at δ = s = 0 sinking at v: F = c_s·c_t/(c_s + c_t)·v, zero without tyre damping
        // (a lone strut damper would give c_s·v = 74 kN at 1.8 m/s)
        let v = 1.8;
        for c_t in [0.0, 2000.0] {
            let st = main_strut(c_t);
            let n = strut_normal(&st, 1e-12, v, 0.0);
            let (c_s, k_t) = (st.damping_n_s_m, st.tyre_spring_n_m);
            let expected = c_s * c_t / (c_s + c_t) * v + k_t * 1e-12;
            assert!(
                (n.normal_n - expected).abs() < 1e-6,
                "c_t {c_t}: {}",
                n.normal_n
            );
            // the rate of rise: with no tyre damping dF/dt = k_t·v at the contact
            let h = 1e-6;
            let later = strut_normal(&st, v * h, v, n.stroke_rate_m_s * h).normal_n;
            if c_t == 0.0 {
                assert!(((later - n.normal_n) / h - k_t * v).abs() < 1e-3 * k_t * v);
            }
        }
        // clear of the runway, or touching it unloaded: no force
        let st = main_strut(0.0);
        assert_eq!(strut_normal(&st, -0.01, v, 0.0).normal_n, 0.0);
        assert_eq!(strut_normal(&st, 0.0, v, 0.0).normal_n, 0.0);
    }

    #[test]
    fn static_stroke_balances_strut_and_tyre() {
        let st = main_strut(0.0);
        let delta = 0.05;
        let s = static_stroke_m(&st, delta);
        let n = strut_normal(&st, delta, 0.0, s);
        // at rest the stroke does not move and the force is the series spring's
        assert!(n.stroke_rate_m_s.abs() < 1e-12, "{}", n.stroke_rate_m_s);
        assert!((n.normal_n - series_spring_n_m(&st) * delta).abs() < 1e-6);
        assert!((n.normal_n - st.spring_n_m * s).abs() < 1e-6);
        assert!((n.normal_n - st.tyre_spring_n_m * (delta - s)).abs() < 1e-6);
    }

    #[test]
    fn a_tyre_that_would_pull_leaves_the_strut_extending_freely() {
        // the aircraft rising fast off a compressed strut with a damped tyre barely
        // deflected: the series force would be negative (here k_s·s + c_s·ṡ ≈ −4.9 kN),
        // so the tyre unloads and the stroke relaxes on its damper
        let st = main_strut(2000.0);
        let (delta, s) = (0.0155, 0.015);
        let (k_s, c_s, k_t, c_t) = (st.spring_n_m, st.damping_n_s_m, st.tyre_spring_n_m, 2000.0);
        let contact_rate = (k_t * (delta - s) + c_t * -3.0 - k_s * s) / (c_s + c_t);
        assert!(k_s * s + c_s * contact_rate < -4000.0);
        let n = strut_normal(&st, delta, -3.0, s);
        assert_eq!(n.normal_n, 0.0);
        let free = -st.spring_n_m * s / st.damping_n_s_m;
        assert!((n.stroke_rate_m_s - free).abs() < 1e-12);
        assert_eq!(free_stroke_rate_m_s(&st, s), free);
        // the time constants: (c_s + c_t)/(k_s + k_t) loaded, c_s/k_s free
        let tau = stroke_time_constant_s(&st);
        let loaded = (c_s + c_t) / (k_s + k_t);
        assert!((tau - loaded).abs() < 1e-15);
    }

    #[test]
    fn sloped_runway_normal_and_height() {
        // 2 % uphill runway heading east: 100 m east the surface is 2 m higher
        let g = Ground::new(Runway {
            heading_deg: 90.0,
            slope: 0.02,
            mu: 1.0,
        });
        let on_surface = Vector3::new(0.0, 100.0, -2.0);
        assert!(g.height_m(&on_surface).abs() < 1e-12);
        assert!((g.up.norm() - 1.0).abs() < 1e-12 && g.up.z < 0.0);
        let (x, y) = g.runway_xy(&Vector3::new(5.0, 100.0, 0.0));
        assert!((x - 100.0).abs() < 1e-9 && (y + 5.0).abs() < 1e-9);
    }
}
