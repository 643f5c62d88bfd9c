//! Flight-situation safety categories I, II-a, II-b, III, IV, V (seed 000,
//! "Safety Classification Categories", Table 1).
//!
//! The category of a flight is read from its integral safety spectrum Σ:
//! "the palette, the 'weight' and the position of the four basic safety
//! colors" — which colours occur, how long the state resides in each, and
//! whether it is still there at the end. Table 1 speaks of "short",
//! "medium" and "long" stays and of having to "leave it by the end of the
//! situation" without giving numbers; here they are explicit thresholds in
//! [`CategoryConfig`] (defaults are ours, see below).
//!
//! # Rules (first match wins)
//!
//! Let y and r be the residence in yellow and red (total time, or the
//! longest single stay with `residence = "longest"`), T the spectrum length,
//! and "at the end" mean the colour occurs in the final `end_window` of the
//! spectrum (with the default 0 s: the colour of the last sample).
//!
//! | category | rule | Table 1 text |
//! |---|---|---|
//! | V | black occurs at all | "at least one (i.e. for a very short time) occurrence … at the 'black' level" |
//! | IV | red occurs, and r ≥ `red_medium` or red at the end | "inside the 'red' zone, for a medium or long time or till the end" |
//! | III | red occurs (r < `red_medium`, not at the end) | "enter the 'red' zone, for a short or between short and medium time, but must leave it by the end" |
//! | II-b | y > `yellow_long` | "may stay for a long time … inside the 'yellow' zone" |
//! | II-a | y > `yellow_short`, or yellow at the end | "may stay temporarily, or for a medium time … inside the 'yellow' zone" |
//! | I | otherwise (y ≤ `yellow_short`, not at the end) | "resides mainly inside the 'green' zone … may stay, for a short time … inside the 'yellow' zone, but must leave it by the end" |
//!
//! Grey ('uncertain') is ignored by the rules, as the seed's "four basic
//! safety colors" are; a spectrum with no basic colour at all has no
//! category (`None`). Comparisons allow a tolerance of 1e-9·max(T, 1 s) so a
//! residence equal to a threshold up to rounding counts as equal.
//!
//! # Defaults (our choice; the seed gives no numbers)
//!
//! The seed's main criterion is "the *relative* residence time of the
//! system state" in each zone, so the defaults are fractions of the
//! spectrum length (60–120 s for the seed's trees):
//!
//! * `yellow_short = "5 %"` — up to 5 % of the flight in yellow is "a short time" (3–6 s);
//! * `yellow_long = "25 %"` — more than 25 % in yellow is "a long time"; between is "medium";
//! * `red_medium = "10 %"` — 10 % or more in red is "a medium or long time"
//!   (red is judged more strictly than yellow: "between short and medium" ends here);
//! * `end_window = "0 s"` — "by the end" means at the last sample;
//! * `residence = "total"` — the 'weight' of a colour is its total time.
//!
//! Each threshold is written as a quantity: `"5 %"` (or `"0.05"`) is a
//! fraction of the spectrum length, `"3 s"` (or `"0.5 min"`) an absolute time.

use super::fuzzy::SafetyColor;
use super::spectrum::Spectrum;
use crate::files::{FileError, load_toml};
use crate::units::{self, Dimension};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A flight-situation safety category (Table 1), from safest to worst.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum SafetyCategory {
    /// Safe.
    #[serde(rename = "I")]
    I,
    /// Conditionally safe – a ('salad green').
    #[serde(rename = "II-a")]
    IIa,
    /// Conditionally safe – b.
    #[serde(rename = "II-b")]
    IIb,
    /// Potentially unsafe ('orange').
    #[serde(rename = "III")]
    III,
    /// Dangerous (prohibited).
    #[serde(rename = "IV")]
    IV,
    /// Catastrophic ('chain reaction').
    #[serde(rename = "V")]
    V,
}

impl SafetyCategory {
    pub const ALL: [SafetyCategory; 6] = [
        SafetyCategory::I,
        SafetyCategory::IIa,
        SafetyCategory::IIb,
        SafetyCategory::III,
        SafetyCategory::IV,
        SafetyCategory::V,
    ];

    /// The seed's code: "I", "II-a", "II-b", "III", "IV", "V".
    pub const fn code(self) -> &'static str {
        match self {
            SafetyCategory::I => "I",
            SafetyCategory::IIa => "II-a",
            SafetyCategory::IIb => "II-b",
            SafetyCategory::III => "III",
            SafetyCategory::IV => "IV",
            SafetyCategory::V => "V",
        }
    }

    /// The seed's name.
    pub const fn name(self) -> &'static str {
        match self {
            SafetyCategory::I => "Safe",
            SafetyCategory::IIa => "Conditionally Safe – a",
            SafetyCategory::IIb => "Conditionally Safe – b",
            SafetyCategory::III => "Potentially Unsafe",
            SafetyCategory::IV => "Dangerous (Prohibited)",
            SafetyCategory::V => "Catastrophic ('Chain Reaction')",
        }
    }
}

impl SafetyCategory {
    /// The category's colour for plots and playback (sRGB): I green, II-a
    /// 'salad green', II-b yellow, III 'orange', IV red, V black (seed 000,
    /// Table 1 and the text after it).
    pub const fn rgb(self) -> [u8; 3] {
        match self {
            SafetyCategory::I => [0, 150, 60],
            SafetyCategory::IIa => [140, 200, 40],
            SafetyCategory::IIb => [235, 200, 0],
            SafetyCategory::III => [245, 130, 20],
            SafetyCategory::IV => [210, 20, 20],
            SafetyCategory::V => [0, 0, 0],
        }
    }

    /// Grey, for 'uncertain' (no category).
    pub const GREY_RGB: [u8; 3] = [150, 150, 150];
}

impl std::fmt::Display for SafetyCategory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.code())
    }
}

/// A residence-time threshold: a fraction of the spectrum length or a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// Fraction of the spectrum length (0.05 = 5 %).
    Fraction(f64),
    /// Absolute time, s.
    Seconds(f64),
}

impl Threshold {
    /// The threshold in seconds for a spectrum `duration_s` long.
    pub fn seconds(self, duration_s: f64) -> f64 {
        match self {
            Threshold::Fraction(f) => f * duration_s,
            Threshold::Seconds(s) => s,
        }
    }

    /// Parses `"5 %"`, `"0.05"` (fractions) or `"3 s"`, `"0.5 min"` (times).
    pub fn parse(text: &str) -> Result<Threshold, String> {
        let (value, unit) = units::parse_quantity(text).map_err(|e| {
            format!("{e}; a threshold is a fraction ('5 %', '0.05') or a time ('3 s')")
        })?;
        if !value.is_finite() || value < 0.0 {
            return Err(format!("threshold '{text}' must be a finite value ≥ 0"));
        }
        match unit.dimension {
            Dimension::Dimensionless if unit.symbol != "Mach" => Ok(Threshold::Fraction(value)),
            Dimension::Time => Ok(Threshold::Seconds(value)),
            other => Err(format!(
                "threshold '{text}' is a {other}; a threshold is a fraction ('5 %', '0.05') or a time ('3 s')"
            )),
        }
    }
}

impl std::fmt::Display for Threshold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Threshold::Fraction(x) => write!(f, "{} %", x * 100.0),
            Threshold::Seconds(s) => write!(f, "{s} s"),
        }
    }
}

impl Serialize for Threshold {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for Threshold {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Threshold, D::Error> {
        let text = String::deserialize(d)?;
        Threshold::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// How a colour's residence is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Residence {
    /// Total time in the colour over the flight (the colour's 'weight').
    #[default]
    Total,
    /// The longest single stay in the colour.
    Longest,
}

/// The thresholds behind Table 1's "short", "medium", "long" and "by the
/// end" (see the module docs for the rules and the defaults' reasons).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CategoryConfig {
    pub residence: Residence,
    /// Longest yellow residence that is still "a short time" (I vs II-a).
    pub yellow_short: Threshold,
    /// Yellow residence above which the stay is "a long time" (II-a vs II-b).
    pub yellow_long: Threshold,
    /// Red residence from which the stay is "a medium or long time" (III vs IV).
    pub red_medium: Threshold,
    /// The final part of the spectrum a colour must have left ("by the end").
    pub end_window: Threshold,
}

impl Default for CategoryConfig {
    fn default() -> CategoryConfig {
        CategoryConfig {
            residence: Residence::Total,
            yellow_short: Threshold::Fraction(0.05),
            yellow_long: Threshold::Fraction(0.25),
            red_medium: Threshold::Fraction(0.10),
            end_window: Threshold::Seconds(0.0),
        }
    }
}

impl CategoryConfig {
    /// Loads a config from a TOML file (all keys optional, defaults as above).
    pub fn load(path: &Path) -> Result<CategoryConfig, FileError> {
        let (config, source): (CategoryConfig, String) = load_toml(path)?;
        config
            .validate()
            .map_err(|(key, message)| FileError::at_key(path, &source, key, message))?;
        Ok(config)
    }

    /// Checks the thresholds are consistent; on error returns the key.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, t) in [
            ("yellow_short", self.yellow_short),
            ("yellow_long", self.yellow_long),
            ("red_medium", self.red_medium),
            ("end_window", self.end_window),
        ] {
            let v = match t {
                Threshold::Fraction(f) => f,
                Threshold::Seconds(s) => s,
            };
            if !v.is_finite() || v < 0.0 {
                return Err((key, format!("threshold {t} must be a finite value ≥ 0")));
            }
        }
        if let (Threshold::Fraction(s), Threshold::Fraction(l))
        | (Threshold::Seconds(s), Threshold::Seconds(l)) = (self.yellow_short, self.yellow_long)
            && s > l
        {
            return Err((
                "yellow_long",
                format!(
                    "yellow_long ({}) is below yellow_short ({})",
                    self.yellow_long, self.yellow_short
                ),
            ));
        }
        Ok(())
    }
}

/// The quantities the rules read from a spectrum (for reports and checks).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Residences {
    pub duration_s: f64,
    pub green_s: f64,
    pub yellow_s: f64,
    pub red_s: f64,
    pub black_s: f64,
    pub has_yellow: bool,
    pub has_red: bool,
    pub has_black: bool,
    pub yellow_at_end: bool,
    pub red_at_end: bool,
}

/// Measures a spectrum as `config` asks.
pub fn residences(spectrum: &Spectrum, config: &CategoryConfig) -> Residences {
    let duration_s = spectrum.duration_s();
    let measure = |c: SafetyColor| match config.residence {
        Residence::Total => spectrum.residence_s(c),
        Residence::Longest => spectrum.longest_s(c),
    };
    let end_s = spectrum.runs.last().map_or(0.0, |r| r.end_s);
    let window_start = end_s - config.end_window.seconds(duration_s);
    let at_end = |c: SafetyColor| {
        spectrum.runs.last().is_some_and(|r| r.color == c)
            || spectrum
                .runs
                .iter()
                .any(|r| r.color == c && r.end_s > window_start)
    };
    Residences {
        duration_s,
        green_s: measure(SafetyColor::Green),
        yellow_s: measure(SafetyColor::Yellow),
        red_s: measure(SafetyColor::Red),
        black_s: measure(SafetyColor::Black),
        has_yellow: spectrum.contains(SafetyColor::Yellow),
        has_red: spectrum.contains(SafetyColor::Red),
        has_black: spectrum.contains(SafetyColor::Black),
        yellow_at_end: at_end(SafetyColor::Yellow),
        red_at_end: at_end(SafetyColor::Red),
    }
}

/// The category of a flight from its integral spectrum (rules in the
/// module docs); `None` if the spectrum has no basic colour.
pub fn categorize(spectrum: &Spectrum, config: &CategoryConfig) -> Option<SafetyCategory> {
    if !spectrum.runs.iter().any(|r| r.color != SafetyColor::Grey) {
        return None;
    }
    let m = residences(spectrum, config);
    let eps = 1e-9 * m.duration_s.max(1.0);
    let limit = |t: Threshold| t.seconds(m.duration_s);
    Some(if m.has_black {
        SafetyCategory::V
    } else if m.has_red {
        if m.red_at_end || m.red_s >= limit(config.red_medium) - eps {
            SafetyCategory::IV
        } else {
            SafetyCategory::III
        }
    } else if m.yellow_s > limit(config.yellow_long) + eps {
        SafetyCategory::IIb
    } else if m.yellow_at_end || m.yellow_s > limit(config.yellow_short) + eps {
        SafetyCategory::IIa
    } else {
        SafetyCategory::I
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_parse_as_fractions_or_times() {
        assert_eq!(Threshold::parse("5 %"), Ok(Threshold::Fraction(0.05)));
        assert_eq!(Threshold::parse("0.05"), Ok(Threshold::Fraction(0.05)));
        assert_eq!(Threshold::parse("3 s"), Ok(Threshold::Seconds(3.0)));
        assert_eq!(Threshold::parse("0.5 min"), Ok(Threshold::Seconds(30.0)));
        assert!(Threshold::parse("3 m").is_err());
        assert!(Threshold::parse("-3 s").is_err());
        assert!(Threshold::parse("three").is_err());
        // 5 % of 60 s, tolerance 1e-12 s
        assert!((Threshold::Fraction(0.05).seconds(60.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn config_round_trips_and_rejects_unknown_keys() {
        let text = toml::to_string(&CategoryConfig::default()).unwrap();
        let back: CategoryConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, CategoryConfig::default());
        let partial: CategoryConfig = toml::from_str("red_medium = \"4 s\"\n").unwrap();
        assert_eq!(partial.red_medium, Threshold::Seconds(4.0));
        assert_eq!(partial.yellow_short, Threshold::Fraction(0.05));
        assert!(toml::from_str::<CategoryConfig>("yelow_short = \"1 s\"\n").is_err());
        let bad = CategoryConfig {
            yellow_short: Threshold::Fraction(0.5),
            ..CategoryConfig::default()
        };
        assert_eq!(bad.validate().unwrap_err().0, "yellow_long");
    }

    #[test]
    fn all_grey_or_empty_has_no_category() {
        let grey = Spectrum::from_samples(&[0.0, 1.0], &[Some(SafetyColor::Grey); 2]);
        assert_eq!(categorize(&grey, &CategoryConfig::default()), None);
        assert_eq!(
            categorize(&Spectrum::default(), &CategoryConfig::default()),
            None
        );
    }
}
