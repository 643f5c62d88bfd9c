//! Ground contact: the runway plane (elevation at the case origin, slope along
//! the runway heading, adhesion factor µ of the Y process of seed 001) and the
//! landing-gear struts as spring–dampers normal to it, with tyre rolling,
//! braking and cornering friction.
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

/// Force of one strut on the airframe, NED, N; and its normal load.
pub struct StrutForce {
    pub force_ned: Vector3<f64>,
    pub normal_load_n: f64,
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

/// The force of a strut whose contact point is at `contact_ned` moving at
/// `contact_vel_ned`, with the airframe's body x axis along `body_x_ned`.
#[inline]
pub fn strut_force(
    strut: &Strut,
    ground: &Ground,
    contact_ned: &Vector3<f64>,
    contact_vel_ned: &Vector3<f64>,
    body_x_ned: &Vector3<f64>,
    body_y_ned: &Vector3<f64>,
    inputs: &GearInputs,
) -> Option<StrutForce> {
    let compression = -ground.height_m(contact_ned);
    if compression <= 0.0 {
        return None;
    }
    let compression_rate = -contact_vel_ned.dot(&ground.up);
    let normal = (strut.spring_n_m * compression + strut.damping_n_s_m * compression_rate).max(0.0);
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
        return Some(StrutForce {
            force_ned: ground.up * normal,
            normal_load_n: normal,
        });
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
    Some(StrutForce {
        force_ned: ground.up * normal + roll_dir * f_roll + side_dir * f_side,
        normal_load_n: normal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
