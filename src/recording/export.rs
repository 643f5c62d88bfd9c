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
use super::{Channel, ImportError, Position, RecorderMap, Recording};
use crate::recording::sensors::SensorModel;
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
    export_arinc717_with_sensors(flight, map, layout, format, &SensorModel::default())
}

/// Encodes `flight` as a recorder with these sensors would: each recorded
/// sample is the truth at its word's time plus the sensor's bias and noise,
/// then quantised by the layout.
pub fn export_arinc717_with_sensors(
    flight: &Flight,
    map: &RecorderMap,
    layout: &Layout,
    format: WordFormat,
    sensors: &SensorModel,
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
        let mut sensor = sensors.stream(&rc.name);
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
                let mut si = ch.value_at(t.clamp(c0, c1)).unwrap_or(f64::NAN);
                if !si.is_finite() {
                    continue;
                }
                if let Some(s) = sensor.as_mut() {
                    si = s.measure(si);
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
    sensors: &SensorModel,
    out: &Path,
) -> Result<ExportReport, ImportError> {
    let layout = arinc717::load_layout(map)?;
    let (bytes, report) = export_arinc717_with_sensors(flight, map, &layout, format, sensors)?;
    std::fs::write(out, bytes).map_err(|e| ImportError::io(out, e))?;
    Ok(report)
}

/// A flight seen through a channel map: one channel per map channel whose
/// column (variable name, or the channel's `name`) the flight has, sampled at
/// the flight's rows. This is what a recorder with that map would have
/// recorded at the flight's rate, without noise or quantisation.
pub fn flight_to_recording(flight: &Flight, map: &RecorderMap) -> Result<Recording, ImportError> {
    let resolved = map.resolve()?;
    let mut channels = Vec::new();
    for rc in &resolved {
        let Some(col) = flight.column(&rc.name) else {
            continue;
        };
        let mut c = rc.new_channel();
        for (&t, &v) in flight.times.iter().zip(&col.values) {
            if v.is_finite() {
                c.times.push(t);
                // the display unit of the flight column is the channel's SI already
                c.values.push(v);
            }
        }
        channels.push(c);
    }
    Ok(Recording {
        source: flight.source.clone(),
        format: super::Format::Csv,
        channels,
        warnings: Vec::new(),
    })
}

/// The source text of a sample: a state label for discretes, else the number
/// in the map's source unit, rounded to `decimals` if given.
fn source_text(rc: &ResolvedChannel, si: f64) -> String {
    if !si.is_finite() {
        return String::new();
    }
    if let Some(states) = &rc.spec.states {
        let v = rc.from_si(si);
        if let Some((label, _)) = states
            .iter()
            .min_by(|a, b| (a.1 - v).abs().total_cmp(&(b.1 - v).abs()))
        {
            return label.clone();
        }
    }
    let v = rc.from_si(si);
    match rc.spec.resolution {
        Some(r) if r > 0.0 && r.is_finite() => {
            let q = (v / r).round() * r;
            let q = if q == 0.0 { 0.0 } else { q }; // no "-0.00"
            // the fewest decimals that write every multiple of r exactly
            let decimals = (0..12)
                .find(|&d| {
                    let x = r * 10f64.powi(d);
                    (x - x.round()).abs() < 1e-9 * x.max(1.0)
                })
                .unwrap_or(12) as usize;
            format!("{q:.decimals$}")
        }
        _ => super::recording::format_number(v),
    }
}

/// Writes a recording as an FDR-style CSV export for `map`: a names row (the
/// map's `source` columns), a units row, then one row per instant at which
/// any channel has a sample, cells filled only where that channel has one.
/// Values are in the map's source units, rounded to each channel's
/// `resolution`; discretes are written as their state labels.
pub fn write_fdr_csv<W: std::io::Write>(
    rec: &Recording,
    map: &RecorderMap,
    out: W,
) -> Result<(), ImportError> {
    let opts = map.csv.as_ref().ok_or_else(|| ImportError::Map {
        file: map.path.clone(),
        at: Position::File,
        message: "writing an FDR CSV needs the map's [csv] section (time_column)".into(),
    })?;
    let resolved = map.resolve()?;
    let cols: Vec<(&ResolvedChannel, &Channel)> = resolved
        .iter()
        .filter(|rc| rc.spec.source.is_some())
        .filter_map(|rc| rec.channel(&rc.name).map(|c| (rc, c)))
        .collect();
    let io = |e: std::io::Error| ImportError::io(&rec.source, e);
    let mut w = std::io::BufWriter::new(out);
    use std::io::Write as _;
    let mut names = vec![opts.time_column.clone()];
    let mut unit_row = vec!["s".to_string()];
    for (rc, _) in &cols {
        names.push(rc.spec.source.clone().unwrap_or_default());
        unit_row.push(if rc.is_discrete() {
            "discrete".into()
        } else {
            rc.spec.unit.clone()
        });
    }
    writeln!(w, "{}", names.join(",")).map_err(io)?;
    if opts.units_row.is_some() {
        writeln!(w, "{}", unit_row.join(",")).map_err(io)?;
    }
    let mut all: Vec<f64> = cols
        .iter()
        .flat_map(|(_, c)| c.times.iter().copied())
        .collect();
    all.sort_by(f64::total_cmp);
    all.dedup();
    let mut cursor = vec![0usize; cols.len()];
    for &t in &all {
        let mut line = format!("{t:.3}");
        for ((rc, c), k) in cols.iter().zip(cursor.iter_mut()) {
            line.push(',');
            while *k < c.times.len() && c.times[*k] < t {
                *k += 1;
            }
            if *k < c.times.len() && c.times[*k] == t {
                line.push_str(&source_text(rc, c.values[*k]));
            }
        }
        writeln!(w, "{line}").map_err(io)?;
    }
    w.flush().map_err(io)
}

/// MCAP writing options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct McapWriteOptions {
    /// "zstd", "lz4" or "" (none).
    pub compression: &'static str,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// Write the summary (indexes); false makes a file only a linear reader reads.
    pub summary: bool,
}

impl Default for McapWriteOptions {
    fn default() -> Self {
        McapWriteOptions {
            compression: "zstd",
            chunk_size: 64 * 1024,
            summary: true,
        }
    }
}

fn set_path(
    obj: &mut serde_json::Map<String, serde_json::Value>,
    path: &[&str],
    v: serde_json::Value,
) {
    match path {
        [] => {}
        [last] => {
            obj.insert((*last).to_string(), v);
        }
        [first, rest @ ..] => {
            let entry = obj
                .entry((*first).to_string())
                .or_insert_with(|| serde_json::Value::Object(Default::default()));
            if let serde_json::Value::Object(inner) = entry {
                set_path(inner, rest, v);
            }
        }
    }
}

/// Writes a recording as an MCAP log with JSON messages and jsonschema
/// schemas, one topic per map topic: each message holds the fields of its
/// topic's channels that have a sample at that instant (missing values are
/// `null`), a `stamp {sec, nanosec}`, and log/publish time = the sample time.
pub fn write_mcap_json<W: std::io::Write + std::io::Seek>(
    rec: &Recording,
    map: &RecorderMap,
    out: W,
    opts: McapWriteOptions,
) -> Result<(), ImportError> {
    let resolved = map.resolve()?;
    let file = rec.source.clone();
    let merr = |e: ::mcap::McapError| {
        ImportError::format(&file, Position::File, format!("MCAP writer: {e}"))
    };
    let compression = match opts.compression {
        "zstd" => Some(::mcap::Compression::Zstd),
        "lz4" => Some(::mcap::Compression::Lz4),
        _ => None,
    };
    let mut w = ::mcap::WriteOptions::new()
        .compression(compression)
        .chunk_size(Some(opts.chunk_size))
        .profile("")
        .library("recon")
        .emit_summary_records(opts.summary)
        .emit_summary_offsets(opts.summary)
        .emit_statistics(opts.summary)
        .emit_chunk_indexes(opts.summary)
        .emit_message_indexes(opts.summary)
        .create(out)
        .map_err(merr)?;
    // topics in map order
    let mut topics: Vec<String> = Vec::new();
    for rc in &resolved {
        if let Some(t) = &rc.spec.topic
            && !topics.contains(t)
        {
            topics.push(t.clone());
        }
    }
    struct Topic<'a> {
        id: u16,
        cols: Vec<(&'a ResolvedChannel, &'a Channel)>,
    }
    let mut tops = Vec::new();
    for t in &topics {
        let cols: Vec<(&ResolvedChannel, &Channel)> = resolved
            .iter()
            .filter(|rc| rc.spec.topic.as_ref() == Some(t))
            .filter_map(|rc| rec.channel(&rc.name).map(|c| (rc, c)))
            .collect();
        if cols.is_empty() {
            continue;
        }
        let mut props = serde_json::Map::new();
        props.insert(
            "stamp".into(),
            serde_json::json!({"type": "object", "properties": {"sec": {"type": "integer"}, "nanosec": {"type": "integer"}}}),
        );
        for (rc, _) in &cols {
            let field = rc.spec.field.clone().unwrap_or_default();
            let ty = if rc.is_discrete() {
                serde_json::json!({"type": "string"})
            } else {
                serde_json::json!({"type": ["number", "null"]})
            };
            let parts: Vec<&str> = field.split('.').collect();
            // nested objects for dotted paths
            let mut node = ty;
            for p in parts.iter().skip(1).rev() {
                node = serde_json::json!({"type": "object", "properties": {*p: node}});
            }
            if let Some(first) = parts.first() {
                props.insert((*first).to_string(), node);
            }
        }
        let title = super::channel_map::snake_name(t);
        let schema = serde_json::json!({"title": title, "type": "object", "properties": props});
        let schema_id = w
            .add_schema(&title, "jsonschema", schema.to_string().as_bytes())
            .map_err(merr)?;
        let id = w
            .add_channel(schema_id, t, "json", &Default::default())
            .map_err(merr)?;
        tops.push(Topic { id, cols });
    }
    // all messages in time order across topics
    let mut events: Vec<(f64, usize)> = Vec::new();
    for (k, tp) in tops.iter().enumerate() {
        let mut ts: Vec<f64> = tp
            .cols
            .iter()
            .flat_map(|(_, c)| c.times.iter().copied())
            .collect();
        ts.sort_by(f64::total_cmp);
        ts.dedup();
        events.extend(ts.into_iter().map(|t| (t, k)));
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut seq = vec![0u32; tops.len()];
    for (t, k) in events {
        let tp = &tops[k];
        let ns = (t * 1e9).round().max(0.0) as u64;
        let mut obj = serde_json::Map::new();
        obj.insert(
            "stamp".into(),
            serde_json::json!({"sec": ns / 1_000_000_000, "nanosec": ns % 1_000_000_000}),
        );
        for (rc, c) in &tp.cols {
            let i = c.times.partition_point(|&x| x < t);
            let v = if i < c.times.len() && c.times[i] == t {
                let si = c.values[i];
                if !si.is_finite() {
                    serde_json::Value::Null
                } else if rc.is_discrete() {
                    serde_json::Value::String(source_text(rc, si))
                } else {
                    serde_json::json!(rc.from_si(si))
                }
            } else {
                continue;
            };
            let field = rc.spec.field.clone().unwrap_or_default();
            let parts: Vec<&str> = field.split('.').collect();
            set_path(&mut obj, &parts, v);
        }
        let data = serde_json::Value::Object(obj).to_string();
        seq[k] += 1;
        w.write_to_known_channel(
            &::mcap::records::MessageHeader {
                channel_id: tp.id,
                sequence: seq[k],
                log_time: ns,
                publish_time: ns,
            },
            data.as_bytes(),
        )
        .map_err(merr)?;
    }
    w.finish().map_err(merr)?;
    Ok(())
}
