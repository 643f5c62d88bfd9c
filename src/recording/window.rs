//! A window over a seekable byte source: how the binary importers (ARINC 717
//! raw frames, MCAP) read files of any size in bounded memory (issue 4,
//! "Speed": memory bounded by the mapped channels, not the file size).
//!
//! The importers ask for byte ranges by their offset in the file; the window
//! keeps one buffer, reads forward in blocks, drops what lies behind the
//! requested range (keeping a small margin for short backward looks, e.g. a
//! sync search from half a subframe back) and seeks when asked for a range
//! that is not near it (an indexed MCAP chunk). The buffer never holds more
//! than a block + the margin + the largest single range asked for (a
//! subframe pair, one MCAP record), whatever the file size; its peak is kept
//! so tests can check that bound.

use std::io::{Read, Seek, SeekFrom};

/// A forward-reading, seekable window over `R`.
pub struct ByteWindow<R> {
    src: R,
    len: u64,
    /// File offset of `buf[0]`.
    base: u64,
    buf: Vec<u8>,
    /// Bytes read at a time (at least).
    block_bytes: usize,
    /// Bytes kept before a requested range when the window moves forward.
    keep_behind_bytes: usize,
    /// Largest buffer capacity so far.
    peak_bytes: usize,
}

impl<R> ByteWindow<R> {
    /// The source's length in bytes.
    pub fn len(&self) -> u64 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The largest the buffer has been, in bytes.
    pub fn peak_bytes(&self) -> usize {
        self.peak_bytes
    }
}

impl<R: Read + Seek> ByteWindow<R> {
    /// A window reading `block_bytes` at a time, keeping `keep_behind_bytes`
    /// before each requested range. The source's length is taken once here.
    pub fn new(
        mut src: R,
        block_bytes: usize,
        keep_behind_bytes: usize,
    ) -> std::io::Result<ByteWindow<R>> {
        let len = src.seek(SeekFrom::End(0))?;
        src.seek(SeekFrom::Start(0))?;
        Ok(ByteWindow {
            src,
            len,
            base: 0,
            buf: Vec::new(),
            block_bytes: block_bytes.max(1),
            keep_behind_bytes,
            peak_bytes: 0,
        })
    }

    /// Bytes `start..end` of the source, cut at its end (shorter, possibly
    /// empty, when the range runs past it).
    pub fn get(&mut self, start: u64, end: u64) -> std::io::Result<&[u8]> {
        let end = end.min(self.len);
        let start = start.min(end);
        let have_end = self.base + self.buf.len() as u64;
        let keep = self.keep_behind_bytes as u64;
        if start < self.base || start.saturating_sub(keep) > have_end {
            // not in or just after the window: start afresh there
            self.buf.clear();
            self.src.seek(SeekFrom::Start(start))?;
            self.base = start;
        } else if end > have_end {
            // moving forward: drop what lies well behind the range
            let drop_to = start.saturating_sub(keep).max(self.base);
            let drop = usize::try_from(drop_to - self.base).unwrap_or(usize::MAX);
            self.buf.drain(..drop.min(self.buf.len()));
            self.base = drop_to;
        }
        let have_end = self.base + self.buf.len() as u64;
        if end > have_end {
            let want_end = end.max(have_end + self.block_bytes as u64).min(self.len);
            let want = usize::try_from(want_end - self.base).unwrap_or(usize::MAX);
            let mut filled = self.buf.len();
            // exactly what is wanted: the buffer's size is the bound tested
            self.buf.reserve_exact(want.saturating_sub(self.buf.len()));
            self.buf.resize(want, 0);
            while filled < want {
                match self.src.read(&mut self.buf[filled..]) {
                    Ok(0) => break,
                    Ok(n) => filled += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => {
                        self.buf.truncate(filled);
                        return Err(e);
                    }
                }
            }
            self.buf.truncate(filled);
            self.peak_bytes = self.peak_bytes.max(self.buf.capacity());
        }
        let s = usize::try_from(start - self.base).unwrap_or(usize::MAX);
        let e = usize::try_from(end - self.base).unwrap_or(usize::MAX);
        let e = e.min(self.buf.len());
        Ok(self.buf.get(s.min(e)..e).unwrap_or(&[]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_match_the_source_and_the_buffer_stays_small() {
        let data: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut w = ByteWindow::new(std::io::Cursor::new(&data), 1000, 100).unwrap();
        assert_eq!(w.len(), 100_000);
        // forward in small steps, a short look back, a far jump back and forward
        let mut ranges: Vec<(u64, u64)> = (0..5000).map(|i| (i * 19, i * 19 + 40)).collect();
        ranges.extend([
            (94_000, 94_010),
            (90, 130),
            (99_990, 100_500),
            (50_000, 53_000),
        ]);
        for (s, e) in ranges {
            let got = w.get(s, e).unwrap().to_vec();
            let want = &data[(s as usize).min(100_000)..(e as usize).min(100_000)];
            assert_eq!(got, want, "{s}..{e}");
        }
        // block + margin + a 3000-byte range, with Vec's rounding up
        assert!(
            w.peak_bytes() <= 2 * (1000 + 100 + 3000),
            "{}",
            w.peak_bytes()
        );
        assert_eq!(w.get(200_000, 200_010).unwrap(), &[] as &[u8]);
    }
}
