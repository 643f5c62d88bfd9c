//! The forest file: a set of situational trees 𝔗 = S·Γ (seed 000, formula
//! (4), Tables 11 and 13), each naming its baseline case S, its hypothesis Γ,
//! its factors with their sweeps, growth rules and safety windows.
//!
//! ```toml
//! constraints = "constraints.toml"     # fuzzy constraints (seed 000 Table 12)
//! categories = "categories.toml"       # category thresholds (Table 1)
//!
//! [[trees]]
//! id = "T1"
//! name = "S1·Γ1: normal takeoff, errors in commanded flight-path and bank angles"
//! case = "s1-normal-takeoff/case.toml"
//! hypothesis = "theta_g x gamma_g"
//! branches = 225                        # optional check: N(F) of Table 13
//! constraints = "constraints-t1.toml"   # optional: this tree's constraints (default: the forest's)
//! windows = [{ rows = "theta_g", columns = "gamma_g" }]
//! rules = ["theta_g >= 15 deg and gamma_g <= -36 deg"]   # optional growth rules
//! [[trees.factors]]
//! id = "theta_g"
//! element = "O2"                        # Table 9: scenario element …
//! attribute = "goal"                    # … and attribute
//! variable = "gamma"                    # which elementary observer
//! sweep = ["2 deg", "16 deg", "1 deg"]  # x_min, x_max, Δx (or one value)
//! [[trees.settings]]                    # optional: a fixed change for the whole tree
//! element = "W2"                        # a W process …
//! attribute = "breakpoints"             # … its profile's argument nodes (values kept),
//! values = ["0 s", "10 s", "12 s", "16 s", "24 s", "32 s", "38 s", "43 s", "50 s", "80 s"]
//! ```
//!
//! Settings let trees on one scenario differ where Table 8 gives each tree its
//! own wind profile timing (trees 5–8); they apply before the factors.
//!
//! Loading checks everything that needs no scenario (formula, sweeps, rules,
//! windows, branch counts) with the file and line of the offending key;
//! [`TreePlan::bind`] then checks elements and attributes against the
//! loaded case, again with the line of the factor in the forest file.

use super::factor::{Sweep, Target, apply_setting};
use super::hypothesis::{Formula, Hypothesis, Rule};
use crate::files::{self, FileError};
use crate::safety::{OthersMode, WindowSpec};
use crate::scenario::Case;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ForestFile {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: String,
    constraints: String,
    #[serde(default)]
    categories: Option<String>,
    /// Integration method of every tree's branches (a tree may set its own);
    /// default: the case's.
    #[serde(default)]
    integrator: Option<crate::dynamics::Integrator>,
    trees: Vec<TreeDef>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TreeDef {
    id: Spanned<String>,
    #[serde(default)]
    name: String,
    case: String,
    hypothesis: Spanned<String>,
    #[serde(default)]
    branches: Option<Spanned<usize>>,
    #[serde(default)]
    duration_s: Option<f64>,
    /// Integration method of this tree's branches (else the forest's, else the case's).
    #[serde(default)]
    integrator: Option<crate::dynamics::Integrator>,
    /// This tree's fuzzy constraints, instead of the forest's (relative to the forest file).
    #[serde(default)]
    constraints: Option<String>,
    #[serde(default)]
    rules: Vec<Spanned<String>>,
    #[serde(default)]
    windows: Vec<WindowDef>,
    /// Fixed changes to the case, the same in every branch (before the factors).
    #[serde(default)]
    settings: Vec<SettingDef>,
    factors: Vec<FactorDef>,
}

/// A fixed change a tree makes to its case, e.g. its own timing of a wind
/// profile's nodes (seed 000 Table 8 gives trees 5-8 each their own).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SettingDef {
    element: Spanned<String>,
    attribute: Spanned<String>,
    /// Values with their units, e.g. ["0 s", "10 s", ...].
    values: Spanned<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FactorDef {
    id: Spanned<String>,
    /// The seed's symbol, e.g. "Φ1 θ_G".
    #[serde(default)]
    symbol: String,
    element: Spanned<String>,
    attribute: Spanned<String>,
    #[serde(default)]
    variable: Option<String>,
    #[serde(default)]
    term: Option<[usize; 2]>,
    sweep: Spanned<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WindowDef {
    rows: Spanned<String>,
    columns: Spanned<String>,
    #[serde(default)]
    others: OthersMode,
}

/// One factor of a tree, before binding to a case.
#[derive(Debug, Clone, PartialEq)]
pub struct FactorPlan {
    pub id: String,
    pub symbol: String,
    pub element: String,
    pub attribute: String,
    pub variable: Option<String>,
    pub term: Option<(usize, usize)>,
    pub sweep: Sweep,
    /// Byte span of `element` in the forest file (for binding errors).
    element_span: Range<usize>,
    attribute_span: Range<usize>,
}

/// A fixed setting of a tree, parsed, before binding to a case.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingPlan {
    pub element: String,
    pub attribute: String,
    pub values_si: Vec<f64>,
    pub dimension: crate::units::Dimension,
    element_span: Range<usize>,
    attribute_span: Range<usize>,
}

/// One tree as planned: its factors (in hypothesis order) and branches.
#[derive(Debug, Clone)]
pub struct TreePlan {
    pub id: String,
    pub name: String,
    /// The baseline case file, resolved against the forest file's folder.
    pub case_path: PathBuf,
    pub hypothesis_text: String,
    pub hypothesis: Hypothesis,
    /// Factors in the order of [`Hypothesis::factors`].
    pub factors: Vec<FactorPlan>,
    /// Fixed changes to the case, applied before the factors.
    pub settings: Vec<SettingPlan>,
    pub rules: Vec<String>,
    pub windows: Vec<WindowSpec>,
    pub duration_s: Option<f64>,
    /// The branches' integration method, if the forest or the tree sets one.
    pub integrator: Option<crate::dynamics::Integrator>,
    /// The tree's own constraint file, if it has one (else the forest's).
    pub constraints_path: Option<PathBuf>,
    /// The forest file (for errors) and its text.
    forest_path: PathBuf,
    forest_source: std::sync::Arc<str>,
}

/// One branch: its 1-based id in the tree and the factor values (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    pub id: usize,
    pub values_si: Vec<f64>,
}

impl TreePlan {
    /// The branches in their fixed order, ids 1…N(F).
    pub fn branches(&self) -> Vec<Branch> {
        self.hypothesis
            .combinations
            .iter()
            .enumerate()
            .map(|(i, c)| Branch {
                id: i + 1,
                values_si: c
                    .iter()
                    .zip(&self.factors)
                    .map(|(&v, f)| f.sweep.values_si[v])
                    .collect(),
            })
            .collect()
    }

    /// N(F).
    pub fn branch_count(&self) -> usize {
        self.hypothesis.combinations.len()
    }

    /// A text that identifies the tree's definition (to refuse resuming a
    /// store grown from a different definition).
    pub fn definition(&self) -> String {
        let factors: Vec<String> = self
            .factors
            .iter()
            .map(|f| {
                format!(
                    "{}={}.{}[{}]{:?}{:?}",
                    f.id,
                    f.element,
                    f.attribute,
                    f.variable.as_deref().unwrap_or(""),
                    f.term,
                    f.sweep.values_si
                )
            })
            .collect();
        let mut definition = format!(
            "{} | {} | {} | rules {:?} | duration {:?}",
            self.case_path.display(),
            self.hypothesis_text,
            factors.join("; "),
            self.rules,
            self.duration_s
        );
        if let Some(i) = self.integrator {
            let _ = write!(definition, " | integrator {}", i.name());
        }
        for st in &self.settings {
            let _ = write!(
                definition,
                " | set {}.{} {:?}",
                st.element, st.attribute, st.values_si
            );
        }
        definition
    }

    fn error(&self, span: &Range<usize>, message: String) -> FileError {
        let (line, column) = files::line_col(&self.forest_source, span.start);
        FileError {
            path: self.forest_path.clone(),
            line: Some(line),
            column: Some(column),
            key: None,
            message,
        }
    }

    /// Binds every factor to `case`: element and attribute must exist and
    /// the sweep's unit must fit. Errors carry the forest file and line.
    pub fn bind(&self, case: &Case) -> Result<Vec<Target>, FileError> {
        self.factors
            .iter()
            .map(|f| {
                Target::resolve(
                    case,
                    &f.element,
                    &f.attribute,
                    f.variable.as_deref(),
                    f.term,
                    f.sweep.dimension,
                )
                .map_err(|m| {
                    let span = if m.contains("unknown element") {
                        &f.element_span
                    } else {
                        &f.attribute_span
                    };
                    self.error(span, format!("tree {}, factor {}: {m}", self.id, f.id))
                })
            })
            .collect()
    }
}

impl TreePlan {
    /// Applies the tree's fixed settings to `case` (its baseline). Errors carry
    /// the forest file and line.
    pub fn apply_settings(&self, case: &mut Case) -> Result<(), FileError> {
        for st in &self.settings {
            apply_setting(
                case,
                &st.element,
                &st.attribute,
                &st.values_si,
                st.dimension,
            )
            .map_err(|m| {
                let span = if m.contains("unknown element") {
                    &st.element_span
                } else {
                    &st.attribute_span
                };
                self.error(
                    span,
                    format!(
                        "tree {}, setting {}.{}: {m}",
                        self.id, st.element, st.attribute
                    ),
                )
            })?;
        }
        Ok(())
    }
}

/// A loaded forest file.
#[derive(Debug, Clone)]
pub struct Forest {
    pub path: PathBuf,
    pub name: String,
    pub description: String,
    pub constraints_path: PathBuf,
    pub categories_path: Option<PathBuf>,
    pub trees: Vec<TreePlan>,
}

fn at(path: &Path, source: &str, span: Range<usize>, message: String) -> FileError {
    let (line, column) = files::line_col(source, span.start);
    FileError {
        path: path.to_path_buf(),
        line: Some(line),
        column: Some(column),
        key: None,
        message,
    }
}

impl Forest {
    /// Loads and checks a forest file.
    pub fn load(path: &Path) -> Result<Forest, FileError> {
        let source = files::read_text(path)?;
        Forest::parse(path, &source)
    }

    /// Parses forest-file text (`path` names it in errors and resolves
    /// relative paths).
    pub fn parse(path: &Path, source: &str) -> Result<Forest, FileError> {
        let file: ForestFile = files::parse_toml(path, source)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let shared: std::sync::Arc<str> = source.into();
        let mut trees: Vec<TreePlan> = Vec::with_capacity(file.trees.len());
        if file.trees.is_empty() {
            return Err(FileError::whole(
                path,
                "a forest needs at least one [[trees]]",
            ));
        }
        for t in file.trees {
            let id = t.id.get_ref().clone();
            if trees.iter().any(|o| o.id == id) {
                return Err(at(
                    path,
                    source,
                    t.id.span(),
                    format!("tree '{id}' is defined twice"),
                ));
            }
            let mut plans: BTreeMap<String, FactorPlan> = BTreeMap::new();
            for f in t.factors {
                let fid = f.id.get_ref().clone();
                if plans.contains_key(&fid) {
                    return Err(at(
                        path,
                        source,
                        f.id.span(),
                        format!("tree {id}: factor '{fid}' is defined twice"),
                    ));
                }
                let sweep = Sweep::parse(f.sweep.get_ref()).map_err(|m| {
                    at(
                        path,
                        source,
                        f.sweep.span(),
                        format!("tree {id}, factor {fid}: {m}"),
                    )
                })?;
                plans.insert(
                    fid.clone(),
                    FactorPlan {
                        id: fid,
                        symbol: f.symbol,
                        element: f.element.get_ref().clone(),
                        attribute: f.attribute.get_ref().clone(),
                        variable: f.variable,
                        term: f.term.map(|[i, j]| (i, j)),
                        sweep,
                        element_span: f.element.span(),
                        attribute_span: f.attribute.span(),
                    },
                );
            }
            let hyp_span = t.hypothesis.span();
            let formula_err = |e: super::hypothesis::FormulaError| {
                // the span includes the opening quote
                let offset = hyp_span.start + 1 + e.offset;
                at(
                    path,
                    source,
                    offset..offset,
                    format!("tree {id}: hypothesis: {}", e.message),
                )
            };
            let formula = Formula::parse(t.hypothesis.get_ref()).map_err(formula_err)?;
            let ids: Vec<String> = formula.factors().into_iter().map(|(i, _)| i).collect();
            if let Some((unused, p)) = plans.iter().find(|(k, _)| !ids.contains(k)) {
                return Err(at(
                    path,
                    source,
                    p.element_span.clone(),
                    format!("tree {id}: factor '{unused}' is not in the hypothesis"),
                ));
            }
            let mut rules = Vec::new();
            for r in &t.rules {
                rules.push(Rule::parse(r.get_ref(), &ids).map_err(|m| {
                    at(
                        path,
                        source,
                        r.span(),
                        format!("tree {id}: growth rule: {m}"),
                    )
                })?);
            }
            let values: BTreeMap<String, Vec<f64>> = plans
                .iter()
                .map(|(k, p)| (k.clone(), p.sweep.values_si.clone()))
                .collect();
            let hypothesis = Hypothesis::build(formula, &values, &rules).map_err(formula_err)?;
            let factors: Vec<FactorPlan> = hypothesis
                .factors
                .iter()
                .filter_map(|k| plans.get(k).cloned())
                .collect();
            if let Some(expected) = &t.branches
                && *expected.get_ref() != hypothesis.combinations.len()
            {
                return Err(at(
                    path,
                    source,
                    expected.span(),
                    format!(
                        "tree {id}: the hypothesis gives {} branches, the file expects {}",
                        hypothesis.combinations.len(),
                        expected.get_ref()
                    ),
                ));
            }
            let mut windows = Vec::new();
            for w in &t.windows {
                for name in [&w.rows, &w.columns] {
                    let varied = factors
                        .iter()
                        .find(|f| f.id == *name.get_ref())
                        .map(|f| f.sweep.len() > 1);
                    match varied {
                        Some(true) => {}
                        Some(false) => {
                            return Err(at(
                                path,
                                source,
                                name.span(),
                                format!(
                                    "tree {id}: window on '{}', which has one value (the tree does not vary it)",
                                    name.get_ref()
                                ),
                            ));
                        }
                        None => {
                            return Err(at(
                                path,
                                source,
                                name.span(),
                                format!(
                                    "tree {id}: window on '{}', which the tree does not vary (factors: {})",
                                    name.get_ref(),
                                    ids.join(", ")
                                ),
                            ));
                        }
                    }
                }
                if w.rows.get_ref() == w.columns.get_ref() {
                    return Err(at(
                        path,
                        source,
                        w.columns.span(),
                        format!("tree {id}: a window needs two different factors"),
                    ));
                }
                windows.push(WindowSpec {
                    rows: w.rows.get_ref().clone(),
                    columns: w.columns.get_ref().clone(),
                    others: w.others,
                });
            }
            if let Some(d) = t.duration_s
                && !(d.is_finite() && d > 0.0)
            {
                return Err(at(
                    path,
                    source,
                    t.id.span(),
                    format!("tree {id}: duration_s must be positive"),
                ));
            }
            let mut settings = Vec::new();
            for st in &t.settings {
                let values = st.values.get_ref();
                let parsed: Vec<(f64, crate::units::Unit)> = values
                    .iter()
                    .map(|v| crate::units::parse_quantity(v).map_err(|e| format!("'{v}': {e}")))
                    .collect::<Result<_, _>>()
                    .map_err(|m| at(path, source, st.values.span(), format!("tree {id}: {m}")))?;
                let Some((_, unit)) = parsed.first() else {
                    return Err(at(
                        path,
                        source,
                        st.values.span(),
                        format!("tree {id}: a setting needs values, each with its unit"),
                    ));
                };
                if parsed
                    .iter()
                    .any(|(x, u)| u.dimension != unit.dimension || !x.is_finite())
                {
                    return Err(at(
                        path,
                        source,
                        st.values.span(),
                        format!(
                            "tree {id}: a setting's values must be finite and of one dimension (found {})",
                            values.join(", ")
                        ),
                    ));
                }
                settings.push(SettingPlan {
                    element: st.element.get_ref().clone(),
                    attribute: st.attribute.get_ref().clone(),
                    values_si: parsed.iter().map(|(x, _)| *x).collect(),
                    dimension: unit.dimension,
                    element_span: st.element.span(),
                    attribute_span: st.attribute.span(),
                });
            }
            trees.push(TreePlan {
                id,
                name: t.name,
                case_path: dir.join(&t.case),
                hypothesis_text: t.hypothesis.get_ref().clone(),
                hypothesis,
                factors,
                settings,
                rules: t.rules.iter().map(|r| r.get_ref().clone()).collect(),
                windows,
                duration_s: t.duration_s,
                integrator: t.integrator.or(file.integrator),
                constraints_path: t.constraints.as_ref().map(|c| dir.join(c)),
                forest_path: path.to_path_buf(),
                forest_source: shared.clone(),
            });
        }
        Ok(Forest {
            path: path.to_path_buf(),
            name: file.name.unwrap_or_else(|| {
                path.file_stem()
                    .map_or("forest".into(), |s| s.to_string_lossy().into_owned())
            }),
            description: file.description,
            constraints_path: dir.join(file.constraints),
            categories_path: file.categories.map(|c| dir.join(c)),
            trees,
        })
    }
}
