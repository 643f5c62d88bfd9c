//! The ARINC 717 exporter: encodes a simulated flight as raw frames with a
//! layout, to make test recordings (`recon export`).
//!
//! Input is the CSV `recon simulate` writes (and `recon import --out`):
//! header `time [s],<name> [<unit>],…` with vocabulary names
//! ([`crate::vars::Var::name`]) and display units, one row per sample. Each
//! layout parameter the map names takes the value of its channel's column
//! (the variable's name, or the channel's `name` for unmapped parameters),
//! interpolated with the channel's interpolation at the instant of its word,
//! then goes through the map's pipeline backwards (SI → source unit, sign,
//! scale, offset), the inverse calibration and the encoding. Quantisation to
//! the nearest count is the only loss, so importing the result recovers each
//! parameter within half its resolution (values outside the count range are
//! clamped and counted).

use super::arinc717::{self, Layout, WordFormat};
use super::channel_map::ResolvedChannel;
use super::{Channel, ImportError, Position, RecorderMap};
use crate::units::{self, Unit};
use std::path::{Path, PathBuf};

/// One column of a flight CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct FlightColumn {
    pub name: String,
    pub unit: Unit,
    /// SI values (NaN for empty cells).
    pub values: Vec<f64>,
}

/// A flight as `recon simulate` writes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    pub source: PathBuf,
    pub times: Vec<f64>,
    pub columns: Vec<FlightColumn>,
}

impl Flight {
    pub fn column(&self, name: &str) -> Option<&FlightColumn> {
        self.columns.iter().find(|c| c.name == name)
    }
}

/// Splits `name [unit]` (unit optional: dimensionless).
pub fn split_header(cell: &str) -> (String, String) {
    let cell = cell.trim().trim_start_matches('\u{feff}');
    match (cell.rfind('['), cell.ends_with(']')) {
        (Some(i), true) => (
            cell[..i].trim().to_string(),
            cell[i + 1..cell.len() - 1].trim().to_string(),
        ),
        _ => (cell.to_string(), "1".to_string()),
    }
}

/// Reads a flight CSV (strict: a bad cell is an error with its row and column).
pub fn read_flight_csv(path: &Path) -> Result<Flight, ImportError> {
    let file = std::fs::File::open(path).map_err(|e| ImportError::io(path, e))?;
    read_flight(std::io::BufReader::new(file), path)
}

/// Reads a flight CSV from any reader.
pub fn read_flight<R: std::io::Read>(reader: R, path: &Path) -> Result<Flight, ImportError> {
    let mut rdr = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(reader);
    let mut rec = ::csv::StringRecord::new();
    let row_pos =
        |rec: &::csv::StringRecord, col: Option<usize>, name: Option<String>| Position::Row {
            row: rec.position().map(|p| p.line()).unwrap_or(0),
            column: col.map(|c| c + 1),
            name,
        };
    let read = |rdr: &mut ::csv::Reader<R>, rec: &mut ::csv::StringRecord| {
        rdr.read_record(rec).map_err(|e| {
            ImportError::format(
                path,
                Position::Row {
                    row: e.position().map(|p| p.line()).unwrap_or(0),
                    column: None,
                    name: None,
                },
                format!("expected CSV text: {e}"),
            )
        })
    };
    if !read(&mut rdr, &mut rec)? {
        return Err(ImportError::format(
            path,
            Position::File,
            "expected a header row `time [s],<name> [<unit>],…`, found an empty file",
        ));
    }
    let mut heads = Vec::new();
    for (i, cell) in rec.iter().enumerate() {
        let (name, unit_text) = split_header(cell);
        let unit = units::unit(&unit_text).map_err(|e| {
            ImportError::format(
                path,
                row_pos(&rec, Some(i), Some(name.clone())),
                e.to_string(),
            )
        })?;
        heads.push((name, unit));
    }
    match heads.first() {
        Some((n, u)) if n == "time" && u.dimension == units::Dimension::Time => {}
        _ => {
            return Err(ImportError::format(
                path,
                row_pos(&rec, Some(0), None),
                "expected the first column to be `time [s]`",
            ));
        }
    }
    let time_unit = heads[0].1;
    let mut times = Vec::new();
    let mut columns: Vec<FlightColumn> = heads[1..]
        .iter()
        .map(|(n, u)| FlightColumn {
            name: n.clone(),
            unit: *u,
            values: Vec::new(),
        })
        .collect();
    while read(&mut rdr, &mut rec)? {
        let parse = |i: usize| -> Result<f64, ImportError> {
            let cell = rec.get(i).unwrap_or("").trim();
            if cell.is_empty() {
                return Ok(f64::NAN);
            }
            cell.parse::<f64>().map_err(|_| {
                ImportError::format(
                    path,
                    row_pos(&rec, Some(i), Some(heads[i].0.clone())),
                    format!("expected a number, found '{cell}'"),
                )
            })
        };
        let t = time_unit.to_si(parse(0)?);
        if !t.is_finite() || times.last().is_some_and(|&p| t <= p) {
            return Err(ImportError::format(
                path,
                row_pos(&rec, Some(0), Some("time".into())),
                "expected a time later than the previous row's",
            ));
        }
        times.push(t);
        for (i, c) in columns.iter_mut().enumerate() {
            let v = parse(i + 1)?;
            c.values.push(c.unit.to_si(v));
        }
    }
    Ok(Flight {
        source: path.to_path_buf(),
        times,
        columns,
    })
}

/// What an export wrote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExportReport {
    pub frames: u64,
    pub subframes: u64,
    pub bytes: u64,
    pub parameters: usize,
    /// Map channels whose column the flight lacks (their words hold 0).
    pub missing: Vec<String>,
    /// Samples clamped to the count range.
    pub clamped: u64,
}

/// Encodes `flight` with the map's layout; returns the file bytes.
pub fn export_arinc717(
    flight: &Flight,
    map: &RecorderMap,
    layout: &Layout,
    format: WordFormat,
) -> Result<(Vec<u8>, ExportReport), ImportError> {
    let compiled = layout.compile()?;
    let resolved: Vec<ResolvedChannel> = map.resolve()?;
    let wps = layout.layout.words_per_second as usize;
    let start = map.arinc717.as_ref().map(|o| o.start_time_s).unwrap_or(0.0);
    let Some(&t_last) = flight.times.last() else {
        return Err(ImportError::format(
            &flight.source,
            Position::File,
            "expected at least one data row",
        ));
    };
    let duration = t_last - start;
    if duration.is_nan() || duration >= 1.0e7 {
        return Err(ImportError::format(
            &flight.source,
            Position::File,
            format!(
                "expected a flight shorter than 10^7 s from the layout start {start} s, found one ending at {t_last} s"
            ),
        ));
    }
    let n_sub = (duration.max(0.0).floor() as u64 + 1).div_ceil(4) * 4;
    let mut words = vec![0u16; n_sub as usize * wps];
    let mut report = ExportReport {
        frames: n_sub / 4,
        subframes: n_sub,
        ..Default::default()
    };
    // sync words and superframe counter
    for s in 0..n_sub as usize {
        words[s * wps] = layout.sync(s);
        if let Some(sf) = &layout.superframe
            && s % 4 == usize::from(sf.subframe - 1)
        {
            let c = (s as u64 / 4) % u64::from(sf.cycle);
            let w = &mut words[s * wps + sf.word as usize - 1];
            *w |= (c << (sf.bits[0] - 1)) as u16;
        }
    }
    for rc in &resolved {
        let Some(src) = &rc.spec.source else { continue };
        let Some(pi) = layout.parameters.iter().position(|p| &p.name == src) else {
            return Err(ImportError::Map {
                file: map.path.clone(),
                at: Position::File,
                message: format!(
                    "channel '{}': parameter '{src}' is not in the layout",
                    rc.name
                ),
            });
        };
        let p = &layout.parameters[pi];
        let cp = &compiled[pi];
        let Some(col) = flight.column(&rc.name) else {
            report.missing.push(format!(
                "the flight has no column '{}' for parameter '{src}'",
                rc.name
            ));
            continue;
        };
        report.parameters += 1;
        let mut ch = Channel::new(&rc.name, src, rc.spec.var, col.unit);
        ch.interpolation = rc.interpolation;
        for (&t, &v) in flight.times.iter().zip(&col.values) {
            if v.is_finite() {
                ch.times.push(t);
                ch.values.push(v);
            }
        }
        let Some((c0, c1)) = ch.span() else {
            report
                .missing
                .push(format!("column '{}' has no values", rc.name));
            continue;
        };
        for s in 0..n_sub {
            let k = (s % 4) as u8 + 1;
            if !cp.subframes.contains(&k) {
                continue;
            }
            if let (Some(n), Some(sf)) = (p.superframe_frame, &layout.superframe)
                && (s / 4) % u64::from(sf.cycle) != u64::from(n)
            {
                continue;
            }
            for &w in &cp.words {
                let t = start + s as f64 + f64::from(w - 1) / wps as f64;
                let si = ch.value_at(t.clamp(c0, c1)).unwrap_or(f64::NAN);
                if !si.is_finite() {
                    continue;
                }
                let eng = rc.from_si(si);
                let (lo, hi) = p.count_range(cp.total_bits);
                let count = p.uncalibrate(eng, cp.total_bits);
                let exact = match &p.calibration {
                    Some(arinc717::Calibration::Polynomial(c)) if c.len() == 2 && c[1] != 0.0 => {
                        (eng - c[0]) / c[1]
                    }
                    None => eng,
                    _ => count,
                };
                if exact < lo - 0.5 || exact > hi + 0.5 {
                    report.clamped += 1;
                }
                let mut bits = p.count_bits(count, cp.total_bits);
                for &(off, lo_b, hi_b) in cp.parts.iter().rev() {
                    let width = hi_b - lo_b + 1;
                    let part = bits & ((1u64 << width) - 1);
                    bits >>= width;
                    let idx = s as usize * wps + (i64::from(w) + off - 1) as usize;
                    words[idx] |= (part << (lo_b - 1)) as u16;
                }
            }
        }
    }
    let bytes = encode_words(&words, format);
    report.bytes = bytes.len() as u64;
    Ok((bytes, report))
}

/// Serializes 12-bit words.
pub fn encode_words(words: &[u16], format: WordFormat) -> Vec<u8> {
    match format {
        WordFormat::Aligned16 => words
            .iter()
            .flat_map(|w| (w & 0x0FFF).to_le_bytes())
            .collect(),
        WordFormat::Packed12 => {
            let mut out = Vec::with_capacity(words.len() * 3 / 2 + 2);
            let mut acc: u32 = 0;
            let mut nbits = 0;
            for &w in words {
                acc |= u32::from(w & 0x0FFF) << nbits;
                nbits += 12;
                while nbits >= 8 {
                    out.push((acc & 0xFF) as u8);
                    acc >>= 8;
                    nbits -= 8;
                }
            }
            if nbits > 0 {
                out.push((acc & 0xFF) as u8);
            }
            out
        }
    }
}

/// Loads the map's layout, encodes the flight and writes `out`.
pub fn export_arinc717_file(
    flight: &Flight,
    map: &RecorderMap,
    format: WordFormat,
    out: &Path,
) -> Result<ExportReport, ImportError> {
    let layout = arinc717::load_layout(map)?;
    let (bytes, report) = export_arinc717(flight, map, &layout, format)?;
    std::fs::write(out, bytes).map_err(|e| ImportError::io(out, e))?;
    Ok(report)
}
