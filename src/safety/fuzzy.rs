//! The safety palette and fuzzy constraints (seed 000, "Safety palette. Fuzzy
//! flight constraints", Figure 2, Table 12).
//!
//! A fuzzy constraint C(x) on one monitored variable x is given by up to six
//! characteristic points `x_f1 < a < b < c < d < x_f2` and colours the
//! variable's definition domain (Figure 2 (b)):
//!
//! ```text
//!   black   |   red    |  yellow  |  green  |  yellow  |   red    |  black
//! ──────── x_f1 ────── a ──────── b ─────── c ──────── d ─────── x_f2 ────────
//!  x < x_f1  [x_f1, a)   [a, b)     [b, c]    (c, d]     (d, x_f2]  x > x_f2
//! ```
//!
//! Green is closed at both ends, each warmer zone takes its inner boundary
//! from the cooler neighbour (the boundary point belongs to the *cooler*
//! colour), and red reaches out to and includes `x_f1`/`x_f2` ("red out to
//! x_f1/x_f2, black beyond"). An absent outer point (`-` in Table 12) means
//! the red zone extends to infinity on that side: no black there. A value
//! that is not a number (NaN, ±∞ from a diverged run) is grey, "uncertain".
//!
//! A constraint is valid from a start event to a stop event (`E*`, `E^*` in
//! Table 12). Validity is the half-open interval `start ≤ t < stop`: the
//! seed's stop event E99 is "t > t*", recognised after the last sample, so
//! `[E1, E99)` covers the whole flight, and two constraints switched by one
//! event (α before and after E8 "flaps retracted") never both apply at the
//! switching sample. An event that never happens resolves to `None`: a
//! constraint whose start never happens is never active, one whose stop
//! never happens stays active to the end.
//!
//! # The points syntax
//!
//! Files write the six points and a unit in one string, in Table 12 order:
//!
//! ```text
//! points = "x_f1 a b c d x_f2 unit"
//! points = "-10 -2.5 0 10 20 25 deg"       # all six points
//! points = "- 160 190 360 400 600 km/h"    # no x_f1: red down to -∞
//! points = "- -28 -20 20 28 - deg"         # neither outer point
//! ```
//!
//! * exactly six whitespace-separated point tokens, then the unit;
//! * a point is a finite decimal number (`1.5`, `-2e3`); `nan`/`inf` are refused;
//! * only the outer points `x_f1` and `x_f2` may be `-` (absent);
//! * the points must be strictly increasing, `x_f1 < a < b < c < d < x_f2`
//!   (the seed's rule), absent points skipped;
//! * the unit is everything after the sixth point (so `m s-1` works) and is
//!   required, even for dimensionless variables (`1` or `%`); its dimension
//!   must be that of the variable (`nz` needs `g` or `m/s2`, not the seed's `-`).
//!
//! Values are converted to SI with [`crate::units`]; inside the code every
//! point is SI, like the flight values it is compared with.

use crate::files::{FileError, line_col, load_toml};
use crate::units::{self, Unit};
use crate::vars::Var;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A safety colour (seed 000, Figure 2 (a)): 'uncertain', 'normal',
/// 'warning', 'dangerous', 'catastrophic'.
///
/// The derived order runs from coolest to hottest, so `max` is the seed's
/// "hottest colour" operation of formula (5): black > red > yellow > green > grey.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SafetyColor {
    /// ξ_W: uncertain (value undefined, or not monitored when the user asks for grey).
    Grey = 1,
    /// ξ_G: normal.
    Green = 2,
    /// ξ_Y: warning, close to the operational constraints.
    Yellow = 3,
    /// ξ_R: dangerous, the operational constraints are violated.
    Red = 4,
    /// ξ_B: catastrophic.
    Black = 5,
}

impl SafetyColor {
    /// All colours, coolest first.
    pub const ALL: [SafetyColor; 5] = [
        SafetyColor::Grey,
        SafetyColor::Green,
        SafetyColor::Yellow,
        SafetyColor::Red,
        SafetyColor::Black,
    ];

    /// The colour's code 1..=5 (0 is used internally for "not monitored").
    pub const fn code(self) -> u8 {
        self as u8
    }

    /// The colour with code 1..=5.
    pub const fn from_code(code: u8) -> Option<SafetyColor> {
        match code {
            1 => Some(SafetyColor::Grey),
            2 => Some(SafetyColor::Green),
            3 => Some(SafetyColor::Yellow),
            4 => Some(SafetyColor::Red),
            5 => Some(SafetyColor::Black),
            _ => None,
        }
    }

    /// The name used in files and reports.
    pub const fn name(self) -> &'static str {
        match self {
            SafetyColor::Grey => "grey",
            SafetyColor::Green => "green",
            SafetyColor::Yellow => "yellow",
            SafetyColor::Red => "red",
            SafetyColor::Black => "black",
        }
    }
}

impl std::fmt::Display for SafetyColor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A points string or constraint that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FuzzyError {
    #[error(
        "expected six points and a unit, 'x_f1 a b c d x_f2 unit' (e.g. '-10 -2.5 0 10 20 25 deg', '-' for an absent outer point), found {found} token(s)"
    )]
    TokenCount { found: usize },
    #[error("point {name} = '{text}' is not a finite number")]
    BadNumber { name: &'static str, text: String },
    #[error("point {name} cannot be absent ('-'); only x_f1 and x_f2 can")]
    InnerAbsent { name: &'static str },
    #[error(
        "points must increase strictly (x_f1 < a < b < c < d < x_f2), but {lo_name} = {lo} is not below {hi_name} = {hi}"
    )]
    NotIncreasing {
        lo_name: &'static str,
        lo: f64,
        hi_name: &'static str,
        hi: f64,
    },
    #[error(transparent)]
    Unit(#[from] units::UnitError),
    #[error("unit '{unit}' is a {found}, but variable '{var}' is a {expected} (e.g. '{example}')")]
    WrongDimension {
        unit: String,
        var: Var,
        found: units::Dimension,
        expected: units::Dimension,
        example: &'static str,
    },
}

const POINT_NAMES: [&str; 6] = ["x_f1", "a", "b", "c", "d", "x_f2"];

/// The characteristic points of a fuzzy constraint, SI values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FuzzyPoints {
    /// Black/red separation below; `None`: red down to -∞.
    pub f1: Option<f64>,
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    /// Red/black separation above; `None`: red up to +∞.
    pub f2: Option<f64>,
}

impl FuzzyPoints {
    /// Checks that the points are finite and strictly increasing.
    pub fn new(
        f1: Option<f64>,
        a: f64,
        b: f64,
        c: f64,
        d: f64,
        f2: Option<f64>,
    ) -> Result<FuzzyPoints, FuzzyError> {
        let all = [f1, Some(a), Some(b), Some(c), Some(d), f2];
        let mut previous: Option<(&'static str, f64)> = None;
        for (name, value) in POINT_NAMES.iter().zip(all) {
            let Some(v) = value else { continue };
            if !v.is_finite() {
                return Err(FuzzyError::BadNumber {
                    name,
                    text: v.to_string(),
                });
            }
            if let Some((lo_name, lo)) = previous
                && lo >= v
            {
                return Err(FuzzyError::NotIncreasing {
                    lo_name,
                    lo,
                    hi_name: name,
                    hi: v,
                });
            }
            previous = Some((name, v));
        }
        Ok(FuzzyPoints { f1, a, b, c, d, f2 })
    }

    /// Parses `"x_f1 a b c d x_f2 unit"` (see the module docs), returning
    /// SI points and the unit they were written in. The dimension is not
    /// checked here; use [`FuzzyPoints::parse_for`] for a known variable.
    pub fn parse(text: &str) -> Result<(FuzzyPoints, Unit), FuzzyError> {
        let tokens: Vec<&str> = text.split_whitespace().collect();
        if tokens.len() < 7 {
            return Err(FuzzyError::TokenCount {
                found: tokens.len(),
            });
        }
        let unit = units::unit(&tokens[6..].join(" "))?;
        let mut values = [None; 6];
        for (k, token) in tokens[..6].iter().enumerate() {
            let name = POINT_NAMES[k];
            if *token == "-" {
                if k != 0 && k != 5 {
                    return Err(FuzzyError::InnerAbsent { name });
                }
                continue;
            }
            let v: f64 = token.parse().map_err(|_| FuzzyError::BadNumber {
                name,
                text: token.to_string(),
            })?;
            if !v.is_finite() {
                return Err(FuzzyError::BadNumber {
                    name,
                    text: token.to_string(),
                });
            }
            values[k] = Some(unit.to_si(v));
        }
        // a..d are present: checked above
        let [f1, a, b, c, d, f2] = values;
        let (Some(a), Some(b), Some(c), Some(d)) = (a, b, c, d) else {
            return Err(FuzzyError::InnerAbsent { name: "a" });
        };
        // a unit with a negative scale would reverse the order; none exists,
        // but the order check below catches it anyway.
        Ok((FuzzyPoints::new(f1, a, b, c, d, f2)?, unit))
    }

    /// Parses the points for `var` and checks the unit's dimension.
    pub fn parse_for(var: Var, text: &str) -> Result<FuzzyPoints, FuzzyError> {
        let (points, unit) = FuzzyPoints::parse(text)?;
        let expected = var.unit();
        if unit.dimension != expected.dimension {
            return Err(FuzzyError::WrongDimension {
                unit: unit.symbol.to_string(),
                var,
                found: unit.dimension,
                expected: expected.dimension,
                example: var.spec().unit,
            });
        }
        Ok(points)
    }

    /// The colour of value `x` (SI), by the interval rules in the module docs.
    #[inline]
    pub fn color(&self, x: f64) -> SafetyColor {
        if x.is_nan() || x.is_infinite() {
            return SafetyColor::Grey;
        }
        if x < self.b {
            if x >= self.a {
                SafetyColor::Yellow
            } else if self.f1.is_none_or(|f1| x >= f1) {
                SafetyColor::Red
            } else {
                SafetyColor::Black
            }
        } else if x <= self.c {
            SafetyColor::Green
        } else if x <= self.d {
            SafetyColor::Yellow
        } else if self.f2.is_none_or(|f2| x <= f2) {
            SafetyColor::Red
        } else {
            SafetyColor::Black
        }
    }
}

/// What a variable's partial spectrum shows where none of its constraints is valid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutsideValidity {
    /// Nothing: the variable is not monitored there (a gap in its partial
    /// spectrum; it does not contribute to the integral spectrum).
    #[default]
    None,
    /// Grey, "uncertain".
    Grey,
}

/// One fuzzy constraint as written: a variable, its points (SI) and the
/// events that bound its validity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FuzzyConstraint {
    pub var: Var,
    pub points: FuzzyPoints,
    /// Start event id (`E*` in Table 12), e.g. `"E1"`.
    pub from: String,
    /// Stop event id (`E^*` in Table 12), e.g. `"E99"`.
    pub to: String,
}

/// A constraint with its validity resolved to times: active for
/// `start_s ≤ t < stop_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimedConstraint {
    pub var: Var,
    pub points: FuzzyPoints,
    /// `+∞` when the start event never happens (never active).
    pub start_s: f64,
    /// `+∞` when the stop event never happens (active to the end).
    pub stop_s: f64,
}

impl TimedConstraint {
    /// A constraint valid over the whole flight.
    pub fn always(var: Var, points: FuzzyPoints) -> TimedConstraint {
        TimedConstraint {
            var,
            points,
            start_s: f64::NEG_INFINITY,
            stop_s: f64::INFINITY,
        }
    }

    /// A constraint valid for `start_s ≤ t < stop_s`.
    pub fn between(var: Var, points: FuzzyPoints, start_s: f64, stop_s: f64) -> TimedConstraint {
        TimedConstraint {
            var,
            points,
            start_s,
            stop_s,
        }
    }

    /// Whether the constraint applies at time `t`.
    pub fn is_valid_at(&self, t: f64) -> bool {
        self.start_s <= t && t < self.stop_s
    }
}

/// A set of fuzzy constraints Ω(C) (e.g. Table 12) and what to show where
/// none applies.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ConstraintSet {
    pub outside_validity: OutsideValidity,
    pub constraints: Vec<FuzzyConstraint>,
}

impl ConstraintSet {
    /// Resolves start/stop events to times with `event_time` (the caller
    /// knows the flight's event times; `None` = the event never happened).
    /// A NaN time is treated as "never happened".
    pub fn resolve(&self, event_time: impl Fn(&str) -> Option<f64>) -> Vec<TimedConstraint> {
        let time = |id: &str| event_time(id).filter(|t| !t.is_nan());
        self.constraints
            .iter()
            .map(|c| TimedConstraint {
                var: c.var,
                points: c.points,
                start_s: time(&c.from).unwrap_or(f64::INFINITY),
                stop_s: time(&c.to).unwrap_or(f64::INFINITY),
            })
            .collect()
    }

    /// The distinct variables monitored, in first-mention order.
    pub fn variables(&self) -> Vec<Var> {
        let mut vars = Vec::new();
        for c in &self.constraints {
            if !vars.contains(&c.var) {
                vars.push(c.var);
            }
        }
        vars
    }
}

/// `constraints.toml` as written (see `cases/seed-000/constraints.toml`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintFile {
    #[serde(default)]
    outside_validity: OutsideValidity,
    #[serde(default)]
    constraints: Vec<ConstraintEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ConstraintEntry {
    variable: Var,
    from: String,
    to: String,
    points: toml::Spanned<String>,
    /// Free text: where the row comes from, why it is there.
    #[serde(default)]
    #[allow(dead_code)]
    note: Option<String>,
}

/// Loads a constraint file: `outside_validity = "none" | "grey"` (optional)
/// and `[[constraints]]` tables with `variable`, `from`, `to`, `points` and an
/// optional `note`. Errors name the file, line, column and key.
pub fn load_constraints(path: &Path) -> Result<ConstraintSet, FileError> {
    let (file, source): (ConstraintFile, String) = load_toml(path)?;
    parse_entries(path, &source, file)
}

/// Parses constraint-file text (for callers that embed `[[constraints]]` in
/// another file, and for tests).
pub fn parse_constraints(path: &Path, source: &str) -> Result<ConstraintSet, FileError> {
    let file: ConstraintFile = crate::files::parse_toml(path, source)?;
    parse_entries(path, source, file)
}

fn parse_entries(
    path: &Path,
    source: &str,
    file: ConstraintFile,
) -> Result<ConstraintSet, FileError> {
    let mut constraints = Vec::with_capacity(file.constraints.len());
    for (k, entry) in file.constraints.into_iter().enumerate() {
        let key = format!("constraints[{k}].points");
        let (line, column) = line_col(source, entry.points.span().start);
        let points =
            FuzzyPoints::parse_for(entry.variable, entry.points.get_ref()).map_err(|e| {
                FileError {
                    path: path.to_path_buf(),
                    line: Some(line),
                    column: Some(column),
                    key: Some(key.clone()),
                    message: e.to_string(),
                }
            })?;
        for (name, id) in [("from", &entry.from), ("to", &entry.to)] {
            if id.trim().is_empty() {
                return Err(FileError {
                    path: path.to_path_buf(),
                    line: Some(line),
                    column: None,
                    key: Some(format!("constraints[{k}].{name}")),
                    message: "an event id is expected (e.g. \"E1\")".to_string(),
                });
            }
        }
        constraints.push(FuzzyConstraint {
            var: entry.variable,
            points,
            from: entry.from,
            to: entry.to,
        });
    }
    Ok(ConstraintSet {
        outside_validity: file.outside_validity,
        constraints,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use SafetyColor::*;

    fn alpha_e1_e8() -> FuzzyPoints {
        // Table 12, α from E1 to E8, already in "SI" for the test (unit 1)
        FuzzyPoints::parse("-10 -2.5 0 10 20 25 1").unwrap().0
    }

    #[test]
    fn colours_at_and_between_every_boundary() {
        // exact: boundary ownership per the module docs
        let p = alpha_e1_e8();
        let cases = [
            (-1e9, Black),
            (-10.000001, Black),
            (-10.0, Red),
            (-5.0, Red),
            (-2.5, Yellow),
            (-1e-12, Yellow),
            (0.0, Green),
            (5.0, Green),
            (10.0, Green),
            (10.000001, Yellow),
            (20.0, Yellow),
            (20.000001, Red),
            (25.0, Red),
            (25.000001, Black),
            (f64::NAN, Grey),
            (f64::INFINITY, Grey),
            (f64::NEG_INFINITY, Grey),
        ];
        for (x, want) in cases {
            assert_eq!(p.color(x), want, "x = {x}");
        }
    }

    #[test]
    fn absent_outer_points_extend_red_to_infinity() {
        let p = FuzzyPoints::parse("- 160 190 360 400 - 1").unwrap().0;
        assert_eq!(p.color(-1e300), Red);
        assert_eq!(p.color(1e300), Red);
        assert_eq!(p.color(159.999), Red);
        assert_eq!(p.color(160.0), Yellow);
    }

    #[test]
    fn parse_converts_to_si() {
        let (p, u) = FuzzyPoints::parse("- 160 190 360 400 600 km/h").unwrap();
        assert_eq!(u.symbol, "km/h");
        // tolerance 1e-12 relative: one multiplication by 1000/3600
        assert!((p.a - 160.0 / 3.6).abs() < 1e-12 * 50.0);
        assert!((p.f2.unwrap() - 600.0 / 3.6).abs() < 1e-12 * 200.0);
        assert!(p.f1.is_none());
        let p = FuzzyPoints::parse_for(Var::Alpha, "-10 -2.5 0 10 20 25 deg").unwrap();
        assert!((p.f2.unwrap() - 25f64.to_radians()).abs() < 1e-15);
        let p = FuzzyPoints::parse_for(Var::VerticalSpeed, "-25 -7 -4.5 15 20 - m s-1").unwrap();
        assert_eq!(p.b, -4.5);
    }

    #[test]
    fn parse_errors() {
        use FuzzyError as E;
        let err = |s: &str| FuzzyPoints::parse(s).unwrap_err();
        assert!(matches!(err("1 2 3 4 5 6"), E::TokenCount { found: 6 }));
        assert!(matches!(err(""), E::TokenCount { found: 0 }));
        assert!(matches!(
            err("1 2 x 4 5 6 deg"),
            E::BadNumber { name: "b", .. }
        ));
        assert!(matches!(
            err("1 2 nan 4 5 6 deg"),
            E::BadNumber { name: "b", .. }
        ));
        assert!(matches!(
            err("1 2 inf 4 5 6 deg"),
            E::BadNumber { name: "b", .. }
        ));
        assert!(matches!(
            err("1 - 3 4 5 6 deg"),
            E::InnerAbsent { name: "a" }
        ));
        assert!(matches!(
            err("1 2 3 3 5 6 deg"),
            E::NotIncreasing {
                lo_name: "b",
                hi_name: "c",
                ..
            }
        ));
        assert!(matches!(
            err("45 -15 -10 10 15 45 deg"),
            E::NotIncreasing {
                lo_name: "x_f1",
                ..
            }
        ));
        assert!(matches!(err("1 2 3 4 5 6 furlong"), E::Unit(_)));
        let e = FuzzyPoints::parse_for(Var::Nz, "-2.5 0.25 0.5 1.5 1.75 3.75 -").unwrap_err();
        assert!(matches!(e, E::WrongDimension { .. }), "{e}");
        assert!(e.to_string().contains("'g'"), "{e}");
    }

    #[test]
    fn validity_is_half_open_and_unresolved_events_mean_never() {
        let set = ConstraintSet {
            outside_validity: OutsideValidity::None,
            constraints: vec![
                FuzzyConstraint {
                    var: Var::Alpha,
                    points: alpha_e1_e8(),
                    from: "E1".into(),
                    to: "E8".into(),
                },
                FuzzyConstraint {
                    var: Var::Alpha,
                    points: alpha_e1_e8(),
                    from: "E8".into(),
                    to: "E99".into(),
                },
            ],
        };
        let resolved = set.resolve(|id| match id {
            "E1" => Some(0.0),
            "E8" => Some(30.0),
            _ => None,
        });
        assert!(resolved[0].is_valid_at(0.0));
        assert!(resolved[0].is_valid_at(29.999));
        assert!(!resolved[0].is_valid_at(30.0));
        assert!(resolved[1].is_valid_at(30.0));
        assert!(resolved[1].is_valid_at(1e9));
        // E8 never happens: the first stays on, the second never starts
        let resolved = set.resolve(|id| (id == "E1").then_some(0.0));
        assert!(resolved[0].is_valid_at(1e9));
        assert!(!resolved[1].is_valid_at(1e9));
        assert_eq!(set.variables(), vec![Var::Alpha]);
    }

    #[test]
    fn file_errors_give_line_and_key() {
        let src = "[[constraints]]\nvariable = \"alpha\"\nfrom = \"E1\"\nto = \"E8\"\npoints = \"-10 -2.5 0 10 20 25 deg\"\n\n[[constraints]]\nvariable = \"nz\"\nfrom = \"E1\"\nto = \"E99\"\npoints = \"-2.5 0.25 0.5 1.5 1.75 3.75 -\"\n";
        let e = parse_constraints(Path::new("c.toml"), src).unwrap_err();
        assert_eq!(e.line, Some(11));
        assert_eq!(e.key.as_deref(), Some("constraints[1].points"));
        let e = parse_constraints(
            Path::new("c.toml"),
            "[[constraints]]\nvariable = \"alfa\"\n",
        )
        .unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(
            e.message.contains("unknown flight variable"),
            "{}",
            e.message
        );
        let e = parse_constraints(Path::new("c.toml"), "[[constraints]]\nvariable = \"alpha\"\nfrom = \"E1\"\nto = \"E8\"\npoints = \"1 2 3 4 5 6 deg\"\ncolour = 1\n").unwrap_err();
        assert_eq!(e.line, Some(6));
    }
}
