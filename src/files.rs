//! Reading the TOML files people write (aircraft, cases, recorder maps) with
//! errors that name the file, line, column and key (DESIGN.md, "Errors once").

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer};
use std::fmt;
use std::path::{Path, PathBuf};

/// An error in a file someone wrote: where it is and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct FileError {
    pub path: PathBuf,
    /// 1-based line and column, when known.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The dotted key the problem is in, when known (e.g. `mass.empty_mass_kg`).
    pub key: Option<String>,
    pub message: String,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(column) = self.column {
                write!(f, ":{column}")?;
            }
        }
        if let Some(key) = &self.key {
            write!(f, ": key '{key}'")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for FileError {}

impl FileError {
    /// An error about `key` in the file whose text is `source`; the line is
    /// that of the key's last component where it can be found.
    pub fn at_key(path: &Path, source: &str, key: &str, message: impl Into<String>) -> FileError {
        let (line, column) = match locate_key(source, key) {
            Some((l, c)) => (Some(l), Some(c)),
            None => (None, None),
        };
        FileError {
            path: path.to_path_buf(),
            line,
            column,
            key: Some(key.to_string()),
            message: message.into(),
        }
    }

    /// An error about the file as a whole (e.g. it cannot be read).
    pub fn whole(path: &Path, message: impl Into<String>) -> FileError {
        FileError {
            path: path.to_path_buf(),
            line: None,
            column: None,
            key: None,
            message: message.into(),
        }
    }
}

/// Reads a file to a string, with the path in the error.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    std::fs::read_to_string(path).map_err(|e| FileError::whole(path, format!("cannot read: {e}")))
}

/// Parses TOML text into `T`, mapping serde errors to line/column and key.
pub fn parse_toml<T: DeserializeOwned>(path: &Path, source: &str) -> Result<T, FileError> {
    toml::from_str::<T>(source).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|span| line_col(source, span.start))
            .map(|(l, c)| (Some(l), Some(c)))
            .unwrap_or((None, None));
        FileError {
            path: path.to_path_buf(),
            line,
            column,
            key: None,
            message: e.message().trim().to_string(),
        }
    })
}

/// Reads and parses a TOML file, returning the value and its text.
pub fn load_toml<T: DeserializeOwned>(path: &Path) -> Result<(T, String), FileError> {
    let source = read_text(path)?;
    let value = parse_toml(path, &source)?;
    Ok((value, source))
}

/// 1-based line and column of byte `offset` in `source`.
pub fn line_col(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..floor_char_boundary(source, offset)];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rfind('\n')
        .map_or(before.len(), |nl| before.len() - nl - 1)
        + 1;
    (line, column)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Finds the line and column where the last component of a dotted key is
/// assigned (`name = …` or `name=`), after the table header of the first
/// components when present. A best effort for validation errors.
pub fn locate_key(source: &str, key: &str) -> Option<(usize, usize)> {
    let parts: Vec<&str> = key
        .split('.')
        .map(|p| p.split('[').next().unwrap_or(p))
        .collect();
    let last = *parts.last()?;
    // start searching after the header of the enclosing table, if any
    let mut start = 0;
    for n in (1..parts.len()).rev() {
        let header = parts[..n].join(".");
        let candidates = [format!("[{header}]"), format!("[[{header}]]")];
        if let Some(pos) = candidates
            .iter()
            .filter_map(|c| source.find(c.as_str()))
            .min()
        {
            start = pos;
            break;
        }
    }
    let mut offset = start;
    for line in source[start..].split_inclusive('\n') {
        let trimmed = line.trim_start();
        let indent = line.len() - trimmed.len();
        if let Some(rest) = trimmed.strip_prefix(last)
            && rest.trim_start().starts_with('=')
        {
            return Some(line_col(source, offset + indent));
        }
        // inline tables: `{ last = … }`
        for pattern in [format!("{{ {last} ="), format!(", {last} =")] {
            if let Some(p) = line.find(pattern.as_str()) {
                return Some(line_col(
                    source,
                    offset + p + pattern.len() - last.len() - 2,
                ));
            }
        }
        offset += line.len();
    }
    None
}

/// serde `deserialize_with` for an `f64` that serde_json wrote from NaN (as
/// `null`): `null` reads back as NaN, so a results file round-trips.
pub fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// [`nan_if_null`] for every element of a list.
pub fn nans_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|x| x.unwrap_or(f64::NAN))
        .collect())
}

/// [`nan_if_null`] for every element of a matrix stored as rows.
pub fn nan_rows_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
    Ok(Vec::<Vec<Option<f64>>>::deserialize(d)?
        .into_iter()
        .map(|row| row.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Serialize, serde::Deserialize)]
    struct WithNans {
        #[serde(deserialize_with = "nan_if_null")]
        sigma: f64,
        #[serde(deserialize_with = "nans_if_null")]
        costs: Vec<f64>,
        #[serde(deserialize_with = "nan_rows_if_null")]
        correlation: Vec<Vec<f64>>,
    }

    #[test]
    fn nan_written_as_null_reads_back_as_nan() {
        let written = WithNans {
            sigma: f64::NAN,
            costs: vec![2.5, f64::NAN],
            correlation: vec![vec![1.0, f64::NAN]],
        };
        let json = serde_json::to_string(&written).unwrap();
        assert_eq!(
            json,
            r#"{"sigma":null,"costs":[2.5,null],"correlation":[[1.0,null]]}"#
        );
        let read: WithNans = serde_json::from_str(&json).unwrap();
        assert!(read.sigma.is_nan());
        assert_eq!(read.costs[0], 2.5);
        assert!(read.costs[1].is_nan());
        assert_eq!(read.correlation[0][0], 1.0);
        assert!(read.correlation[0][1].is_nan());
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Demo {
        mass_kg: f64,
        name: String,
    }

    #[test]
    fn serde_errors_carry_line_and_column() {
        let src = "name = \"x\"\nmas_kg = 3.0\n";
        let err = parse_toml::<Demo>(Path::new("demo.toml"), src).unwrap_err();
        assert_eq!(err.line, Some(2));
        assert_eq!(err.column, Some(1));
        assert!(
            err.message.contains("unknown field `mas_kg`"),
            "{}",
            err.message
        );
        let text = err.to_string();
        assert!(text.starts_with("demo.toml:2:1: "), "{text}");
    }

    #[test]
    fn keys_are_located_inside_their_table() {
        let src = "[a]\nx = 1\n[mass]\nx = 2\nempty_mass_kg = -3\n";
        assert_eq!(locate_key(src, "mass.x"), Some((4, 1)));
        assert_eq!(locate_key(src, "mass.empty_mass_kg"), Some((5, 1)));
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
    }
}
