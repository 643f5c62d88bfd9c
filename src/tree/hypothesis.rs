//! Operational hypotheses Γ (seed 000, formula (3), Tables 10–11) and growth
//! rules (the "logical check conditions, which control the tree growth
//! process", section "Experiment statistics").
//!
//! Formula (3) is a product of sums: Γ = Π_i [Σ_k Φ_k^i]. A file writes it
//! as text, `x` (or `×`, `*`) for the independent combination (Cartesian
//! product) and `+` for the dependent one (values varied together, by
//! index); `+` binds tighter than `x`, as in (3), and parentheses group:
//!
//! ```text
//! theta_g x gamma_g                      225 = 15 · 15
//! h_dot_g x (h_fl + d_elev) x h_dot_g1   147 = 7 · 7 · 3   (h_fl and d_elev by index)
//! f10 + (theta_g x gamma_g)              a one-value factor added to every branch
//! ```
//!
//! In a dependent combination all members must have the same number of
//! combinations, except that a member with exactly one (a constant such as
//! Φ10 "left engine out", Table 13) is added to all of them.
//!
//! The enumeration order is fixed (the leftmost factor varies slowest), so
//! branch ids are stable from run to run, which `--resume` relies on.

use std::collections::BTreeMap;

/// A parsed hypothesis formula.
#[derive(Debug, Clone, PartialEq)]
pub enum Formula {
    /// A factor id, with its byte offset in the formula text.
    Factor(String, usize),
    /// Independent combination (×).
    Product(Vec<Formula>),
    /// Dependent combination (+).
    Sum(Vec<Formula>),
}

/// An error in a formula: byte offset in the text and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct FormulaError {
    pub offset: usize,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Id(String),
    Times,
    Plus,
    Open,
    Close,
}

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, FormulaError> {
    let mut out = Vec::new();
    let mut chars = text.char_indices().peekable();
    while let Some(&(i, c)) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '+' {
            out.push((Tok::Plus, i));
            chars.next();
        } else if c == '*' || c == '×' {
            out.push((Tok::Times, i));
            chars.next();
        } else if c == '(' {
            out.push((Tok::Open, i));
            chars.next();
        } else if c == ')' {
            out.push((Tok::Close, i));
            chars.next();
        } else if c.is_alphanumeric() || c == '_' {
            let mut id = String::new();
            while let Some(&(_, d)) = chars.peek() {
                if d.is_alphanumeric() || d == '_' || d == '-' || d == '.' {
                    id.push(d);
                    chars.next();
                } else {
                    break;
                }
            }
            out.push((if id == "x" { Tok::Times } else { Tok::Id(id) }, i));
        } else {
            return Err(FormulaError {
                offset: i,
                message: format!("unexpected '{c}' (expected a factor id, 'x', '+', '(' or ')')"),
            });
        }
    }
    Ok(out)
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    at: usize,
    end: usize,
}

impl Parser {
    fn offset(&self) -> usize {
        self.toks.get(self.at).map_or(self.end, |t| t.1)
    }
    fn product(&mut self) -> Result<Formula, FormulaError> {
        let mut items = vec![self.sum()?];
        while matches!(self.toks.get(self.at), Some((Tok::Times, _))) {
            self.at += 1;
            items.push(self.sum()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Formula::Product(items)
        })
    }
    fn sum(&mut self) -> Result<Formula, FormulaError> {
        let mut items = vec![self.atom()?];
        while matches!(self.toks.get(self.at), Some((Tok::Plus, _))) {
            self.at += 1;
            items.push(self.atom()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Formula::Sum(items)
        })
    }
    fn atom(&mut self) -> Result<Formula, FormulaError> {
        let offset = self.offset();
        match self.toks.get(self.at).cloned() {
            Some((Tok::Id(id), at)) => {
                self.at += 1;
                Ok(Formula::Factor(id, at))
            }
            Some((Tok::Open, _)) => {
                self.at += 1;
                let inner = self.product()?;
                match self.toks.get(self.at) {
                    Some((Tok::Close, _)) => {
                        self.at += 1;
                        Ok(inner)
                    }
                    _ => Err(FormulaError {
                        offset: self.offset(),
                        message: "expected ')'".into(),
                    }),
                }
            }
            _ => Err(FormulaError {
                offset,
                message: "expected a factor id or '('".into(),
            }),
        }
    }
}

impl Formula {
    /// Parses formula text.
    pub fn parse(text: &str) -> Result<Formula, FormulaError> {
        let toks = lex(text)?;
        let mut p = Parser {
            toks,
            at: 0,
            end: text.len(),
        };
        let f = p.product()?;
        if p.at < p.toks.len() {
            return Err(FormulaError {
                offset: p.offset(),
                message: "unexpected text after the formula".into(),
            });
        }
        Ok(f)
    }

    /// Factor ids in order of appearance, with their offsets.
    pub fn factors(&self) -> Vec<(String, usize)> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect(&self, out: &mut Vec<(String, usize)>) {
        match self {
            Formula::Factor(id, at) => out.push((id.clone(), *at)),
            Formula::Product(v) | Formula::Sum(v) => v.iter().for_each(|f| f.collect(out)),
        }
    }

    /// The combinations: each a list of (factor position, value index),
    /// factor positions in the order of [`Formula::factors`].
    fn combinations(
        &self,
        lens: &[usize],
        next: &mut usize,
    ) -> Result<Vec<Vec<(usize, usize)>>, FormulaError> {
        match self {
            Formula::Factor(_, _) => {
                let k = *next;
                *next += 1;
                Ok((0..lens[k]).map(|v| vec![(k, v)]).collect())
            }
            Formula::Product(items) => {
                let mut acc: Vec<Vec<(usize, usize)>> = vec![Vec::new()];
                for f in items {
                    let part = f.combinations(lens, next)?;
                    let mut out = Vec::with_capacity(acc.len() * part.len());
                    for a in &acc {
                        for p in &part {
                            let mut c = a.clone();
                            c.extend_from_slice(p);
                            out.push(c);
                        }
                    }
                    acc = out;
                }
                Ok(acc)
            }
            Formula::Sum(items) => {
                let parts: Vec<_> = items
                    .iter()
                    .map(|f| f.combinations(lens, next))
                    .collect::<Result<_, _>>()?;
                let n = parts.iter().map(Vec::len).max().unwrap_or(0);
                if let Some(bad) = parts.iter().position(|p| p.len() != n && p.len() != 1) {
                    let ids: Vec<String> = items.iter().map(|f| f.to_string()).collect();
                    let lens: Vec<String> = parts.iter().map(|p| p.len().to_string()).collect();
                    return Err(FormulaError {
                        offset: items[bad].first_offset(),
                        message: format!(
                            "dependent factors {} have {} values: a dependent (+) combination needs equal counts (or one value)",
                            ids.join(" + "),
                            lens.join(", ")
                        ),
                    });
                }
                Ok((0..n)
                    .map(|i| {
                        parts
                            .iter()
                            .flat_map(|p| p[if p.len() == 1 { 0 } else { i }].iter().copied())
                            .collect()
                    })
                    .collect())
            }
        }
    }

    fn first_offset(&self) -> usize {
        match self {
            Formula::Factor(_, at) => *at,
            Formula::Product(v) | Formula::Sum(v) => v.first().map_or(0, |f| f.first_offset()),
        }
    }
}

impl std::fmt::Display for Formula {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let join = |f: &mut std::fmt::Formatter<'_>, v: &[Formula], op: &str| {
            write!(f, "(")?;
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    write!(f, " {op} ")?;
                }
                write!(f, "{x}")?;
            }
            write!(f, ")")
        };
        match self {
            Formula::Factor(id, _) => write!(f, "{id}"),
            Formula::Product(v) => join(f, v, "x"),
            Formula::Sum(v) => join(f, v, "+"),
        }
    }
}

/// Comparison of a growth-rule condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

/// One condition `factor op value` of a growth rule, value in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    pub factor: usize,
    pub op: Op,
    pub value_si: f64,
}

/// A growth rule: combinations for which all conditions hold are not grown.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    pub text: String,
    pub conditions: Vec<Condition>,
}

impl Rule {
    /// Parses `"theta_g >= 15 deg and gamma_g <= -30 deg"` (`and` or `&&`);
    /// `factors` are the hypothesis's factor ids.
    pub fn parse(text: &str, factors: &[String]) -> Result<Rule, String> {
        let mut conditions = Vec::new();
        for part in text.split("&&").flat_map(|p| p.split(" and ")) {
            let part = part.trim();
            let ops = [
                ("<=", Op::Le),
                (">=", Op::Ge),
                ("==", Op::Eq),
                ("!=", Op::Ne),
                ("<", Op::Lt),
                (">", Op::Gt),
            ];
            let Some((pos, sym, op)) = ops
                .iter()
                .filter_map(|(s, o)| part.find(s).map(|p| (p, *s, *o)))
                .min_by_key(|(p, s, _)| (*p, usize::MAX - s.len()))
            else {
                return Err(format!(
                    "condition '{part}': expected `factor <op> value` (op: < <= > >= == !=)"
                ));
            };
            let name = part[..pos].trim();
            let factor = factors.iter().position(|f| f == name).ok_or_else(|| {
                format!(
                    "condition '{part}': '{name}' is not a factor of the hypothesis ({})",
                    factors.join(", ")
                )
            })?;
            let value = part[pos + sym.len()..].trim();
            let (value_si, _) = crate::units::parse_quantity(value)
                .map_err(|e| format!("condition '{part}': {e}"))?;
            conditions.push(Condition {
                factor,
                op,
                value_si,
            });
        }
        if conditions.is_empty() {
            return Err("empty growth rule".into());
        }
        Ok(Rule {
            text: text.to_string(),
            conditions,
        })
    }

    /// True if the rule excludes a combination with these factor values (SI).
    pub fn excludes(&self, values_si: &[f64]) -> bool {
        self.conditions.iter().all(|c| {
            let x = values_si[c.factor];
            let tol = 1e-9 * c.value_si.abs().max(1e-9);
            match c.op {
                Op::Lt => x < c.value_si - tol,
                Op::Le => x <= c.value_si + tol,
                Op::Gt => x > c.value_si + tol,
                Op::Ge => x >= c.value_si - tol,
                Op::Eq => (x - c.value_si).abs() <= tol,
                Op::Ne => (x - c.value_si).abs() > tol,
            }
        })
    }
}

/// A hypothesis with its combinations enumerated and pruned.
#[derive(Debug, Clone, PartialEq)]
pub struct Hypothesis {
    pub formula: Formula,
    /// Factor ids in order of appearance.
    pub factors: Vec<String>,
    /// The surviving combinations: one value index per factor (same order).
    pub combinations: Vec<Vec<usize>>,
    /// How many combinations the rules pruned.
    pub pruned: usize,
}

impl Hypothesis {
    /// Enumerates `formula` given each factor's values (SI), then prunes
    /// with `rules`. `values` maps factor id → sweep.
    pub fn build(
        formula: Formula,
        values: &BTreeMap<String, Vec<f64>>,
        rules: &[Rule],
    ) -> Result<Hypothesis, FormulaError> {
        let ids = formula.factors();
        let mut lens = Vec::with_capacity(ids.len());
        for (k, (id, at)) in ids.iter().enumerate() {
            if ids[..k].iter().any(|(o, _)| o == id) {
                return Err(FormulaError {
                    offset: *at,
                    message: format!("factor '{id}' appears twice in the hypothesis"),
                });
            }
            let Some(v) = values.get(id) else {
                let known: Vec<&str> = values.keys().map(String::as_str).collect();
                return Err(FormulaError {
                    offset: *at,
                    message: format!(
                        "'{id}' is not a defined factor (factors: {})",
                        known.join(", ")
                    ),
                });
            };
            lens.push(v.len());
        }
        let mut next = 0;
        let raw = formula.combinations(&lens, &mut next)?;
        let n = ids.len();
        let mut combinations = Vec::with_capacity(raw.len());
        let mut pruned = 0;
        let mut xs = vec![0.0; n];
        for c in raw {
            let mut dense = vec![0; n];
            for (k, v) in c {
                dense[k] = v;
            }
            for (k, &v) in dense.iter().enumerate() {
                xs[k] = values.get(&ids[k].0).map_or(f64::NAN, |s| s[v]);
            }
            if rules.iter().any(|r| r.excludes(&xs)) {
                pruned += 1;
            } else {
                combinations.push(dense);
            }
        }
        Ok(Hypothesis {
            formula,
            factors: ids.into_iter().map(|(id, _)| id).collect(),
            combinations,
            pruned,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(spec: &[(&str, usize)]) -> BTreeMap<String, Vec<f64>> {
        spec.iter()
            .map(|(id, n)| (id.to_string(), (0..*n).map(|i| i as f64).collect()))
            .collect()
    }

    #[test]
    fn products_and_sums() {
        let v = values(&[("a", 3), ("b", 4), ("c", 4), ("k", 1)]);
        let count = |t: &str| {
            Hypothesis::build(Formula::parse(t).unwrap(), &v, &[]).map(|h| h.combinations.len())
        };
        assert_eq!(count("a x b").unwrap(), 12);
        assert_eq!(count("a × b * c").unwrap(), 48);
        assert_eq!(count("b + c").unwrap(), 4);
        assert_eq!(count("a x (b + c)").unwrap(), 12);
        assert_eq!(count("k + (a x b)").unwrap(), 12);
        assert!(count("a + b").unwrap_err().message.contains("equal counts"));
        assert!(count("a x a").unwrap_err().message.contains("twice"));
        assert!(
            count("a x zz")
                .unwrap_err()
                .message
                .contains("not a defined")
        );
        // order: leftmost slowest; dependent by index
        let h = Hypothesis::build(Formula::parse("a x (b + c)").unwrap(), &v, &[]).unwrap();
        assert_eq!(h.factors, ["a", "b", "c"]);
        assert_eq!(h.combinations[0], [0, 0, 0]);
        assert_eq!(h.combinations[1], [0, 1, 1]);
        assert_eq!(h.combinations[4], [1, 0, 0]);
    }

    #[test]
    fn parse_errors_have_offsets() {
        assert_eq!(Formula::parse("a x (b").unwrap_err().offset, 6);
        assert_eq!(Formula::parse("a x ").unwrap_err().offset, 4);
        assert_eq!(Formula::parse("a ? b").unwrap_err().offset, 2);
    }

    #[test]
    fn rules_prune() {
        let v = values(&[("a", 3), ("b", 4)]);
        let ids = vec!["a".to_string(), "b".to_string()];
        let r = Rule::parse("a >= 1 and b < 2", &ids).unwrap();
        let h = Hypothesis::build(Formula::parse("a x b").unwrap(), &v, &[r]).unwrap();
        assert_eq!(h.pruned, 4);
        assert_eq!(h.combinations.len(), 8);
        assert!(Rule::parse("q > 1", &ids).is_err());
    }
}
