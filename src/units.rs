//! Units of measure at the boundaries of the model.
//!
//! Inside `recon` every quantity is SI (m, s, kg, N, rad, Pa, K). People,
//! recorders and seed tables speak ft, kt, km/h, deg, g, %, lb, psf, inHg…;
//! this module converts at the boundary and nowhere else (DESIGN.md,
//! "Conventions"). Seed 001 ("FLIGHT VARIABLE") asks that every variable
//! carry its measurement unit; [`crate::vars`] names each variable's display
//! unit with the symbols defined here.
//!
//! A value in unit `u` becomes SI as `si = value * u.scale + u.offset`
//! (the offset is non-zero only for °C and °F).

use std::fmt;

/// The physical dimension of a unit; two units convert only within one dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dimension {
    Dimensionless,
    Length,
    Velocity,
    Acceleration,
    Angle,
    AngularRate,
    AngularAcceleration,
    Time,
    Frequency,
    Mass,
    Force,
    Moment,
    Pressure,
    Temperature,
    Density,
    Area,
    Inertia,
    Power,
    Stiffness,
    Damping,
    MassFlow,
    Jerk,
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Dimension::Dimensionless => "dimensionless",
            Dimension::Length => "length",
            Dimension::Velocity => "velocity",
            Dimension::Acceleration => "acceleration",
            Dimension::Angle => "angle",
            Dimension::AngularRate => "angular rate",
            Dimension::AngularAcceleration => "angular acceleration",
            Dimension::Time => "time",
            Dimension::Frequency => "frequency",
            Dimension::Mass => "mass",
            Dimension::Force => "force",
            Dimension::Moment => "moment",
            Dimension::Pressure => "pressure",
            Dimension::Temperature => "temperature",
            Dimension::Density => "density",
            Dimension::Area => "area",
            Dimension::Inertia => "moment of inertia",
            Dimension::Power => "power",
            Dimension::Stiffness => "stiffness",
            Dimension::Damping => "damping",
            Dimension::MassFlow => "mass flow",
            Dimension::Jerk => "jerk",
        };
        f.write_str(name)
    }
}

/// A unit of measure: `si = value * scale + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// The canonical symbol, as written in files and reports.
    pub symbol: &'static str,
    pub dimension: Dimension,
    pub scale: f64,
    pub offset: f64,
}

impl Unit {
    /// Converts a value in this unit to SI.
    pub fn to_si(&self, value: f64) -> f64 {
        value * self.scale + self.offset
    }

    /// Converts an SI value to this unit.
    pub fn from_si(&self, value_si: f64) -> f64 {
        (value_si - self.offset) / self.scale
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol)
    }
}

/// Standard gravity, m/s² (ISO 80000-3; the value FDR load factors refer to).
pub const G0_M_S2: f64 = 9.806_65;
const FT_M: f64 = 0.3048;
const LB_KG: f64 = 0.453_592_37;
const LBF_N: f64 = LB_KG * G0_M_S2;
const SLUG_KG: f64 = LBF_N / FT_M;
const NMI_M: f64 = 1852.0;
const DEG_RAD: f64 = std::f64::consts::PI / 180.0;

const fn u(symbol: &'static str, dimension: Dimension, scale: f64) -> Unit {
    Unit {
        symbol,
        dimension,
        scale,
        offset: 0.0,
    }
}

/// Every unit `recon` understands, with the aliases people write for it.
/// The first alias is the canonical symbol.
const UNITS: &[(&[&str], Unit)] = &[
    (&["1", "-", ""], u("1", Dimension::Dimensionless, 1.0)),
    (
        &["%", "pct", "percent"],
        u("%", Dimension::Dimensionless, 0.01),
    ),
    (
        &["Mach", "mach", "M"],
        u("Mach", Dimension::Dimensionless, 1.0),
    ),
    // length
    (&["m", "meter", "metre"], u("m", Dimension::Length, 1.0)),
    (&["km"], u("km", Dimension::Length, 1000.0)),
    (&["mm"], u("mm", Dimension::Length, 0.001)),
    (&["cm"], u("cm", Dimension::Length, 0.01)),
    (&["ft", "feet", "foot"], u("ft", Dimension::Length, FT_M)),
    (
        &["in", "inch", "inches"],
        u("in", Dimension::Length, 0.0254),
    ),
    (&["nmi", "NM", "nm"], u("nmi", Dimension::Length, NMI_M)),
    (
        &["mi", "statute_mile"],
        u("mi", Dimension::Length, 1609.344),
    ),
    // velocity
    (&["m/s", "mps", "m s-1"], u("m/s", Dimension::Velocity, 1.0)),
    (
        &["km/h", "kmh", "kph", "km/hr"],
        u("km/h", Dimension::Velocity, 1000.0 / 3600.0),
    ),
    (
        &["kt", "kts", "knot", "knots", "kn"],
        u("kt", Dimension::Velocity, NMI_M / 3600.0),
    ),
    (
        &["ft/s", "fps", "ft/sec"],
        u("ft/s", Dimension::Velocity, FT_M),
    ),
    (
        &["ft/min", "fpm"],
        u("ft/min", Dimension::Velocity, FT_M / 60.0),
    ),
    (&["m/min"], u("m/min", Dimension::Velocity, 1.0 / 60.0)),
    (&["mph"], u("mph", Dimension::Velocity, 1609.344 / 3600.0)),
    (
        &["mm/h", "mm/hr"],
        u("mm/h", Dimension::Velocity, 0.001 / 3600.0),
    ),
    // acceleration
    (
        &["m/s2", "m/s^2", "m/s²", "mps2"],
        u("m/s2", Dimension::Acceleration, 1.0),
    ),
    (
        &["ft/s2", "ft/s^2", "ft/s²", "fps2"],
        u("ft/s2", Dimension::Acceleration, FT_M),
    ),
    (&["g", "G"], u("g", Dimension::Acceleration, G0_M_S2)),
    (
        &["kt/s", "kts/s"],
        u("kt/s", Dimension::Acceleration, NMI_M / 3600.0),
    ),
    (
        &["km/h/s"],
        u("km/h/s", Dimension::Acceleration, 1000.0 / 3600.0),
    ),
    (&["m/s3", "m/s^3"], u("m/s3", Dimension::Jerk, 1.0)),
    // angle
    (
        &["rad", "radian", "radians"],
        u("rad", Dimension::Angle, 1.0),
    ),
    (
        &["deg", "degree", "degrees", "°", "degr"],
        u("deg", Dimension::Angle, DEG_RAD),
    ),
    (
        &["rev"],
        u("rev", Dimension::Angle, 2.0 * std::f64::consts::PI),
    ),
    (&["rad/s", "rps"], u("rad/s", Dimension::AngularRate, 1.0)),
    (
        &["deg/s", "degr/s", "dps", "°/s"],
        u("deg/s", Dimension::AngularRate, DEG_RAD),
    ),
    (
        &["rpm", "RPM", "rev/min"],
        u(
            "rpm",
            Dimension::AngularRate,
            2.0 * std::f64::consts::PI / 60.0,
        ),
    ),
    (
        &["rad/s2", "rad/s^2"],
        u("rad/s2", Dimension::AngularAcceleration, 1.0),
    ),
    (
        &["deg/s2", "deg/s^2"],
        u("deg/s2", Dimension::AngularAcceleration, DEG_RAD),
    ),
    // time and frequency
    (
        &["s", "sec", "second", "seconds"],
        u("s", Dimension::Time, 1.0),
    ),
    (&["ms"], u("ms", Dimension::Time, 0.001)),
    (&["min"], u("min", Dimension::Time, 60.0)),
    (
        &["h", "hr", "hour", "hours"],
        u("h", Dimension::Time, 3600.0),
    ),
    (&["Hz", "hz", "1/s"], u("Hz", Dimension::Frequency, 1.0)),
    // mass
    (&["kg"], u("kg", Dimension::Mass, 1.0)),
    (&["t", "tonne"], u("t", Dimension::Mass, 1000.0)),
    (&["lb", "lbs", "lbm"], u("lb", Dimension::Mass, LB_KG)),
    (&["slug"], u("slug", Dimension::Mass, SLUG_KG)),
    // force and moment
    (&["N"], u("N", Dimension::Force, 1.0)),
    (&["kN"], u("kN", Dimension::Force, 1000.0)),
    (&["daN"], u("daN", Dimension::Force, 10.0)),
    (&["lbf"], u("lbf", Dimension::Force, LBF_N)),
    (&["kgf"], u("kgf", Dimension::Force, G0_M_S2)),
    (&["N*m", "Nm", "N.m"], u("N*m", Dimension::Moment, 1.0)),
    (
        &["ft*lbf", "ft*lb", "ftlb", "ft.lbf", "lbf*ft"],
        u("ft*lbf", Dimension::Moment, LBF_N * FT_M),
    ),
    // pressure
    (&["Pa"], u("Pa", Dimension::Pressure, 1.0)),
    (&["hPa", "mbar", "mb"], u("hPa", Dimension::Pressure, 100.0)),
    (&["kPa"], u("kPa", Dimension::Pressure, 1000.0)),
    (
        &["psf", "lbf/ft2"],
        u("psf", Dimension::Pressure, LBF_N / (FT_M * FT_M)),
    ),
    (
        &["psi", "lbf/in2"],
        u("psi", Dimension::Pressure, LBF_N / (0.0254 * 0.0254)),
    ),
    (&["inHg"], u("inHg", Dimension::Pressure, 3386.389)),
    (&["mmHg"], u("mmHg", Dimension::Pressure, 133.322_387_415)),
    // temperature (offset units)
    (&["K"], u("K", Dimension::Temperature, 1.0)),
    (
        &["degC", "°C", "C", "degc"],
        Unit {
            symbol: "degC",
            dimension: Dimension::Temperature,
            scale: 1.0,
            offset: 273.15,
        },
    ),
    (
        &["degF", "°F", "F", "degf"],
        Unit {
            symbol: "degF",
            dimension: Dimension::Temperature,
            scale: 5.0 / 9.0,
            offset: 273.15 - 32.0 * 5.0 / 9.0,
        },
    ),
    (&["degR", "R"], u("degR", Dimension::Temperature, 5.0 / 9.0)),
    // density, area, inertia
    (&["kg/m3", "kg/m^3"], u("kg/m3", Dimension::Density, 1.0)),
    (
        &["slug/ft3", "slug/ft^3"],
        u(
            "slug/ft3",
            Dimension::Density,
            SLUG_KG / (FT_M * FT_M * FT_M),
        ),
    ),
    (&["m2", "m^2", "m²"], u("m2", Dimension::Area, 1.0)),
    (
        &["ft2", "ft^2", "ft²", "sqft"],
        u("ft2", Dimension::Area, FT_M * FT_M),
    ),
    (
        &["kg*m2", "kg*m^2", "kgm2"],
        u("kg*m2", Dimension::Inertia, 1.0),
    ),
    (
        &["slug*ft2", "slug*ft^2"],
        u("slug*ft2", Dimension::Inertia, SLUG_KG * FT_M * FT_M),
    ),
    // power
    (&["W"], u("W", Dimension::Power, 1.0)),
    (&["kW"], u("kW", Dimension::Power, 1000.0)),
    (
        &["hp", "shp"],
        u("hp", Dimension::Power, 745.699_871_582_270_2),
    ),
    // gear and mass flow
    (&["N/m"], u("N/m", Dimension::Stiffness, 1.0)),
    (
        &["lbf/ft", "lbs/ft", "lb/ft"],
        u("lbf/ft", Dimension::Stiffness, LBF_N / FT_M),
    ),
    (&["N*s/m", "Ns/m"], u("N*s/m", Dimension::Damping, 1.0)),
    (
        &["lbf*s/ft", "lbs/ft/sec", "lb/ft/s"],
        u("lbf*s/ft", Dimension::Damping, LBF_N / FT_M),
    ),
    (&["kg/s"], u("kg/s", Dimension::MassFlow, 1.0)),
    (&["kg/h"], u("kg/h", Dimension::MassFlow, 1.0 / 3600.0)),
    (
        &["lb/h", "pph", "lb/hr"],
        u("lb/h", Dimension::MassFlow, LB_KG / 3600.0),
    ),
];

/// A unit symbol, quantity or conversion that could not be understood.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    #[error("unknown unit '{0}' (expected one of: {list})", list = known_symbols())]
    Unknown(String),
    #[error("'{text}' is not a number followed by a unit (e.g. '190 km/h', '-8 deg')")]
    BadQuantity { text: String },
    #[error("unit '{found}' is a {found_dim}, but a {expected} is expected here")]
    WrongDimension {
        found: String,
        found_dim: Dimension,
        expected: Dimension,
    },
}

/// The canonical symbols, comma separated (for error messages and `--help`).
pub fn known_symbols() -> String {
    UNITS
        .iter()
        .map(|(aliases, _)| aliases[0])
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Looks a unit up by any of its symbols (case-sensitive: `M` is Mach, `m` is metre).
pub fn unit(symbol: &str) -> Result<Unit, UnitError> {
    let symbol = symbol.trim();
    UNITS
        .iter()
        .find(|(aliases, _)| aliases.contains(&symbol))
        .map(|(_, unit)| *unit)
        .ok_or_else(|| UnitError::Unknown(symbol.to_string()))
}

/// Looks a unit up and checks its dimension.
pub fn unit_of(symbol: &str, expected: Dimension) -> Result<Unit, UnitError> {
    let found = unit(symbol)?;
    if found.dimension != expected {
        return Err(UnitError::WrongDimension {
            found: found.symbol.to_string(),
            found_dim: found.dimension,
            expected,
        });
    }
    Ok(found)
}

/// Parses a quantity written as a number and a unit ("190 km/h", "-8deg",
/// "1.5e3 ft") and returns its SI value with the unit found.
pub fn parse_quantity(text: &str) -> Result<(f64, Unit), UnitError> {
    let trimmed = text.trim();
    let split = number_prefix_len(trimmed);
    if split == 0 {
        return Err(UnitError::BadQuantity {
            text: text.to_string(),
        });
    }
    let value: f64 = trimmed[..split]
        .parse()
        .map_err(|_| UnitError::BadQuantity {
            text: text.to_string(),
        })?;
    let found = unit(&trimmed[split..])?;
    Ok((found.to_si(value), found))
}

/// Parses a quantity and requires a dimension; returns the SI value.
pub fn parse_quantity_of(text: &str, expected: Dimension) -> Result<f64, UnitError> {
    let (value_si, found) = parse_quantity(text)?;
    if found.dimension != expected {
        return Err(UnitError::WrongDimension {
            found: found.symbol.to_string(),
            found_dim: found.dimension,
            expected,
        });
    }
    Ok(value_si)
}

/// Length of the leading floating-point literal in `s` (0 if none).
fn number_prefix_len(s: &str) -> usize {
    let bytes = s.as_bytes();
    let mut i = 0;
    if i < bytes.len() && (bytes[i] == b'+' || bytes[i] == b'-') {
        i += 1;
    }
    let digits_start = i;
    while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
        i += 1;
    }
    if i == digits_start {
        return 0;
    }
    // exponent, only if followed by digits (so "1e" in "1em" is not eaten)
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        let exp_digits = j;
        while j < bytes.len() && bytes[j].is_ascii_digit() {
            j += 1;
        }
        if j > exp_digits {
            i = j;
        }
    }
    i
}

/// Converts between two units of one dimension.
pub fn convert(value: f64, from: &str, to: &str) -> Result<f64, UnitError> {
    let from_unit = unit(from)?;
    let to_unit = unit_of(to, from_unit.dimension)?;
    Ok(to_unit.from_si(from_unit.to_si(value)))
}

/// Degrees to radians.
pub fn deg(value_deg: f64) -> f64 {
    value_deg * DEG_RAD
}

/// Radians to degrees.
pub fn to_deg(value_rad: f64) -> f64 {
    value_rad / DEG_RAD
}

/// Knots to m/s.
pub fn kt(value_kt: f64) -> f64 {
    value_kt * NMI_M / 3600.0
}

/// m/s to knots.
pub fn to_kt(value_m_s: f64) -> f64 {
    value_m_s * 3600.0 / NMI_M
}

/// Feet to metres.
pub fn ft(value_ft: f64) -> f64 {
    value_ft * FT_M
}

/// Metres to feet.
pub fn to_ft(value_m: f64) -> f64 {
    value_m / FT_M
}

/// Pounds (mass) to kilograms.
pub fn lb(value_lb: f64) -> f64 {
    value_lb * LB_KG
}

#[cfg(test)]
mod tests {
    use super::*;

    // References: NIST SP 811 (2008), Appendix B conversion factors.
    #[test]
    fn conversions_match_nist_sp811() {
        let cases = [
            (1.0, "ft", "m", 0.3048),
            (1.0, "kt", "m/s", 0.514_444_444),
            (100.0, "km/h", "m/s", 27.777_777_8),
            (1.0, "lb", "kg", 0.453_592_37),
            (1.0, "lbf", "N", 4.448_221_615),
            (1.0, "psf", "Pa", 47.880_259),
            (29.92, "inHg", "hPa", 1013.2),
            (1.0, "slug*ft2", "kg*m2", 1.355_817_962),
            (1.0, "hp", "W", 745.699_872),
            (1.0, "g", "m/s2", 9.806_65),
            (180.0, "deg", "rad", std::f64::consts::PI),
            (1000.0, "ft/min", "m/s", 5.08),
            (2080.0, "rpm", "rad/s", 217.817_2),
            (15.0, "degC", "K", 288.15),
            (59.0, "degF", "degC", 15.0),
            (1.0, "nmi", "ft", 6_076.115_49),
        ];
        for (value, from, to, expected) in cases {
            let got = convert(value, from, to).unwrap();
            // NIST factors are given to 7–10 significant digits; inHg to 5.
            assert!(
                (got - expected).abs() <= 1e-4 * expected.abs().max(1.0),
                "{value} {from} -> {to}: got {got}, expected {expected}"
            );
        }
    }

    #[test]
    fn quantities_parse_with_and_without_space() {
        let (v, un) = parse_quantity("190 km/h").unwrap();
        assert!((v - 52.777_777_8).abs() < 1e-6);
        assert_eq!(un.symbol, "km/h");
        assert!(
            (parse_quantity_of("-8deg", Dimension::Angle).unwrap() + 0.139_626_34).abs() < 1e-8
        );
        assert!((parse_quantity_of("1.5e3 ft", Dimension::Length).unwrap() - 457.2).abs() < 1e-9);
        assert!((parse_quantity_of("7 %", Dimension::Dimensionless).unwrap() - 0.07).abs() < 1e-12);
    }

    #[test]
    fn wrong_dimension_and_unknown_units_are_errors_that_say_why() {
        let err = parse_quantity_of("10 kt", Dimension::Angle).unwrap_err();
        assert!(err.to_string().contains("velocity"), "{err}");
        let err = unit("furlong").unwrap_err();
        assert!(err.to_string().contains("unknown unit 'furlong'"), "{err}");
        assert!(parse_quantity("fast").is_err());
        assert!(parse_quantity("").is_err());
        assert!(parse_quantity("1e").is_err());
    }

    #[test]
    fn round_trip_to_si_and_back_is_exact_to_rounding() {
        for (aliases, un) in UNITS {
            let x = 123.456;
            let back = un.from_si(un.to_si(x));
            assert!((back - x).abs() < 1e-9, "{}: {back}", aliases[0]);
        }
    }
}
