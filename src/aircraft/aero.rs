//! Aerodynamic coefficients as data (DESIGN.md, "Aerodynamics as data"):
//! each of CL, CD, CY (wind axes) and Cl, Cm, Cn (body axes, about the
//! aerodynamic reference point) is a sum of terms, each the product of a
//! constant, some aerodynamic inputs and at most one 1–3-D table of inputs.
//! This holds derivative build-ups (JSBSim style) and table databases alike,
//! and the rain increments ΔCL, ΔCD, ΔCm of seed 001 ("RAIN-TYPE PROCESS") as
//! terms of the input `rain`.
//!
//! Lift terms are evaluated first, so drag terms may use `cl` and `cl_squared`
//! (induced drag).

use super::table::{Table, TableDef};
use super::{ControlLimits, build_table};
use serde::Deserialize;

macro_rules! aero_inputs {
    ($( $variant:ident = $name:literal, $doc:literal; )*) => {
        /// An input an aerodynamic term may multiply by or look up.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum AeroInput { $( #[doc = $doc] $variant ),* }

        impl AeroInput {
            pub const ALL: &'static [AeroInput] = &[ $( AeroInput::$variant ),* ];

            pub fn name(self) -> &'static str {
                match self { $( AeroInput::$variant => $name ),* }
            }

            pub fn from_name(name: &str) -> Option<AeroInput> {
                match name { $( $name => Some(AeroInput::$variant), )* _ => None }
            }
        }
    };
}

aero_inputs! {
    Alpha = "alpha", "angle of attack, rad";
    Beta = "beta", "sideslip angle, rad";
    AbsBeta = "abs_beta", "|beta|, rad";
    Mach = "mach", "Mach number";
    Flap = "flap", "flap deflection, rad";
    FlapNorm = "flap_norm", "flap deflection as a fraction of its maximum";
    Gear = "gear", "gear position, 0 up … 1 down";
    SpoilerNorm = "spoiler_norm", "ground-spoiler deflection as a fraction of its maximum";
    AirbrakeNorm = "airbrake_norm", "airbrake deflection as a fraction of its maximum";
    Elevator = "elevator", "elevator deflection, rad, trailing edge down +";
    AbsElevator = "abs_elevator", "|elevator|, rad";
    Aileron = "aileron", "left-aileron deflection, rad, trailing edge down + (rolls right)";
    Rudder = "rudder", "rudder deflection, rad, trailing edge left + (yaws left)";
    PHat = "p_hat", "non-dimensional roll rate p b / (2 V), air-relative";
    QHat = "q_hat", "non-dimensional pitch rate q c / (2 V), air-relative";
    RHat = "r_hat", "non-dimensional yaw rate r b / (2 V), air-relative";
    AlphaDotHat = "alpha_dot_hat", "non-dimensional alpha rate (dα/dt) c / (2 V)";
    HeightOverSpan = "h_over_b", "height of the aerodynamic reference point above the ground / span";
    Phi = "phi", "bank angle, rad";
    Rain = "rain", "rain intensity, m/s of liquid water (file unit mm/h)";
    Cl = "cl", "total lift coefficient (drag terms only)";
    ClSquared = "cl_squared", "square of the total lift coefficient (drag terms only)";
}

/// Number of aerodynamic inputs.
pub const N_AERO_INPUTS: usize = AeroInput::ALL.len();

/// The six coefficient axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    Lift = 0,
    Drag = 1,
    Side = 2,
    Roll = 3,
    Pitch = 4,
    Yaw = 5,
}

/// One term as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermDef {
    pub name: String,
    /// Where the numbers come from (kept with the data, shown in reports).
    #[serde(default)]
    pub source: String,
    #[serde(default)]
    pub factors: Vec<String>,
    #[serde(default = "one")]
    pub value: f64,
    #[serde(default)]
    pub table: Option<TableDef>,
}

fn one() -> f64 {
    1.0
}

/// The aerodynamic section of an aircraft file.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroDef {
    #[serde(default)]
    pub lift: Vec<TermDef>,
    #[serde(default)]
    pub drag: Vec<TermDef>,
    #[serde(default)]
    pub side: Vec<TermDef>,
    #[serde(default)]
    pub roll: Vec<TermDef>,
    #[serde(default)]
    pub pitch: Vec<TermDef>,
    #[serde(default)]
    pub yaw: Vec<TermDef>,
}

/// Most breakpoints a one-argument table may have to be stored inside its term.
const INLINE_BREAKPOINTS: usize = 8;

/// A one-argument table with few breakpoints, stored inline (no pointer to
/// follow): the common case of derivative build-ups (JSBSim's CLalpha, CD0 …).
#[derive(Debug, Clone, Copy, PartialEq)]
struct InlineTable {
    n: usize,
    bps: [f64; INLINE_BREAKPOINTS],
    values: [f64; INLINE_BREAKPOINTS],
}

impl InlineTable {
    fn of(table: &Table) -> Option<InlineTable> {
        let bps = table.breakpoints(0);
        let n = bps.len();
        if table.arity() != 1 || !(2..=INLINE_BREAKPOINTS).contains(&n) {
            return None;
        }
        let mut t = InlineTable {
            n,
            bps: [f64::INFINITY; INLINE_BREAKPOINTS],
            values: [0.0; INLINE_BREAKPOINTS],
        };
        t.bps[..n].copy_from_slice(bps);
        t.values[..n].copy_from_slice(table.values());
        Some(t)
    }

    /// The same interpolation as [`Table::eval_1d`] (same interval choice, same arithmetic).
    #[inline(always)]
    fn eval(&self, x: f64) -> f64 {
        // (2 ≤ n ≤ 8 by construction; the clamp lets the indices below go unchecked)
        let n = self.n.clamp(2, INLINE_BREAKPOINTS);
        // clamped ends: the fractions 0 and 1 of the table's lerp, kept (signed zeros)
        if x.is_nan() || x <= self.bps[0] {
            let (a, b) = (self.values[0], self.values[1]);
            return a + (b - a) * 0.0;
        }
        if x >= self.bps[n - 1] {
            let (a, b) = (self.values[n - 2], self.values[n - 1]);
            return a + (b - a) * 1.0;
        }
        // here x < bps[n − 1] and the unused breakpoints are +∞: the scan stops
        // inside the table without counting to n
        let mut i = 0;
        while i + 2 < INLINE_BREAKPOINTS && self.bps[i + 1] < x {
            i += 1;
        }
        let f = (x - self.bps[i]) / (self.bps[i + 1] - self.bps[i]);
        let (a, b) = (self.values[i], self.values[i + 1]);
        a + (b - a) * f
    }
}

/// How a term's table is evaluated.
#[derive(Debug, Clone)]
enum Lookup {
    None,
    /// One argument, few breakpoints, stored inline.
    Inline {
        arg: usize,
        table: InlineTable,
    },
    /// One argument, stored in the [`Table`].
    OneD {
        arg: usize,
    },
    /// Two or three arguments.
    General,
}

/// Most factors a term multiplies without a loop.
const FAST_FACTORS: usize = 3;

/// A validated term: `value · Π inputs[factors] · table(inputs[args])`.
#[derive(Debug, Clone)]
pub struct Term {
    pub name: String,
    pub source: String,
    value: f64,
    factors: Vec<usize>,
    table: Option<(Table, [usize; 3])>,
    /// For a one-argument table: its value where the argument is zero (rain, say),
    /// so that the common case costs no lookup.
    table_at_zero: f64,
    /// The first [`FAST_FACTORS`] factors (padding unused), and their count.
    fast_factors: [usize; FAST_FACTORS],
    n_factors: usize,
    lookup: Lookup,
}

impl Term {
    fn new(
        name: String,
        source: String,
        value: f64,
        factors: Vec<usize>,
        table: Option<(Table, [usize; 3])>,
    ) -> Term {
        let table_at_zero = table.as_ref().map_or(0.0, |(tb, _)| tb.eval(&[0.0; 3]));
        let mut fast_factors = [0; FAST_FACTORS];
        for (k, f) in factors.iter().take(FAST_FACTORS).enumerate() {
            fast_factors[k] = (*f).min(N_AERO_INPUTS - 1);
        }
        let lookup = match &table {
            None => Lookup::None,
            Some((t, args)) if t.arity() == 1 => match InlineTable::of(t) {
                Some(inline) => Lookup::Inline {
                    arg: args[0].min(N_AERO_INPUTS - 1),
                    table: inline,
                },
                None => Lookup::OneD {
                    arg: args[0].min(N_AERO_INPUTS - 1),
                },
            },
            Some(_) => Lookup::General,
        };
        Term {
            name,
            source,
            value,
            n_factors: factors.len(),
            factors,
            table,
            table_at_zero,
            fast_factors,
            lookup,
        }
    }

    /// The constant factor.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Indices (`AeroInput as usize`) of the inputs the term multiplies by.
    pub fn factors(&self) -> &[usize] {
        &self.factors
    }

    /// The table and the inputs of its arguments, if any.
    pub fn table(&self) -> Option<&(Table, [usize; 3])> {
        self.table.as_ref()
    }

    #[inline(always)]
    fn eval(&self, inputs: &[f64; N_AERO_INPUTS]) -> f64 {
        // the same products in the same order as a loop over the factors
        let f = &self.fast_factors;
        let c = match self.n_factors {
            0 => self.value,
            1 => self.value * inputs[f[0]],
            2 => self.value * inputs[f[0]] * inputs[f[1]],
            3 => self.value * inputs[f[0]] * inputs[f[1]] * inputs[f[2]],
            _ => {
                let mut c = self.value;
                for &k in &self.factors {
                    c *= inputs[k];
                }
                c
            }
        };
        match &self.lookup {
            // `c + 0.0` is `c`, with a zero made +0 as `if c == 0.0 { 0.0 }` would
            Lookup::None => c + 0.0,
            _ if c == 0.0 => 0.0,
            Lookup::Inline { arg, table } => {
                let x = inputs[*arg];
                c * if x == 0.0 {
                    self.table_at_zero
                } else {
                    table.eval(x)
                }
            }
            Lookup::OneD { arg } => {
                let x = inputs[*arg];
                c * match &self.table {
                    Some((table, _)) if x != 0.0 => table.eval_1d(x),
                    _ => self.table_at_zero,
                }
            }
            Lookup::General => match &self.table {
                Some((table, args)) => {
                    c * table.eval(&[inputs[args[0]], inputs[args[1]], inputs[args[2]]])
                }
                None => c,
            },
        }
    }

    fn uses(&self, input: AeroInput) -> bool {
        let i = input as usize;
        self.factors.contains(&i)
            || self
                .table
                .as_ref()
                .is_some_and(|(t, a)| a[..t.arity()].contains(&i))
    }
}

/// A term that is a constant, at most one input and a short one-argument table
/// (stored inline): `value · inputs[factor] · table(inputs[arg])`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TabledTerm {
    value: f64,
    /// The input multiplied by, if any.
    factor: Option<usize>,
    arg: usize,
    table_at_zero: f64,
    table: InlineTable,
}

impl TabledTerm {
    fn of(t: &Term) -> Option<TabledTerm> {
        let Lookup::Inline { arg, table } = &t.lookup else {
            return None;
        };
        let factor = match t.factors.as_slice() {
            [] => None,
            [f] => Some((*f).min(N_AERO_INPUTS - 1)),
            _ => return None,
        };
        Some(TabledTerm {
            value: t.value,
            factor,
            arg: *arg,
            table_at_zero: t.table_at_zero,
            table: *table,
        })
    }

    /// The same value as [`Term::eval`] of the term it was made from.
    #[inline(always)]
    fn eval(&self, inputs: &[f64; N_AERO_INPUTS]) -> f64 {
        let c = match self.factor {
            None => self.value,
            Some(f) => self.value * inputs[f],
        };
        if c == 0.0 {
            return 0.0;
        }
        let x = inputs[self.arg];
        c * if x == 0.0 {
            self.table_at_zero
        } else {
            self.table.eval(x)
        }
    }
}

/// The terms of one coefficient axis, with a flat form compiled from them for
/// evaluation: the constant terms summed once, the terms that are a constant
/// times one input (most of a derivative build-up) as (constant, input) pairs
/// in one contiguous list, the terms of at most one input and a short inline
/// table (CLα, CD0, the rain increments, a control's Mach table) in another, and
/// the rest (larger tables, several factors) as terms.
/// The sum is the same as the terms' sum up to the order of the additions: the
/// linear and the tabled terms are summed in two separate sums (two chains of
/// dependent additions instead of one), each with the terms of the lift
/// coefficient (`cl`, `cl_squared`) last, so that a drag sum waits for the
/// lift only at its end.
#[derive(Debug, Clone, Default)]
pub struct AxisTerms {
    terms: Vec<Term>,
    constant: f64,
    linear: Vec<(f64, usize)>,
    tabled: Vec<TabledTerm>,
    general: Vec<Term>,
}

impl AxisTerms {
    /// Builds an axis from its terms.
    pub fn new(terms: Vec<Term>) -> AxisTerms {
        let mut axis = AxisTerms {
            terms,
            ..AxisTerms::default()
        };
        for t in &axis.terms {
            match (t.factors.as_slice(), &t.table) {
                ([], None) => axis.constant += t.value,
                ([f], None) => axis.linear.push((t.value, (*f).min(N_AERO_INPUTS - 1))),
                _ => match TabledTerm::of(t) {
                    Some(tabled) => axis.tabled.push(tabled),
                    None => axis.general.push(t.clone()),
                },
            }
        }
        // (stable sorts: the order of the others is kept)
        let of_lift = |i: usize| i == AeroInput::Cl as usize || i == AeroInput::ClSquared as usize;
        axis.linear.sort_by_key(|&(_, input)| of_lift(input));
        axis.tabled
            .sort_by_key(|t| t.factor.is_some_and(of_lift) || of_lift(t.arg));
        axis
    }

    /// The terms as validated.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// Sum of the terms.
    #[inline]
    pub fn eval(&self, inputs: &[f64; N_AERO_INPUTS]) -> f64 {
        let mut linear = self.constant;
        for &(value, input) in &self.linear {
            // (the index is an input's, below N_AERO_INPUTS by construction)
            linear += value * inputs[input];
        }
        let mut tabled = 0.0;
        for t in &self.tabled {
            tabled += t.eval(inputs);
        }
        for t in &self.general {
            tabled += t.eval(inputs);
        }
        linear + tabled
    }
}

/// The aerodynamic model: terms per axis.
#[derive(Debug, Clone)]
pub struct AeroModel {
    pub axes: [AxisTerms; 6],
    /// Maximum deflections used to normalise flap, spoiler and airbrake inputs, rad.
    pub flap_max_rad: f64,
    pub spoiler_max_rad: f64,
    pub airbrake_max_rad: f64,
    /// Whether any force term depends on dα/dt (then forces are evaluated twice).
    pub forces_use_alpha_dot: bool,
}

/// Coefficients of one evaluation: [CL, CD, CY, Cl, Cm, Cn].
pub type Coefficients = [f64; 6];

impl AeroModel {
    pub fn from_def(
        def: &AeroDef,
        controls: &ControlLimits,
    ) -> Result<AeroModel, (String, String)> {
        let lists = [
            ("lift", &def.lift),
            ("drag", &def.drag),
            ("side", &def.side),
            ("roll", &def.roll),
            ("pitch", &def.pitch),
            ("yaw", &def.yaw),
        ];
        let mut axes: [Vec<Term>; 6] = Default::default();
        for (axis, (label, terms)) in lists.iter().enumerate() {
            for (k, t) in terms.iter().enumerate() {
                let key = format!("aerodynamics.{label}[{k}]");
                let input = |name: &str, what: &str| -> Result<usize, (String, String)> {
                    let inp = AeroInput::from_name(name).ok_or_else(|| {
                        (
                            format!("{key}.{what}"),
                            format!(
                                "unknown aerodynamic input '{name}' in term '{}' (expected one of: {})",
                                t.name,
                                AeroInput::ALL.iter().map(|a| a.name()).collect::<Vec<_>>().join(", ")
                            ),
                        )
                    })?;
                    if matches!(inp, AeroInput::Cl | AeroInput::ClSquared) && *label == "lift" {
                        return Err((
                            format!("{key}.{what}"),
                            format!(
                                "lift term '{}' cannot depend on the lift coefficient itself",
                                t.name
                            ),
                        ));
                    }
                    Ok(inp as usize)
                };
                let factors = t
                    .factors
                    .iter()
                    .map(|f| input(f, "factors"))
                    .collect::<Result<Vec<_>, _>>()?;
                let table = match &t.table {
                    None => None,
                    Some(td) => {
                        let mut args = [0usize; 3];
                        for (j, a) in td.args.iter().enumerate().take(3) {
                            args[j] = input(a, "table.args")?;
                        }
                        Some((build_table(&format!("{key}.table"), td)?, args))
                    }
                };
                if !t.value.is_finite() {
                    return Err((format!("{key}.value"), "value must be finite".into()));
                }
                if t.value == 0.0 {
                    // a zero term contributes nothing: validated above, not evaluated
                    continue;
                }
                axes[axis].push(Term::new(
                    t.name.clone(),
                    t.source.clone(),
                    t.value,
                    factors,
                    table,
                ));
            }
        }
        let forces_use_alpha_dot = axes[..3]
            .iter()
            .flatten()
            .any(|t| t.uses(AeroInput::AlphaDotHat));
        let axes = axes.map(AxisTerms::new);
        Ok(AeroModel {
            axes,
            flap_max_rad: controls.flap.max.max(f64::EPSILON),
            spoiler_max_rad: controls.spoiler.max.max(f64::EPSILON),
            airbrake_max_rad: controls.airbrake.max.max(f64::EPSILON),
            forces_use_alpha_dot,
        })
    }

    /// Sum of one axis's terms.
    #[inline]
    pub fn axis(&self, axis: Axis, inputs: &[f64; N_AERO_INPUTS]) -> f64 {
        self.axes[axis as usize].eval(inputs)
    }

    /// CL, CD, CY; sets `cl` and `cl_squared` in `inputs` after the lift terms.
    #[inline]
    pub fn forces(&self, inputs: &mut [f64; N_AERO_INPUTS]) -> [f64; 3] {
        let cl = self.axis(Axis::Lift, inputs);
        inputs[AeroInput::Cl as usize] = cl;
        inputs[AeroInput::ClSquared as usize] = cl * cl;
        [
            cl,
            self.axis(Axis::Drag, inputs),
            self.axis(Axis::Side, inputs),
        ]
    }

    /// Cl, Cm, Cn about the aerodynamic reference point.
    #[inline]
    pub fn moments(&self, inputs: &[f64; N_AERO_INPUTS]) -> [f64; 3] {
        [
            self.axis(Axis::Roll, inputs),
            self.axis(Axis::Pitch, inputs),
            self.axis(Axis::Yaw, inputs),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline table's scan (to a constant bound over its +∞ padding) against
    /// [`Table::eval_1d`] of the same breakpoints (itself checked against a plain
    /// scan in `table.rs`): bit for bit, from 2 to 8 breakpoints, between, at and
    /// beyond them.
    #[test]
    fn inline_tables_interpolate_as_the_table_does() {
        for n in 2..=INLINE_BREAKPOINTS {
            let bps: Vec<f64> = (0..n).map(|k| (k * k) as f64 * 0.3 - 1.0).collect();
            let values: Vec<f64> = (0..n).map(|k| ((k * 7) % 5) as f64 - 2.5).collect();
            let table = Table::new_1d(bps.clone(), values).unwrap();
            let inline = InlineTable::of(&table).unwrap();
            let (lo, hi) = (bps[0] - 1.0, bps[n - 1] + 1.0);
            let xs = (0..=500)
                .map(|k| lo + (hi - lo) * f64::from(k) / 500.0)
                .chain(bps.iter().copied());
            for x in xs {
                assert_eq!(
                    inline.eval(x).to_bits(),
                    table.eval_1d(x).to_bits(),
                    "n = {n}, x = {x}"
                );
            }
        }
    }

    /// The compiled form of each axis (constants summed, linear pairs, inline
    /// tabled terms, the rest) against the definition: the plain sum of the
    /// commuter's terms, each evaluated on its own, on inputs spread over and
    /// beyond the tables' breakpoints, with zeros (the rain and control fast
    /// paths) mixed in. Only the order of the additions differs: 1e-12.
    #[test]
    fn compiled_axes_sum_the_terms() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/aircraft/commuter.toml");
        let ac = crate::aircraft::Aircraft::load(&path).unwrap();
        let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut tabled = 0;
        for axis in &ac.aero.axes {
            tabled += axis.tabled.len();
        }
        assert!(tabled >= 8, "{tabled} inline tabled terms");
        for _ in 0..2000 {
            let mut inputs = [0.0; N_AERO_INPUTS];
            for v in inputs.iter_mut() {
                let r = next();
                *v = if r < 0.2 { 0.0 } else { (next() - 0.5) * 4.0 };
            }
            for axis in &ac.aero.axes {
                let by_terms: f64 = axis.terms().iter().map(|t| t.eval(&inputs)).sum();
                let compiled = axis.eval(&inputs);
                assert!(
                    (compiled - by_terms).abs() <= 1e-12 * (1.0 + by_terms.abs()),
                    "{compiled} vs {by_terms}"
                );
            }
        }
    }
}
