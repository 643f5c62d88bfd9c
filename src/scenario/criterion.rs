//! Event recognition criteria (seed 001, "FLIGHT EVENT", formula (3)):
//! Cr = (v □ R)₁ ∧ (v □ R)₂ ∨ …, each elementary criterion a flight variable
//! (or a sum of variables), a relation and a right part R ≡ a Un or
//! R ≡ [a; b] Un.
//!
//! Written as text in case files, e.g.
//! `"ias >= 190 km/h"`, `"height_agl <= 30 m and vertical_speed >= 0.5 m/s"`,
//! `"theta ~ 7 deg"` (AE: approximately equal, default tolerance 1 % of the
//! variable's display range, or `"theta ~ 7 +- 0.5 deg"`),
//! `"vertical_speed in [-1, 1] ft/s"` (BEL), `"vertical_speed not in [-1, 1] ft/s"` (NA),
//! `"load_left + load_right == 0 N"`. Relations: `>` GT, `<` LT, `==` EQ,
//! `>=` GE, `<=` LE, `!=` NE, `~` AE, `in` BEL, `not in` NA (the complement
//! of BEL: the seed lists NA without defining it). EQ and NE compare with the
//! same tolerance as AE, since a continuous variable is never exactly equal.
//! `and` binds tighter than `or`.

use crate::dynamics::model::Outputs;
use crate::units::{self, Unit};
use crate::vars::Var;
use std::fmt;

/// The relation □ of an elementary criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Relation {
    GT,
    LT,
    EQ,
    GE,
    LE,
    NE,
    AE,
    BEL,
    NA,
}

/// (v □ R): SI values.
#[derive(Debug, Clone, PartialEq)]
pub struct Elementary {
    /// The variables summed on the left.
    pub vars: Vec<Var>,
    pub relation: Relation,
    /// a (and b for BEL/NA), SI.
    pub a: f64,
    pub b: f64,
    /// Tolerance for AE/EQ/NE, SI.
    pub tolerance: f64,
}

/// A compound criterion: an OR of ANDs of elementary criteria.
#[derive(Debug, Clone, PartialEq)]
pub struct Criterion {
    pub any_of: Vec<Vec<Elementary>>,
    pub text: String,
}

/// A criterion that cannot be understood.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("criterion '{text}': {reason}")]
pub struct CriterionError {
    pub text: String,
    pub reason: String,
}

impl Elementary {
    #[inline]
    pub fn holds(&self, o: &Outputs) -> bool {
        let x: f64 = match self.vars.as_slice() {
            // (the common case: one variable, no loop)
            [v] => o[*v as usize],
            vars => vars.iter().map(|v| o[*v as usize]).sum(),
        };
        if x.is_nan() {
            return false;
        }
        match self.relation {
            Relation::GT => x > self.a,
            Relation::LT => x < self.a,
            Relation::GE => x >= self.a,
            Relation::LE => x <= self.a,
            // the tolerance boundary is inclusive (up to rounding of unit conversions)
            Relation::EQ | Relation::AE => (x - self.a).abs() <= self.tolerance * (1.0 + 1e-9),
            Relation::NE => (x - self.a).abs() > self.tolerance * (1.0 + 1e-9),
            Relation::BEL => x >= self.a && x <= self.b,
            Relation::NA => x < self.a || x > self.b,
        }
    }
}

impl Criterion {
    /// Whether the criterion holds for these variable values.
    #[inline]
    pub fn holds(&self, o: &Outputs) -> bool {
        if let [all] = self.any_of.as_slice()
            && let [e] = all.as_slice()
        {
            // (the common case: one elementary criterion, no loops)
            return e.holds(o);
        }
        self.any_of.iter().any(|all| all.iter().all(|e| e.holds(o)))
    }

    /// Whether, once it holds, it holds at every later time whatever the flight: each
    /// of its terms compares the time alone, by GT or GE (an event on it then waits
    /// for its delay with nothing to look at).
    pub fn holds_for_good_once_true(&self) -> bool {
        self.any_of
            .iter()
            .flatten()
            .all(|e| e.vars == [Var::Time] && matches!(e.relation, Relation::GT | Relation::GE))
    }

    /// Every variable the criterion reads.
    pub fn variables(&self) -> impl Iterator<Item = Var> + '_ {
        self.any_of
            .iter()
            .flatten()
            .flat_map(|e| e.vars.iter().copied())
    }

    /// Parses the text form (see the module documentation).
    pub fn parse(text: &str) -> Result<Criterion, CriterionError> {
        let err = |reason: String| CriterionError {
            text: text.to_string(),
            reason,
        };
        let lower = format!(" {} ", text.trim());
        let mut any_of = Vec::new();
        for alt in split_word(&lower, "or") {
            let mut all = Vec::new();
            for term in split_word(&alt, "and") {
                all.push(parse_elementary(term.trim()).map_err(err)?);
            }
            any_of.push(all);
        }
        if any_of.is_empty() || any_of.iter().any(Vec::is_empty) {
            return Err(err("empty criterion".into()));
        }
        Ok(Criterion {
            any_of,
            text: text.trim().to_string(),
        })
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Splits on a whole word (surrounded by spaces).
fn split_word(s: &str, word: &str) -> Vec<String> {
    let pat = format!(" {word} ");
    s.split(&pat)
        .map(|p| format!(" {} ", p.trim()))
        .filter(|p| !p.trim().is_empty())
        .collect()
}

const RELATIONS: &[(&str, Relation)] = &[
    (" not in ", Relation::NA),
    (" in ", Relation::BEL),
    (">=", Relation::GE),
    ("<=", Relation::LE),
    ("==", Relation::EQ),
    ("!=", Relation::NE),
    ("~", Relation::AE),
    (">", Relation::GT),
    ("<", Relation::LT),
    ("=", Relation::EQ),
];

fn parse_elementary(term: &str) -> Result<Elementary, String> {
    let padded = format!(" {term} ");
    let (pos, sym, relation) = RELATIONS
        .iter()
        .filter_map(|(sym, rel)| padded.find(sym).map(|p| (p, *sym, *rel)))
        .min_by_key(|(p, sym, _)| (*p, std::cmp::Reverse(sym.len())))
        .ok_or_else(|| {
            format!("no relation in '{term}' (expected one of >, <, >=, <=, ==, !=, ~, in, not in)")
        })?;
    let left = padded[..pos].trim();
    let right = padded[pos + sym.len()..].trim();
    let mut vars = Vec::new();
    for name in left.split('+') {
        let name = name.trim();
        vars.push(Var::from_name(name).ok_or_else(|| {
            format!(
                "unknown flight variable '{name}' (expected one of: {})",
                Var::known_names()
            )
        })?);
    }
    let unit_of_var = vars[0].unit();
    for v in &vars[1..] {
        if v.unit().dimension != unit_of_var.dimension {
            return Err(format!(
                "cannot add {} and {}: different kinds of quantity",
                vars[0], v
            ));
        }
    }
    let (a, b, tolerance, unit) = match relation {
        Relation::BEL | Relation::NA => {
            let open = right
                .find('[')
                .ok_or("an interval [a, b] is expected after 'in'")?;
            let close = right
                .find(']')
                .ok_or("an interval [a, b] is expected after 'in'")?;
            if close < open {
                return Err("an interval [a, b] is expected after 'in'".into());
            }
            let inner = &right[open + 1..close];
            let parts: Vec<&str> = inner.split([',', ';']).map(str::trim).collect();
            if parts.len() != 2 {
                return Err(format!("interval '[{inner}]' needs two numbers"));
            }
            let unit = unit_for(right[close + 1..].trim(), unit_of_var)?;
            let a = number(parts[0])?;
            let b = number(parts[1])?;
            if b <= a {
                return Err(format!("interval [{a}, {b}] must have b > a"));
            }
            (unit.to_si(a), unit.to_si(b), 0.0, unit)
        }
        _ => {
            // "7 deg", "7 +- 0.5 deg"
            let (value_text, tol_text) = match right.split_once("+-") {
                Some((v, t)) => (v.trim(), Some(t.trim())),
                None => (right, None),
            };
            let (num_part, unit_text) = split_number(if let Some(t) = tol_text {
                t
            } else {
                value_text
            });
            let value = number(if tol_text.is_some() {
                value_text
            } else {
                num_part
            })?;
            let unit = unit_for(unit_text, unit_of_var)?;
            let tol = match tol_text {
                Some(_) => {
                    let t = number(num_part)?;
                    if t < 0.0 {
                        return Err("tolerance must be zero or positive".into());
                    }
                    t * unit.scale
                }
                None => {
                    let s = vars[0].spec();
                    0.01 * (s.max - s.min) * unit_of_var.scale
                }
            };
            (unit.to_si(value), 0.0, tol, unit)
        }
    };
    let _ = unit;
    Ok(Elementary {
        vars,
        relation,
        a,
        b,
        tolerance,
    })
}

fn number(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("'{s}' is not a number"))
}

fn split_number(s: &str) -> (&str, &str) {
    let s = s.trim();
    let end = s
        .char_indices()
        .find(|(i, c)| {
            !(c.is_ascii_digit() || *c == '.' || ((*c == '-' || *c == '+') && *i == 0) || *c == 'e')
        })
        .map_or(s.len(), |(i, _)| i);
    (&s[..end], s[end..].trim())
}

/// The unit written after the number, or the variable's display unit when none;
/// it must be of the variable's kind.
fn unit_for(text: &str, var_unit: Unit) -> Result<Unit, String> {
    if text.is_empty() {
        return Ok(var_unit);
    }
    let u = units::unit(text).map_err(|e| e.to_string())?;
    if u.dimension != var_unit.dimension {
        return Err(format!(
            "unit '{text}' is a {}; the variable needs a unit of {} (e.g. {})",
            u.dimension, var_unit.dimension, var_unit.symbol
        ));
    }
    Ok(u)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::model::N_VARS;

    fn outputs(pairs: &[(Var, f64)]) -> Outputs {
        let mut o = [0.0; N_VARS];
        for (v, x) in pairs {
            o[*v as usize] = *x;
        }
        o
    }

    #[test]
    fn every_relation_on_both_sides_of_its_threshold() {
        let kmh = 1000.0 / 3600.0;
        let cases = [
            ("ias > 190 km/h", 190.1, 190.0),
            ("ias >= 190 km/h", 190.0, 189.9),
            ("ias < 190 km/h", 189.9, 190.0),
            ("ias <= 190 km/h", 190.0, 190.1),
            ("ias in [180, 200] km/h", 180.0, 179.9),
            ("ias not in [180, 200] km/h", 200.1, 200.0),
            ("ias ~ 190 +- 2 km/h", 192.0, 192.1),
            ("ias == 190 +- 1 km/h", 189.0, 188.9),
            ("ias != 190 +- 1 km/h", 191.1, 191.0),
        ];
        for (text, yes, no) in cases {
            let c = Criterion::parse(text).unwrap();
            assert!(
                c.holds(&outputs(&[(Var::Ias, yes * kmh)])),
                "{text} at {yes}"
            );
            assert!(
                !c.holds(&outputs(&[(Var::Ias, no * kmh)])),
                "{text} at {no}"
            );
        }
    }

    #[test]
    fn and_binds_tighter_than_or_and_sums_work() {
        let c =
            Criterion::parse("height_agl <= 30 m and vertical_speed >= 0.5 m/s or time > 100 s")
                .unwrap();
        assert!(c.holds(&outputs(&[
            (Var::HeightAgl, 20.0),
            (Var::VerticalSpeed, 1.0)
        ])));
        assert!(!c.holds(&outputs(&[
            (Var::HeightAgl, 20.0),
            (Var::VerticalSpeed, 0.0)
        ])));
        assert!(c.holds(&outputs(&[(Var::HeightAgl, 50.0), (Var::Time, 101.0)])));
        let s = Criterion::parse("load_left + load_right <= 0 N").unwrap();
        assert!(s.holds(&outputs(&[])));
        assert!(!s.holds(&outputs(&[(Var::LoadLeft, 10.0)])));
    }

    #[test]
    fn default_tolerance_is_one_percent_of_the_display_range() {
        // theta display range -90..90 deg: 1.8 deg
        let c = Criterion::parse("theta ~ 7 deg").unwrap();
        assert!((c.any_of[0][0].tolerance - 1.8_f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn errors_say_what_was_expected() {
        for (text, needle) in [
            ("alfa > 3 deg", "unknown flight variable 'alfa'"),
            (
                "alpha > 3 kt",
                "is a velocity; the variable needs a unit of angle",
            ),
            ("alpha 3 deg", "no relation"),
            ("ias in [200, 100] kt", "b > a"),
            ("ias > fast", "not a number"),
        ] {
            let e = Criterion::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
