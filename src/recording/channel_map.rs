//! Recorder definitions as data: the channel map.
//!
//! A channel map (a TOML file in `recorders/`) says, for one recorder, which
//! source field becomes which model variable ([`crate::vars::Var`]), in which
//! unit, with which scale, offset and sign, and how discrete strings
//! (`AIR`/`GROUND`, `DOWN`/`UP`) become numbers. It also carries the
//! format-specific reading options (`[csv]`, `[mcap]`, `[arinc717]`). One map
//! may serve several formats of the same recorder: a channel names its CSV
//! column / ARINC parameter in `source` and its MCAP topic and field path in
//! `topic` and `field`.
//!
//! The value pipeline is `si = unit.to_si(sign * (raw * scale + offset))`,
//! where `raw` is the number in the file (or the state table's value for a
//! discrete label). A channel with no `var` is imported under `name` with its
//! source unit (SI inside where the dimension is known).
//!
//! ```toml
//! [recorder]
//! name = "L410 FDR"
//! [csv]
//! time_column = "TIME"
//! units_row = 2
//! [[channel]]
//! source = "AIR/GROUND"
//! topic = "/fdr/configuration"
//! field = "air_ground"
//! var = "on_ground"
//! unit = "1"
//! states = { AIR = 0, GROUND = 1 }
//! ```

use super::recording::Interpolation;
use super::{ImportError, Position};
use crate::units::{self, Unit};
use crate::vars::Var;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn one() -> f64 {
    1.0
}

/// A recorder definition: the whole map file.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderMap {
    pub recorder: RecorderInfo,
    #[serde(default)]
    pub csv: Option<CsvOptions>,
    #[serde(default)]
    pub mcap: Option<McapOptions>,
    #[serde(default)]
    pub arinc717: Option<Arinc717Options>,
    #[serde(default, rename = "channel")]
    pub channels: Vec<ChannelSpec>,
    /// The file this map was loaded from (relative paths resolve against its folder).
    #[serde(skip)]
    pub path: PathBuf,
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecorderInfo {
    pub name: String,
    #[serde(default)]
    pub description: Option<String>,
}

/// How time is written in a CSV file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeFormat {
    /// A number in `time_unit` (default s).
    Seconds,
    /// `HH:MM:SS` or `HH:MM:SS.sss` (a wrap past midnight adds a day).
    Hms,
    /// A frame counter: `t = counter / counter_rate_hz`; with a
    /// `subframe_column`, `t = (frame * subframes_per_frame + subframe - subframe_base) / counter_rate_hz`.
    Counter,
}

/// What to do with a row whose time is not after the previous row's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeOrder {
    /// Stop with an error naming the row.
    Reject,
    /// Keep the row; sort each channel by time at the end (one warning).
    Sort,
    /// Skip the row with a warning.
    Drop,
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvOptions {
    /// `","`, `";"`, `"\t"` (or `"tab"`); omitted: detected from the header line.
    #[serde(default)]
    pub delimiter: Option<String>,
    /// 1-based row holding the column names.
    #[serde(default = "default_names_row")]
    pub names_row: u64,
    /// 1-based row holding the units, if any.
    #[serde(default)]
    pub units_row: Option<u64>,
    pub time_column: String,
    #[serde(default = "default_time_format")]
    pub time_format: TimeFormat,
    /// Unit of a `seconds` time column (s, ms, min, h).
    #[serde(default = "default_time_unit")]
    pub time_unit: String,
    #[serde(default)]
    pub counter_rate_hz: Option<f64>,
    #[serde(default)]
    pub subframe_column: Option<String>,
    #[serde(default)]
    pub subframes_per_frame: Option<u32>,
    /// Number of the first subframe (1 for 1-based counters).
    #[serde(default)]
    pub subframe_base: Option<u32>,
    #[serde(default = "default_time_order")]
    pub time_order: TimeOrder,
    /// Cells that mean "no value" besides the empty cell (e.g. "NCD", "-").
    #[serde(default)]
    pub missing: Vec<String>,
}

fn default_names_row() -> u64 {
    1
}
fn default_time_format() -> TimeFormat {
    TimeFormat::Seconds
}
fn default_time_unit() -> String {
    "s".to_string()
}
fn default_time_order() -> TimeOrder {
    TimeOrder::Reject
}

/// Which time an MCAP sample gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum McapTime {
    LogTime,
    PublishTime,
    /// The message's own stamp field (`stamp_field`, default `header.stamp`).
    HeaderStamp,
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McapOptions {
    #[serde(default = "default_mcap_time")]
    pub time: McapTime,
    /// Field path of the stamp for `time = "header_stamp"` (a
    /// `builtin_interfaces/Time`, or `{sec, nanosec}` in JSON).
    #[serde(default)]
    pub stamp_field: Option<String>,
    /// Seconds subtracted from every time (e.g. a wall-clock epoch), default 0.
    #[serde(default)]
    pub time_offset_s: f64,
}

fn default_mcap_time() -> McapTime {
    McapTime::LogTime
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arinc717Options {
    /// The frame layout file, relative to this map.
    pub layout: PathBuf,
    /// `packed12` (a 12-bit bitstream) or `aligned16` (one word per 16-bit
    /// little-endian unit, low 12 bits); omitted: detected.
    #[serde(default)]
    pub word_format: Option<String>,
    /// Time of the first frame's subframe 1, s (raw frames carry no time base).
    #[serde(default)]
    pub start_time_s: f64,
}

/// One channel of the map.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// CSV column name or ARINC 717 parameter name.
    #[serde(default)]
    pub source: Option<String>,
    /// MCAP topic.
    #[serde(default)]
    pub topic: Option<String>,
    /// MCAP field path inside the message: `a.b.c`, `a[2].b`.
    #[serde(default)]
    pub field: Option<String>,
    /// The model variable, if any.
    #[serde(default)]
    pub var: Option<Var>,
    /// Output name; defaults to the variable's name, else a snake_case form of the source.
    #[serde(default)]
    pub name: Option<String>,
    /// The unit of the value after scale/offset/sign ("1" for discretes).
    pub unit: String,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
    /// +1 or -1: flips the source's sign convention to the model's.
    #[serde(default = "one")]
    pub sign: f64,
    /// Default: `hold` for discretes (with `states`), `linear` otherwise.
    #[serde(default)]
    pub interpolation: Option<Interpolation>,
    /// Discrete-state table: label in the file → value (in `unit`).
    #[serde(default)]
    pub states: Option<BTreeMap<String, f64>>,
    /// Resolution of the source, in `unit` (used by checks and the exporter).
    #[serde(default)]
    pub resolution: Option<f64>,
    /// Free text: sign or frame convention of the source, for people.
    #[serde(default)]
    pub note: Option<String>,
}

/// A channel spec checked against the vocabulary and the units.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedChannel {
    pub name: String,
    pub spec: ChannelSpec,
    /// Unit of the value after scale/offset/sign.
    pub source_unit: Unit,
    /// Unit the channel is shown in (the variable's, else the source unit).
    pub display_unit: Unit,
    pub interpolation: Interpolation,
}

impl ResolvedChannel {
    /// A number from the file → SI.
    pub fn to_si(&self, raw: f64) -> f64 {
        self.source_unit
            .to_si(self.spec.sign * (raw * self.spec.scale + self.spec.offset))
    }

    /// SI → the number the file would hold (inverse of [`to_si`](Self::to_si)).
    pub fn from_si(&self, si: f64) -> f64 {
        (self.source_unit.from_si(si) / self.spec.sign - self.spec.offset) / self.spec.scale
    }

    /// A discrete label → SI, if the map knows the label.
    pub fn state_si(&self, label: &str) -> Option<f64> {
        let states = self.spec.states.as_ref()?;
        let v = states
            .get(label)
            .or_else(|| {
                states
                    .iter()
                    .find(|(k, _)| k.eq_ignore_ascii_case(label))
                    .map(|(_, v)| v)
            })
            .copied()?;
        Some(self.source_unit.to_si(v))
    }

    pub fn is_discrete(&self) -> bool {
        self.spec.states.is_some()
    }

    /// Builds the empty output channel.
    pub fn new_channel(&self) -> super::Channel {
        let source = match (&self.spec.source, &self.spec.topic, &self.spec.field) {
            (_, Some(t), Some(f)) if self.spec.source.is_none() => format!("{t}.{f}"),
            (Some(s), _, _) => s.clone(),
            _ => self.name.clone(),
        };
        let mut c = super::Channel::new(&self.name, &source, self.spec.var, self.display_unit);
        c.interpolation = self.interpolation;
        if let Some(states) = &self.spec.states {
            let mut st: Vec<(String, f64)> = states
                .iter()
                .map(|(k, v)| {
                    (
                        k.clone(),
                        self.display_unit.from_si(self.source_unit.to_si(*v)),
                    )
                })
                .collect();
            st.sort_by(|a, b| a.1.total_cmp(&b.1));
            c.states = st;
        }
        c.resolution_si = self.spec.resolution.map(|r| {
            (self.source_unit.to_si(r * self.spec.scale) - self.source_unit.to_si(0.0)).abs()
        });
        c
    }
}

/// A snake_case name from a source label: "TORQUE ENGINE 1" → "torque_engine_1".
pub fn snake_name(source: &str) -> String {
    let mut out = String::new();
    let mut pending = false;
    for ch in source.chars() {
        if ch.is_ascii_alphanumeric() {
            if pending && !out.is_empty() {
                out.push('_');
            }
            pending = false;
            out.push(ch.to_ascii_lowercase());
        } else {
            pending = true;
        }
    }
    if out.is_empty() {
        "channel".into()
    } else {
        out
    }
}

impl RecorderMap {
    /// Loads and validates a map file.
    pub fn load(path: &Path) -> Result<RecorderMap, ImportError> {
        let text = std::fs::read_to_string(path).map_err(|source| ImportError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses and validates map text; `path` is used for messages and relative paths.
    pub fn parse(text: &str, path: &Path) -> Result<RecorderMap, ImportError> {
        let mut map: RecorderMap = parse_definition(text, path)?;
        map.path = path.to_path_buf();
        map.resolve()?;
        Ok(map)
    }

    fn err(&self, message: String) -> ImportError {
        ImportError::Map {
            file: self.path.clone(),
            at: Position::File,
            message,
        }
    }

    /// Checks every channel and returns them resolved (names unique, units
    /// known and of the variable's dimension, sign ±1, scale non-zero).
    pub fn resolve(&self) -> Result<Vec<ResolvedChannel>, ImportError> {
        let mut out: Vec<ResolvedChannel> = Vec::with_capacity(self.channels.len());
        for (i, spec) in self.channels.iter().enumerate() {
            let label = spec
                .source
                .clone()
                .or_else(|| match (&spec.topic, &spec.field) {
                    (Some(t), Some(f)) => Some(format!("{t}.{f}")),
                    _ => None,
                })
                .ok_or_else(|| {
                    self.err(format!(
                        "channel #{}: needs `source` (CSV column / ARINC parameter) or `topic` and `field` (MCAP)",
                        i + 1
                    ))
                })?;
            let source_unit =
                units::unit(&spec.unit).map_err(|e| self.err(format!("channel '{label}': {e}")))?;
            let display_unit = match spec.var {
                Some(v) => {
                    let vu = v.unit();
                    if vu.dimension != source_unit.dimension {
                        return Err(self.err(format!(
                            "channel '{label}': unit '{}' is a {}, but variable '{}' is a {} (in {})",
                            spec.unit, source_unit.dimension, v, vu.dimension, vu.symbol
                        )));
                    }
                    vu
                }
                None => source_unit,
            };
            if spec.sign != 1.0 && spec.sign != -1.0 {
                return Err(self.err(format!(
                    "channel '{label}': sign must be 1 or -1, found {}",
                    spec.sign
                )));
            }
            if !(spec.scale.is_finite() && spec.scale != 0.0 && spec.offset.is_finite()) {
                return Err(self.err(format!(
                    "channel '{label}': scale must be finite and non-zero and offset finite"
                )));
            }
            if spec.topic.is_some() != spec.field.is_some() {
                return Err(self.err(format!(
                    "channel '{label}': `topic` and `field` go together"
                )));
            }
            let name = spec
                .name
                .clone()
                .or_else(|| spec.var.map(|v| v.name().to_string()))
                .unwrap_or_else(|| snake_name(&label));
            if out.iter().any(|c| c.name == name) {
                return Err(self.err(format!(
                    "channel '{label}': the name '{name}' is used twice (give one a `name`)"
                )));
            }
            let interpolation = spec.interpolation.unwrap_or(if spec.states.is_some() {
                Interpolation::Hold
            } else {
                Interpolation::Linear
            });
            out.push(ResolvedChannel {
                name,
                spec: spec.clone(),
                source_unit,
                display_unit,
                interpolation,
            });
        }
        Ok(out)
    }

    /// The folder relative paths in this map resolve against.
    pub fn dir(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    }
}

/// Parses a recorder definition (map or frame layout), with serde's error at its line and column.
pub(crate) fn parse_definition<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, ImportError> {
    toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                let (line, column) = crate::files::line_col(text, s.start);
                Position::Row {
                    row: line as u64,
                    column: Some(column),
                    name: None,
                }
            })
            .unwrap_or(Position::File);
        ImportError::Map {
            file: path.to_path_buf(),
            at,
            message: e.message().to_string(),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_and_wrong_dimensions_are_errors_with_a_place() {
        let bad =
            "[recorder]\nname = \"x\"\n[[channel]]\nsource = \"A\"\nunit = \"ft\"\nsclae = 2\n";
        let e = RecorderMap::parse(bad, Path::new("m.toml")).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("m.toml") && s.contains("sclae") && s.contains("row 6"),
            "{s}"
        );
        let bad =
            "[recorder]\nname = \"x\"\n[[channel]]\nsource = \"A\"\nunit = \"ft\"\nvar = \"cas\"\n";
        let s = RecorderMap::parse(bad, Path::new("m.toml"))
            .unwrap_err()
            .to_string();
        assert!(s.contains("velocity") && s.contains("'A'"), "{s}");
    }

    #[test]
    fn pipeline_and_inverse() {
        let text = "[recorder]\nname = \"x\"\n[[channel]]\nsource = \"RUD\"\nunit = \"deg\"\nvar = \"rudder\"\nsign = -1\nscale = 0.5\noffset = 1\n";
        let m = RecorderMap::parse(text, Path::new("m.toml")).unwrap();
        let r = &m.resolve().unwrap()[0];
        let si = r.to_si(4.0);
        assert!((si - (-3.0f64).to_radians()).abs() < 1e-15);
        assert!((r.from_si(si) - 4.0).abs() < 1e-12);
        assert_eq!(r.name, "rudder");
        assert_eq!(snake_name("TORQUE ENGINE 1"), "torque_engine_1");
        assert_eq!(snake_name("AIR/GROUND"), "air_ground");
    }
}
