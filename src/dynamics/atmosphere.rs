//! ICAO Standard Atmosphere (ISA, ICAO Doc 7488) with a temperature offset
//! and a sea-level pressure offset, and the air-data relations (CAS, EAS,
//! Mach, pressure altitude) the instruments and FDRs use.
//!
//! With an offset ΔT the temperature is T(h) = T_ISA(h) + ΔT and the pressure
//! follows from hydrostatic balance with that temperature, so the pressure
//! altitude differs from the geometric one as it does in the real atmosphere.
//! Heights are geopotential (the difference from geometric height is below
//! 0.2 % up to 6 km, and is kept: h_geopotential = R h / (R + h)).

/// Sea-level standard pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
/// Sea-level standard temperature, K.
pub const T0_K: f64 = 288.15;
/// Sea-level standard density, kg/m³.
pub const RHO0_KG_M3: f64 = 1.225;
/// Specific gas constant of dry air, J/(kg·K).
pub const R_AIR: f64 = 287.052_87;
/// Ratio of specific heats.
pub const GAMMA_AIR: f64 = 1.4;
/// Tropospheric lapse rate, K/m.
pub const LAPSE_K_M: f64 = 0.0065;
/// Tropopause geopotential height, m.
pub const H_TROPOPAUSE_M: f64 = 11_000.0;
/// Earth radius used for geopotential height (ICAO), m.
const R_EARTH_GEOPOTENTIAL_M: f64 = 6_356_766.0;
const G0: f64 = crate::units::G0_M_S2;
/// g0 / (R L), the pressure exponent of the troposphere.
const EXPONENT: f64 = G0 / (R_AIR * LAPSE_K_M);

/// The atmosphere of a case: ISA plus offsets.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Atmosphere {
    /// Temperature deviation from ISA, K.
    #[serde(default)]
    pub delta_t_k: f64,
    /// Sea-level pressure (QNH-like), Pa.
    #[serde(default = "default_p0")]
    pub sea_level_pressure_pa: f64,
}

fn default_p0() -> f64 {
    P0_PA
}

impl Default for Atmosphere {
    fn default() -> Self {
        Atmosphere {
            delta_t_k: 0.0,
            sea_level_pressure_pa: P0_PA,
        }
    }
}

/// The state of the air at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirState {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kg_m3: f64,
    pub speed_of_sound_m_s: f64,
}

/// Geopotential height of a geometric height above MSL, m.
pub fn geopotential_m(h_geometric_m: f64) -> f64 {
    R_EARTH_GEOPOTENTIAL_M * h_geometric_m / (R_EARTH_GEOPOTENTIAL_M + h_geometric_m)
}

impl Atmosphere {
    /// True for the standard atmosphere (no offsets): then pressure altitude is the
    /// geopotential height itself.
    #[inline]
    pub fn is_standard(&self) -> bool {
        self.delta_t_k == 0.0 && self.sea_level_pressure_pa == P0_PA
    }

    /// ISA pressure altitude at geometric height `h_m` (m), given the static pressure there.
    #[inline]
    pub fn pressure_altitude_at(&self, h_m: f64, pressure_pa: f64) -> f64 {
        if self.is_standard() {
            geopotential_m(h_m)
        } else {
            pressure_altitude_m(pressure_pa)
        }
    }

    /// Air at geometric height `h_m` above MSL.
    pub fn at(&self, h_m: f64) -> AirState {
        let hg = geopotential_m(h_m);
        let t_sl = T0_K + self.delta_t_k;
        let (temperature_k, pressure_pa) = if hg <= H_TROPOPAUSE_M {
            let t = t_sl - LAPSE_K_M * hg;
            // (t/t_sl)^EXPONENT as exp(EXPONENT·ln): within a few ulps of `powf`, at
            // half its cost (this runs at every model evaluation)
            (
                t,
                self.sea_level_pressure_pa * (EXPONENT * (t / t_sl).ln()).exp(),
            )
        } else {
            let t11 = t_sl - LAPSE_K_M * H_TROPOPAUSE_M;
            let p11 = self.sea_level_pressure_pa * (t11 / t_sl).powf(EXPONENT);
            (
                t11,
                p11 * (-G0 * (hg - H_TROPOPAUSE_M) / (R_AIR * t11)).exp(),
            )
        };
        // (the inverse of R·T is ready long before the pressure: the density waits
        // for a product, not a division)
        let inv_rt = 1.0 / (R_AIR * temperature_k);
        AirState {
            temperature_k,
            pressure_pa,
            density_kg_m3: pressure_pa * inv_rt,
            speed_of_sound_m_s: (GAMMA_AIR * R_AIR * temperature_k).sqrt(),
        }
    }
}

/// ISA pressure altitude of a static pressure, m (geopotential, as altimeters read).
pub fn pressure_altitude_m(pressure_pa: f64) -> f64 {
    let ratio = pressure_pa / P0_PA;
    let p11 = P0_PA * ((T0_K - LAPSE_K_M * H_TROPOPAUSE_M) / T0_K).powf(EXPONENT);
    if pressure_pa >= p11 {
        T0_K / LAPSE_K_M * (1.0 - ratio.powf(1.0 / EXPONENT))
    } else {
        let t11 = T0_K - LAPSE_K_M * H_TROPOPAUSE_M;
        H_TROPOPAUSE_M - R_AIR * t11 / G0 * (pressure_pa / p11).ln()
    }
}

/// Static pressure at an ISA pressure altitude, Pa (inverse of [`pressure_altitude_m`]).
pub fn pressure_at_pressure_altitude(hp_m: f64) -> f64 {
    Atmosphere::default()
        .at(geometric_from_geopotential(hp_m))
        .pressure_pa
}

fn geometric_from_geopotential(hg: f64) -> f64 {
    R_EARTH_GEOPOTENTIAL_M * hg / (R_EARTH_GEOPOTENTIAL_M - hg)
}

/// Speed of sound at ISA sea level, m/s.
pub fn a0_m_s() -> f64 {
    (GAMMA_AIR * R_AIR * T0_K).sqrt()
}

/// x^3.5 as x³·√x (the St Venant exponent γ/(γ−1) with γ = 1.4): the same value
/// to rounding, at a fraction of `powf`'s cost.
#[inline]
fn pow_3_5(x: f64) -> f64 {
    x * x * x * x.sqrt()
}

/// Calibrated airspeed from Mach and static pressure (subsonic, St Venant), m/s.
pub fn cas_from_mach(mach: f64, pressure_pa: f64) -> f64 {
    let qc = pressure_pa * (pow_3_5(1.0 + 0.2 * mach * mach) - 1.0);
    a0_m_s() * (5.0 * ((qc / P0_PA + 1.0).powf(2.0 / 7.0) - 1.0)).sqrt()
}

/// Mach from calibrated airspeed and static pressure (subsonic).
pub fn mach_from_cas(cas_m_s: f64, pressure_pa: f64) -> f64 {
    let x = cas_m_s / a0_m_s();
    let qc = P0_PA * (pow_3_5(1.0 + 0.2 * x * x) - 1.0);
    (5.0 * ((qc / pressure_pa + 1.0).powf(2.0 / 7.0) - 1.0)).sqrt()
}

/// True airspeed from calibrated airspeed at a given air state, m/s.
pub fn tas_from_cas(cas_m_s: f64, air: &AirState) -> f64 {
    mach_from_cas(cas_m_s, air.pressure_pa) * air.speed_of_sound_m_s
}

/// Equivalent airspeed, m/s.
pub fn eas(tas_m_s: f64, density_kg_m3: f64) -> f64 {
    tas_m_s * (density_kg_m3 / RHO0_KG_M3).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{ft, kt};

    // Reference: ICAO Doc 7488 (Manual of the ICAO Standard Atmosphere), tables by geopotential altitude.
    #[test]
    fn isa_table_values() {
        let atm = Atmosphere::default();
        // (geopotential m, T K, p Pa, rho kg/m3)
        let table = [
            (0.0, 288.15, 101_325.0, 1.2250),
            (1000.0, 281.65, 89_874.6, 1.1117),
            (5000.0, 255.65, 54_019.9, 0.73612),
            (11_000.0, 216.65, 22_632.0, 0.36392),
            (15_000.0, 216.65, 12_044.6, 0.19367),
        ];
        for (hg, t, p, rho) in table {
            let air = atm.at(geometric_from_geopotential(hg));
            assert!((air.temperature_k - t).abs() < 0.01, "T at {hg}");
            assert!(
                (air.pressure_pa / p - 1.0).abs() < 1e-4,
                "p at {hg}: {}",
                air.pressure_pa
            );
            assert!((air.density_kg_m3 / rho - 1.0).abs() < 2e-4, "rho at {hg}");
        }
        assert!((a0_m_s() - 340.294).abs() < 0.01);
    }

    #[test]
    fn pressure_altitude_inverts_isa_and_feels_offsets() {
        for hp in [-300.0, 0.0, 1500.0, 9000.0, 13_000.0] {
            let p = pressure_at_pressure_altitude(hp);
            assert!((pressure_altitude_m(p) - hp).abs() < 1e-6);
        }
        // 10 hPa above standard reads about 84 m (276 ft) low: the "30 ft per hPa" rule at MSL is 27.3 ft/hPa.
        let high = Atmosphere {
            delta_t_k: 0.0,
            sea_level_pressure_pa: 102_325.0,
        };
        let hp = pressure_altitude_m(high.at(0.0).pressure_pa);
        assert!((hp + ft(273.0)).abs() < ft(4.0), "hp = {hp}");
        // ISA+20: geometric height of the 10,000 ft pressure level is ~7 % higher (temperature ratio)
        let warm = Atmosphere {
            delta_t_k: 20.0,
            sea_level_pressure_pa: P0_PA,
        };
        let p10k = pressure_at_pressure_altitude(ft(10_000.0));
        let mut lo = 0.0;
        let mut hi = 5000.0;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if warm.at(mid).pressure_pa > p10k {
                lo = mid
            } else {
                hi = mid
            }
        }
        let ratio = lo / geometric_from_geopotential(ft(10_000.0));
        assert!((ratio - 1.0713).abs() < 0.005, "ratio {ratio}");
    }

    #[test]
    fn cas_equals_tas_at_sea_level_and_is_lower_aloft() {
        let atm = Atmosphere::default();
        let sl = atm.at(0.0);
        let v = kt(150.0);
        let m = v / sl.speed_of_sound_m_s;
        assert!((cas_from_mach(m, sl.pressure_pa) - v).abs() < 1e-9);
        // 150 kt CAS at 10,000 ft ISA: the standard CAS–EAS compressibility chart gives
        // EAS ≈ 149.6 kt, and ICAO Doc 7488's density ratio σ = 0.7385 gives TAS = EAS/√σ ≈ 174.1 kt
        let air = atm.at(geometric_from_geopotential(ft(10_000.0)));
        let tas = tas_from_cas(v, &air);
        assert!(
            (crate::units::to_kt(tas) - 174.1).abs() < 0.3,
            "tas {}",
            crate::units::to_kt(tas)
        );
        let m2 = mach_from_cas(v, air.pressure_pa);
        assert!((cas_from_mach(m2, air.pressure_pa) - v).abs() < 1e-9);
    }
}
