//! MCAP logs (drones, robotic aircraft, ROS 2 bags) with the `mcap` crate.
//!
//! Reading is indexed when the file has a summary: only the chunks that hold
//! a mapped channel are decompressed (zstd, lz4 or none). A file without a
//! summary — e.g. cut short by a crash or a full disk — is walked record by
//! record from the start instead, recovering every message up to the damage;
//! a damaged record or chunk is reported with its byte offset and skipped
//! when its length field still lets the walk go on.
//!
//! Message encodings: `json` (with a `jsonschema` schema: mapped fields are
//! checked against its `properties`) and `cdr` with a `ros2msg` schema, decoded
//! from the schema text in the file ([`super::ros2msg`], [`super::cdr`]).
//! A sample's time is the log time, the publish time or the message's own
//! stamp (`[mcap] time`), in seconds minus `time_offset_s`. Missing values
//! (`null` in JSON, NaN in CDR) become "no computed data" samples.
//!
//! The file is streamed through a [`ByteWindow`]: a record (a chunk) at a
//! time, by seeking to the indexed chunks or walking forward, with each
//! chunk decompressed into one reused buffer. Memory is a read block, the
//! largest chunk (compressed and decompressed) and the mapped samples —
//! not the file size (issue 4, "Speed").

use super::cdr::{Selector, Value};
use super::channel_map::{McapOptions, McapTime, ResolvedChannel};
use super::json_fields::{JsonField, JsonMessage, JsonWant};
use super::ros2msg::{MsgSchema, Step};
use super::window::ByteWindow;
use super::{Channel, Format, ImportError, Importer, Position, RecorderMap, Recording, Warnings};
use ::mcap::records::Record;
use std::collections::HashMap;
use std::io::{Read, Seek};
use std::path::Path;

/// The MCAP magic bytes that open (and close) every file.
pub const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// The MCAP importer.
pub struct McapImporter;

impl Importer for McapImporter {
    fn format(&self) -> Format {
        Format::Mcap
    }
    fn probe(&self, head: &[u8]) -> bool {
        head.starts_with(MAGIC)
    }
    fn import(&self, path: &Path, map: &RecorderMap) -> Result<Recording, ImportError> {
        let file = std::fs::File::open(path).map_err(|e| ImportError::io(path, e))?;
        import_reader(file, path, map)
    }
}

struct SchemaRec {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

enum Decoder {
    Json {
        paths: Vec<(usize, Vec<String>)>,
        stamp: Option<Vec<String>>,
        /// The single-pass reader, when the paths allow one.
        fast: Option<JsonWant>,
    },
    Cdr {
        /// The mapped fields' paths, then the stamp's when one is read.
        selector: Selector,
        /// The channel of each of the selector's first paths.
        channels: Vec<usize>,
        stamp: bool,
    },
    /// Mapped topic whose messages cannot be decoded (already warned).
    Failed,
}

struct ChanRec {
    /// Whether the map reads this topic.
    mapped: bool,
    topic: String,
    schema_id: u16,
    encoding: String,
    decoder: Option<Decoder>,
}

/// Hashes a channel id with one multiplication: the lookup runs once per
/// message, and SipHash's flood resistance buys nothing for at most 65 536
/// distinct 16-bit ids.
#[derive(Default)]
struct IdHasher(u64);

impl std::hash::Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u16(u16::from(b) ^ (self.0 as u16).rotate_left(8));
        }
    }
    fn write_u16(&mut self, id: u16) {
        self.0 = (self.0 ^ u64::from(id)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

type ChanMap = HashMap<u16, ChanRec, std::hash::BuildHasherDefault<IdHasher>>;

struct State {
    opts: McapOptions,
    resolved: Vec<ResolvedChannel>,
    by_topic: HashMap<String, Vec<usize>>,
    channels: Vec<Channel>,
    schemas: HashMap<u16, SchemaRec>,
    chans: ChanMap,
    warnings: Warnings,
    messages: u64,
    /// Per channel: messages that lacked the field (e.g. a short dynamic
    /// array), and the first such message's position.
    missing: HashMap<usize, (u64, Position)>,
    /// The decompressed chunk (reused from chunk to chunk).
    scratch: Vec<u8>,
    /// A message's samples (channel, SI value) before they are stored (reused).
    sample_buf: Vec<(usize, f64)>,
    /// The CDR selector's output slots, reused from message to message.
    cdr_slots: Vec<Option<Value>>,
    /// zstd's context (reused).
    zstd: Option<zstd::bulk::Decompressor<'static>>,
}

fn json_path(field: &str) -> Vec<String> {
    field.split('.').map(str::to_string).collect()
}

/// Whether a jsonschema describes `path` (through `properties` and `items`).
fn jsonschema_has(schema: &serde_json::Value, path: &[String]) -> bool {
    let mut cur = schema;
    for seg in path {
        let name = seg.split('[').next().unwrap_or(seg);
        match cur.get("properties").and_then(|p| p.get(name)) {
            Some(s) => cur = s,
            None => return false,
        }
        for _ in 0..seg.matches('[').count() {
            match cur.get("items") {
                Some(s) => cur = s,
                None => return false,
            }
        }
    }
    true
}

impl State {
    fn build_decoder(&mut self, chan_id: u16, offset: u64) -> Decoder {
        let Some(ch) = self.chans.get(&chan_id) else {
            return Decoder::Failed;
        };
        let topic = ch.topic.clone();
        let idx = self.by_topic.get(&topic).cloned().unwrap_or_default();
        let at = Position::Record {
            topic: Some(topic.clone()),
            offset,
            log_time_ns: None,
        };
        let stamp_field = self
            .opts
            .stamp_field
            .clone()
            .unwrap_or("header.stamp".into());
        let want_stamp = self.opts.time == McapTime::HeaderStamp;
        let schema = self.schemas.get(&ch.schema_id);
        match ch.encoding.as_str() {
            "json" => {
                let parsed: Option<serde_json::Value> = schema
                    .filter(|s| s.encoding == "jsonschema")
                    .and_then(|s| serde_json::from_slice(&s.data).ok());
                let mut paths = Vec::new();
                for k in idx {
                    let Some(field) = self.resolved[k].spec.field.clone() else {
                        continue;
                    };
                    let p = json_path(&field);
                    if let Some(js) = &parsed
                        && !jsonschema_has(js, &p)
                    {
                        self.warnings.push(
                            at.clone(),
                            format!(
                                "field '{field}' is not in the jsonschema of '{}'; read anyway",
                                schema.map(|s| s.name.as_str()).unwrap_or("?")
                            ),
                        );
                    }
                    paths.push((k, p));
                }
                let stamp = want_stamp.then(|| json_path(&stamp_field));
                let fast = JsonWant::build(&paths, stamp.as_deref());
                Decoder::Json { paths, stamp, fast }
            }
            "cdr" => {
                let Some(s) = schema.filter(|s| s.encoding == "ros2msg") else {
                    self.warnings.push(
                        at,
                        "cdr messages need a ros2msg schema (found none or another encoding); topic skipped",
                    );
                    return Decoder::Failed;
                };
                let text = String::from_utf8_lossy(&s.data);
                let parsed = match MsgSchema::parse(&s.name, &text) {
                    Ok(p) => p,
                    Err(e) => {
                        self.warnings
                            .push(at, format!("schema '{}': {e}; topic skipped", s.name));
                        return Decoder::Failed;
                    }
                };
                let mut paths = Vec::new();
                for k in idx {
                    let Some(field) = self.resolved[k].spec.field.clone() else {
                        continue;
                    };
                    match parsed.compile_path(&field) {
                        Ok(steps) => paths.push((k, steps)),
                        Err(e) => self.warnings.push(
                            at.clone(),
                            format!("{e}; channel '{}' stays empty", self.resolved[k].name),
                        ),
                    }
                }
                let stamp = if want_stamp {
                    match parsed.compile_path(&stamp_field) {
                        Ok(s) => Some(s),
                        Err(e) => {
                            self.warnings
                                .push(at, format!("stamp field: {e}; topic skipped"));
                            return Decoder::Failed;
                        }
                    }
                } else {
                    None
                };
                let (channels, mut steps): (Vec<usize>, Vec<Vec<Step>>) = paths.into_iter().unzip();
                steps.extend(stamp.iter().cloned());
                Decoder::Cdr {
                    selector: Selector::new(&parsed, &steps),
                    channels,
                    stamp: stamp.is_some(),
                }
            }
            other => {
                self.warnings.push(
                    at,
                    format!("message encoding '{other}' is not supported (expected json or cdr); topic skipped"),
                );
                Decoder::Failed
            }
        }
    }

    fn value_si(rc: &ResolvedChannel, v: Option<f64>, s: Option<&str>) -> Option<f64> {
        match (v, s) {
            (Some(x), _) if x.is_nan() => Some(f64::NAN),
            (Some(x), _) => Some(rc.to_si(x)),
            (None, Some(text)) => rc
                .state_si(text)
                .or_else(|| text.parse::<f64>().ok().map(|x| rc.to_si(x))),
            (None, None) => None,
        }
    }

    /// Stores the samples of one message; `fields` is a reused buffer for
    /// the JSON reader (no allocation per message).
    fn message<'d>(
        &mut self,
        chan_id: u16,
        log_time: u64,
        publish_time: u64,
        data: &'d [u8],
        offset: u64,
        fields: &mut Vec<Option<JsonField<'d>>>,
    ) {
        let Some(ch) = self.chans.get(&chan_id) else {
            self.warnings.push(
                Position::Record {
                    topic: None,
                    offset,
                    log_time_ns: Some(log_time),
                },
                format!(
                    "message on channel id {chan_id}, which no channel record defined; skipped"
                ),
            );
            return;
        };
        if !ch.mapped {
            return;
        }
        self.messages += 1;
        let ch = if ch.decoder.is_none() {
            let d = self.build_decoder(chan_id, offset);
            let Some(c) = self.chans.get_mut(&chan_id) else {
                return;
            };
            c.decoder = Some(d);
            &*c
        } else {
            ch
        };
        let at = || Position::Record {
            topic: Some(ch.topic.clone()),
            offset,
            log_time_ns: Some(log_time),
        };
        let base_time = match self.opts.time {
            McapTime::PublishTime => publish_time as f64 / 1e9,
            _ => log_time as f64 / 1e9,
        };
        // (reused from message to message: no allocation per message)
        let mut samples = std::mem::take(&mut self.sample_buf);
        samples.clear();
        let mut absent: Vec<usize> = Vec::new();
        let mut time = base_time;
        let mut problems: Vec<String> = Vec::new();
        match &ch.decoder {
            Some(Decoder::Json { paths, stamp, fast }) => {
                // one pass over the message without its DOM when the paths
                // allow it; the DOM when the fast reader declines (anything
                // unusual: invalid JSON, a non-object where keys are wanted,
                // a duplicated key, a value that is no number, string or null)
                if fields.len() < paths.len() {
                    // (grown to the most paths of any topic, never shrunk)
                    fields.resize_with(paths.len(), || None);
                }
                let slots = &mut fields[..paths.len()];
                let quick = fast.as_ref().and_then(|w| w.read_into(data, slots));
                let dom: serde_json::Value;
                let from_dom: JsonMessage;
                let (stamp_s, found) = match quick {
                    Some(stamp_s) => (stamp_s, &*slots),
                    None => {
                        dom = match serde_json::from_slice(data) {
                            Ok(v) => v,
                            Err(e) => {
                                let p = at();
                                self.warnings
                                    .push(p, format!("expected a JSON message: {e}; skipped"));
                                return;
                            }
                        };
                        from_dom = JsonMessage::from_dom(&dom, paths, stamp.as_deref());
                        (from_dom.stamp_s, &from_dom.fields[..])
                    }
                };
                if stamp.is_some() {
                    match stamp_s {
                        Some(t) => time = t,
                        None => problems
                            .push("no stamp {sec, nanosec} in the message; log time used".into()),
                    }
                }
                for ((k, p), field) in paths.iter().zip(found) {
                    let rc = &self.resolved[*k];
                    let (number, text) = match field {
                        None => {
                            absent.push(*k);
                            continue;
                        }
                        Some(JsonField::Null) => {
                            samples.push((*k, f64::NAN));
                            continue;
                        }
                        Some(JsonField::Number(x)) => (Some(*x), None),
                        Some(JsonField::Text(t)) => (None, Some(t.as_ref())),
                        Some(JsonField::Other(_)) => (None, None),
                    };
                    match Self::value_si(rc, number, text) {
                        Some(si) => samples.push((*k, si)),
                        None => problems.push(format!(
                            "field '{}' holds {}, expected a number{}",
                            p.join("."),
                            field.as_ref().map(JsonField::to_json).unwrap_or_default(),
                            if rc.is_discrete() {
                                " or a state label"
                            } else {
                                ""
                            }
                        )),
                    }
                }
            }
            Some(Decoder::Cdr {
                selector,
                channels,
                stamp,
            }) => {
                // (one buffer for every topic: at least as long as this one's paths)
                let mut all_slots = std::mem::take(&mut self.cdr_slots);
                if all_slots.len() < selector.n_paths() {
                    all_slots.resize(selector.n_paths(), None);
                }
                let slots = &mut all_slots[..selector.n_paths()];
                if let Err(e) = selector.decode(data, slots) {
                    let p = at();
                    self.warnings.push(p, format!("{e}; message skipped"));
                    self.cdr_slots = all_slots;
                    self.sample_buf = samples;
                    return;
                }
                if *stamp {
                    match slots[channels.len()].as_ref().and_then(cdr_stamp) {
                        Some(t) => time = t,
                        None => problems
                            .push("stamp is not a builtin_interfaces/Time; log time used".into()),
                    }
                }
                for (k, x) in channels.iter().zip(slots.iter()) {
                    let rc = &self.resolved[*k];
                    let Some(x) = x else {
                        absent.push(*k);
                        continue;
                    };
                    let s = match x {
                        Value::Str(s) => Some(s.as_str()),
                        _ => None,
                    };
                    match Self::value_si(rc, x.as_f64(), s) {
                        Some(si) => samples.push((*k, si)),
                        None => problems.push(format!(
                            "field '{}' of channel '{}' is {:?}, expected a number{}",
                            rc.spec.field.as_deref().unwrap_or(""),
                            rc.name,
                            Some(x),
                            if rc.is_discrete() {
                                " or a state label"
                            } else {
                                ""
                            }
                        )),
                    }
                }
                self.cdr_slots = all_slots;
            }
            _ => return,
        }
        let t = time - self.opts.time_offset_s;
        for &(k, si) in &samples {
            let c = &mut self.channels[k];
            c.times.push(t);
            c.values.push(si);
        }
        self.sample_buf = samples;
        for k in absent {
            let first = at();
            self.missing.entry(k).or_insert((0, first)).0 += 1;
        }
        if !problems.is_empty() {
            let p = at();
            self.warnings.push(p, problems.join("; "));
        }
    }

    fn record(&mut self, rec: Record<'_>, offset: u64, in_chunk: bool) -> bool {
        match rec {
            Record::Schema { header, data } => {
                self.schemas.insert(
                    header.id,
                    SchemaRec {
                        name: header.name,
                        encoding: header.encoding,
                        data: data.into_owned(),
                    },
                );
            }
            Record::Channel(c) => {
                let mapped = self.by_topic.contains_key(&c.topic);
                self.chans.entry(c.id).or_insert(ChanRec {
                    mapped,
                    topic: c.topic,
                    schema_id: c.schema_id,
                    encoding: c.message_encoding,
                    decoder: None,
                });
            }
            Record::Message { header, data } => {
                self.message(
                    header.channel_id,
                    header.log_time,
                    header.publish_time,
                    &data,
                    offset,
                    &mut Vec::new(),
                );
            }
            Record::Chunk { header, data } if !in_chunk => {
                self.chunk(header, &data, offset);
            }
            Record::DataEnd(_) | Record::Footer(_) if !in_chunk => return false,
            _ => {}
        }
        true
    }

    fn chunk(&mut self, header: ::mcap::records::ChunkHeader, data: &[u8], offset: u64) {
        // the reader allocates the uncompressed size up front: refuse sizes no
        // compression of these bytes can reach (a damaged header)
        let plausible = if header.compression.is_empty() {
            header.uncompressed_size == data.len() as u64
        } else {
            header.uncompressed_size
                <= MAX_CHUNK_RATIO
                    .saturating_mul(data.len() as u64)
                    .max(1 << 20)
        };
        if !plausible {
            self.warnings.push(
                Position::Byte { offset },
                format!(
                    "chunk header claims {} bytes uncompressed from {} bytes ({}); damaged chunk skipped",
                    header.uncompressed_size,
                    data.len(),
                    if header.compression.is_empty() { "uncompressed" } else { &header.compression }
                ),
            );
            return;
        }
        if !["", "zstd", "lz4"].contains(&header.compression.as_str()) {
            self.warnings.push(
                Position::Byte { offset },
                format!(
                    "chunk compression '{}' is not supported (expected zstd, lz4 or none); skipped",
                    header.compression
                ),
            );
            return;
        }
        // decompressed here, not by mcap's chunk reader, so that a damaged
        // record length inside cannot make it allocate without bound
        let expected = usize::try_from(header.uncompressed_size).unwrap_or(usize::MAX);
        if header.compression.is_empty() {
            self.records_in(data, offset);
            return;
        }
        let mut records = std::mem::take(&mut self.scratch);
        if !self.decompress_whole(&header.compression, data, expected, &mut records) {
            // damaged: keep what decompresses
            records = partial_decompress(&header.compression, data, expected);
            if records.len() < expected {
                self.warnings.push(
                    Position::Byte { offset },
                    format!(
                        "chunk damaged: {} of its {expected} bytes decompress; the records in them are kept",
                        records.len()
                    ),
                );
            }
        }
        self.records_in(&records, offset);
        self.scratch = records;
    }

    /// Decompresses a whole chunk of `expected` bytes into `out` (reused);
    /// false when it does not decompress to exactly that size.
    fn decompress_whole(
        &mut self,
        compression: &str,
        data: &[u8],
        expected: usize,
        out: &mut Vec<u8>,
    ) -> bool {
        out.clear();
        if out.try_reserve_exact(expected).is_err() {
            return false;
        }
        match compression {
            "zstd" => {
                if self.zstd.is_none() {
                    self.zstd = zstd::bulk::Decompressor::new().ok();
                }
                let Some(z) = self.zstd.as_mut() else {
                    return false;
                };
                matches!(z.decompress_to_buffer(data, out), Ok(n) if n == expected)
            }
            "lz4" => {
                use std::io::Read;
                let Ok(d) = lz4::Decoder::new(data) else {
                    return false;
                };
                // one byte more than expected tells a longer stream
                let limit = u64::try_from(expected)
                    .unwrap_or(u64::MAX)
                    .saturating_add(1);
                matches!(d.take(limit).read_to_end(out), Ok(n) if n == expected)
            }
            _ => false,
        }
    }

    /// Reads the records of a decompressed chunk (messages located at the chunk's offset).
    fn records_in(&mut self, records: &[u8], offset: u64) {
        let mut pos = 0usize;
        let mut fields = Vec::new();
        while pos < records.len() {
            let (op, range) = match record_at(records, pos) {
                Ok(r) => r,
                Err(e) => {
                    self.warnings.push(
                        Position::Byte { offset },
                        format!("chunk damaged at its byte {pos}: {e}; the rest of this chunk is skipped"),
                    );
                    break;
                }
            };
            pos = range.end;
            if let Some((chan, log_time, publish_time, data)) =
                message_fields(op, &records[range.clone()])
            {
                // the common record, read here without building a Record
                self.message(chan, log_time, publish_time, data, offset, &mut fields);
                continue;
            }
            match parse(op, &records[range]) {
                Ok(Some(rec)) => {
                    self.record(rec, offset, true);
                }
                Ok(None) => {}
                Err(e) => self.warnings.push(
                    Position::Byte { offset },
                    format!("damaged record (opcode 0x{op:02x}) at chunk byte {pos}: {e}; skipped"),
                ),
            }
        }
    }
}

const OP_FOOTER: u8 = 0x02;
const OP_SCHEMA: u8 = 0x03;
const OP_CHANNEL: u8 = 0x04;
const OP_MESSAGE: u8 = 0x05;
const OP_CHUNK: u8 = 0x06;
const OP_CHUNK_INDEX: u8 = 0x08;
const OP_DATA_END: u8 = 0x0F;

/// Checks the length prefixes of a record body before `mcap` parses it: its
/// parser reserves a string's or map's declared length up front, so a
/// damaged length would allocate up to 4 GiB (found by fuzzing).
fn lengths_ok(op: u8, body: &[u8]) -> bool {
    let mut c = Cursor { buf: body, pos: 0 };
    let string = |c: &mut Cursor<'_>| -> Option<()> {
        let n = c.u32()? as usize;
        c.take(n).map(|_| ())
    };
    let ok = (|| -> Option<()> {
        match op {
            OP_SCHEMA => {
                c.take(2)?;
                string(&mut c)?;
                string(&mut c)?;
                string(&mut c)?; // data: u32-prefixed bytes
            }
            OP_CHANNEL => {
                c.take(4)?;
                string(&mut c)?;
                string(&mut c)?;
                let n = c.u32()? as usize;
                let map = c.take(n)?;
                let mut m = Cursor { buf: map, pos: 0 };
                while m.pos < map.len() {
                    string(&mut m)?;
                    string(&mut m)?;
                }
            }
            OP_MESSAGE => {
                c.take(22)?;
            }
            OP_CHUNK => {
                c.take(28)?;
                string(&mut c)?;
                let n = usize::try_from(c.u64()?).ok()?;
                c.take(n)?;
            }
            OP_CHUNK_INDEX => {
                c.take(32)?;
                let n = c.u32()? as usize;
                if !n.is_multiple_of(10) {
                    return None;
                }
                c.take(n)?;
                c.take(8)?;
                string(&mut c)?;
                c.take(16)?;
            }
            OP_FOOTER => {
                c.take(20)?;
            }
            OP_DATA_END => {
                c.take(4)?;
            }
            _ => return None,
        }
        Some(())
    })();
    ok.is_some()
}

/// A message record's channel id, log time, publish time and data (the
/// fields `mcap` would parse: u16, u32 sequence, u64, u64, the rest).
fn message_fields(op: u8, body: &[u8]) -> Option<(u16, u64, u64, &[u8])> {
    if op != OP_MESSAGE {
        return None;
    }
    let head = body.get(..22)?;
    let u64_at = |i: usize| {
        let mut a = [0u8; 8];
        a.copy_from_slice(&head[i..i + 8]);
        u64::from_le_bytes(a)
    };
    Some((
        u16::from_le_bytes([head[0], head[1]]),
        u64_at(6),
        u64_at(14),
        &body[22..],
    ))
}

/// Parses the records the importer uses; `Ok(None)` for every other kind
/// (skipped unparsed), `Err` for a damaged one.
fn parse(op: u8, body: &[u8]) -> Result<Option<Record<'_>>, String> {
    if !used(op) {
        return Ok(None);
    }
    if !lengths_ok(op, body) {
        return Err(format!(
            "a length inside the record (opcode 0x{op:02x}) runs past its {} bytes",
            body.len()
        ));
    }
    ::mcap::read::parse_record(op, body)
        .map(Some)
        .map_err(|e| e.to_string())
}

type SummaryParts = (
    Vec<(u16, SchemaRec)>,
    Vec<::mcap::records::Channel>,
    Vec<::mcap::records::ChunkIndex>,
);

/// Reads the summary section through the footer: schemas, channels and
/// chunk indexes. `Ok(None)` when the file has no summary; `Err` (the outer
/// one) only for a read error.
fn read_summary<R: Read + Seek>(
    win: &mut ByteWindow<R>,
) -> std::io::Result<Result<Option<SummaryParts>, String>> {
    let footer_len = 1 + 8 + 20;
    let len = win.len();
    let no_footer = "the file does not end with a footer and the MCAP magic";
    if len < (MAGIC.len() * 2 + footer_len) as u64 {
        return Ok(Err(no_footer.into()));
    }
    let at = len - (MAGIC.len() + footer_len) as u64;
    let tail = win.get(at, len)?;
    if !tail.ends_with(MAGIC) {
        return Ok(Err(no_footer.into()));
    }
    let footer = match record_at(tail, 0) {
        Ok((OP_FOOTER, body)) if body.len() == 20 => &tail[body],
        Ok(_) => return Ok(Err(format!("expected the footer record at byte {at}"))),
        Err(e) => return Ok(Err(e)),
    };
    let mut c = Cursor {
        buf: footer,
        pos: 0,
    };
    let start = c.u64().unwrap_or(0);
    if start == 0 {
        return Ok(Ok(None));
    }
    if start < MAGIC.len() as u64 || start > at {
        return Ok(Err(format!(
            "the footer's summary start {start} is outside the file"
        )));
    }
    // the summary section (its size grows with the chunk count, not the data)
    let buf = win.get(start, len)?;
    let end = usize::try_from(at - start).unwrap_or(usize::MAX);
    let (mut schemas, mut channels, mut chunks) = (Vec::new(), Vec::new(), Vec::new());
    let mut pos = 0usize;
    while pos < end {
        let (op, range) = match record_at(buf, pos) {
            Ok(r) => r,
            Err(e) => return Ok(Err(e)),
        };
        pos = range.end;
        match parse(op, &buf[range]) {
            Ok(Some(Record::Schema { header, data })) => schemas.push((
                header.id,
                SchemaRec {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            )),
            Ok(Some(Record::Channel(ch))) => channels.push(ch),
            Ok(Some(Record::ChunkIndex(ci))) => chunks.push(ci),
            Ok(_) => {}
            Err(e) => {
                return Ok(Err(format!(
                    "summary record at byte {}: {e}",
                    start + pos as u64
                )));
            }
        }
    }
    Ok(Ok(Some((schemas, channels, chunks))))
}

/// Largest uncompressed/compressed ratio believed in a chunk header (zstd's
/// practical maximum for very repetitive data is far below this).
const MAX_CHUNK_RATIO: u64 = 1024;

/// Reads little-endian integers and MCAP strings from a slice, bounds-checked.
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.buf.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }
    fn u64(&mut self) -> Option<u64> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Some(u64::from_le_bytes(a))
    }
    fn u32(&mut self) -> Option<u32> {
        let mut a = [0u8; 4];
        a.copy_from_slice(self.take(4)?);
        Some(u32::from_le_bytes(a))
    }
}

/// Decompresses as much of a cut-short stream as possible.
fn partial_decompress(compression: &str, data: &[u8], limit: usize) -> Vec<u8> {
    use std::io::Read;
    fn drain<R: Read>(mut r: R, limit: usize) -> Vec<u8> {
        let mut out = Vec::new();
        let mut buf = [0u8; 16 * 1024];
        while out.len() < limit {
            match r.read(&mut buf) {
                Ok(0) | Err(_) => break,
                Ok(n) => out.extend_from_slice(&buf[..n]),
            }
        }
        out.truncate(limit);
        out
    }
    match compression {
        "" => data[..data.len().min(limit)].to_vec(),
        "zstd" => match zstd::stream::read::Decoder::new(data) {
            Ok(d) => drain(d, limit),
            Err(_) => Vec::new(),
        },
        "lz4" => match lz4::Decoder::new(data) {
            Ok(d) => drain(d, limit),
            Err(_) => Vec::new(),
        },
        _ => Vec::new(),
    }
}

impl State {
    /// Recovers the complete records at the start of a truncated chunk
    /// (`body` is what the file holds of the chunk record's body).
    fn salvage_chunk(&mut self, body: &[u8], offset: u64) -> u64 {
        let mut c = Cursor { buf: body, pos: 0 };
        let header = (|| {
            let _start = c.u64()?;
            let _end = c.u64()?;
            let uncompressed = c.u64()?;
            let _crc = c.u32()?;
            let n = c.u32()? as usize;
            let comp = String::from_utf8_lossy(c.take(n)?).into_owned();
            let _compressed = c.u64()?;
            Some((uncompressed, comp))
        })();
        let Some((uncompressed, comp)) = header else {
            return 0;
        };
        // never trust the size field for more than the data could hold
        let limit = usize::try_from(uncompressed)
            .unwrap_or(usize::MAX)
            .min(body.len().saturating_mul(64).max(1 << 20));
        let data = partial_decompress(&comp, &body[c.pos..], limit);
        let before = self.messages;
        // the cut record at the end is expected: keep the complete ones quietly
        let mut pos = 0usize;
        while let Ok((op, range)) = record_at(&data, pos) {
            pos = range.end;
            if let Ok(Some(rec)) = parse(op, &data[range]) {
                self.record(rec, offset, true);
            }
        }
        self.messages - before
    }
}

fn cdr_stamp(v: &Value) -> Option<f64> {
    match v {
        Value::Struct(fs) if fs.len() == 2 => Some(fs[0].as_f64()? + fs[1].as_f64()? * 1e-9),
        _ => None,
    }
}

/// Reads one top-level record at `offset`: (opcode, body range) or why not.
fn record_at(buf: &[u8], offset: usize) -> Result<(u8, std::ops::Range<usize>), String> {
    let left = buf.len().saturating_sub(offset);
    if left < 9 {
        return Err(format!(
            "expected a record header (opcode + 8-byte length), found {left} bytes: the file is truncated"
        ));
    }
    let op = buf[offset];
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&buf[offset + 1..offset + 9]);
    let len = u64::from_le_bytes(len_bytes);
    let start = offset + 9;
    if len > (buf.len() - start) as u64 {
        return Err(format!(
            "record (opcode 0x{op:02x}) of {len} bytes, but only {} bytes are left: the file is truncated",
            buf.len() - start
        ));
    }
    Ok((op, start..start + len as usize))
}

/// Where a top-level record at `offset` of the file lies: (opcode, body
/// start, body end), or why it cannot be read (the messages of [`record_at`]).
fn record_header<R: Read + Seek>(
    win: &mut ByteWindow<R>,
    offset: u64,
) -> std::io::Result<Result<(u8, u64, u64), String>> {
    let len = win.len();
    let head = win.get(offset, offset.saturating_add(9))?;
    if head.len() < 9 {
        return Ok(Err(format!(
            "expected a record header (opcode + 8-byte length), found {} bytes: the file is truncated",
            head.len()
        )));
    }
    let op = head[0];
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&head[1..9]);
    let body_len = u64::from_le_bytes(len_bytes);
    let start = offset + 9;
    if body_len > len - start {
        return Ok(Err(format!(
            "record (opcode 0x{op:02x}) of {body_len} bytes, but only {} bytes are left: the file is truncated",
            len - start
        )));
    }
    Ok(Ok((op, start, start + body_len)))
}

/// Whether the importer reads records of this opcode (others are skipped unread).
fn used(op: u8) -> bool {
    [
        OP_SCHEMA,
        OP_CHANNEL,
        OP_MESSAGE,
        OP_CHUNK,
        OP_CHUNK_INDEX,
        OP_FOOTER,
        OP_DATA_END,
    ]
    .contains(&op)
}

/// Bytes read at a time; the read buffer holds about this much, or one
/// record (a chunk) when it is larger.
const BLOCK_BYTES: usize = 1 << 20;
/// At most this much of a cut-short chunk is read to recover its records.
const SALVAGE_BYTES: u64 = 64 << 20;

/// Reads an MCAP file held in memory (the file is named `path` in messages).
pub fn import_bytes(buf: &[u8], path: &Path, map: &RecorderMap) -> Result<Recording, ImportError> {
    import_reader(std::io::Cursor::new(buf), path, map)
}

/// Reads an MCAP file from a seekable source a record at a time: memory is
/// the read buffer (a block, or the largest chunk), one decompressed chunk
/// and the mapped samples, not the file size. With a summary, only the
/// chunks that hold a mapped channel are read (by their index); without one
/// the records are walked from the start.
pub fn import_reader<R: Read + Seek>(
    source: R,
    path: &Path,
    map: &RecorderMap,
) -> Result<Recording, ImportError> {
    import_reader_stats(source, path, map).map(|(r, _)| r)
}

/// The buffers an MCAP read needed (bounded by the chunk size, not the file).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct McapStats {
    /// Largest read buffer: a block, or the largest record read whole (a chunk).
    pub peak_buffer_bytes: u64,
    /// Largest decompressed chunk buffer.
    pub peak_chunk_bytes: u64,
}

/// [`import_reader`], also saying how large its buffers grew.
pub fn import_reader_stats<R: Read + Seek>(
    source: R,
    path: &Path,
    map: &RecorderMap,
) -> Result<(Recording, McapStats), ImportError> {
    let io = |e| ImportError::io(path, e);
    let mut win = ByteWindow::new(source, BLOCK_BYTES, 0).map_err(io)?;
    if !win
        .get(0, MAGIC.len() as u64)
        .map_err(io)?
        .starts_with(MAGIC)
    {
        return Err(ImportError::Incompatible {
            file: path.to_path_buf(),
            format: Format::Mcap,
            reason: "expected the MCAP magic 89 4D 43 41 50 30 0D 0A at byte 0".into(),
        });
    }
    let resolved: Vec<ResolvedChannel> = map.resolve()?;
    let mut by_topic: HashMap<String, Vec<usize>> = HashMap::new();
    for (k, rc) in resolved.iter().enumerate() {
        if let Some(t) = &rc.spec.topic {
            by_topic.entry(t.clone()).or_default().push(k);
        }
    }
    let channels = resolved.iter().map(ResolvedChannel::new_channel).collect();
    let mut st = State {
        opts: map.mcap.clone().unwrap_or(McapOptions {
            time: McapTime::LogTime,
            stamp_field: None,
            time_offset_s: 0.0,
        }),
        resolved,
        by_topic,
        channels,
        schemas: HashMap::new(),
        chans: ChanMap::default(),
        warnings: Warnings::new(path),
        messages: 0,
        missing: HashMap::new(),
        scratch: Vec::new(),
        sample_buf: Vec::new(),
        cdr_slots: Vec::new(),
        zstd: None,
    };

    // indexed read when there is a summary with chunk indexes
    let summary = match read_summary(&mut win).map_err(io)? {
        Ok(s) => s,
        Err(e) => {
            st.warnings.push(
                Position::File,
                format!(
                    "no readable summary ({e}); reading the file linearly to recover its messages"
                ),
            );
            None
        }
    };
    let mut indexed = false;
    if let Some((schemas, chans, chunk_indexes)) = summary.filter(|s| !s.2.is_empty()) {
        indexed = true;
        for (id, sc) in schemas {
            st.schemas.insert(id, sc);
        }
        for c in chans {
            st.chans.insert(
                c.id,
                ChanRec {
                    mapped: st.by_topic.contains_key(&c.topic),
                    topic: c.topic,
                    schema_id: c.schema_id,
                    encoding: c.message_encoding,
                    decoder: None,
                },
            );
        }
        let wanted: Vec<u16> = st
            .chans
            .iter()
            .filter(|(_, c)| c.mapped)
            .map(|(id, _)| *id)
            .collect();
        let mut idx = chunk_indexes;
        idx.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        for ci in &idx {
            if !ci.message_index_offsets.is_empty()
                && !ci.message_index_offsets.keys().any(|k| wanted.contains(k))
            {
                continue;
            }
            let offset = ci.chunk_start_offset;
            let parsed = match record_header(&mut win, offset).map_err(io)? {
                Ok((op, start, end)) => Ok((op, win.get(start, end).map_err(io)?)),
                Err(e) => Err(e),
            }
            .and_then(|(op, body)| parse(op, body));
            match parsed {
                Ok(Some(Record::Chunk { header, data })) => st.chunk(header, &data, offset),
                Ok(_) => st.warnings.push(
                    Position::Byte { offset },
                    "the chunk index points at a record that is not a chunk; skipped",
                ),
                Err(e) => st.warnings.push(
                    Position::Byte { offset },
                    format!("indexed chunk: {e}; skipped"),
                ),
            }
        }
    }
    if !indexed {
        let len = win.len();
        let mut offset = MAGIC.len() as u64;
        // the header record must come first; after that, any record
        loop {
            if offset == len {
                st.warnings.push(
                    Position::Byte { offset },
                    "the file ends without a footer (truncated); messages up to here were read",
                );
                break;
            }
            let (op, start, end) = match record_header(&mut win, offset).map_err(io)? {
                Ok(r) => r,
                Err(e) if win.get(offset, offset + 1).map_err(io)? == [OP_CHUNK] => {
                    // a chunk cut short: decompress what is there and keep its whole records
                    // (at most SALVAGE_BYTES of it: a damaged length in a
                    // large file must not pull the rest of it into memory)
                    let from = (offset + 9).min(len);
                    let rest = win
                        .get(from, from.saturating_add(SALVAGE_BYTES))
                        .map_err(io)?;
                    let n = st.salvage_chunk(rest, offset);
                    st.warnings.push(
                        Position::Byte { offset },
                        format!("{e}; {n} messages recovered from the start of this chunk"),
                    );
                    break;
                }
                Err(e) => {
                    st.warnings.push(
                        Position::Byte { offset },
                        format!("{e}; messages before this point were read"),
                    );
                    break;
                }
            };
            if used(op) {
                match parse(op, win.get(start, end).map_err(io)?) {
                    Ok(Some(rec)) => {
                        if !st.record(rec, offset, false) {
                            break;
                        }
                    }
                    Ok(None) => {}
                    Err(e) => st.warnings.push(
                        Position::Byte { offset },
                        format!("damaged record (opcode 0x{op:02x}): {e}; skipped"),
                    ),
                }
            }
            offset = end;
        }
    }
    let mut missing: Vec<(usize, (u64, Position))> = st.missing.drain().collect();
    missing.sort_by_key(|(k, _)| *k);
    for (k, (n, first)) in missing {
        let rc = &st.resolved[k];
        st.warnings.push(
            first,
            format!(
                "field '{}' (channel '{}') is absent from {n} messages of its topic, the first here \
                 (e.g. an array shorter than the index)",
                rc.spec.field.as_deref().unwrap_or(""),
                rc.name
            ),
        );
    }
    for c in &mut st.channels {
        c.sort_by_time();
    }
    if st.messages == 0 && !st.by_topic.is_empty() {
        st.warnings.push(
            Position::File,
            format!(
                "no message on any mapped topic ({})",
                st.by_topic.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        );
    }
    let stats = McapStats {
        peak_buffer_bytes: win.peak_bytes() as u64,
        peak_chunk_bytes: st.scratch.capacity() as u64,
    };
    Ok((
        Recording {
            source: path.to_path_buf(),
            format: Format::Mcap,
            channels: st.channels,
            warnings: st.warnings.finish(),
        },
        stats,
    ))
}
