//! FDR engineering-units CSV exports (what FDR replay tools write).
//!
//! A names row, an optional units row, then one row per time step; each
//! parameter is filled only on the rows of its own rate (sparse cells). Time
//! is seconds, `HH:MM:SS(.sss)` or a frame/subframe counter with a rate.
//! The file is streamed row by row and only the mapped columns are kept, so a
//! multi-GB export costs memory in proportion to the mapped samples only.
//! A bad cell is a warning (row, column, name, what was expected) and the
//! rest of the row and file is still read; rows whose time does not increase
//! are rejected, dropped or sorted as the map's `time_order` says.

use super::channel_map::{CsvOptions, ResolvedChannel, TimeFormat, TimeOrder};
use super::csv_records::RecordReader;
use super::{Channel, Format, ImportError, Importer, Position, RecorderMap, Recording, Warnings};
use crate::units;
use std::io::Read;
use std::path::Path;

/// The CSV importer.
pub struct CsvImporter;

impl Importer for CsvImporter {
    fn format(&self) -> Format {
        Format::Csv
    }

    /// Text: no NUL bytes and valid UTF-8 (allowing a cut last character).
    fn probe(&self, head: &[u8]) -> bool {
        if head.is_empty() || head.contains(&0) {
            return false;
        }
        match std::str::from_utf8(head) {
            Ok(_) => true,
            Err(e) => e.error_len().is_none() && e.valid_up_to() + 4 > head.len(),
        }
    }

    fn import(&self, path: &Path, map: &RecorderMap) -> Result<Recording, ImportError> {
        let file = std::fs::File::open(path).map_err(|e| ImportError::io(path, e))?;
        import_reader(std::io::BufReader::with_capacity(1 << 20, file), path, map)
    }
}

/// Detects the delimiter from the first line: the most frequent of `,` `;` tab.
pub fn sniff_delimiter(head: &[u8]) -> u8 {
    let line_end = head.iter().position(|&b| b == b'\n').unwrap_or(head.len());
    let line = &head[..line_end];
    let count = |d: u8| line.iter().filter(|&&b| b == d).count();
    let mut best = (b',', count(b','));
    for d in [b';', b'\t'] {
        let c = count(d);
        if c > best.1 {
            best = (d, c);
        }
    }
    best.0
}

fn delimiter_of(opts: &CsvOptions, head: &[u8], map_path: &Path) -> Result<u8, ImportError> {
    match opts.delimiter.as_deref() {
        None => Ok(sniff_delimiter(head)),
        Some("tab") | Some("\t") | Some("\\t") => Ok(b'\t'),
        Some(d) if d.len() == 1 => Ok(d.as_bytes()[0]),
        Some(d) => Err(ImportError::Map {
            file: map_path.to_path_buf(),
            at: Position::File,
            message: format!("csv.delimiter must be one character or \"tab\", found '{d}'"),
        }),
    }
}

/// Parses `HH:MM:SS`, `HH:MM:SS.sss` or `MM:SS.sss` into seconds.
pub fn parse_hms(text: &str) -> Option<f64> {
    let parts: Vec<&str> = text.split(':').collect();
    let (h, m, s) = match parts.as_slice() {
        [h, m, s] => (h.parse::<u32>().ok()?, m.parse::<u32>().ok()?, *s),
        [m, s] => (0, m.parse::<u32>().ok()?, *s),
        _ => return None,
    };
    let sec: f64 = s.parse().ok()?;
    if m >= 60 || !(0.0..61.0).contains(&sec) {
        return None;
    }
    Some(f64::from(h) * 3600.0 + f64::from(m) * 60.0 + sec)
}

struct TimeParser {
    format: TimeFormat,
    scale: f64,
    rate_hz: f64,
    subframes: Option<(usize, f64, f64)>, // column, per frame, base
    day_offset: f64,
    last_raw: Option<f64>,
}

impl TimeParser {
    /// The common cell, seconds as a plain decimal, straight from its bytes
    /// (what [`parse`](Self::parse) gives it); `None` sends the cell there.
    fn parse_fast(&self, cell: &[u8]) -> Option<f64> {
        match self.format {
            TimeFormat::Seconds => fast_decimal(cell).map(|t| t * self.scale),
            _ => None,
        }
    }

    fn parse(&mut self, cell: &str, sub: Option<&str>) -> Result<f64, String> {
        match self.format {
            TimeFormat::Seconds => parse_f64(cell)
                .filter(|t| t.is_finite())
                .map(|t| t * self.scale)
                .ok_or_else(|| format!("expected a time in seconds, found '{cell}'")),
            TimeFormat::Hms => {
                let raw = parse_hms(cell)
                    .ok_or_else(|| format!("expected a time HH:MM:SS(.sss), found '{cell}'"))?;
                if let Some(prev) = self.last_raw
                    && raw + 43_200.0 < prev
                {
                    self.day_offset += 86_400.0;
                }
                self.last_raw = Some(raw);
                Ok(raw + self.day_offset)
            }
            TimeFormat::Counter => {
                let frame: f64 = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|t| t.is_finite())
                    .ok_or_else(|| format!("expected a frame counter, found '{cell}'"))?;
                let count = match (self.subframes, sub) {
                    (Some((_, per, base)), Some(s)) => {
                        let s: f64 = s
                            .parse::<f64>()
                            .ok()
                            .filter(|t| t.is_finite())
                            .ok_or_else(|| format!("expected a subframe counter, found '{s}'"))?;
                        frame * per + (s - base)
                    }
                    (Some(_), None) => return Err("the subframe cell is missing".into()),
                    (None, _) => frame,
                };
                Ok(count / self.rate_hz)
            }
        }
    }
}

/// Powers of ten exact in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a decimal number, bit-identical to `str::parse::<f64>`. Plain
/// `[+-]digits[.digits]` with a mantissa below 2^53 and at most 22 decimals
/// (what FDR exports hold) takes Clinger's fast path: `m / 10^k` with both
/// exact is one correctly rounded division, hence the correctly rounded
/// value. Anything else (exponents, long mantissas, inf, nan) goes to
/// `str::parse`.
pub fn parse_f64(s: &str) -> Option<f64> {
    fast_decimal(s.as_bytes()).or_else(|| s.parse().ok())
}

/// The fast path of [`parse_f64`] on the cell's bytes: `Some` for a plain
/// decimal it handles exactly, `None` for anything else (then `str::parse`
/// decides, after the UTF-8 check).
fn fast_decimal(b: &[u8]) -> Option<f64> {
    let (neg, digits) = match b {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, b),
    };
    // at most 19 digits (no u64 overflow) and one point
    if digits.len() > 20 {
        return None;
    }
    let mut m: u64 = 0;
    let mut point: Option<usize> = None;
    for (i, &c) in digits.iter().enumerate() {
        let d = c.wrapping_sub(b'0');
        if d <= 9 {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        } else if c == b'.' && point.is_none() {
            point = Some(i);
        } else {
            return None;
        }
    }
    let (n_digits, decimals) = match point {
        Some(i) => (digits.len() - 1, digits.len() - 1 - i),
        None => (digits.len(), 0),
    };
    // exactness needs m <= 2^53
    if n_digits == 0 || n_digits > 19 || m > (1u64 << 53) || decimals >= POW10.len() {
        return None;
    }
    let v = m as f64 / POW10[decimals];
    Some(if neg { -v } else { v })
}

fn trim(b: &[u8]) -> &[u8] {
    b.trim_ascii()
}

/// Reads CSV text from any reader (the file is named `path` in messages).
pub fn import_reader<R: Read>(
    mut reader: R,
    path: &Path,
    map: &RecorderMap,
) -> Result<Recording, ImportError> {
    let opts = map.csv.as_ref().ok_or_else(|| ImportError::Map {
        file: map.path.clone(),
        at: Position::File,
        message: "the map has no [csv] section (time_column, units_row…) to read a CSV file with"
            .into(),
    })?;
    let resolved = map.resolve()?;
    // sniff the delimiter from the first bytes, then chain them back
    let mut head = vec![0u8; 8192];
    let mut n = 0;
    while n < head.len() {
        let k = reader
            .read(&mut head[n..])
            .map_err(|e| ImportError::io(path, e))?;
        if k == 0 {
            break;
        }
        n += k;
    }
    head.truncate(n);
    let delimiter = delimiter_of(opts, &head, &map.path)?;
    let chained = std::io::Cursor::new(head).chain(reader);
    let mut record = RecordReader::new(chained, delimiter);

    let mut warnings = Warnings::new(path);
    let mut header: Option<Vec<String>> = None;
    // (column, index into `resolved`/`channels`)
    let mut mapped: Vec<(usize, usize)> = Vec::new();
    let mut channels: Vec<Channel> = resolved.iter().map(ResolvedChannel::new_channel).collect();
    let mut time_col = 0usize;
    let mut tp = TimeParser {
        format: opts.time_format,
        scale: 1.0,
        rate_hz: 1.0,
        subframes: None,
        day_offset: 0.0,
        last_raw: None,
    };
    let units_row = opts.units_row.unwrap_or(0);
    let data_start = opts.names_row.max(units_row) + 1;
    let mut prev_time: Option<f64> = None;
    let mut unsorted = 0u64;
    let mut rows = 0u64;

    loop {
        let row = match record.read_record() {
            Ok(Some(row)) => row,
            Ok(None) => break,
            Err(e) => {
                return Err(ImportError::format(
                    path,
                    Position::Row {
                        row: 0,
                        column: None,
                        name: None,
                    },
                    format!("read error: {e}"),
                ));
            }
        };
        if row < opts.names_row {
            continue;
        }
        if header.is_none() {
            let names: Vec<String> = record
                .iter()
                .map(|b| {
                    String::from_utf8_lossy(trim(b))
                        .trim_start_matches('\u{feff}')
                        .trim()
                        .to_string()
                })
                .collect();
            let find = |name: &str| {
                names
                    .iter()
                    .position(|n| n == name)
                    .or_else(|| names.iter().position(|n| n.eq_ignore_ascii_case(name)))
            };
            time_col = find(&opts.time_column).ok_or_else(|| {
                ImportError::format(
                    path,
                    Position::Row {
                        row,
                        column: None,
                        name: None,
                    },
                    format!(
                        "expected a time column '{}' in the names row (found: {})",
                        opts.time_column,
                        names.join(", ")
                    ),
                )
            })?;
            match opts.time_format {
                TimeFormat::Seconds => {
                    tp.scale = units::unit_of(&opts.time_unit, units::Dimension::Time)
                        .map_err(|e| ImportError::Map {
                            file: map.path.clone(),
                            at: Position::File,
                            message: format!("csv.time_unit: {e}"),
                        })?
                        .scale;
                }
                TimeFormat::Counter => {
                    tp.rate_hz = opts
                        .counter_rate_hz
                        .filter(|r| *r > 0.0 && r.is_finite())
                        .ok_or_else(|| ImportError::Map {
                            file: map.path.clone(),
                            at: Position::File,
                            message: "time_format = \"counter\" needs counter_rate_hz > 0".into(),
                        })?;
                    if let Some(sc) = &opts.subframe_column {
                        let col = find(sc).ok_or_else(|| {
                            ImportError::format(
                                path,
                                Position::Row {
                                    row,
                                    column: None,
                                    name: None,
                                },
                                format!("expected a subframe column '{sc}'"),
                            )
                        })?;
                        let per = opts.subframes_per_frame.unwrap_or(4);
                        tp.subframes = Some((
                            col,
                            f64::from(per),
                            f64::from(opts.subframe_base.unwrap_or(1)),
                        ));
                    }
                }
                TimeFormat::Hms => {}
            }
            for (k, rc) in resolved.iter().enumerate() {
                let Some(src) = &rc.spec.source else { continue };
                match find(src) {
                    Some(col) => mapped.push((col, k)),
                    None => warnings.push(
                        Position::Row {
                            row,
                            column: None,
                            name: None,
                        },
                        format!(
                            "mapped column '{src}' is not in the file; channel '{}' stays empty",
                            rc.name
                        ),
                    ),
                }
            }
            header = Some(names);
            continue;
        }
        if row == units_row {
            for &(col, k) in &mapped {
                let cell = String::from_utf8_lossy(record.get(col).map(trim).unwrap_or(b""));
                let rc = &resolved[k];
                if cell.is_empty() || cell.eq_ignore_ascii_case("discrete") {
                    continue;
                }
                match units::unit(&cell) {
                    Ok(u)
                        if u.dimension == rc.source_unit.dimension
                            && u.scale == rc.source_unit.scale
                            && u.offset == rc.source_unit.offset => {}
                    _ if rc.spec.scale != 1.0 || rc.spec.offset != 0.0 => {}
                    _ => warnings.push(
                        Position::Row {
                            row,
                            column: Some(col + 1),
                            name: rc.spec.source.clone(),
                        },
                        format!(
                            "the units row says '{cell}', the map says '{}'; the map is used",
                            rc.spec.unit
                        ),
                    ),
                }
            }
            continue;
        }
        if row < data_start {
            continue;
        }
        rows += 1;
        if record.len() == 1 && trim(record.get(0).unwrap_or(b"")).is_empty() {
            continue; // blank line
        }
        let tbytes = record.get(time_col).map(trim).unwrap_or(b"");
        let parsed = match tp.parse_fast(tbytes) {
            Some(t) => Ok(t),
            None => {
                let sub = tp.subframes.map(|(c, _, _)| {
                    String::from_utf8_lossy(record.get(c).map(trim).unwrap_or(b"")).into_owned()
                });
                tp.parse(&String::from_utf8_lossy(tbytes), sub.as_deref())
            }
        };
        let t = match parsed {
            Ok(t) => t,
            Err(msg) => {
                warnings.push(
                    Position::Row {
                        row,
                        column: Some(time_col + 1),
                        name: Some(opts.time_column.clone()),
                    },
                    format!("{msg}; row skipped"),
                );
                continue;
            }
        };
        if let Some(p) = prev_time
            && t <= p
        {
            let what = if t == p { "duplicates" } else { "is before" };
            match opts.time_order {
                TimeOrder::Reject => {
                    return Err(ImportError::format(
                        path,
                        Position::Row {
                            row,
                            column: Some(time_col + 1),
                            name: Some(opts.time_column.clone()),
                        },
                        format!(
                            "time {t} s {what} the previous row's {p} s; expected increasing time \
                             (set csv.time_order = \"sort\" or \"drop\" in the map to accept such files)"
                        ),
                    ));
                }
                TimeOrder::Drop => {
                    warnings.push(
                        Position::Row {
                            row,
                            column: Some(time_col + 1),
                            name: Some(opts.time_column.clone()),
                        },
                        format!("time {t} s {what} the previous row's {p} s; row dropped"),
                    );
                    continue;
                }
                TimeOrder::Sort => {
                    if unsorted == 0 {
                        warnings.push(
                            Position::Row {
                                row,
                                column: Some(time_col + 1),
                                name: Some(opts.time_column.clone()),
                            },
                            format!("time {t} s {what} the previous row's {p} s; samples will be sorted by time"),
                        );
                    }
                    unsorted += 1;
                }
            }
        }
        if prev_time.is_none_or(|p| t > p) {
            prev_time = Some(t);
        }
        for &(col, k) in &mapped {
            let Some(raw) = record.get(col) else { continue };
            let cell = trim(raw);
            if cell.is_empty() {
                continue;
            }
            let rc = &resolved[k];
            if opts.missing.iter().any(|m| m.as_bytes() == cell) {
                let c = &mut channels[k];
                c.times.push(t);
                c.values.push(f64::NAN);
                continue;
            }
            // the common cell: a plain decimal number
            if !rc.is_discrete()
                && let Some(v) = fast_decimal(cell)
            {
                let c = &mut channels[k];
                c.times.push(t);
                c.values.push(rc.to_si(v));
                continue;
            }
            let text = match std::str::from_utf8(cell) {
                Ok(s) => s,
                Err(_) => {
                    warnings.push(
                        Position::Row {
                            row,
                            column: Some(col + 1),
                            name: rc.spec.source.clone(),
                        },
                        "expected a number, found bytes that are not UTF-8; cell skipped",
                    );
                    continue;
                }
            };
            let value = if rc.is_discrete() {
                rc.state_si(text)
                    .or_else(|| parse_f64(text).map(|v| rc.to_si(v)))
            } else {
                parse_f64(text).filter(|v| !v.is_nan()).map(|v| rc.to_si(v))
            };
            match value {
                Some(v) => {
                    let c = &mut channels[k];
                    c.times.push(t);
                    c.values.push(v);
                }
                None => {
                    let expected = match &rc.spec.states {
                        Some(st) => format!(
                            "one of the states {}",
                            st.keys().cloned().collect::<Vec<_>>().join("/")
                        ),
                        None => format!("a number in {}", rc.spec.unit),
                    };
                    let shown: String = text.chars().take(40).collect();
                    warnings.push(
                        Position::Row {
                            row,
                            column: Some(col + 1),
                            name: rc.spec.source.clone(),
                        },
                        format!("expected {expected}, found '{shown}'; cell skipped"),
                    );
                }
            }
        }
    }
    if header.is_none() {
        return Err(ImportError::format(
            path,
            Position::Row {
                row: opts.names_row,
                column: None,
                name: None,
            },
            "expected a names row, found end of file",
        ));
    }
    if unsorted > 0 {
        for c in &mut channels {
            c.sort_by_time();
        }
    }
    if rows == 0 {
        warnings.push(Position::File, "no data rows");
    }
    Ok(Recording {
        source: path.to_path_buf(),
        format: Format::Csv,
        channels,
        warnings: warnings.finish(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(extra: &str) -> RecorderMap {
        let text = format!(
            "[recorder]\nname = \"t\"\n[csv]\ntime_column = \"TIME\"\nunits_row = 2\n{extra}\n\
             [[channel]]\nsource = \"ALT\"\nunit = \"ft\"\nvar = \"pressure_altitude\"\n\
             [[channel]]\nsource = \"WOW\"\nunit = \"1\"\nvar = \"on_ground\"\nstates = {{ AIR = 0, GROUND = 1 }}\n"
        );
        RecorderMap::parse(&text, Path::new("t.toml")).unwrap()
    }

    #[test]
    fn sparse_cells_discretes_and_semicolons() {
        let data = "TIME;ALT;WOW\ns;ft;discrete\n0.0;100;AIR\n0.5;;\n1.0;110;GROUND\n";
        let r = import_reader(data.as_bytes(), Path::new("x.csv"), &map("")).unwrap();
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
        let alt = r.channel("pressure_altitude").unwrap();
        assert_eq!(alt.times, vec![0.0, 1.0]);
        assert!((alt.values[1] - 110.0 * 0.3048).abs() < 1e-12);
        let wow = r.channel("on_ground").unwrap();
        assert_eq!(wow.values, vec![0.0, 1.0]);
        assert_eq!(wow.value_at(0.9), Some(0.0));
    }

    #[test]
    fn bad_cells_are_warnings_with_row_and_column() {
        let data = "TIME,ALT,WOW\ns,ft,discrete\n0,100,AIR\n1,1x0,MAYBE\nzz,5,AIR\n3,130,GROUND\n";
        let r = import_reader(data.as_bytes(), Path::new("x.csv"), &map("")).unwrap();
        let w: Vec<String> = r.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(
            w[0].contains("x.csv: row 4, column 2 (ALT)") && w[0].contains("'1x0'"),
            "{w:?}"
        );
        assert!(
            w[1].contains("row 4, column 3 (WOW)") && w[1].contains("AIR/GROUND"),
            "{w:?}"
        );
        assert!(w[2].contains("row 5, column 1 (TIME)"), "{w:?}");
        assert_eq!(
            r.channel("pressure_altitude").unwrap().times,
            vec![0.0, 3.0]
        );
    }

    #[test]
    fn time_order_reject_drop_sort() {
        let data = "TIME,ALT,WOW\ns,ft,discrete\n0,100,AIR\n2,120,AIR\n1,110,AIR\n3,130,AIR\n";
        let e = import_reader(data.as_bytes(), Path::new("x.csv"), &map("")).unwrap_err();
        assert!(
            e.to_string().contains("x.csv: row 5, column 1 (TIME)"),
            "{e}"
        );
        let r = import_reader(
            data.as_bytes(),
            Path::new("x.csv"),
            &map("time_order = \"drop\""),
        )
        .unwrap();
        assert_eq!(
            r.channel("pressure_altitude").unwrap().times,
            vec![0.0, 2.0, 3.0]
        );
        let r = import_reader(
            data.as_bytes(),
            Path::new("x.csv"),
            &map("time_order = \"sort\""),
        )
        .unwrap();
        assert_eq!(
            r.channel("pressure_altitude").unwrap().times,
            vec![0.0, 1.0, 2.0, 3.0]
        );
        assert_eq!(r.warnings.len(), 1);
    }

    #[test]
    fn fast_float_path_is_bit_identical_to_std() {
        for s in [
            "0",
            "-0.0",
            "1860",
            "0.998",
            "-0.001",
            "45.75679",
            "15.97129",
            "100.25",
            "9007199254740993",
            "123456789012345678901",
            "1e5",
            "1.5E-3",
            ".5",
            "5.",
            "-.25",
            "0.1234567890123456789012",
            "inf",
            "NaN",
            "",
            "-",
            ".",
            "1.2.3",
            "+7.125",
            "00012.500",
        ] {
            let a = parse_f64(s);
            let b = s.parse::<f64>().ok();
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{s}");
        }
        // every 3-decimal value of a large range
        for i in -200_000i64..200_000 {
            let s = format!(
                "{}{}.{:03}",
                if i < 0 { "-" } else { "" },
                i.abs() / 1000,
                i.abs() % 1000
            );
            assert_eq!(
                parse_f64(&s).map(f64::to_bits),
                s.parse::<f64>().ok().map(f64::to_bits),
                "{s}"
            );
        }
    }

    #[test]
    fn hms_and_counter_times() {
        assert_eq!(parse_hms("01:02:03.5"), Some(3723.5));
        assert_eq!(parse_hms("02:03"), Some(123.0));
        assert_eq!(parse_hms("1:99:00"), None);
        let data = "TIME\tALT\tWOW\n\n23:59:59.5\t1\tAIR\n00:00:00.5\t2\tAIR\n";
        let m = map("").clone();
        let mut m2 = m;
        if let Some(c) = m2.csv.as_mut() {
            c.time_format = TimeFormat::Hms;
            c.units_row = None;
        }
        let r = import_reader(data.as_bytes(), Path::new("x.csv"), &m2).unwrap();
        let alt = r.channel("pressure_altitude").unwrap();
        assert_eq!(alt.times, vec![86_399.5, 86_400.5]);
        let data = "TIME,SF,ALT,WOW\n\n10,1,1,AIR\n10,2,2,AIR\n10,3,3,AIR\n";
        let mut m3 = map("");
        if let Some(c) = m3.csv.as_mut() {
            c.time_format = TimeFormat::Counter;
            c.counter_rate_hz = Some(1.0);
            c.subframe_column = Some("SF".into());
            c.units_row = None;
        }
        let r = import_reader(data.as_bytes(), Path::new("x.csv"), &m3).unwrap();
        assert_eq!(
            r.channel("pressure_altitude").unwrap().times,
            vec![40.0, 41.0, 42.0]
        );
    }
}
