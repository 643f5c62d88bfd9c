//! The mapped fields of a JSON message (MCAP `json` encoding, seed 001's
//! recorded time histories arriving as one small JSON object per message).
//!
//! Two readers give the same [`JsonMessage`]:
//! - [`JsonWant::read`] scans the message bytes once, keeps only the wanted
//!   keys (a tree built from the map's field paths) and validates every other
//!   value while skipping it: no DOM, no allocation, numbers converted by
//!   serde_json (so rounded as the DOM rounds them);
//! - [`JsonMessage::from_dom`] looks the paths up in a parsed
//!   `serde_json::Value` (array indices such as `a[2]` allowed).
//!
//! The fast reader declines (returns `None`) whenever its answer could differ
//! from the DOM's: invalid JSON, a wanted object that is not an object, a
//! duplicated wanted key, a value that is not a number, string or null, a
//! wanted string or any key with escapes, nesting deeper than
//! [`MAX_DEPTH`], a stamp it cannot read. The caller then uses the DOM, so results and
//! warnings are the same whichever reader ran (tested below).

use std::borrow::Cow;

/// A mapped field's value in one message.
#[derive(Debug, Clone, PartialEq)]
pub enum JsonField<'d> {
    Null,
    Number(f64),
    Text(Cow<'d, str>),
    /// Anything else (bool, object, array), as JSON text for the warning.
    Other(String),
}

impl JsonField<'_> {
    /// The value as JSON text (how a warning quotes it).
    pub fn to_json(&self) -> String {
        match self {
            JsonField::Null => "null".into(),
            JsonField::Number(x) => serde_json::Value::from(*x).to_string(),
            JsonField::Text(t) => serde_json::Value::from(t.as_ref()).to_string(),
            JsonField::Other(s) => s.clone(),
        }
    }
}

/// The wanted fields of one message: per path (in the decoder's order) its
/// value or `None` when absent, and the stamp in seconds when one was wanted
/// and found.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonMessage<'d> {
    pub stamp_s: Option<f64>,
    pub fields: Vec<Option<JsonField<'d>>>,
}

/// Follows `path` ("a.b[2]" segments, already split at dots) in a DOM.
pub fn json_get<'v>(v: &'v serde_json::Value, path: &[String]) -> Option<&'v serde_json::Value> {
    let mut cur = v;
    for seg in path {
        // "name[2][0]"
        let (name, rest) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg.as_str(), ""),
        };
        cur = cur.get(name)?;
        let mut rest = rest;
        while let Some(close) = rest.find(']') {
            let idx: usize = rest.get(1..close)?.parse().ok()?;
            cur = cur.get(idx)?;
            rest = &rest[close + 1..];
        }
    }
    Some(cur)
}

/// A stamp: seconds, or `{sec|secs, nanosec|nsec}` (ROS 1 and 2 names).
pub fn json_stamp(v: &serde_json::Value) -> Option<f64> {
    if let Some(x) = v.as_f64() {
        return Some(x);
    }
    let sec = v.get("sec").or_else(|| v.get("secs"))?.as_f64()?;
    let ns = v
        .get("nanosec")
        .or_else(|| v.get("nsec"))
        .and_then(|n| n.as_f64())
        .unwrap_or(0.0);
    Some(sec + ns * 1e-9)
}

impl<'d> JsonMessage<'d> {
    /// The wanted fields looked up in a parsed message.
    pub fn from_dom(
        v: &'d serde_json::Value,
        paths: &[(usize, Vec<String>)],
        stamp: Option<&[String]>,
    ) -> JsonMessage<'d> {
        let fields = paths
            .iter()
            .map(|(_, p)| {
                json_get(v, p).map(|x| match x {
                    serde_json::Value::Null => JsonField::Null,
                    serde_json::Value::Number(n) => n
                        .as_f64()
                        .map_or(JsonField::Other(x.to_string()), JsonField::Number),
                    serde_json::Value::String(s) => JsonField::Text(Cow::Borrowed(s)),
                    other => JsonField::Other(other.to_string()),
                })
            })
            .collect();
        JsonMessage {
            stamp_s: stamp.and_then(|sp| json_get(v, sp)).and_then(json_stamp),
            fields,
        }
    }
}

/// The tree of wanted keys of a topic's messages.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonWant {
    keys: Vec<(String, WantNode)>,
    /// Whether a stamp is among the wanted keys, here or below.
    wants_stamp: bool,
}

#[derive(Debug, Clone, PartialEq)]
enum WantNode {
    /// The value of these paths (indices into the decoder's paths).
    Field(Vec<usize>),
    Stamp,
    Object(JsonWant),
}

/// At most this many wanted keys in one object (a bit mask finds duplicates).
const MAX_KEYS_PER_OBJECT: usize = 64;

impl JsonWant {
    /// The tree for these paths and stamp path, or `None` when the fast
    /// reader cannot serve them (an array index, a path that is a prefix of
    /// another, too many keys in one object).
    pub fn build(paths: &[(usize, Vec<String>)], stamp: Option<&[String]>) -> Option<JsonWant> {
        let mut root = JsonWant {
            keys: Vec::new(),
            wants_stamp: false,
        };
        for (j, (_, p)) in paths.iter().enumerate() {
            root.insert(p, WantNode::Field(vec![j]))?;
        }
        if let Some(sp) = stamp {
            root.insert(sp, WantNode::Stamp)?;
            root.wants_stamp = true;
        }
        root.fits().then_some(root)
    }

    fn fits(&self) -> bool {
        self.keys.len() <= MAX_KEYS_PER_OBJECT
            && self.keys.iter().all(|(_, n)| match n {
                WantNode::Object(o) => o.fits(),
                _ => true,
            })
    }

    fn insert(&mut self, path: &[String], leaf: WantNode) -> Option<()> {
        let (first, rest) = path.split_first()?;
        if first.contains('[') || first.contains(']') {
            return None;
        }
        let Some(at) = self.keys.iter().position(|(k, _)| k == first) else {
            let node = if rest.is_empty() {
                leaf
            } else {
                let mut sub = JsonWant {
                    keys: Vec::new(),
                    wants_stamp: false,
                };
                sub.insert(rest, leaf)?;
                WantNode::Object(sub)
            };
            self.keys.push((first.clone(), node));
            return Some(());
        };
        match (&mut self.keys[at].1, rest.is_empty(), leaf) {
            (WantNode::Object(o), false, leaf) => o.insert(rest, leaf),
            (WantNode::Field(js), true, WantNode::Field(more)) => {
                js.extend(more);
                Some(())
            }
            _ => None,
        }
    }

    /// Reads the wanted fields of one message in one pass, or `None` when
    /// the DOM must decide (see the module doc).
    pub fn read<'d>(&self, data: &'d [u8], paths: usize) -> Option<JsonMessage<'d>> {
        let mut fields: Vec<_> = (0..paths).map(|_| None).collect();
        let stamp_s = self.read_into(data, &mut fields)?;
        Some(JsonMessage { stamp_s, fields })
    }

    /// [`read`](Self::read) into reused slots, one per path (a prefix of
    /// a buffer kept from message to message: no allocation, no resizing);
    /// `Some(stamp)` when it answers.
    pub fn read_into<'d>(
        &self,
        data: &'d [u8],
        fields: &mut [Option<JsonField<'d>>],
    ) -> Option<Option<f64>> {
        fields.fill(None);
        let mut sc = Scanner { b: data, i: 0 };
        sc.ws();
        let mut stamp = Stamp {
            wanted: self.wants_stamp,
            seconds: None,
        };
        sc.wanted_object(self, fields, &mut stamp, 0)?;
        sc.ws();
        (sc.i == data.len() && (stamp.seconds.is_some() || !stamp.wanted)).then_some(stamp.seconds)
    }
}

/// The stamp a message read wants and what was found.
struct Stamp {
    wanted: bool,
    seconds: Option<f64>,
}

/// Nesting deeper than this declines (serde_json refuses depth 128, and the
/// scanner must not recurse without bound on any input).
const MAX_DEPTH: usize = 100;

/// A number token longer than this (without an exponent) is checked for
/// range like one with an exponent (a long integer can overflow f64).
const LONG_NUMBER: usize = 300;

/// 2^53: every integer up to it is exact in an f64. A number whose decimal
/// significand (at most 19 digits) is at most this and whose power of ten is
/// at most 22 is converted by one multiplication or division of two exact
/// operands, which rounds correctly: the value every correct parser
/// (serde_json's included) gives. Other numbers are converted by serde_json
/// from their text.
const MAX_EXACT_INTEGER: u64 = 1 << 53;

/// The powers of ten exact in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The bytes that end a plain run inside a string: `"`, `\`, control
/// characters (invalid there) and non-ASCII bytes (UTF-8 to validate).
const STRING_STOP: [bool; 256] = {
    let mut t = [false; 256];
    let mut c = 0;
    while c < 256 {
        t[c] = c == b'"' as usize || c == b'\\' as usize || c < 0x20 || c >= 0x80;
        c += 1;
    }
    t
};

/// A byte repeated in each of a word's eight bytes.
const fn bytes8(c: u8) -> u64 {
    u64::from_le_bytes([c; 8])
}

/// The high bit of each byte of `word` (eight message bytes, the first in
/// the low byte) that is a [`STRING_STOP`] byte, and possibly of bytes after
/// the first such one: the lowest set bit marks the first stop byte exactly.
/// (Each test below is exact for the bytes before its own first hit, where
/// no borrow runs: `w - 0x01…` & `!w` flags a zero byte, `w - 0x20…` & `!w`
/// a byte below 0x20, the byte's own high bit one of 0x80 and above.)
#[inline]
fn stop_bits(word: u64) -> u64 {
    const ONES: u64 = bytes8(0x01);
    let quote = word ^ bytes8(b'"');
    let backslash = word ^ bytes8(b'\\');
    let zero_quote = quote.wrapping_sub(ONES) & !quote;
    let zero_backslash = backslash.wrapping_sub(ONES) & !backslash;
    let control = word.wrapping_sub(bytes8(0x20)) & !word;
    (zero_quote | zero_backslash | control | word) & bytes8(0x80)
}

/// The end of the run of decimal digits of `b` from `i`, each appended to
/// `significand` (wrapping past 19 digits).
#[inline]
fn digits_at(b: &[u8], mut i: usize, significand: &mut u64) -> usize {
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *significand = significand.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// The high bit of each byte of `word` that is not an ASCII digit (exact
/// byte by byte: with `a` the byte xor `'0'`, `(a & 0x7f) + 0x76` carries
/// into the high bit when `a & 0x7f` is 10 or more, and never into the next
/// byte).
#[inline]
fn non_digit_bits(word: u64) -> u64 {
    let a = word ^ bytes8(b'0');
    (((a & bytes8(0x7f)).wrapping_add(bytes8(0x76))) | a) & bytes8(0x80)
}

/// The end of the run of decimal digits of `b` from `i`: eight bytes at a
/// time while there are eight, then byte by byte.
#[inline(always)]
fn skip_digits_at(b: &[u8], mut i: usize) -> usize {
    while let Some(w) = b.get(i..i.saturating_add(8)) {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(w);
        let n = (non_digit_bits(u64::from_le_bytes(bytes)).trailing_zeros() / 8) as usize;
        i += n;
        if n < 8 {
            return i;
        }
    }
    while let Some(c) = b.get(i) {
        if !c.is_ascii_digit() {
            break;
        }
        i += 1;
    }
    i
}

/// Whether `a` and `b` hold the same bytes (a message's key against a
/// wanted one): from 8 bytes on, compared a word at a time (the last word
/// overlapping the one before) rather than by a call of `memcmp`.
#[inline]
fn same_bytes(a: &[u8], b: &[u8]) -> bool {
    let n = a.len();
    if n != b.len() {
        return false;
    }
    if n < 8 {
        return a == b;
    }
    let word = |s: &[u8], i: usize| {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(&s[i..i + 8]);
        u64::from_le_bytes(bytes)
    };
    let mut i = 0;
    while i + 8 < n {
        if word(a, i) != word(b, i) {
            return false;
        }
        i += 8;
    }
    word(a, n - 8) == word(b, n - 8)
}

/// How many bytes of `s` come before its first [`STRING_STOP`] byte (all of
/// them when it has none): eight at a time, then byte by byte.
#[inline]
fn plain_run(s: &[u8]) -> usize {
    let mut words = s.chunks_exact(8);
    let mut run = 0;
    for w in words.by_ref() {
        let mut bytes = [0u8; 8];
        bytes.copy_from_slice(w);
        let stops = stop_bits(u64::from_le_bytes(bytes));
        if stops != 0 {
            return run + (stops.trailing_zeros() / 8) as usize;
        }
        run += 8;
    }
    run + words
        .remainder()
        .iter()
        .position(|&c| STRING_STOP[usize::from(c)])
        .unwrap_or(words.remainder().len())
}

/// A strict scanner of one JSON text (RFC 8259 grammar) over the message
/// bytes: it reads the wanted keys and validates everything it skips, so
/// that it answers only where serde_json's DOM would give the same. Numbers
/// are converted by serde_json itself (the DOM's rounding).
struct Scanner<'d> {
    b: &'d [u8],
    i: usize,
}

impl<'d> Scanner<'d> {
    #[inline]
    fn ws(&mut self) {
        // (compact JSON has none: one comparison when the next byte is a token)
        while let Some(&c) = self.b.get(self.i) {
            if c > b' ' || !matches!(c, b' ' | b'\n' | b'\r' | b'\t') {
                break;
            }
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    fn eat(&mut self, c: u8) -> Option<()> {
        (self.peek()? == c).then(|| self.i += 1)
    }

    /// A string at `"`: its bytes (valid UTF-8) when it holds no escape,
    /// `Err(())` when it holds valid escapes (the caller decides), `None`
    /// when invalid (or a `\u` escape, left to serde_json: surrogate rules).
    /// The usual string, printable ASCII without escapes, is one plain run
    /// up to its closing quote; anything else is read by
    /// [`string_slow`](Self::string_slow).
    #[inline]
    fn string(&mut self) -> Option<Result<&'d [u8], ()>> {
        if self.peek()? != b'"' {
            return None;
        }
        let rest = self.b.get(self.i + 1..)?;
        let run = plain_run(rest);
        if let (Some(b'"'), Some(text)) = (rest.get(run), rest.get(..run)) {
            self.i += run + 2;
            return Some(Ok(text));
        }
        self.string_slow()
    }

    /// [`string`](Self::string) for a string with escapes, control or
    /// non-ASCII bytes, or unterminated.
    #[inline(never)]
    fn string_slow(&mut self) -> Option<Result<&'d [u8], ()>> {
        self.eat(b'"')?;
        let start = self.i;
        let mut escaped = false;
        let mut ascii = true;
        loop {
            // the plain run up to the next quote, backslash, control or non-ASCII byte
            self.i += plain_run(self.b.get(self.i..)?);
            match *self.b.get(self.i)? {
                b'"' => break,
                b'\\' => {
                    escaped = true;
                    self.i += 1;
                    match self.peek()? {
                        b'"' | b'\\' | b'/' | b'b' | b'f' | b'n' | b'r' | b't' => {}
                        _ => return None,
                    }
                }
                0..=0x1f => return None,
                _ => ascii = false,
            }
            self.i += 1;
        }
        let text = &self.b[start..self.i];
        self.i += 1;
        if !ascii {
            std::str::from_utf8(text).ok()?;
        }
        Some(if escaped { Err(()) } else { Ok(text) })
    }

    /// A number's value as serde_json reads it (`None`: not a number token,
    /// or out of range). The grammar is checked here; the value is computed
    /// here when the decimal is exact in binary arithmetic (see
    /// [`MAX_EXACT_INTEGER`]), else by serde_json from the token's text.
    #[inline(always)]
    fn number(&mut self) -> Option<f64> {
        let b = self.b;
        let start = self.i;
        let negative = b.get(start) == Some(&b'-');
        let int_start = start + usize::from(negative);
        // the significant digits as an integer (exact while at most 19)
        let mut significand = 0u64;
        let mut i = match b.get(int_start) {
            Some(b'0') => int_start + 1,
            Some(b'1'..=b'9') => digits_at(b, int_start, &mut significand),
            _ => return None,
        };
        let mut digit_count = i - int_start;
        let mut fraction_digits = 0;
        if b.get(i) == Some(&b'.') {
            let from = i + 1;
            i = digits_at(b, from, &mut significand);
            fraction_digits = i - from;
            (fraction_digits > 0).then_some(())?;
            digit_count += fraction_digits;
        }
        // the explicit exponent (`None` beyond i64: serde_json decides)
        let mut exponent = Some(0i64);
        if let Some(b'e' | b'E') = b.get(i) {
            i += 1;
            let minus = b.get(i) == Some(&b'-');
            if let Some(b'-' | b'+') = b.get(i) {
                i += 1;
            }
            let from = i;
            let mut e = Some(0i64);
            while let Some(&c) = b.get(i) {
                let d = c.wrapping_sub(b'0');
                if d > 9 {
                    break;
                }
                e = e
                    .and_then(|e| e.checked_mul(10))
                    .and_then(|e| e.checked_add(i64::from(d)));
                i += 1;
            }
            (i > from).then_some(())?;
            exponent = e.map(|e| if minus { -e } else { e });
        }
        self.i = i;
        let text = &b[start..i];
        let power = exponent.and_then(|e| e.checked_sub(i64::try_from(fraction_digits).ok()?));
        if let Some(p) = power
            && digit_count <= 19
            && significand <= MAX_EXACT_INTEGER
            && let Some(&pow) = usize::try_from(p.unsigned_abs())
                .ok()
                .and_then(|k| POW10.get(k))
        {
            let x = significand as f64;
            let x = if p >= 0 { x * pow } else { x / pow };
            return Some(if negative { -x } else { x });
        }
        serde_json::from_slice::<f64>(text).ok()
    }

    fn literal(&mut self, word: &[u8]) -> Option<()> {
        let end = self.i.checked_add(word.len())?;
        (self.b.get(self.i..end)? == word).then(|| self.i = end)
    }

    /// Skips one value, validating it.
    fn skip_value(&mut self, depth: usize) -> Option<()> {
        match self.peek()? {
            b'"' => self.string().map(|_| ()),
            b'{' => {
                let depth = self.deeper(depth)?;
                self.members(|s| {
                    let _escaped_or_not = s.string()?;
                    s.colon()?;
                    s.skip_item(depth)
                })
            }
            b'[' => {
                let depth = self.deeper(depth)?;
                self.sequence(b'[', b']', |s| s.skip_item(depth))
            }
            b't' => self.literal(b"true"),
            b'f' => self.literal(b"false"),
            b'n' => self.literal(b"null"),
            _ => self.skip_number(),
        }
    }

    /// [`skip_value`](Self::skip_value) for a member's value or an
    /// element, the usual leaves (strings, numbers) without the recursive
    /// call.
    #[inline(always)]
    fn skip_item(&mut self, depth: usize) -> Option<()> {
        match self.peek()? {
            b'"' => self.string().map(|_| ()),
            b'-' | b'0'..=b'9' => self.skip_number(),
            _ => self.skip_value(depth),
        }
    }

    /// Passes over a number token, checking its grammar as
    /// [`number`](Self::number) does but without computing its value; only
    /// an exponent or a very long number can be out of range, and such a
    /// token is checked by serde_json (which accepts every value `number`
    /// finds exact, all of them in range).
    #[inline(always)]
    fn skip_number(&mut self) -> Option<()> {
        let b = self.b;
        let start = self.i;
        let int_start = start + usize::from(b.get(start) == Some(&b'-'));
        let mut i = match b.get(int_start) {
            Some(b'0') => int_start + 1,
            Some(b'1'..=b'9') => skip_digits_at(b, int_start),
            _ => return None,
        };
        if b.get(i) == Some(&b'.') {
            let from = i + 1;
            i = skip_digits_at(b, from);
            (i > from).then_some(())?;
        }
        let mut exponent = false;
        if let Some(b'e' | b'E') = b.get(i) {
            exponent = true;
            i += 1;
            if let Some(b'-' | b'+') = b.get(i) {
                i += 1;
            }
            let from = i;
            i = skip_digits_at(b, from);
            (i > from).then_some(())?;
        }
        self.i = i;
        if exponent || i - start > LONG_NUMBER {
            serde_json::from_slice::<f64>(&b[start..i]).ok()?;
        }
        Some(())
    }

    fn deeper(&self, depth: usize) -> Option<usize> {
        (depth < MAX_DEPTH).then_some(depth + 1)
    }

    fn colon(&mut self) -> Option<()> {
        self.ws();
        self.eat(b':')?;
        self.ws();
        Some(())
    }

    /// An object at `{`: `member` reads each "key": value (at the key).
    fn members(&mut self, member: impl FnMut(&mut Self) -> Option<()>) -> Option<()> {
        self.sequence(b'{', b'}', member)
    }

    /// `open` item (`,` item)* `close`, or `open` `close`; `item` reads one
    /// element (an array's value, an object's member).
    fn sequence(
        &mut self,
        open: u8,
        close: u8,
        mut item: impl FnMut(&mut Self) -> Option<()>,
    ) -> Option<()> {
        self.eat(open)?;
        self.ws();
        if self.eat(close).is_some() {
            return Some(());
        }
        loop {
            self.ws();
            item(self)?;
            self.ws();
            match self.peek()? {
                b',' => self.i += 1,
                c if c == close => {
                    self.i += 1;
                    return Some(());
                }
                _ => return None,
            }
        }
    }

    /// An object holding wanted keys (anything else there declines).
    fn wanted_object(
        &mut self,
        want: &JsonWant,
        fields: &mut [Option<JsonField<'d>>],
        stamp: &mut Stamp,
        depth: usize,
    ) -> Option<()> {
        let depth = self.deeper(depth)?;
        let mut seen = 0u64;
        self.members(|s| {
            // an escaped key may spell a wanted one: the DOM decides
            let key = s.string()?.ok()?;
            s.colon()?;
            let Some(k) = want
                .keys
                .iter()
                .position(|(w, _)| same_bytes(w.as_bytes(), key))
            else {
                return s.skip_value(depth);
            };
            if seen & (1 << k) != 0 {
                return None; // duplicated wanted key
            }
            seen |= 1 << k;
            match &want.keys[k].1 {
                WantNode::Field(js) => {
                    let v = s.field()?;
                    if let [j] = js[..] {
                        if let Some(slot) = fields.get_mut(j) {
                            *slot = Some(v);
                        }
                    } else {
                        for &j in js {
                            if let Some(slot) = fields.get_mut(j) {
                                *slot = Some(v.clone());
                            }
                        }
                    }
                }
                WantNode::Stamp => stamp.seconds = Some(s.stamp(depth)?),
                WantNode::Object(o) => s.wanted_object(o, fields, stamp, depth)?,
            }
            Some(())
        })
    }

    /// A wanted value: a number, a plain string or null (anything else declines).
    #[inline(always)]
    fn field(&mut self) -> Option<JsonField<'d>> {
        match self.peek()? {
            b'n' => self.literal(b"null").map(|_| JsonField::Null),
            b'"' => {
                let text = std::str::from_utf8(self.string()?.ok()?).ok()?;
                Some(JsonField::Text(Cow::Borrowed(text)))
            }
            _ => self.number().map(JsonField::Number),
        }
    }

    /// A stamp (see [`json_stamp`]): seconds or an object of number parts;
    /// declines where the DOM reader could read it differently (a part that
    /// is not a number, a duplicated part).
    fn stamp(&mut self, depth: usize) -> Option<f64> {
        if self.peek()? != b'{' {
            return self.number();
        }
        let depth = self.deeper(depth)?;
        const PARTS: [&str; 4] = ["sec", "secs", "nanosec", "nsec"];
        let mut parts: [Option<f64>; 4] = [None; 4];
        self.members(|s| {
            let key = s.string()?.ok()?;
            s.colon()?;
            match PARTS.iter().position(|p| p.as_bytes() == key) {
                Some(i) if parts[i].is_some() => None,
                Some(i) => {
                    parts[i] = Some(s.number()?);
                    Some(())
                }
                None => s.skip_value(depth),
            }
        })?;
        let sec = parts[0].or(parts[1])?;
        Some(sec + parts[2].or(parts[3]).unwrap_or(0.0) * 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paths(fields: &[&str]) -> Vec<(usize, Vec<String>)> {
        fields
            .iter()
            .enumerate()
            .map(|(k, f)| (k, f.split('.').map(str::to_string).collect()))
            .collect()
    }

    fn both<'d>(
        data: &'d str,
        paths: &[(usize, Vec<String>)],
        stamp: Option<&[String]>,
        dom: &'d mut Option<serde_json::Value>,
    ) -> (Option<JsonMessage<'d>>, Option<JsonMessage<'d>>) {
        let want = JsonWant::build(paths, stamp).expect("plain paths build");
        let fast = want.read(data.as_bytes(), paths.len());
        *dom = serde_json::from_str(data).ok();
        let slow = dom.as_ref().map(|v| JsonMessage::from_dom(v, paths, stamp));
        (fast, slow)
    }

    #[test]
    fn fast_reader_agrees_with_the_dom_or_declines() {
        let p = paths(&["pose.alt", "pose.ias", "mode", "pose.alt"]);
        let stamp: Vec<String> = vec!["header".into(), "stamp".into()];
        let messages = [
            // (message, whether the fast reader must answer)
            (
                r#"{"header":{"stamp":{"sec":12,"nanosec":500000000}},"pose":{"alt":1523.25,"ias":-3,"x":[1,{"y":2}]},"mode":"FLAPS 15"}"#,
                true,
            ),
            (
                r#"{"pose":{"ias":7e2,"alt":null},"header":{"stamp":3.5},"extra":{"pose":{"alt":9}}}"#,
                true,
            ),
            (
                r#"{"header":{"stamp":{"secs":4,"nsec":25}},"pose":{},"mode":"tab\tand \"quote\"","p\u006fse":1}"#,
                false,
            ), // escaped duplicate key 'pose' → DOM
            (
                r#"{"header":{"stamp":{"secs":4}},"pose":{"alt":1,"alt":2}}"#,
                false,
            ), // duplicated wanted key
            (
                r#"{"header":{"stamp":{"sec":"x"}},"pose":{"alt":1}}"#,
                false,
            ), // stamp not readable
            (r#"{"pose":{"alt":1}}"#, false), // no stamp
            (r#"{"header":{"stamp":1},"pose":{"alt":true}}"#, false), // bool
            (r#"{"header":{"stamp":1},"pose":7}"#, false), // not an object
            (r#"{"header":{"stamp":1},"pose":{"alt":1}"#, false), // truncated
            (
                r#"{"header":{"stamp":1},"pose":{"alt":18446744073709551616}}"#,
                true,
            ), // beyond u64
        ];
        for (text, answers) in messages {
            let mut dom = None;
            let (fast, slow) = both(text, &p, Some(&stamp), &mut dom);
            assert_eq!(fast.is_some(), answers, "{text}");
            if let Some(f) = fast {
                assert_eq!(Some(f), slow, "{text}");
            }
        }
        // the first message, field by field
        let mut dom = None;
        let (fast, _) = both(messages[0].0, &p, Some(&stamp), &mut dom);
        let m = fast.expect("answers");
        assert_eq!(m.stamp_s, Some(12.5));
        assert_eq!(m.fields[0], Some(JsonField::Number(1523.25)));
        assert_eq!(m.fields[1], Some(JsonField::Number(-3.0)));
        assert_eq!(m.fields[2], Some(JsonField::Text("FLAPS 15".into())));
        assert_eq!(m.fields[3], m.fields[0]);
    }

    /// The word-at-a-time scans find what the byte loops find: every byte
    /// value at every position of a word (and past it), behind every kind
    /// of byte, and random runs of the bytes that matter.
    #[test]
    fn word_scans_agree_with_byte_scans() {
        let string_run = |s: &[u8]| {
            s.iter()
                .position(|&c| STRING_STOP[usize::from(c)])
                .unwrap_or(s.len())
        };
        let digit_run = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
        let check = |s: &[u8]| {
            assert_eq!(plain_run(s), string_run(s), "{s:?}");
            for from in 0..=s.len() {
                assert_eq!(
                    skip_digits_at(s, from),
                    from + digit_run(&s[from..]),
                    "{s:?}"
                );
            }
        };
        for fill in [b'a', b'7', b' ', 0x7f, 0xc3, 0x1f, b'"'] {
            for at in 0..20 {
                for c in 0..=255u8 {
                    let mut s = vec![fill; 20];
                    s[at] = c;
                    check(&s);
                    check(&s[..at + 1]);
                }
            }
        }
        let alphabet = b"0123456789\"\\\x00\x1f\x20\x7f\x80\xbf\xff/:.eE-+az";
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let len = (state % 40) as usize;
            let s: Vec<u8> = (0..len)
                .map(|k| alphabet[((state >> (k % 8 * 8)) as usize + k) % alphabet.len()])
                .collect();
            check(&s);
        }
        // keys of every length, equal and differing at each byte
        for n in 0..40usize {
            let a: Vec<u8> = (0..n).map(|k| b'a' + (k % 26) as u8).collect();
            assert!(same_bytes(&a, &a.clone()));
            assert!(!same_bytes(&a, &a[..n.saturating_sub(1)]) || n == 0);
            for at in 0..n {
                let mut b = a.clone();
                b[at] ^= 0x20;
                assert!(!same_bytes(&a, &b), "{n} {at}");
            }
        }
    }

    /// A wanted string of random bytes (escapes, `\u`, control, UTF-8 and
    /// broken UTF-8, quotes) and a skipped one: the fast reader gives the
    /// DOM's answer or declines, and answers the plain ones.
    #[test]
    fn strings_agree_with_the_dom() {
        let p = paths(&["mode", "x"]);
        let want = JsonWant::build(&p, None).expect("builds");
        let pieces: [&[u8]; 14] = [
            b"a",
            b"FLAPS 15",
            b"\\\"",
            b"\\n",
            b"\\u00e9",
            b"\\",
            b"\"",
            b"\x01",
            b"\t",
            "\u{e9}".as_bytes(),
            b"\xc3",
            b"\xff",
            "\u{1f600}".as_bytes(),
            b"0123456789",
        ];
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let (mut plain, mut answered_plain) = (0, 0);
        for _ in 0..20_000 {
            let mut text = [Vec::new(), Vec::new()];
            for t in &mut text {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                for k in 0..(state % 6) {
                    t.extend_from_slice(pieces[((state >> (8 * k + 8)) % 14) as usize]);
                }
            }
            let mut m = b"{\"mode\":\"".to_vec();
            m.extend_from_slice(&text[0]);
            m.extend_from_slice(b"\",\"other\":\"");
            m.extend_from_slice(&text[1]);
            m.extend_from_slice(b"\",\"x\":1.5}");
            let fast = want.read(&m, p.len());
            let dom: Option<serde_json::Value> = serde_json::from_slice(&m).ok();
            let is_plain = |t: &[u8]| {
                std::str::from_utf8(t).is_ok()
                    && !t.iter().any(|&c| c == b'"' || c == b'\\' || c < 0x20)
            };
            if is_plain(&text[0]) && is_plain(&text[1]) {
                plain += 1;
                answered_plain += usize::from(fast.is_some());
            }
            if let Some(f) = fast {
                let dom = dom.unwrap_or_else(|| panic!("DOM refuses {m:?}"));
                let slow = JsonMessage::from_dom(&dom, &p, None);
                assert_eq!(format!("{f:?}"), format!("{slow:?}"), "{m:?}");
            }
        }
        assert!(plain > 1000, "{plain} plain messages");
        assert_eq!(answered_plain, plain);
    }

    #[test]
    fn paths_the_fast_reader_cannot_serve() {
        assert!(JsonWant::build(&paths(&["a[2]"]), None).is_none());
        assert!(JsonWant::build(&paths(&["a", "a.b"]), None).is_none());
        assert!(JsonWant::build(&paths(&["a.b", "a"]), None).is_none());
        let stamp: Vec<String> = vec!["t".into()];
        assert!(JsonWant::build(&paths(&["t"]), Some(&stamp)).is_none());
        let many: Vec<String> = (0..65).map(|i| format!("k{i}")).collect();
        let refs: Vec<&str> = many.iter().map(String::as_str).collect();
        assert!(JsonWant::build(&paths(&refs), None).is_none());
        assert!(JsonWant::build(&paths(&refs[..64]), None).is_some());
    }

    /// A JSON number token, valid or not: shortest round-trip decimals of
    /// every magnitude (15-17 digits), decimals of 1-19 digits with the
    /// point anywhere, integers beyond 2^53 and u64, exponents past f64.
    fn arb_number() -> impl proptest::strategy::Strategy<Value = String> {
        use proptest::prelude::*;
        prop_oneof![
            (-1e6f64..1e6).prop_map(|x| format!("{x}")),
            (any::<i64>(), 0usize..25).prop_map(|(m, k)| {
                let digits = m.unsigned_abs().to_string();
                let k = k.min(digits.len());
                let (a, b) = digits.split_at(digits.len() - k);
                let a = if a.is_empty() { "0" } else { a };
                let sign = if m < 0 { "-" } else { "" };
                if b.is_empty() {
                    format!("{sign}{a}")
                } else {
                    format!("{sign}{a}.{b}")
                }
            }),
            any::<f64>().prop_map(|x| format!("{x:?}")),
            any::<f64>().prop_map(|x| format!("{x:e}")),
            any::<i64>().prop_map(|x| x.to_string()),
            any::<u64>().prop_map(|x| x.to_string()),
            (any::<u32>(), 0u32..400).prop_map(|(m, e)| format!("{m}.5E-{e}")),
            (any::<u32>(), 0u32..400).prop_map(|(m, e)| format!("-{m}e+{e}")),
            Just("-0".to_string()),
            Just("-0.0".to_string()),
            Just("01".to_string()),
            Just("1.".to_string()),
            Just("-".to_string()),
            Just("1".repeat(320)),
        ]
    }

    /// A value where a field is wanted: mostly what the fast reader takes.
    fn arb_wanted_value() -> impl proptest::strategy::Strategy<Value = String> {
        use proptest::prelude::*;
        prop_oneof![
            4 => arb_number(),
            1 => Just("null".to_string()),
            1 => Just("\"AIR\"".to_string()),
            1 => arb_json(),
        ]
    }

    /// A JSON value from a small grammar over the wanted names and others,
    /// with the number forms, escapes and nesting the scanner must judge.
    fn arb_json() -> impl proptest::strategy::Strategy<Value = String> {
        use proptest::prelude::*;
        let key = prop_oneof![
            Just("\"pose\"".to_string()),
            Just("\"alt\"".to_string()),
            Just("\"ias\"".to_string()),
            Just("\"mode\"".to_string()),
            Just("\"header\"".to_string()),
            Just("\"stamp\"".to_string()),
            Just("\"sec\"".to_string()),
            Just("\"nanosec\"".to_string()),
            Just("\"nsec\"".to_string()),
            Just("\"x\"".to_string()),
            Just("\"a\\nb\"".to_string()),
            Just("\"p\\u006fse\"".to_string()),
            Just("\"h\u{e9}\"".to_string()),
        ];
        let number = arb_number();
        let leaf = prop_oneof![
            number,
            Just("null".to_string()),
            Just("true".to_string()),
            Just("fals".to_string()),
            Just("\"AIR\"".to_string()),
            Just("\"tab\\tq\\\"\"".to_string()),
            Just("\"\\u00e9\"".to_string()),
            Just("\"caf\u{e9}\"".to_string()),
        ];
        let ws = prop_oneof![Just(""), Just(" "), Just("\n\t "), Just("\r")];
        leaf.prop_recursive(4, 40, 6, move |inner| {
            let member = (key.clone(), ws.clone(), inner.clone())
                .prop_map(|(k, w, v)| format!("{w}{k}{w}:{w}{v}{w}"));
            prop_oneof![
                proptest::collection::vec(member, 0..6)
                    .prop_map(|m| format!("{{{}}}", m.join(","))),
                proptest::collection::vec(inner, 0..4).prop_map(|v| format!("[{}]", v.join(","))),
            ]
        })
    }

    /// Whatever the bytes (valid or not, cut or flipped), the fast reader
    /// answers only what the DOM gives; and it does answer many intact
    /// messages (deterministic runner: the counts are reproducible).
    #[test]
    fn fast_reader_never_disagrees_with_the_dom() {
        use proptest::prelude::*;
        use proptest::strategy::ValueTree;
        use proptest::test_runner::TestRunner;
        // messages: an object of members drawn from the grammar, the wanted
        // keys among them; some cut short or with a flipped bit
        let message = (
            (
                proptest::option::weighted(0.8, (arb_number(), arb_wanted_value())),
                proptest::option::weighted(0.8, arb_number()),
                proptest::option::of(arb_wanted_value()),
                proptest::option::of(arb_json()),
                proptest::collection::vec(arb_json(), 0..3),
            )
                .prop_map(|(pose, x, mode, header, others)| {
                    let mut m: Vec<(&str, String)> = Vec::new();
                    if let Some((alt, ias)) = pose {
                        m.push(("pose", format!(r#"{{"alt":{alt},"ias":{ias}}}"#)));
                    }
                    m.extend(x.map(|x| ("x", x)));
                    m.extend(mode.map(|v| ("mode", v)));
                    m.extend(header.map(|v| ("header", v)));
                    for (k, v) in others.into_iter().enumerate() {
                        m.insert(k.min(m.len()), ("other", v));
                    }
                    m
                }),
            proptest::option::weighted(0.2, 0usize..200),
            proptest::option::weighted(0.2, (0usize..200, 0u8..8)),
        );
        let p = paths(&["pose.alt", "pose.ias", "mode", "x", "pose.alt"]);
        let stamp: Vec<String> = vec!["header".into(), "stamp".into()];
        let mut runner = TestRunner::deterministic();
        let (mut intact, mut answered, mut numbers) = (0, 0, 0);
        for _ in 0..6000 {
            let (members, cut, flip) = message.new_tree(&mut runner).expect("tree").current();
            let body: Vec<String> = members
                .iter()
                .map(|(k, v)| format!("\"{k}\":{v}"))
                .collect();
            let mut bytes = format!("{{{}}}", body.join(",")).into_bytes();
            let damaged = cut.is_some() || flip.is_some();
            if let Some(c) = cut {
                bytes.truncate(c.min(bytes.len()));
            }
            if let Some((at, bit)) = flip
                && let Some(b) = bytes.get_mut(at)
            {
                *b ^= 1 << bit;
            }
            let dom: Option<serde_json::Value> = serde_json::from_slice(&bytes).ok();
            for st in [None, Some(stamp.as_slice())] {
                let want = JsonWant::build(&p, st).expect("plain paths build");
                let fast = want.read(&bytes, p.len());
                if !damaged && st.is_none() {
                    intact += 1;
                    answered += usize::from(fast.is_some());
                }
                if let Some(f) = fast {
                    let text = String::from_utf8_lossy(&bytes);
                    let dom = dom.as_ref().unwrap_or_else(|| panic!("DOM refuses {text}"));
                    let slow = JsonMessage::from_dom(dom, &p, st);
                    // Debug tells -0.0 from 0.0 (== would not)
                    assert_eq!(format!("{f:?}"), format!("{slow:?}"), "{text}");
                    numbers += f
                        .fields
                        .iter()
                        .filter(|x| matches!(x, Some(JsonField::Number(_))))
                        .count();
                }
            }
        }
        // (most intact ones decline for a reason: a repeated wanted key, a
        // wanted object that is not one, a wanted value that is an array)
        assert!(
            answered * 8 > intact,
            "answered {answered} of {intact} intact messages"
        );
        assert!(numbers > 2000, "{numbers} numbers compared");
    }

    #[test]
    fn fast_reader_answers_the_exporters_messages_and_deep_nesting_declines() {
        // the shape recon's MCAP writer produces: the reader must answer it
        let p = paths(&["computed_airspeed_kt", "mach"]);
        let text = r#"{"computed_airspeed_kt":98.12345678901234,"mach":0.15000000000000002,"stamp":{"nanosec":125000000,"sec":1234}}"#;
        let want = JsonWant::build(&p, None).expect("builds");
        let m = want.read(text.as_bytes(), 2).expect("answers");
        assert_eq!(m.fields[0], Some(JsonField::Number(98.12345678901234)));
        assert_eq!(m.fields[1], Some(JsonField::Number(0.15000000000000002)));
        let stamp: Vec<String> = vec!["stamp".into()];
        let want = JsonWant::build(&p, Some(&stamp)).expect("builds");
        let m = want.read(text.as_bytes(), 2).expect("answers");
        assert_eq!(m.stamp_s, Some(1234.125));
        // 10 000 nested arrays: declined (no stack overflow), as serde refuses them
        let deep = format!(r#"{{"x":{}1{}}}"#, "[".repeat(10_000), "]".repeat(10_000));
        assert!(serde_json::from_str::<serde_json::Value>(&deep).is_err());
        assert!(want.read(deep.as_bytes(), 2).is_none());
    }
}
