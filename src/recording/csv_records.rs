//! The record reader under the FDR CSV importer (issue 4, "What to build"
//! §3 and "Speed": CSV ≥ 150 MB/s, multi-GB files streamed).
//!
//! It splits a byte stream into records and fields exactly as the `csv`
//! crate's reader does with this importer's settings (default dialect:
//! `"` quotes, doubled quotes, `\r`, `\n` or `\r\n` ends a record, empty
//! lines skipped, a leading UTF-8 BOM dropped; flexible record lengths, no
//! header handling), and reports the same line for each record as
//! `csv::ByteRecord::position().line()`: one plus the number of `\n` bytes
//! the `csv` reader had consumed when the record's read began (so blank
//! lines before a record, and the `\n` of a `\r\n`, count only from the next
//! record on).
//!
//! A line without a quote character (what FDR exports write) is split in
//! place: `memchr` finds its end, eight bytes at a time find the delimiters.
//! A line with a quote goes to `csv_core`, the `csv` crate's own parser,
//! from the record's first byte to its end (which may be lines later). A
//! property test (`tests/recording_csv_records.rs`) compares records and
//! lines with the `csv` crate on random input with and without quotes.

use std::io::Read;

/// Bytes read at a time (the buffer grows only for a longer line).
const BLOCK_BYTES: usize = 1 << 20;

/// Streams the records of CSV text; see the module docs for the dialect.
pub struct RecordReader<R> {
    inner: R,
    buf: Vec<u8>,
    /// Unconsumed bytes are `buf[pos..end]`.
    pos: usize,
    end: usize,
    eof: bool,
    started: bool,
    delimiter: u8,
    /// The `csv` reader's line counter: 1 + the `\n` bytes consumed.
    line: u64,
    /// For lines with quotes.
    core: csv_core::Reader,
    /// The current record: `n_fields` fields ending at `field_ends` (offsets
    /// into `buf` when split in place, into `out` when parsed by `csv_core`);
    /// the first starts at `first_start`, the others `gap` bytes after the
    /// previous one's end (1: the delimiter; 0 for `csv_core`'s output).
    field_ends: Vec<usize>,
    n_fields: usize,
    first_start: usize,
    gap: usize,
    from_core: bool,
    out: Vec<u8>,
}

impl<R: Read> RecordReader<R> {
    /// A reader splitting on `delimiter`.
    pub fn new(inner: R, delimiter: u8) -> Self {
        Self::with_block(inner, delimiter, BLOCK_BYTES)
    }

    /// [`new`](Self::new) reading `block_bytes` (at least 1) at a time.
    pub fn with_block(inner: R, delimiter: u8, block_bytes: usize) -> Self {
        RecordReader {
            inner,
            buf: vec![0; block_bytes.max(1)],
            pos: 0,
            end: 0,
            eof: false,
            started: false,
            delimiter,
            line: 1,
            core: csv_core::ReaderBuilder::new().delimiter(delimiter).build(),
            field_ends: vec![0; 64],
            n_fields: 0,
            first_start: 0,
            gap: 1,
            from_core: false,
            out: vec![0; 1024],
        }
    }

    /// Reads the next record: `Some(line)` (as the `csv` crate reports it)
    /// or `None` at the end of the input.
    pub fn read_record(&mut self) -> std::io::Result<Option<u64>> {
        let row = self.line;
        if !self.started {
            while self.end < 3 && self.fill()? {}
            if self.buf[..self.end].starts_with(b"\xef\xbb\xbf") {
                self.pos = 3;
            }
            self.started = true;
        }
        // empty lines, and the `\n` of a `\r\n`
        loop {
            if self.pos == self.end && !self.fill()? {
                return Ok(None);
            }
            match self.buf[self.pos] {
                b'\n' => self.line += 1,
                b'\r' => {}
                _ => break,
            }
            self.pos += 1;
        }
        loop {
            let rest = &self.buf[self.pos..self.end];
            let (len, term) = match memchr::memchr2(b'\n', b'\r', rest) {
                Some(i) => (i, 1),
                None if self.eof => (rest.len(), 0),
                None => {
                    self.fill()?;
                    continue;
                }
            };
            let line = &rest[..len];
            if memchr::memchr(b'"', line).is_some() {
                break;
            }
            if self.field_ends.len() <= len {
                self.field_ends.resize(len + 1, 0);
            }
            self.n_fields = split_fields(line, self.pos, self.delimiter, &mut self.field_ends);
            self.first_start = self.pos;
            self.gap = 1;
            self.from_core = false;
            if term == 1 && rest[len] == b'\n' {
                self.line += 1;
            }
            self.pos += len + term;
            return Ok(Some(row));
        }
        self.read_with_core()?;
        Ok(Some(row))
    }

    /// The record from `pos` (a line with a quote) through `csv_core`.
    fn read_with_core(&mut self) -> std::io::Result<()> {
        use csv_core::ReadRecordResult as R;
        // a fresh state, past the start of input (no BOM is stripped here)
        self.core.reset();
        let _ = self
            .core
            .read_record(b"\n", &mut self.out, &mut self.field_ends);
        let (mut nout, mut nend) = (0, 0);
        loop {
            if self.pos == self.end && !self.eof {
                self.fill()?;
                continue;
            }
            let input = &self.buf[self.pos..self.end];
            let (res, nin, o, e) =
                self.core
                    .read_record(input, &mut self.out[nout..], &mut self.field_ends[nend..]);
            self.line += memchr::memchr_iter(b'\n', &input[..nin]).count() as u64;
            self.pos += nin;
            nout += o;
            nend += e;
            match res {
                R::InputEmpty => {}
                R::OutputFull => {
                    let n = self.out.len();
                    self.out.resize(2 * n, 0);
                }
                R::OutputEndsFull => {
                    let n = self.field_ends.len();
                    self.field_ends.resize(2 * n, 0);
                }
                R::Record | R::End => break,
            }
        }
        self.n_fields = nend;
        self.first_start = 0;
        self.gap = 0;
        self.from_core = true;
        Ok(())
    }

    /// Reads more input after `buf[pos..end]` (moved to the front, the buffer
    /// doubled when full); false at the end of the input.
    fn fill(&mut self) -> std::io::Result<bool> {
        if self.eof {
            return Ok(false);
        }
        if self.pos > 0 {
            self.buf.copy_within(self.pos..self.end, 0);
            self.end -= self.pos;
            self.pos = 0;
        }
        if self.end == self.buf.len() {
            let n = self.buf.len();
            self.buf.resize(2 * n, 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.end..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(false);
                }
                Ok(k) => {
                    self.end += k;
                    return Ok(true);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// Number of fields of the current record.
    pub fn len(&self) -> usize {
        self.n_fields
    }

    /// Whether the current record has no fields (only before the first read).
    pub fn is_empty(&self) -> bool {
        self.n_fields == 0
    }

    /// Field `i` of the current record.
    pub fn get(&self, i: usize) -> Option<&[u8]> {
        if i >= self.n_fields {
            return None;
        }
        let end = *self.field_ends.get(i)?;
        let start = match i.checked_sub(1) {
            None => self.first_start,
            Some(j) => *self.field_ends.get(j)? + self.gap,
        };
        let src = if self.from_core { &self.out } else { &self.buf };
        src.get(start..end)
    }

    /// The fields of the current record.
    pub fn iter(&self) -> impl Iterator<Item = &[u8]> {
        (0..self.len()).filter_map(|i| self.get(i))
    }
}

/// Splits `line` (no quote, no line end) at `delimiter`: writes each
/// field's end (offset by `base`) into `ends` (at least `line.len() + 1`
/// long) and returns the number of fields. Eight bytes at a time: a byte
/// equal to the delimiter is one whose XOR with it is zero, found exactly
/// (no carries between bytes) by the high bit of `((x & 0x7f..) + 0x7f..) | x`.
fn split_fields(line: &[u8], base: usize, delimiter: u8, ends: &mut [usize]) -> usize {
    const LOW7: u64 = 0x7f7f_7f7f_7f7f_7f7f;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let pattern = u64::from_ne_bytes([delimiter; 8]);
    let mut n = 0;
    let (chunks, tail) = line.as_chunks::<8>();
    for (k, chunk) in chunks.iter().enumerate() {
        let x = u64::from_le_bytes(*chunk) ^ pattern;
        let mut hits = !(((x & LOW7) + LOW7) | x) & HIGH;
        let chunk_base = base + 8 * k;
        while hits != 0 {
            if let Some(e) = ends.get_mut(n) {
                *e = chunk_base + (hits.trailing_zeros() / 8) as usize;
            }
            n += 1;
            hits &= hits - 1;
        }
    }
    let tail_base = base + 8 * chunks.len();
    for (j, &b) in tail.iter().enumerate() {
        if b == delimiter {
            if let Some(e) = ends.get_mut(n) {
                *e = tail_base + j;
            }
            n += 1;
        }
    }
    if let Some(e) = ends.get_mut(n) {
        *e = base + line.len();
    }
    (n + 1).min(ends.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records(data: &[u8], block: usize) -> Vec<(u64, Vec<Vec<u8>>)> {
        let mut r = RecordReader::with_block(data, b',', block);
        let mut v = Vec::new();
        while let Some(line) = r.read_record().unwrap() {
            v.push((line, r.iter().map(<[u8]>::to_vec).collect()));
        }
        v
    }

    #[test]
    fn lines_and_fields_as_the_csv_crate() {
        let data = b"\xef\xbb\xbfa,b\r\n\r\nc,,\"d,\"\"e\"\"\nf\"\nlong line 0123456789,x\n";
        let got = records(data, 3);
        let f = |s: &[&str]| s.iter().map(|x| x.as_bytes().to_vec()).collect::<Vec<_>>();
        assert_eq!(
            got,
            vec![
                (1, f(&["a", "b"])),
                (1, f(&["c", "", "d,\"e\"\nf"])),
                (5, f(&["long line 0123456789", "x"])),
            ]
        );
    }
}
