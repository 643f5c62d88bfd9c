//! The kinematic wind estimate from the record alone (the wind triangle):
//! W = V_ground − V_air, with the ground velocity from ground speed and
//! track (horizontal) and from the derivative of pressure altitude
//! (vertical), and the air velocity from TAS (CAS and pressure altitude
//! through the case atmosphere), angle of attack (sideslip taken as zero) and
//! the attitude. Smoothing: every input is read through its channel's
//! interpolation and averaged over a centred window of `smooth_s` seconds
//! (boxcar, 11 points); the vertical ground speed is the centred difference of
//! pressure altitude over the same window.
//!
//! The estimate degrades component by component with the record: without
//! ground speed and track (a legacy record) the horizontal wind is not
//! observable this way, and without an angle of attack the vertical wind is
//! not either (α = θ − γ holds only in still air); those components come out
//! as NaN (`horizontal`, `vertical` false), the fit starts them from zero, and
//! the inverse dynamics have to find them (the fit report says so).
//!
//! Without an AoA the vertical wind can still be estimated from the normal
//! accelerometer ([`vertical_from_load_factor`]): the α at which the aircraft's
//! model gives the recorded nz (at the recorded TAS, attitude, lever and flaps)
//! stands in for the vane. This needs the aircraft's lift curve besides the
//! record (an error in it, e.g. a lift increment, is a steady vertical wind).

use crate::dynamics::atmosphere::{self, Atmosphere};
use crate::dynamics::model::{ned_from_body, quat_from_euler};
use crate::files::nans_if_null;
use crate::recording::Recording;
use crate::vars::Var;
use nalgebra::Vector3;

/// The estimate at a set of times: NED wind, m/s (NaN where not observable).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KinematicWind {
    pub times_s: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub north: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub east: Vec<f64>,
    #[serde(deserialize_with = "nans_if_null")]
    pub down: Vec<f64>,
    /// Whether the horizontal components could be estimated (ground speed and track recorded).
    pub horizontal: bool,
    /// Whether the vertical component could be estimated (angle of attack recorded).
    pub vertical: bool,
    pub method: String,
}

fn smoothed(rec: &Recording, var: Var, t: f64, half_s: f64) -> Option<f64> {
    let ch = rec.by_var(var)?;
    let n = 11;
    let mut sum = 0.0;
    let mut count = 0.0;
    let angle = matches!(var, Var::Psi | Var::Track);
    let reference = ch.value_at(t)?;
    for k in 0..n {
        let tt = t - half_s + 2.0 * half_s * k as f64 / (n - 1) as f64;
        if let Some(v) = ch.value_at(tt) {
            let v = if angle {
                reference + crate::pilot::wrap_angle(v - reference)
            } else {
                v
            };
            sum += v;
            count += 1.0;
        }
    }
    (count > 0.0).then(|| sum / count)
}

/// The wind triangle at `times` (recording time base).
pub fn estimate(
    rec: &Recording,
    atmosphere: &Atmosphere,
    times: &[f64],
    smooth_s: f64,
) -> KinematicWind {
    let half = 0.5 * smooth_s;
    let horizontal = rec.by_var(Var::GroundSpeed).is_some() && rec.by_var(Var::Track).is_some();
    let vertical = rec.by_var(Var::Alpha).is_some();
    let mut out = KinematicWind {
        times_s: times.to_vec(),
        north: Vec::new(),
        east: Vec::new(),
        down: Vec::new(),
        horizontal,
        vertical,
        method: format!(
            "wind triangle: ground velocity (ground speed, track; d/dt of pressure altitude) minus air velocity \
             (TAS from CAS, alpha, sideslip zero, attitude); inputs averaged over {smooth_s} s (boxcar)"
        ),
    };
    for &t in times {
        let get = |v: Var| smoothed(rec, v, t, half);
        let Some(air) = air_data_at(rec, atmosphere, t, half) else {
            out.north.push(f64::NAN);
            out.east.push(f64::NAN);
            out.down.push(f64::NAN);
            continue;
        };
        let alpha = get(Var::Alpha).unwrap_or(0.0);
        let v_air = air.velocity_ned(alpha);
        let hdot = climb_rate_at(rec, t, smooth_s);
        out.down
            .push(if vertical { -hdot - v_air.z } else { f64::NAN });
        if horizontal {
            let gs = get(Var::GroundSpeed).unwrap_or(f64::NAN);
            let trk = get(Var::Track).unwrap_or(f64::NAN);
            out.north.push(gs * trk.cos() - v_air.x);
            out.east.push(gs * trk.sin() - v_air.y);
        } else {
            out.north.push(f64::NAN);
            out.east.push(f64::NAN);
        }
    }
    out
}

/// The smoothed air data at `t` (inputs averaged over ±`half` s): TAS, m/s;
/// geometric altitude, m; attitude (φ, θ, ψ), rad. None where one is missing.
struct AirData {
    tas_m_s: f64,
    altitude_m: f64,
    euler: (f64, f64, f64),
}

fn air_data_at(rec: &Recording, atmosphere: &Atmosphere, t: f64, half: f64) -> Option<AirData> {
    let get = |v: Var| smoothed(rec, v, t, half);
    let (cas, hp) = (get(Var::Cas)?, get(Var::PressureAlt)?);
    let euler = (get(Var::Phi)?, get(Var::Theta)?, get(Var::Psi)?);
    let altitude_m = geometric_altitude(atmosphere, atmosphere::pressure_at_pressure_altitude(hp));
    let tas_m_s = atmosphere::tas_from_cas(cas, &atmosphere.at(altitude_m));
    Some(AirData {
        tas_m_s,
        altitude_m,
        euler,
    })
}

impl AirData {
    /// The air velocity (NED, m/s) at angle of attack `alpha`, sideslip zero.
    fn velocity_ned(&self, alpha: f64) -> Vector3<f64> {
        let (phi, theta, psi) = self.euler;
        let r = ned_from_body(&quat_from_euler(phi, theta, psi));
        r * (Vector3::new(alpha.cos(), 0.0, alpha.sin()) * self.tas_m_s)
    }
}

/// The climb rate at `t`, m/s: the centred difference of pressure altitude
/// over `smooth_s` (NaN where it is not recorded).
fn climb_rate_at(rec: &Recording, t: f64, smooth_s: f64) -> f64 {
    let half = 0.5 * smooth_s;
    let altitude = rec.by_var(Var::PressureAlt);
    match (
        altitude.and_then(|c| c.value_at(t + half)),
        altitude.and_then(|c| c.value_at(t - half)),
    ) {
        (Some(a), Some(b)) if smooth_s > 0.0 => (a - b) / smooth_s,
        _ => f64::NAN,
    }
}

/// The α (rad) at which the aircraft gives a normal load factor: (recording time,
/// TAS m/s, altitude m, (φ, θ, ψ) rad, nz m/s²) → α, None where it cannot.
pub type AlphaOf<'a> = dyn Fn(f64, f64, f64, (f64, f64, f64), f64) -> Option<f64> + 'a;

/// The vertical wind from the normal load factor where no AoA is recorded:
/// W_down = −ḣ − V_air,down with V_air from TAS, attitude and
/// α = `alpha_of(t, tas, altitude, (φ, θ, ψ), nz)` (the α at which the aircraft
/// produces the recorded nz; None where it cannot). Inputs smoothed as in
/// [`estimate`]. Returns the down component at `times` (NaN where not estimated).
pub fn vertical_from_load_factor(
    rec: &Recording,
    atmosphere: &Atmosphere,
    times: &[f64],
    smooth_s: f64,
    alpha_of: &AlphaOf<'_>,
) -> Vec<f64> {
    let half = 0.5 * smooth_s;
    times
        .iter()
        .map(|&t| {
            let (Some(air), Some(nz)) = (
                air_data_at(rec, atmosphere, t, half),
                smoothed(rec, Var::Nz, t, half),
            ) else {
                return f64::NAN;
            };
            let Some(alpha) = alpha_of(t, air.tas_m_s, air.altitude_m, air.euler, nz) else {
                return f64::NAN;
            };
            -climb_rate_at(rec, t, smooth_s) - air.velocity_ned(alpha).z
        })
        .collect()
}

/// Geometric height at which the case atmosphere has pressure `p` (bisection).
pub fn geometric_altitude(atmosphere: &Atmosphere, p: f64) -> f64 {
    let (mut lo, mut hi) = (-2000.0, 25_000.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if atmosphere.at(mid).pressure_pa > p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
