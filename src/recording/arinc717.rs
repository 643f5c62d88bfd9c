//! ARINC 717 raw flight-data-recorder frames: frame layouts as data, and the
//! reader.
//!
//! An ARINC 717 stream is a sequence of subframes of `words_per_second`
//! 12-bit words (64, 128, 256, 512 or 1024); one subframe lasts one second and
//! four subframes make a frame. Word 1 of each subframe is its sync word
//! (0x247, 0x5B8, 0xA47, 0xDB8 by default). A superframe counter in a fixed
//! word counts frames modulo the superframe cycle, so parameters recorded
//! once per superframe can be placed. A parameter occupies one or more parts
//! (word, bit range) in some or all subframes; its rate follows from the
//! layout. Formats: BNR (binary, optionally two's complement with the sign in
//! the top bit), BCD (4-bit digits), discrete (the raw bits); calibration
//! turns the raw count into engineering units (a polynomial or a breakpoint
//! table).
//!
//! Two file forms are read: 16-bit-aligned words (each word in the low 12
//! bits of a little-endian u16; what most FDR download tools write) and a
//! packed 12-bit bitstream (two words in three bytes, least significant bit
//! first). The reader looks for two consecutive sync words one subframe
//! apart (at any byte for aligned files, at any bit for bitstreams), then
//! reads subframe by subframe. A subframe whose sync word is wrong while the
//! next subframe's is right is skipped as damaged (position and count
//! reported); when neither is found, sync is lost, reported, and searched for
//! again from there on. Sample times come from the stream position (one
//! second per subframe), so the time base survives damaged and lost
//! subframes.
//!
//! The file is streamed through a [`ByteWindow`] (about 1 MiB at a time),
//! so memory is that buffer and the mapped samples, not the file size
//! (issue 4, "Speed"). Each subframe's words are unpacked once, and the
//! samples are taken through per-subframe slot tables (which parameter's
//! parts sit in which words) built from the layout before reading. The
//! channels whose slots are all plain (one part, BNR or discrete, identity
//! or linear calibration, no superframe selection) and whose parameter has
//! no range to check are decoded a batch of 64 subframes at a time, slot by
//! slot over the batch (`BlockChannel`): the same samples in the same
//! order, without the per-sample branches and vector pushes of the slot
//! loop.

use super::channel_map::ResolvedChannel;
use super::window::ByteWindow;
use super::{Channel, Format, ImportError, Importer, Position, RecorderMap, Recording, Warnings};
use crate::units;
use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

/// Default sync words of subframes 1–4.
pub const DEFAULT_SYNC: [u16; 4] = [0x247, 0x5B8, 0xA47, 0xDB8];

/// How words are stored in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WordFormat {
    /// Each word in the low 12 bits of a little-endian 16-bit unit.
    Aligned16,
    /// A continuous bitstream of 12-bit words, least significant bit first
    /// (two words in three bytes).
    Packed12,
}

impl WordFormat {
    fn stride_bits(self) -> usize {
        match self {
            WordFormat::Aligned16 => 16,
            WordFormat::Packed12 => 12,
        }
    }
    fn search_step_bits(self) -> usize {
        match self {
            WordFormat::Aligned16 => 8,
            WordFormat::Packed12 => 1,
        }
    }
    pub fn parse(s: &str) -> Option<WordFormat> {
        match s {
            "aligned16" => Some(WordFormat::Aligned16),
            "packed12" => Some(WordFormat::Packed12),
            _ => None,
        }
    }
}

fn default_sync() -> Vec<u16> {
    DEFAULT_SYNC.to_vec()
}

/// The whole layout file.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layout {
    pub layout: LayoutInfo,
    #[serde(default)]
    pub superframe: Option<SuperframeCounter>,
    #[serde(default, rename = "parameter")]
    pub parameters: Vec<Parameter>,
    #[serde(skip)]
    pub path: PathBuf,
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutInfo {
    pub name: String,
    /// Words per subframe (= per second): 64, 128, 256, 512 or 1024.
    pub words_per_second: u32,
    /// Sync words of subframes 1..4.
    #[serde(default = "default_sync")]
    pub sync_words: Vec<u16>,
}

/// Where the superframe (frame) counter is.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuperframeCounter {
    /// Subframe (1..4) holding the counter.
    pub subframe: u8,
    /// Word (2..words_per_second).
    pub word: u32,
    /// Bit range `[lsb, msb]`, 1-based (bit 1 = least significant).
    pub bits: [u8; 2],
    /// Frames per superframe (the counter counts 0..cycle-1).
    pub cycle: u32,
}

/// Parameter encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// Binary; with `signed = true` two's complement, sign in the top bit.
    Bnr,
    /// Binary-coded decimal: 4-bit digits, least significant digit in the low bits.
    Bcd,
    /// The raw bits as an unsigned number (discretes, packed flags).
    Discrete,
}

/// One part of a parameter: a word and a bit range in it.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// Word within the subframe (2..=words_per_second; word 1 is the sync word).
    /// For a parameter sampled in several words, the offset from the sample's word.
    #[serde(default)]
    pub word: Option<u32>,
    #[serde(default)]
    pub word_offset: Option<u32>,
    /// `[lsb, msb]`, 1-based.
    pub bits: [u8; 2],
}

/// Raw count → engineering units.
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum Calibration {
    /// `eng = c[0] + c[1]·raw + c[2]·raw² + …`
    Polynomial(Vec<f64>),
    /// Breakpoints `[raw, eng]`, raw increasing; linear between, clamped outside.
    Table(Vec<[f64; 2]>),
}

#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    pub name: String,
    /// Engineering unit after calibration.
    pub unit: String,
    #[serde(default = "bnr")]
    pub encoding: Encoding,
    #[serde(default)]
    pub signed: bool,
    /// Subframes (1..4) the parameter is in; default all four.
    #[serde(default)]
    pub subframes: Option<Vec<u8>>,
    /// Words of the subframe a sample starts at (one sample per word listed).
    #[serde(default)]
    pub words: Vec<u32>,
    /// Bit range for single-part parameters.
    #[serde(default)]
    pub bits: Option<[u8; 2]>,
    /// Parts, most significant first, for parameters spread over words.
    #[serde(default)]
    pub parts: Vec<Part>,
    /// Recorded only in the frame whose superframe counter equals this.
    #[serde(default)]
    pub superframe_frame: Option<u32>,
    /// Default: `polynomial = [0, 1]` (raw count = engineering value).
    #[serde(default)]
    pub calibration: Option<Calibration>,
    /// Engineering range; values outside are reported and dropped.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
}

fn bnr() -> Encoding {
    Encoding::Bnr
}

/// A parameter checked and flattened: its sample slots and bit parts.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledParam {
    pub index: usize,
    pub subframes: Vec<u8>,
    /// Sample slots: word positions (1-based) of the first part.
    pub words: Vec<u32>,
    /// (word offset from the slot word, lsb, msb), most significant first.
    pub parts: Vec<(i64, u8, u8)>,
    pub total_bits: u32,
}

impl Layout {
    pub fn load(path: &Path) -> Result<Layout, ImportError> {
        let text = std::fs::read_to_string(path).map_err(|e| ImportError::io(path, e))?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Layout, ImportError> {
        let mut l: Layout = super::channel_map::parse_definition(text, path)?;
        l.path = path.to_path_buf();
        l.compile()?;
        Ok(l)
    }

    fn err(&self, message: String) -> ImportError {
        ImportError::Map {
            file: self.path.clone(),
            at: Position::File,
            message,
        }
    }

    /// Checks the layout and flattens every parameter.
    pub fn compile(&self) -> Result<Vec<CompiledParam>, ImportError> {
        let wps = self.layout.words_per_second;
        if ![64, 128, 256, 512, 1024].contains(&wps) {
            return Err(self.err(format!(
                "words_per_second must be 64, 128, 256, 512 or 1024, found {wps}"
            )));
        }
        if self.layout.sync_words.len() != 4 || self.layout.sync_words.iter().any(|&s| s > 0xFFF) {
            return Err(self.err("sync_words must be four 12-bit words".into()));
        }
        if let Some(sf) = &self.superframe {
            if !(1..=4).contains(&sf.subframe) || !(2..=wps).contains(&sf.word) {
                return Err(self.err(format!(
                    "superframe counter at subframe {} word {}: expected subframe 1..4, word 2..{wps}",
                    sf.subframe, sf.word
                )));
            }
            check_bits(sf.bits).map_err(|m| self.err(format!("superframe counter: {m}")))?;
            let width = u32::from(sf.bits[1] - sf.bits[0] + 1);
            if sf.cycle == 0 || u64::from(sf.cycle) > 1u64 << width {
                return Err(self.err(format!(
                    "superframe cycle {} does not fit in {width} bits",
                    sf.cycle
                )));
            }
        }
        let mut out = Vec::new();
        for (index, p) in self.parameters.iter().enumerate() {
            let e = |m: String| self.err(format!("parameter '{}': {m}", p.name));
            units::unit(&p.unit).map_err(|u| e(u.to_string()))?;
            let subframes = p.subframes.clone().unwrap_or(vec![1, 2, 3, 4]);
            if subframes.is_empty() || subframes.iter().any(|s| !(1..=4).contains(s)) {
                return Err(e("subframes must be in 1..4".into()));
            }
            let mut parts = Vec::new();
            let words: Vec<u32>;
            if p.parts.is_empty() {
                let bits = p.bits.unwrap_or([1, 12]);
                check_bits(bits).map_err(&e)?;
                parts.push((0i64, bits[0], bits[1]));
                words = p.words.clone();
            } else {
                if p.bits.is_some() {
                    return Err(e("give `bits` or `parts`, not both".into()));
                }
                let first_word = p.parts[0].word;
                words = match (first_word, p.words.is_empty()) {
                    (Some(w), true) => vec![w],
                    (None, false) => p.words.clone(),
                    _ => {
                        return Err(e(
                            "parts: give the first part's `word`, or `words` with each part's `word_offset`".into(),
                        ));
                    }
                };
                for part in &p.parts {
                    check_bits(part.bits).map_err(&e)?;
                    let off = match (part.word, part.word_offset, first_word) {
                        (Some(w), None, Some(w0)) => i64::from(w) - i64::from(w0),
                        (None, Some(o), None) => i64::from(o),
                        _ => {
                            return Err(e(
                                "every part has `word` (absolute) or every part `word_offset`"
                                    .into(),
                            ));
                        }
                    };
                    parts.push((off, part.bits[0], part.bits[1]));
                }
            }
            if words.is_empty() {
                return Err(e("no `words` to sample the parameter in".into()));
            }
            for &w in &words {
                for &(off, _, _) in &parts {
                    let ww = i64::from(w) + off;
                    if ww < 2 || ww > i64::from(wps) {
                        return Err(e(format!(
                            "word {ww} is outside 2..{wps} (word 1 holds the sync word)"
                        )));
                    }
                }
            }
            let total_bits: u32 = parts.iter().map(|&(_, a, b)| u32::from(b - a + 1)).sum();
            if total_bits > 48 {
                return Err(e(format!("{total_bits} bits: at most 48")));
            }
            if p.encoding == Encoding::Bcd && p.signed {
                return Err(e("BCD parameters are unsigned here".into()));
            }
            if p.superframe_frame.is_some() {
                match &self.superframe {
                    None => return Err(e("superframe_frame needs a [superframe] counter".into())),
                    Some(sf) if p.superframe_frame >= Some(sf.cycle) => {
                        return Err(e(format!(
                            "superframe_frame must be below the cycle {}",
                            sf.cycle
                        )));
                    }
                    _ => {}
                }
            }
            match &p.calibration {
                Some(Calibration::Polynomial(c))
                    if c.is_empty() || c.iter().any(|x| !x.is_finite()) =>
                {
                    return Err(e("calibration polynomial needs finite coefficients".into()));
                }
                Some(Calibration::Table(t))
                    if t.len() < 2
                        || t.windows(2).any(|w| {
                            w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater)
                        })
                        || t.iter().any(|r| !r[1].is_finite()) =>
                {
                    return Err(e(
                        "calibration table needs ≥ 2 rows with raw increasing".into()
                    ));
                }
                _ => {}
            }
            out.push(CompiledParam {
                index,
                subframes,
                words,
                parts,
                total_bits,
            });
        }
        // two parameters must not claim the same bits
        let mut owner: std::collections::HashMap<(u8, i64, u8), &str> = Default::default();
        for c in &out {
            let p = &self.parameters[c.index];
            for &s in &c.subframes {
                for &w in &c.words {
                    for &(off, lo, hi) in &c.parts {
                        for b in lo..=hi {
                            let key = (s, i64::from(w) + off, b);
                            if p.superframe_frame.is_some() {
                                continue; // shared between frames by design
                            }
                            if let Some(other) = owner.insert(key, &p.name) {
                                return Err(self.err(format!(
                                    "parameters '{other}' and '{}' both use subframe {s} word {} bit {b}",
                                    p.name, key.1
                                )));
                            }
                        }
                    }
                }
            }
        }
        Ok(out)
    }

    pub fn sync(&self, subframe0: usize) -> u16 {
        self.layout.sync_words[subframe0 % 4]
    }
}

fn check_bits(bits: [u8; 2]) -> Result<(), String> {
    if bits[0] < 1 || bits[1] > 12 || bits[0] > bits[1] {
        return Err(format!(
            "bits [{}, {}]: expected [lsb, msb] with 1 <= lsb <= msb <= 12",
            bits[0], bits[1]
        ));
    }
    Ok(())
}

/// Extracts bits `lo..=hi` (1-based) of a 12-bit word.
pub fn field(word: u16, lo: u8, hi: u8) -> u64 {
    let width = u32::from(hi - lo + 1);
    (u64::from(word) >> (lo - 1)) & ((1u64 << width) - 1)
}

impl Parameter {
    /// Raw assembled bits → the raw count (sign, BCD applied).
    pub fn raw_count(&self, bits: u64, total_bits: u32) -> Option<f64> {
        match self.encoding {
            Encoding::Bnr if self.signed => {
                let sign = 1u64 << (total_bits - 1);
                let v = if bits & sign != 0 {
                    bits as i64 - (1i64 << total_bits)
                } else {
                    bits as i64
                };
                Some(v as f64)
            }
            Encoding::Bnr | Encoding::Discrete => Some(bits as f64),
            Encoding::Bcd => {
                let mut v = 0u64;
                let mut mul = 1u64;
                let mut b = bits;
                let mut left = total_bits;
                while left > 0 {
                    let d = b & 0xF;
                    if d > 9 {
                        return None;
                    }
                    v += d * mul;
                    mul *= 10;
                    b >>= 4;
                    left = left.saturating_sub(4);
                }
                Some(v as f64)
            }
        }
    }

    /// Raw count range `(min, max)` the bits can hold.
    pub fn count_range(&self, total_bits: u32) -> (f64, f64) {
        match self.encoding {
            Encoding::Bnr if self.signed => (
                -((1u64 << (total_bits - 1)) as f64),
                ((1u64 << (total_bits - 1)) - 1) as f64,
            ),
            Encoding::Bcd => {
                let full = total_bits / 4;
                let top = total_bits % 4;
                let max = (10f64.powi(full as i32) - 1.0)
                    + if top > 0 {
                        (((1u64 << top) - 1).min(9)) as f64 * 10f64.powi(full as i32)
                    } else {
                        0.0
                    };
                (0.0, max)
            }
            _ => (0.0, ((1u64 << total_bits) - 1) as f64),
        }
    }

    /// Raw count → bits (inverse of [`raw_count`](Self::raw_count)).
    pub fn count_bits(&self, count: f64, total_bits: u32) -> u64 {
        let (lo, hi) = self.count_range(total_bits);
        let c = count.round().clamp(lo, hi) as i64;
        match self.encoding {
            Encoding::Bnr if self.signed => (c as u64) & ((1u64 << total_bits) - 1),
            Encoding::Bcd => {
                let mut v = c as u64;
                let mut out = 0u64;
                let mut shift = 0;
                while v > 0 && shift < 48 {
                    out |= (v % 10) << shift;
                    v /= 10;
                    shift += 4;
                }
                out
            }
            _ => c as u64,
        }
    }

    /// Raw count → engineering value.
    pub fn calibrate(&self, count: f64) -> f64 {
        match &self.calibration {
            None => count,
            // the fold below for two coefficients, written out (same arithmetic)
            Some(Calibration::Polynomial(c)) if c.len() == 2 => c[1] * count + c[0],
            Some(Calibration::Polynomial(c)) => c.iter().rev().fold(0.0, |acc, &k| acc * count + k),
            Some(Calibration::Table(t)) => {
                let i = t.partition_point(|r| r[0] <= count);
                if i == 0 {
                    t[0][1]
                } else if i == t.len() {
                    t[t.len() - 1][1]
                } else {
                    let (a, b) = (t[i - 1], t[i]);
                    a[1] + (count - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
                }
            }
        }
    }

    /// Engineering value → raw count (nearest count), within the count range.
    pub fn uncalibrate(&self, eng: f64, total_bits: u32) -> f64 {
        let (lo, hi) = self.count_range(total_bits);
        let count = match &self.calibration {
            None => eng,
            Some(Calibration::Polynomial(c)) if c.len() <= 2 => {
                let slope = c.get(1).copied().unwrap_or(0.0);
                if slope == 0.0 {
                    lo
                } else {
                    (eng - c[0]) / slope
                }
            }
            _ => {
                // monotonic search over the count range (bisection on f(count) - eng)
                let f = |x: f64| self.calibrate(x) - eng;
                let (mut a, mut b) = (lo, hi);
                let increasing = self.calibrate(hi) >= self.calibrate(lo);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if (f(m) < 0.0) == increasing {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                0.5 * (a + b)
            }
        };
        // pick the neighbouring count that calibrates closest
        let c0 = count.floor().clamp(lo, hi);
        let c1 = count.ceil().clamp(lo, hi);
        if (self.calibrate(c0) - eng).abs() <= (self.calibrate(c1) - eng).abs() {
            c0
        } else {
            c1
        }
    }

    /// The largest engineering step of one count (the resolution), over the range.
    pub fn resolution(&self, total_bits: u32) -> f64 {
        let (lo, hi) = self.count_range(total_bits);
        match &self.calibration {
            None => 1.0,
            Some(Calibration::Polynomial(c)) if c.len() <= 2 => {
                c.get(1).copied().unwrap_or(0.0).abs()
            }
            _ => {
                let n = 4096.0_f64.min(hi - lo);
                let step = (hi - lo) / n;
                let mut worst: f64 = 0.0;
                let mut x = lo;
                while x < hi {
                    worst = worst.max((self.calibrate(x + 1.0) - self.calibrate(x)).abs());
                    x += step;
                }
                worst
            }
        }
    }
}

/// Reads words from the raw bytes at bit positions.
pub struct WordReader<'a> {
    pub bytes: &'a [u8],
    pub format: WordFormat,
}

impl WordReader<'_> {
    pub fn total_bits(&self) -> usize {
        self.bytes.len() * 8
    }

    /// The 12-bit word starting at bit `pos`, if the file holds it.
    pub fn word(&self, pos: usize) -> Option<u16> {
        match self.format {
            WordFormat::Aligned16 => {
                if !pos.is_multiple_of(8) {
                    return None;
                }
                let i = pos / 8;
                let b = self.bytes.get(i..i + 2)?;
                Some(u16::from_le_bytes([b[0], b[1]]) & 0x0FFF)
            }
            WordFormat::Packed12 => {
                if pos + 12 > self.total_bits() {
                    return None;
                }
                let byte = pos / 8;
                let shift = pos % 8;
                let mut v: u32 = 0;
                for k in 0..3 {
                    v |= u32::from(*self.bytes.get(byte + k).unwrap_or(&0)) << (8 * k);
                }
                Some(((v >> shift) & 0x0FFF) as u16)
            }
        }
    }

    /// All words of a subframe starting at bit `pos` into `out` (one per
    /// element; 0 where the bytes end).
    pub fn words_into(&self, pos: usize, out: &mut [u16]) {
        match self.format {
            WordFormat::Aligned16 if pos.is_multiple_of(8) => {
                let from = self.bytes.get(pos / 8..).unwrap_or(&[]);
                // a plain zip over byte pairs (vectorizes), zeros past the end
                let (pairs, _) = from.as_chunks::<2>();
                for (w, b) in out.iter_mut().zip(pairs) {
                    *w = u16::from_le_bytes(*b) & 0x0FFF;
                }
                for w in out.iter_mut().skip(pairs.len()) {
                    *w = 0;
                }
            }
            // the whole subframe and one byte more in the file: each word from the
            // three bytes at its first bit, without the per-byte checks of `word`
            // the whole subframe and one byte more in the file: every pair of
            // words is the 24 bits at the same shift in the next three bytes
            // (and the first bits of the fourth)
            WordFormat::Packed12 if (pos + out.len() * 12) / 8 + 2 < self.bytes.len() => {
                let bytes = &self.bytes[pos / 8..];
                let first = pos % 8;
                let n = out.len();
                let mut pairs = out.chunks_exact_mut(2);
                for (pair, b) in (&mut pairs).zip(bytes.windows(4).step_by(3)) {
                    let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) >> first;
                    pair[0] = (v & 0x0FFF) as u16;
                    pair[1] = ((v >> 12) & 0x0FFF) as u16;
                }
                let done = n - pairs.into_remainder().len();
                for (k, w) in out.iter_mut().enumerate().skip(done) {
                    let bit = first + 12 * k;
                    let b = &bytes[bit / 8..bit / 8 + 3];
                    let v = u32::from(b[0]) | u32::from(b[1]) << 8 | u32::from(b[2]) << 16;
                    *w = ((v >> (bit % 8)) & 0x0FFF) as u16;
                }
            }
            _ => {
                let stride = self.format.stride_bits();
                for (k, w) in out.iter_mut().enumerate() {
                    *w = self.word(pos + k * stride).unwrap_or(0);
                }
            }
        }
    }
}

/// What the reader found, besides the samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameStats {
    pub subframes_read: u64,
    pub subframes_damaged: u64,
    pub sync_losses: u64,
    pub bytes_skipped: u64,
    /// The largest the read buffer was (bounded, whatever the file size).
    pub peak_buffer_bytes: u64,
}

/// The ARINC 717 importer.
pub struct Arinc717Importer;

impl Importer for Arinc717Importer {
    fn format(&self) -> Format {
        Format::Arinc717
    }
    /// Raw frames have no magic: any binary data may be; the reader decides.
    fn probe(&self, head: &[u8]) -> bool {
        !head.is_empty()
    }
    fn import(&self, path: &Path, map: &RecorderMap) -> Result<Recording, ImportError> {
        let file = std::fs::File::open(path).map_err(|e| ImportError::io(path, e))?;
        let layout = load_layout(map)?;
        import_reader(file, path, map, &layout).map(|(r, _)| r)
    }
}

/// The layout a map names in `[arinc717] layout`.
pub fn load_layout(map: &RecorderMap) -> Result<Layout, ImportError> {
    let opts = map.arinc717.as_ref().ok_or_else(|| ImportError::Map {
        file: map.path.clone(),
        at: Position::File,
        message: "the map has no [arinc717] section naming a frame layout".into(),
    })?;
    Layout::load(&map.dir().join(&opts.layout))
}

/// Bytes read at a time; the read buffer stays near this size.
const BLOCK_BYTES: usize = 1 << 20;
/// Bytes kept behind the current subframe: a sync search starts up to half a
/// subframe (at most 1024 words × 16 bits / 2 = 1 KiB) back.
const KEEP_BEHIND_BYTES: usize = 4096;
/// Sync search positions examined per window request (bits).
const SCAN_BITS: usize = 8 * (BLOCK_BYTES / 2);

struct Target {
    param: usize,
    compiled: usize,
    channel: usize,
}

/// One sample slot of a subframe, with everything the decode loop needs
/// at hand: the parameter and channel, its word, its parts
/// (`parts[range]`) and the slot's time within the subframe.
struct Slot<'a> {
    param: &'a Parameter,
    resolved: &'a ResolvedChannel,
    channel: usize,
    /// Taken only in the frame whose superframe counter equals this.
    superframe_frame: Option<u64>,
    total_bits: u32,
    calibration: SlotCalibration,
    word: u32,
    parts: std::ops::Range<usize>,
    /// The common slot without the general decode (`None`: the general one).
    plain: Option<PlainSlot>,
    dt_s: f64,
}

/// The common slot, decoded in a few operations without branches: one
/// part, a BNR or discrete count (a signed BNR by sign extension), an
/// identity or linear calibration, no superframe selection. The same
/// numbers as the general path: the sign extension is its two's
/// complement (`bits - 2^n` when the top bit is set), the identity is
/// `1 · count + 0` (exact for an integer count).
#[derive(Clone, Copy)]
struct PlainSlot {
    part: SlotPart,
    /// `64 - total bits` for a signed BNR, else 0.
    sign_shift: u32,
    c0: f64,
    c1: f64,
}

impl PlainSlot {
    fn of(p: &Parameter, part: SlotPart, total_bits: u32) -> Option<PlainSlot> {
        let (c0, c1) = match SlotCalibration::of(p) {
            SlotCalibration::Identity => (0.0, 1.0),
            SlotCalibration::Linear { c0, c1 } => (c0, c1),
            SlotCalibration::General => return None,
        };
        let sign_shift = match p.encoding {
            Encoding::Bnr if p.signed => 64u32.checked_sub(total_bits)?,
            Encoding::Bnr | Encoding::Discrete => 0,
            Encoding::Bcd => return None,
        };
        (p.superframe_frame.is_none() && (1..=16).contains(&total_bits)).then_some(PlainSlot {
            part,
            sign_shift,
            c0,
            c1,
        })
    }

    /// The engineering value from the subframe's words.
    fn eng(&self, words: &[u16]) -> f64 {
        self.eng_of_word(words.get(self.part.word0).copied().unwrap_or(0))
    }

    /// The engineering value from the slot's word.
    fn eng_of_word(&self, word: u16) -> f64 {
        let bits = u64::from((word >> self.part.shift) & self.part.mask);
        let count = ((bits << self.sign_shift) as i64 >> self.sign_shift) as f64;
        self.c1 * count + self.c0
    }
}

/// A part resolved for one slot: zero-based word index, bit shift, width.
#[derive(Clone, Copy)]
struct SlotPart {
    word0: usize,
    shift: u8,
    width: u8,
    /// `width` ones.
    mask: u16,
}

/// A parameter's calibration as the decode loop applies it: the common
/// cases without the match on the layout's data (same arithmetic as
/// [`Parameter::calibrate`]).
#[derive(Clone, Copy)]
enum SlotCalibration {
    Identity,
    /// `c1 · count + c0`
    Linear {
        c0: f64,
        c1: f64,
    },
    /// Anything else: [`Parameter::calibrate`].
    General,
}

impl SlotCalibration {
    fn of(p: &Parameter) -> SlotCalibration {
        match &p.calibration {
            None => SlotCalibration::Identity,
            Some(Calibration::Polynomial(c)) if c.len() == 2 => {
                SlotCalibration::Linear { c0: c[0], c1: c[1] }
            }
            _ => SlotCalibration::General,
        }
    }

    fn apply(self, p: &Parameter, count: f64) -> f64 {
        match self {
            SlotCalibration::Identity => count,
            SlotCalibration::Linear { c0, c1 } => c1 * count + c0,
            SlotCalibration::General => p.calibrate(count),
        }
    }
}

/// The per-subframe tables (subframes 1..4): every sample slot in the
/// order the samples are taken (targets in map order, then their words).
fn slot_tables<'a>(
    targets: &[Target],
    compiled: &[CompiledParam],
    layout: &'a Layout,
    resolved: &'a [ResolvedChannel],
    wps: usize,
) -> ([Vec<Slot<'a>>; 4], Vec<SlotPart>) {
    let mut slots: [Vec<Slot>; 4] = Default::default();
    let mut parts = Vec::new();
    for (k, table) in slots.iter_mut().enumerate() {
        for tg in targets {
            let cp = &compiled[tg.compiled];
            let (Some(param), Some(rc)) =
                (layout.parameters.get(tg.param), resolved.get(tg.channel))
            else {
                continue;
            };
            if !cp.subframes.contains(&((k + 1) as u8)) {
                continue;
            }
            for &w in &cp.words {
                let start = parts.len();
                for &(off, lo, hi) in &cp.parts {
                    // compile() checked 2 <= w + off <= wps
                    let word0 = usize::try_from(i64::from(w) + off - 1).unwrap_or(0);
                    parts.push(SlotPart {
                        word0: word0.min(wps - 1),
                        shift: lo - 1,
                        width: hi - lo + 1,
                        mask: ((1u32 << (hi - lo + 1)) - 1) as u16,
                    });
                }
                let plain = match &parts[start..] {
                    [one] => PlainSlot::of(param, *one, cp.total_bits),
                    _ => None,
                };
                table.push(Slot {
                    param,
                    resolved: rc,
                    channel: tg.channel,
                    superframe_frame: param.superframe_frame.map(u64::from),
                    total_bits: cp.total_bits,
                    calibration: SlotCalibration::of(param),
                    word: w,
                    parts: start..parts.len(),
                    plain,
                    dt_s: f64::from(w - 1) / wps as f64,
                });
            }
        }
    }
    (slots, parts)
}

/// A channel whose every slot is a plain one and whose parameter has no
/// range to check (so no sample is dropped or reported): its samples are
/// decoded a [`Batch`] of subframes at a time, slot by slot, each slot's
/// decode constants held over the batch's subframes of its identity —
/// instead of subframe by subframe through the slot table, where a
/// parameter has only one to eight slots in a subframe. The same numbers in
/// the same order as the slot table's loop.
struct BlockChannel<'a> {
    channel: usize,
    resolved: &'a ResolvedChannel,
    /// Its slots in subframes 1..4, in the slot table's order: the plain
    /// decode and the slot's time within the subframe.
    slots: [Vec<(PlainSlot, f64)>; 4],
}

/// Takes the [`BlockChannel`]s' slots out of the slot tables.
fn block_channels<'a>(tables: &mut [Vec<Slot<'a>>; 4]) -> Vec<BlockChannel<'a>> {
    let mut blocks: Vec<BlockChannel<'a>> = Vec::new();
    let mut general = std::collections::BTreeSet::new();
    for s in tables.iter().flatten() {
        if s.plain.is_none() || s.param.range.is_some() {
            general.insert(s.channel);
        }
    }
    for (k, table) in tables.iter_mut().enumerate() {
        table.retain(|s| {
            let Some(plain) = s.plain.filter(|_| !general.contains(&s.channel)) else {
                return true;
            };
            let i = match blocks.iter().position(|b| b.channel == s.channel) {
                Some(i) => i,
                None => {
                    blocks.push(BlockChannel {
                        channel: s.channel,
                        resolved: s.resolved,
                        slots: Default::default(),
                    });
                    blocks.len() - 1
                }
            };
            if let Some(slots) = blocks.get_mut(i).and_then(|b| b.slots.get_mut(k)) {
                slots.push((plain, s.dt_s));
            }
            false
        });
    }
    blocks
}

/// Subframes read whose [`BlockChannel`] samples are not yet decoded: their
/// words (`words_per_second` each), identities (subframe 0..3 of the frame)
/// and start times.
struct Batch {
    wps: usize,
    /// [`BATCH_SUBFRAMES`] subframes' words; the first
    /// `identities.len()` hold the batch.
    words: Vec<u16>,
    identities: Vec<usize>,
    t_subs: Vec<f64>,
    /// Scratch of [`decode_into`](Self::decode_into): for one channel, its
    /// subframes of each identity in the batch as (index of the subframe's
    /// first sample in the channel's share, subframe start time, index of
    /// the subframe's first word); and the share's times and values.
    rows: [Vec<(usize, f64, usize)>; 4],
    times: Vec<f64>,
    values: Vec<f64>,
}

/// Subframes per [`Batch`] (16 KiB of words at 128 words per second).
const BATCH_SUBFRAMES: usize = 64;

impl Batch {
    fn new(wps: usize) -> Batch {
        Batch {
            wps,
            words: vec![0; BATCH_SUBFRAMES * wps],
            identities: Vec::with_capacity(BATCH_SUBFRAMES),
            t_subs: Vec::with_capacity(BATCH_SUBFRAMES),
            rows: Default::default(),
            times: Vec::new(),
            values: Vec::new(),
        }
    }

    /// The next subframe's words, to be filled (every word) and closed with
    /// [`close_subframe`](Self::close_subframe); the batch is never full
    /// here ([`decode_into`](Self::decode_into) empties a full one).
    fn next_words(&mut self) -> &mut [u16] {
        let start = self.identities.len() * self.wps;
        &mut self.words[start..start + self.wps]
    }

    /// The subframe whose words [`next_words`](Self::next_words) holds is
    /// subframe `identity` (0..3) of its frame, starting at `t_sub`.
    fn close_subframe(&mut self, identity: usize, t_sub: f64) {
        self.identities.push(identity);
        self.t_subs.push(t_sub);
    }

    fn is_full(&self) -> bool {
        self.identities.len() >= BATCH_SUBFRAMES
    }

    /// Appends the batch's samples of every block channel and empties it.
    fn decode_into(&mut self, blocks: &[BlockChannel], channels: &mut [Channel]) {
        for b in blocks {
            let Some(c) = channels.get_mut(b.channel) else {
                continue;
            };
            for rows in &mut self.rows {
                rows.clear();
            }
            let mut n = 0;
            for (i, (&k, &t_sub)) in self.identities.iter().zip(&self.t_subs).enumerate() {
                if let (Some(rows), Some(slots)) = (self.rows.get_mut(k), b.slots.get(k)) {
                    rows.push((n, t_sub, i * self.wps));
                    n += slots.len();
                }
            }
            if self.times.len() < n {
                self.times.resize(n, 0.0);
                self.values.resize(n, 0.0);
            }
            let (times, values) = (&mut self.times[..n], &mut self.values[..n]);
            decode_share(b, &self.rows, &self.words, times, values);
            c.times.extend_from_slice(times);
            c.values.extend_from_slice(values);
        }
        self.identities.clear();
        self.t_subs.clear();
    }
}

/// One block channel's samples of a batch into `times` and `values` (its
/// share, in order: subframe by subframe, slot by slot), a slot at a time
/// over the batch's subframes of the slot's identity (`rows`, as in
/// [`Batch::rows`]).
fn decode_share(
    b: &BlockChannel,
    rows: &[Vec<(usize, f64, usize)>; 4],
    words: &[u16],
    times: &mut [f64],
    values: &mut [f64],
) {
    for (slots, rows) in b.slots.iter().zip(rows) {
        for (j, (plain, dt_s)) in slots.iter().enumerate() {
            for &(first, t_sub, word0) in rows {
                let word = words.get(word0 + plain.part.word0).copied().unwrap_or(0);
                if let (Some(t), Some(v)) = (times.get_mut(first + j), values.get_mut(first + j)) {
                    *t = t_sub + dt_s;
                    *v = b.resolved.to_si(plain.eng_of_word(word));
                }
            }
        }
    }
}

/// One slot of parameter `p` with the single part `bits` (`[lsb, msb]`)
/// decoded from `word` both ways, for the test that compares them:
/// `(plain path, None when the slot is not a plain one; general path, None
/// when the count is not valid BCD)`.
#[doc(hidden)]
pub fn decode_both_ways(p: &Parameter, bits: [u8; 2], word: u16) -> (Option<f64>, Option<f64>) {
    let [lo, hi] = bits;
    if check_bits(bits).is_err() {
        return (None, None);
    }
    let width = hi - lo + 1;
    let part = SlotPart {
        word0: 0,
        shift: lo - 1,
        width,
        mask: ((1u32 << width) - 1) as u16,
    };
    let total_bits = u32::from(width);
    let plain = PlainSlot::of(p, part, total_bits).map(|s| s.eng(&[word]));
    let general = p
        .raw_count(u64::from((word >> part.shift) & part.mask), total_bits)
        .map(|count| SlotCalibration::of(p).apply(p, count));
    (plain, general)
}

/// Finds a lock: a sync word at `pos` and the next subframe's sync one subframe later.
fn find_sync<R: Read + Seek>(
    w: &mut ByteWindow<R>,
    format: WordFormat,
    layout: &Layout,
    from: usize,
    sub_bits: usize,
) -> std::io::Result<Option<(usize, usize)>> {
    find_sync_before(w, format, layout, from, sub_bits, usize::MAX)
}

/// [`find_sync`] considering only lock positions below `limit` (bits).
fn find_sync_before<R: Read + Seek>(
    w: &mut ByteWindow<R>,
    format: WordFormat,
    layout: &Layout,
    from: usize,
    sub_bits: usize,
    limit: usize,
) -> std::io::Result<Option<(usize, usize)>> {
    let step = format.search_step_bits();
    let total = total_bits(w);
    let last_start = limit.min(total);
    let mut pos = from.div_ceil(step) * step;
    while pos + 12 <= total && pos < last_start {
        // a block of positions, with the next subframe's sync word after it
        let block_end = pos.saturating_add(SCAN_BITS).min(last_start);
        let start_byte = pos / 8;
        let end_byte = (block_end + sub_bits + 24) / 8 + 1;
        let r = WordReader {
            bytes: w.get(start_byte as u64, end_byte as u64)?,
            format,
        };
        let base = start_byte * 8;
        while pos + 12 <= total && pos < block_end {
            let lp = pos - base;
            if let Some(word) = r.word(lp)
                && let Some(k) = layout.layout.sync_words.iter().position(|&s| s == word)
            {
                match r.word(lp + sub_bits) {
                    Some(next) if next == layout.sync(k + 1) => return Ok(Some((pos, k))),
                    // the last subframe of the file: one sync word is all there is
                    None if pos + sub_bits <= total => return Ok(Some((pos, k))),
                    _ => {}
                }
            }
            pos += step;
        }
    }
    Ok(None)
}

fn total_bits<R>(w: &ByteWindow<R>) -> usize {
    usize::try_from(w.len())
        .unwrap_or(usize::MAX / 8)
        .saturating_mul(8)
}

/// Reads raw frames held in memory (the file is named `path` in messages).
pub fn import_bytes(
    bytes: &[u8],
    path: &Path,
    map: &RecorderMap,
    layout: &Layout,
) -> Result<(Recording, FrameStats), ImportError> {
    import_reader(std::io::Cursor::new(bytes), path, map, layout)
}

/// Reads raw frames from a seekable source, a block at a time: memory is the
/// read buffer (about [`BLOCK_BYTES`]) and the mapped samples, not the file.
pub fn import_reader<R: Read + Seek>(
    source: R,
    path: &Path,
    map: &RecorderMap,
    layout: &Layout,
) -> Result<(Recording, FrameStats), ImportError> {
    let io = |e| ImportError::io(path, e);
    let mut win = ByteWindow::new(source, BLOCK_BYTES, KEEP_BEHIND_BYTES).map_err(io)?;
    let compiled = layout.compile()?;
    let resolved: Vec<ResolvedChannel> = map.resolve()?;
    let mut channels: Vec<Channel> = resolved.iter().map(ResolvedChannel::new_channel).collect();
    let mut targets = Vec::new();
    for (ci, rc) in resolved.iter().enumerate() {
        let Some(src) = &rc.spec.source else { continue };
        let Some(pi) = layout.parameters.iter().position(|p| &p.name == src) else {
            return Err(ImportError::Map {
                file: map.path.clone(),
                at: Position::File,
                message: format!(
                    "channel '{}': parameter '{src}' is not in the layout {}",
                    rc.name,
                    layout.path.display()
                ),
            });
        };
        let p = &layout.parameters[pi];
        let lu = units::unit(&p.unit).map_err(|e| ImportError::Map {
            file: layout.path.clone(),
            at: Position::File,
            message: format!("parameter '{}': {e}", p.name),
        })?;
        if lu.dimension != rc.source_unit.dimension {
            return Err(ImportError::Map {
                file: map.path.clone(),
                at: Position::File,
                message: format!(
                    "channel '{}': unit '{}' is a {}, but layout parameter '{src}' is in '{}' ({})",
                    rc.name, rc.spec.unit, rc.source_unit.dimension, p.unit, lu.dimension
                ),
            });
        }
        let k = pi; // compile() keeps the parameters' order
        let cp = &compiled[k];
        channels[ci].resolution_si =
            Some((rc.to_si(p.resolution(cp.total_bits)) - rc.to_si(0.0)).abs());
        targets.push(Target {
            param: pi,
            compiled: k,
            channel: ci,
        });
    }
    let opts = map.arinc717.as_ref();
    let forced = match opts.and_then(|o| o.word_format.as_deref()) {
        None => None,
        Some(s) => Some(WordFormat::parse(s).ok_or_else(|| ImportError::Map {
            file: map.path.clone(),
            at: Position::File,
            message: format!(
                "arinc717.word_format must be \"aligned16\" or \"packed12\", found '{s}'"
            ),
        })?),
    };
    let wps = layout.layout.words_per_second as usize;
    // detect the word format: the one that finds a sync first
    let format = match forced {
        Some(f) => f,
        None => {
            // a lock within the first 8 subframes (a wrong format never locks;
            // searching all of a large file bit by bit would take seconds)
            let mut found = None;
            for limit in [8 * wps * 16, usize::MAX] {
                // then, for long leading junk, the whole file
                let a =
                    find_sync_before(&mut win, WordFormat::Aligned16, layout, 0, wps * 16, limit)
                        .map_err(io)?;
                let p =
                    find_sync_before(&mut win, WordFormat::Packed12, layout, 0, wps * 12, limit)
                        .map_err(io)?;
                found = match (a, p) {
                    (Some((pa, _)), Some((pp, _))) if pp < pa => Some(WordFormat::Packed12),
                    (Some(_), _) => Some(WordFormat::Aligned16),
                    (None, Some(_)) => Some(WordFormat::Packed12),
                    (None, None) => None,
                };
                if found.is_some() {
                    break;
                }
            }
            match found {
                Some(f) => f,
                None => {
                    return Err(ImportError::format(
                        path,
                        Position::Byte { offset: 0 },
                        format!(
                            "no ARINC 717 sync found: expected two of the sync words {} one subframe \
                             ({wps} words) apart, as 16-bit-aligned words or a packed 12-bit bitstream",
                            layout
                                .layout
                                .sync_words
                                .iter()
                                .map(|s| format!("0x{s:03X}"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
        }
    };
    let stride = format.stride_bits();
    let sub_bits = wps * stride;
    let total = total_bits(&win);
    let mut warnings = Warnings::new(path);
    let mut stats = FrameStats::default();
    let start_time = opts.map(|o| o.start_time_s).unwrap_or(0.0);

    let Some((first, k0)) = find_sync(&mut win, format, layout, 0, sub_bits).map_err(io)? else {
        return Err(ImportError::format(
            path,
            Position::Byte { offset: 0 },
            "no ARINC 717 sync found with the word format of the map",
        ));
    };
    if first > 0 {
        stats.bytes_skipped += (first / 8) as u64;
        warnings.push(
            Position::Byte { offset: 0 },
            format!("{} bytes before the first sync word skipped", first / 8),
        );
    }
    let (mut slots, slot_parts) = slot_tables(&targets, &compiled, layout, &resolved, wps);
    // room for every sample the rest of the file can hold (the mapped
    // channels' size, not the file's)
    let subframes_left = (total - first) / sub_bits + 1;
    let mut expected = vec![0usize; channels.len()];
    for table in &slots {
        for s in table {
            let per_cycle = match (s.superframe_frame, &layout.superframe) {
                (Some(_), Some(sf)) => sf.cycle.max(1) as usize,
                _ => 1,
            };
            expected[s.channel] += subframes_left / 4 / per_cycle + 1;
        }
    }
    for (c, n) in channels.iter_mut().zip(expected) {
        c.reserve_samples(n);
    }
    let blocks = block_channels(&mut slots);
    let mut batch = Batch::new(wps);
    // subframe index (from the start of the first frame) of a stream position
    let mut origin = first as f64 - (k0 * sub_bits) as f64;
    let index_of = |pos: usize, origin: f64| -> u64 {
        ((pos as f64 - origin) / sub_bits as f64).round().max(0.0) as u64
    };
    let frame_pos = |idx: u64, pos: usize, word: Option<u32>| Position::Frame {
        frame: idx / 4 + 1,
        subframe: (idx % 4) as u8 + 1,
        word,
        byte_offset: (pos / 8) as u64,
    };

    let mut pos = first;
    let mut last_good: Option<usize> = None;
    let mut frame_counter: Option<(u64, u64)> = None; // (frame index, counter value)
    let mut current_counter: Option<u64> = None;
    while pos + sub_bits <= total {
        let idx = index_of(pos, origin);
        let k = (idx % 4) as usize;
        let expected = layout.sync(k);
        // this subframe and the next one's sync word
        let start_byte = pos / 8;
        let r = WordReader {
            bytes: win
                .get(start_byte as u64, ((pos + sub_bits + 24) / 8 + 1) as u64)
                .map_err(io)?,
            format,
        };
        let lp = pos - start_byte * 8;
        let here = r.word(lp);
        if here != Some(expected) {
            let next_ok = r.word(lp + sub_bits) == Some(layout.sync(k + 1));
            if next_ok {
                stats.subframes_damaged += 1;
                warnings.push(
                    frame_pos(idx, pos, Some(1)),
                    format!(
                        "damaged subframe skipped: sync word {} where 0x{expected:03X} was expected",
                        here.map(|w| format!("0x{w:03X}")).unwrap_or("(none)".into())
                    ),
                );
                pos += sub_bits;
                continue;
            }
            stats.sync_losses += 1;
            let lost_at = pos;
            // search from half a subframe back: a bit slip or dropped bytes
            // move the next sync word earlier than expected
            let from = (pos.saturating_sub(sub_bits / 2)).max(last_good.map_or(0, |g| g + 1));
            match find_sync(&mut win, format, layout, from, sub_bits).map_err(io)? {
                Some((p2, k2)) => {
                    // the subframe index nearest the stream position that has
                    // the identity of the sync word found
                    let mut new_idx = index_of(p2, origin).saturating_sub(1).max(idx);
                    while (new_idx % 4) as usize != k2 {
                        new_idx += 1;
                    }
                    let skipped = new_idx.saturating_sub(idx);
                    stats.subframes_damaged += skipped;
                    stats.bytes_skipped += (p2.abs_diff(lost_at) / 8) as u64;
                    warnings.push(
                        frame_pos(idx, lost_at, Some(1)),
                        format!(
                            "sync lost (found {} where 0x{expected:03X} was expected); re-acquired at byte {} \
                             (frame {}, subframe {}), {skipped} subframes skipped",
                            here.map(|w| format!("0x{w:03X}")).unwrap_or("(none)".into()),
                            p2 / 8,
                            new_idx / 4 + 1,
                            k2 + 1
                        ),
                    );
                    // realign the origin so times follow the stream position
                    origin = p2 as f64 - new_idx as f64 * sub_bits as f64;
                    pos = p2;
                    continue;
                }
                None => {
                    warnings.push(
                        frame_pos(idx, lost_at, Some(1)),
                        format!(
                            "sync lost (found {} where 0x{expected:03X} was expected) and not found again; \
                             the last {} bytes are not read",
                            here.map(|w| format!("0x{w:03X}")).unwrap_or("(none)".into()),
                            (total - lost_at) / 8
                        ),
                    );
                    break;
                }
            }
        }
        stats.subframes_read += 1;
        last_good = Some(pos);
        // the whole subframe is in the file (pos + sub_bits <= total)
        let words = batch.next_words();
        r.words_into(lp, words);
        let words = &*words;
        let frame = idx / 4;
        // superframe counter
        if let Some(sf) = &layout.superframe
            && usize::from(sf.subframe - 1) == k
        {
            let w = words.get(sf.word as usize - 1).copied().unwrap_or(0);
            let c = field(w, sf.bits[0], sf.bits[1]);
            if let Some((f_prev, c_prev)) = frame_counter {
                let expect = (c_prev + (frame - f_prev)) % u64::from(sf.cycle);
                if c != expect {
                    warnings.push(
                        frame_pos(idx, pos, Some(sf.word)),
                        format!("superframe counter {c}, expected {expect}"),
                    );
                }
            }
            frame_counter = Some((frame, c));
            current_counter = Some(c);
        } else if let Some((f_prev, c_prev)) = frame_counter {
            current_counter = layout
                .superframe
                .as_ref()
                .map(|sf| (c_prev + frame.saturating_sub(f_prev)) % u64::from(sf.cycle));
        }
        let t_sub = start_time + idx as f64;
        let table = slots.get(k).map_or(&[][..], Vec::as_slice);
        for slot in table {
            let p = slot.param;
            let w = slot.word;
            let eng = match &slot.plain {
                Some(plain) => plain.eng(words),
                None => {
                    if slot.superframe_frame.is_some() && slot.superframe_frame != current_counter {
                        continue;
                    }
                    let mut bits = 0u64;
                    for sp in slot_parts.get(slot.parts.clone()).unwrap_or(&[]) {
                        let word = words.get(sp.word0).copied().unwrap_or(0);
                        bits = (bits << sp.width) | u64::from((word >> sp.shift) & sp.mask);
                    }
                    let Some(count) = p.raw_count(bits, slot.total_bits) else {
                        warnings.push(
                            frame_pos(idx, pos + (w as usize - 1) * stride, Some(w)),
                            format!(
                                "parameter '{}': 0x{bits:X} is not BCD; sample dropped",
                                p.name
                            ),
                        );
                        continue;
                    };
                    slot.calibration.apply(p, count)
                }
            };
            if let Some([lo, hi]) = p.range
                && !(lo..=hi).contains(&eng)
            {
                warnings.push(
                    frame_pos(idx, pos + (w as usize - 1) * stride, Some(w)),
                    format!(
                        "parameter '{}' = {eng} {}, outside its range {lo}..{hi}; sample dropped",
                        p.name, p.unit
                    ),
                );
                continue;
            }
            if let Some(c) = channels.get_mut(slot.channel) {
                c.times.push(t_sub + slot.dt_s);
                c.values.push(slot.resolved.to_si(eng));
            }
        }
        batch.close_subframe(k, t_sub);
        if batch.is_full() {
            batch.decode_into(&blocks, &mut channels);
        }
        pos += sub_bits;
    }
    let tail = total.saturating_sub(pos);
    if tail >= 8 * 2 && tail < sub_bits {
        warnings.push(
            Position::Byte {
                offset: (pos / 8) as u64,
            },
            format!(
                "{} bytes at the end are less than a subframe; not read",
                tail / 8
            ),
        );
    }
    if stats.subframes_damaged > 0 || stats.sync_losses > 0 {
        warnings.push(
            Position::File,
            format!(
                "{} subframes read, {} damaged or lost subframes skipped, {} sync losses",
                stats.subframes_read, stats.subframes_damaged, stats.sync_losses
            ),
        );
    }
    batch.decode_into(&blocks, &mut channels);
    for c in &mut channels {
        c.sort_by_time();
    }
    stats.peak_buffer_bytes = win.peak_bytes() as u64;
    Ok((
        Recording {
            source: path.to_path_buf(),
            format: Format::Arinc717,
            channels,
            warnings: warnings.finish(),
        },
        stats,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bnr_bcd_and_calibration() {
        let p = Parameter {
            name: "x".into(),
            unit: "deg".into(),
            encoding: Encoding::Bnr,
            signed: true,
            subframes: None,
            words: vec![2],
            bits: None,
            parts: vec![],
            superframe_frame: None,
            calibration: Some(Calibration::Polynomial(vec![0.0, 180.0 / 2048.0])),
            range: None,
        };
        assert_eq!(p.raw_count(0xFFF, 12), Some(-1.0));
        assert_eq!(p.raw_count(0x800, 12), Some(-2048.0));
        assert_eq!(p.count_bits(-1.0, 12), 0xFFF);
        assert!((p.calibrate(1024.0) - 90.0).abs() < 1e-12);
        assert_eq!(p.uncalibrate(90.0, 12), 1024.0);
        assert_eq!(p.uncalibrate(1000.0, 12), 2047.0); // clamped
        let mut b = p.clone();
        b.encoding = Encoding::Bcd;
        b.signed = false;
        b.calibration = None;
        assert_eq!(b.raw_count(0x359, 12), Some(359.0));
        assert_eq!(b.raw_count(0x3A9, 12), None);
        assert_eq!(b.count_bits(359.0, 12), 0x359);
        assert_eq!(b.count_range(11), (0.0, 799.0));
        let mut t = p.clone();
        t.signed = false;
        t.calibration = Some(Calibration::Table(vec![
            [0.0, 0.0],
            [1000.0, 10.0],
            [4095.0, 100.0],
        ]));
        assert!((t.calibrate(500.0) - 5.0).abs() < 1e-12);
        let c = t.uncalibrate(50.0, 12);
        assert!((t.calibrate(c) - 50.0).abs() <= 0.5 * t.resolution(12) + 1e-9);
    }

    #[test]
    fn packed_and_aligned_words() {
        let bytes = [0x47u8, 0x82, 0x5B, 0x00];
        let r = WordReader {
            bytes: &bytes,
            format: WordFormat::Packed12,
        };
        assert_eq!(r.word(0), Some(0x247));
        assert_eq!(r.word(12), Some(0x5B8));
        assert_eq!(r.word(24), None);
        let a = WordReader {
            bytes: &[0x47, 0x02, 0xB8, 0x05],
            format: WordFormat::Aligned16,
        };
        assert_eq!(a.word(0), Some(0x247));
        assert_eq!(a.word(16), Some(0x5B8));
        assert_eq!(a.word(8), Some(0x802 & 0xFFF));
    }

    #[test]
    fn packed_subframe_words_equal_word_by_word_reads() {
        // pseudo-random bytes; subframes starting at every bit offset, with the fast
        // path (room to spare) and the checked path (ending at the file's end)
        let mut x = 0x2545_F491_4F6C_DD1Du64;
        let bytes: Vec<u8> = (0..200)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        for len in [200, 97] {
            let r = WordReader {
                bytes: &bytes[..len],
                format: WordFormat::Packed12,
            };
            for pos in 0..24 {
                let mut out = [0u16; 64];
                r.words_into(pos, &mut out);
                for (k, w) in out.iter().enumerate() {
                    assert_eq!(
                        *w,
                        r.word(pos + 12 * k).unwrap_or(0),
                        "len {len} pos {pos} word {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn overlapping_bits_are_a_layout_error() {
        let text = "[layout]\nname = \"x\"\nwords_per_second = 64\n\
                    [[parameter]]\nname = \"A\"\nunit = \"1\"\nwords = [2]\nbits = [1, 8]\n\
                    [[parameter]]\nname = \"B\"\nunit = \"1\"\nwords = [2]\nbits = [8, 12]\n";
        let e = Layout::parse(text, Path::new("l.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("'A' and 'B' both use subframe 1 word 2 bit 8"),
            "{e}"
        );
    }
}
