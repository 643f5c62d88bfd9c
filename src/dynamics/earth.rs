//! The earth model: a flat, non-rotating tangent plane at the case origin
//! (NED: x north, y east, z down), with WGS-84 geodetic coordinates in and out
//! through ECEF, and WGS-84 normal gravity at the origin's latitude
//! (Somigliana) with the free-air height correction.
//!
//! For reconstruction windows of minutes and tens of kilometres the flat,
//! non-rotating approximation errs by less than the recorders resolve
//! (Coriolis acceleration ≈ 2 Ω V ≈ 0.01 m/s² at 70 m/s); positions and
//! heights are exchanged with recordings in geodetic form.

use nalgebra::{Matrix3, Vector3};

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
const E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// The case origin: the point where NED position is zero.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Origin {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Height of the origin (e.g. the runway threshold) above MSL, m.
    pub elevation_m: f64,
}

impl Default for Origin {
    fn default() -> Self {
        Origin {
            lat_deg: 0.0,
            lon_deg: 0.0,
            elevation_m: 0.0,
        }
    }
}

/// Tangent-plane frame at an origin, precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentPlane {
    pub origin: Origin,
    origin_ecef: Vector3<f64>,
    /// Rotation ECEF → NED.
    ned_from_ecef: Matrix3<f64>,
    /// Normal gravity at the origin's latitude on the ellipsoid, m/s².
    pub gravity0_m_s2: f64,
}

/// Geodetic → ECEF, m.
pub fn ecef_from_geodetic(lat_rad: f64, lon_rad: f64, h_m: f64) -> Vector3<f64> {
    let (sl, cl) = lat_rad.sin_cos();
    let n = WGS84_A_M / (1.0 - E2 * sl * sl).sqrt();
    Vector3::new(
        (n + h_m) * cl * lon_rad.cos(),
        (n + h_m) * cl * lon_rad.sin(),
        (n * (1.0 - E2) + h_m) * sl,
    )
}

/// ECEF → geodetic (lat rad, lon rad, h m), by Bowring's iteration (converges to < 1 mm in 3 steps near the surface).
pub fn geodetic_from_ecef(p: &Vector3<f64>) -> (f64, f64, f64) {
    let lon = p.y.atan2(p.x);
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let mut lat = p.z.atan2(rho * (1.0 - E2));
    let mut h = 0.0;
    for _ in 0..5 {
        let sl = lat.sin();
        let n = WGS84_A_M / (1.0 - E2 * sl * sl).sqrt();
        h = if lat.cos().abs() > 1e-9 {
            rho / lat.cos() - n
        } else {
            p.z.abs() - n * (1.0 - E2)
        };
        lat = p.z.atan2(rho * (1.0 - E2 * n / (n + h)));
    }
    (lat, lon, h)
}

/// WGS-84 normal gravity on the ellipsoid (Somigliana), m/s².
pub fn normal_gravity_m_s2(lat_rad: f64) -> f64 {
    let s2 = lat_rad.sin().powi(2);
    9.780_325_335_9 * (1.0 + 0.001_931_852_652_41 * s2) / (1.0 - E2 * s2).sqrt()
}

impl TangentPlane {
    pub fn new(origin: Origin) -> TangentPlane {
        let (lat, lon) = (origin.lat_deg.to_radians(), origin.lon_deg.to_radians());
        let (sl, cl) = lat.sin_cos();
        let (so, co) = lon.sin_cos();
        let ned_from_ecef = Matrix3::new(
            -sl * co,
            -sl * so,
            cl, //
            -so,
            co,
            0.0, //
            -cl * co,
            -cl * so,
            -sl,
        );
        TangentPlane {
            origin,
            origin_ecef: ecef_from_geodetic(lat, lon, origin.elevation_m),
            ned_from_ecef,
            gravity0_m_s2: normal_gravity_m_s2(lat),
        }
    }

    /// Gravity magnitude at geometric height `h_msl_m` (free-air correction, 3.086e-6 s⁻²).
    #[inline]
    pub fn gravity_m_s2(&self, h_msl_m: f64) -> f64 {
        self.gravity0_m_s2 - 3.086e-6 * h_msl_m
    }

    /// NED position of a geodetic point, m.
    pub fn ned_from_geodetic(&self, lat_deg: f64, lon_deg: f64, h_msl_m: f64) -> Vector3<f64> {
        let p = ecef_from_geodetic(lat_deg.to_radians(), lon_deg.to_radians(), h_msl_m);
        self.ned_from_ecef * (p - self.origin_ecef)
    }

    /// Geodetic (lat deg, lon deg, h m) of a NED position.
    pub fn geodetic_from_ned(&self, ned: &Vector3<f64>) -> (f64, f64, f64) {
        let p = self.origin_ecef + self.ned_from_ecef.transpose() * ned;
        let (lat, lon, h) = geodetic_from_ecef(&p);
        (lat.to_degrees(), lon.to_degrees(), h)
    }

    /// Height above MSL of a NED position on the tangent plane (flat-earth: elevation − down).
    #[inline]
    pub fn altitude_msl_m(&self, ned: &Vector3<f64>) -> f64 {
        self.origin.elevation_m - ned.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodetic_round_trip_and_known_ecef() {
        // Reference: WGS-84 ECEF of (0°, 0°, 0 m) is (a, 0, 0); of the pole (0, 0, b), b = 6356752.3142 m.
        let e = ecef_from_geodetic(0.0, 0.0, 0.0);
        assert!((e - Vector3::new(WGS84_A_M, 0.0, 0.0)).norm() < 1e-6);
        let pole = ecef_from_geodetic(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        assert!((pole.z - 6_356_752.314_2).abs() < 1e-3);
        let plane = TangentPlane::new(Origin {
            lat_deg: 45.72,
            lon_deg: 16.07,
            elevation_m: 106.7,
        });
        let ned = Vector3::new(-3500.0, 7200.0, -450.0);
        let (lat, lon, h) = plane.geodetic_from_ned(&ned);
        let back = plane.ned_from_geodetic(lat, lon, h);
        assert!((back - ned).norm() < 1e-6, "{back}");
        // 1 km north at 45.72° N is 1/111.14 km of latitude (meridian arc 111.14 km/deg there)
        let (lat1, _, _) = plane.geodetic_from_ned(&Vector3::new(1000.0, 0.0, 0.0));
        assert!(
            ((lat1 - 45.72) * 111_140.0 - 1000.0).abs() < 2.0,
            "{}",
            (lat1 - 45.72) * 111_140.0
        );
    }

    #[test]
    fn normal_gravity_at_equator_and_pole() {
        // WGS-84 (NIMA TR8350.2): γe = 9.7803253359, γp = 9.8321849378 m/s²
        assert!((normal_gravity_m_s2(0.0) - 9.780_325_335_9).abs() < 1e-9);
        assert!((normal_gravity_m_s2(std::f64::consts::FRAC_PI_2) - 9.832_184_937_8).abs() < 1e-7);
    }
}
