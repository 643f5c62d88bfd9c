//! The playback's 3D frame: east-north-up (ENU) on the model's tangent plane.
//!
//! The model flies in NED at the case origin ([`crate::dynamics::earth`]: x
//! north, y east, z down). Rerun's 3D views want z up, so everything 3D is
//! written in ENU: x east, y north, z up, metres from the case origin, with
//! z = altitude MSL − the origin's elevation (the model's flat-earth height,
//! [`TangentPlane::altitude_msl_m`]). The root is tagged
//! `ViewCoordinates::RIGHT_HAND_Z_UP` (x right = east, y forward = north,
//! z up), so the viewer shows north up the screen.
//!
//! The aircraft's pose maps body axes (x forward, y right wing, z down) to
//! ENU: q_enu←body = q_enu←ned ⊗ q_ned←body, where q_enu←ned is the
//! half-turn about (north + east)/√2 that swaps x and y and flips z.

use crate::dynamics::earth::TangentPlane;
use crate::dynamics::model::{ned_from_body, quat_from_euler};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// ENU point of a NED position, m (f32, as Rerun stores positions).
pub fn enu_from_ned(ned: &Vector3<f64>) -> [f32; 3] {
    [ned.y as f32, ned.x as f32, -ned.z as f32]
}

/// ENU point of a flight sample: north and east from the origin (m) and
/// altitude MSL (m) over a plane whose origin is at `origin_elevation_m`.
pub fn enu_from_north_east_alt(
    north_m: f64,
    east_m: f64,
    alt_msl_m: f64,
    origin_elevation_m: f64,
) -> [f32; 3] {
    [
        east_m as f32,
        north_m as f32,
        (alt_msl_m - origin_elevation_m) as f32,
    ]
}

/// ENU point of a geodetic position (deg, deg, m MSL) on `plane`: east and
/// north on the tangent plane, up = altitude − the origin's elevation (the
/// model's flat-earth height; the plane's own z would fall below it by the
/// earth's curvature, d²/2R ≈ 6 m at 9 km).
pub fn enu_from_geodetic(
    plane: &TangentPlane,
    lat_deg: f64,
    lon_deg: f64,
    alt_msl_m: f64,
) -> [f32; 3] {
    let ned = plane.ned_from_geodetic(lat_deg, lon_deg, alt_msl_m);
    enu_from_north_east_alt(ned.x, ned.y, alt_msl_m, plane.origin.elevation_m)
}

/// ENU components of a NED vector (e.g. the wind), f32.
pub fn enu_vector_from_ned(north: f64, east: f64, down: f64) -> [f32; 3] {
    [east as f32, north as f32, -down as f32]
}

/// The rotation ENU ← NED.
fn enu_from_ned_matrix() -> Matrix3<f64> {
    Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

/// The aircraft's attitude as the quaternion ENU ← body, (x, y, z, w), from
/// the Euler angles bank φ, pitch θ, heading ψ (rad, ZYX as the model).
pub fn quat_enu_from_body(phi_rad: f64, theta_rad: f64, psi_rad: f64) -> [f32; 4] {
    let r_nb = ned_from_body(&quat_from_euler(phi_rad, theta_rad, psi_rad));
    let r = Rotation3::from_matrix_unchecked(enu_from_ned_matrix() * r_nb);
    let q = UnitQuaternion::from_rotation_matrix(&r);
    [q.i as f32, q.j as f32, q.k as f32, q.w as f32]
}

/// One box of the aircraft's schematic shape, body axes (x forward, y right, z down), m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeBox {
    pub name: &'static str,
    pub center_m: [f32; 3],
    pub half_size_m: [f32; 3],
}

/// A schematic aircraft at true size from its span and mean chord: a fuselage
/// of 0.75 span (the L410's 14.4 m over 19.5 m), a wing, a tailplane of 0.35
/// span and a fin of 0.15 span at 0.42 fuselage lengths aft of the CG.
pub fn aircraft_shape(span_m: f64, chord_m: f64) -> Vec<ShapeBox> {
    let span = span_m as f32;
    let chord = chord_m as f32;
    let length = 0.75 * span;
    let width = 0.09 * length;
    let tail_x = -0.42 * length;
    let fin_height = 0.15 * span;
    vec![
        ShapeBox {
            name: "fuselage",
            center_m: [0.0, 0.0, 0.0],
            half_size_m: [length / 2.0, width / 2.0, width / 2.0],
        },
        ShapeBox {
            name: "wing",
            center_m: [0.0, 0.0, -width / 2.0],
            half_size_m: [chord / 2.0, span / 2.0, 0.06 * chord],
        },
        ShapeBox {
            name: "tailplane",
            center_m: [tail_x, 0.0, -width / 2.0],
            half_size_m: [0.3 * chord, 0.175 * span, 0.05 * chord],
        },
        ShapeBox {
            name: "fin",
            center_m: [tail_x, 0.0, -width / 2.0 - fin_height / 2.0],
            half_size_m: [0.35 * chord, 0.04 * chord, fin_height / 2.0],
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::earth::Origin;

    fn rotate(q: [f32; 4], v: [f64; 3]) -> Vector3<f64> {
        let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3] as f64,
            q[0] as f64,
            q[1] as f64,
            q[2] as f64,
        ));
        q * Vector3::new(v[0], v[1], v[2])
    }

    fn close(a: Vector3<f64>, b: [f64; 3]) -> bool {
        (a - Vector3::new(b[0], b[1], b[2])).norm() < 1e-6
    }

    /// Checked against: the half-turn about east, (x, y, z, w) = (1, 0, 0, 0),
    /// derived by hand from q_enu←ned = (√½, √½, 0, 0) and a 90° heading
    /// quaternion (0, 0, √½, √½): heading east, the nose points east, the right
    /// wing south, the belly down.
    #[test]
    fn heading_east_level_is_a_half_turn_about_east() {
        let q = quat_enu_from_body(0.0, 0.0, 90f64.to_radians());
        let sign = q[0].signum();
        let expected = [1.0, 0.0, 0.0, 0.0];
        for k in 0..4 {
            assert!((q[k] * sign - expected[k]).abs() < 1e-6, "{q:?}");
        }
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [1.0, 0.0, 0.0]));
        assert!(close(rotate(q, [0.0, 1.0, 0.0]), [0.0, -1.0, 0.0]));
        assert!(close(rotate(q, [0.0, 0.0, 1.0]), [0.0, 0.0, -1.0]));
    }

    /// Checked against: heading north, level: q = (√½, √½, 0, 0), the nose
    /// north (0, 1, 0), the right wing east (1, 0, 0).
    #[test]
    fn heading_north_level_is_the_ned_to_enu_swap() {
        let q = quat_enu_from_body(0.0, 0.0, 0.0);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let sign = q[0].signum();
        for (k, e) in [h, h, 0.0, 0.0].iter().enumerate() {
            assert!((q[k] * sign - e).abs() < 1e-6, "{q:?}");
        }
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        assert!(close(rotate(q, [0.0, 1.0, 0.0]), [1.0, 0.0, 0.0]));
    }

    /// Checked against: pitch 10° up heading north puts the nose at
    /// (0, cos 10°, sin 10°); bank 30° right heading north puts the right
    /// wing at (cos 30°, 0, −sin 30°).
    #[test]
    fn pitch_and_bank_move_nose_and_wing_as_expected() {
        let t = 10f64.to_radians();
        let q = quat_enu_from_body(0.0, t, 0.0);
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, t.cos(), t.sin()]));
        let p = 30f64.to_radians();
        let q = quat_enu_from_body(p, 0.0, 0.0);
        assert!(close(rotate(q, [0.0, 1.0, 0.0]), [p.cos(), 0.0, -p.sin()]));
    }

    /// Checked against: NED (100, 200, −50) is ENU (200, 100, 50); a flight
    /// sample 50 m above an origin at 106.68 m MSL has z = 50; 1 km north of
    /// 45.72° N on the WGS-84 tangent plane is ENU (0, 1000, ·) and a point
    /// 300 m above the origin's elevation has z = 300.
    #[test]
    fn positions_map_to_east_north_up() {
        assert_eq!(
            enu_from_ned(&Vector3::new(100.0, 200.0, -50.0)),
            [200.0, 100.0, 50.0]
        );
        assert_eq!(
            enu_from_north_east_alt(100.0, 200.0, 156.68, 106.68),
            [200.0, 100.0, 50.0]
        );
        let plane = TangentPlane::new(Origin {
            lat_deg: 45.72,
            lon_deg: 16.07,
            elevation_m: 106.68,
        });
        let (lat, lon, h) = plane.geodetic_from_ned(&Vector3::new(1000.0, 0.0, 0.0));
        let p = enu_from_geodetic(&plane, lat, lon, h);
        // h is 0.08 m above the origin's elevation there (curvature, 1 km²/2R)
        assert!(p[0].abs() < 1e-3 && (p[1] - 1000.0).abs() < 1e-3, "{p:?}");
        assert!((p[2] - 0.0785).abs() < 2e-3, "{p:?}");
        let p = enu_from_geodetic(&plane, lat, lon, 106.68 + 300.0);
        assert!((p[2] - 300.0).abs() < 1e-3, "{p:?}");
        assert_eq!(enu_vector_from_ned(3.0, -4.0, 1.0), [-4.0, 3.0, -1.0]);
    }

    #[test]
    fn shape_is_centred_and_sized_by_span() {
        let s = aircraft_shape(19.7, 2.13);
        let wing = s.iter().find(|b| b.name == "wing").unwrap();
        assert!((wing.half_size_m[1] * 2.0 - 19.7).abs() < 1e-4);
        let fin = s.iter().find(|b| b.name == "fin").unwrap();
        // the fin stands up: its centre is above the fuselage (negative body z)
        assert!(fin.center_m[2] < 0.0 && fin.center_m[0] < 0.0);
    }
}
