//! The CSV importer's record reader (`recording::csv_records`, issue 4
//! "CSV" and "Speed") against the reference, the `csv` crate's reader with
//! the importer's settings: the same records, fields and reported lines on
//! random input, quote-free (the in-place split) and with quotes (the
//! `csv_core` fallback), through small and large read blocks.

use proptest::prelude::*;
use recon::recording::csv_records::RecordReader;

type Records = Vec<(u64, Vec<Vec<u8>>)>;

fn reference(data: &[u8], delimiter: u8) -> Records {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delimiter)
        .from_reader(data);
    let mut record = csv::ByteRecord::new();
    let mut v = Vec::new();
    while rdr.read_byte_record(&mut record).expect("in-memory input") {
        let line = record.position().map(|p| p.line()).expect("a position");
        v.push((line, record.iter().map(<[u8]>::to_vec).collect()));
    }
    v
}

fn ours(data: &[u8], delimiter: u8, block: usize) -> Records {
    let mut r = RecordReader::with_block(data, delimiter, block);
    let mut v = Vec::new();
    while let Some(line) = r.read_record().expect("in-memory input") {
        assert_eq!(r.len(), r.iter().count());
        v.push((line, r.iter().map(<[u8]>::to_vec).collect()));
    }
    v
}

/// Random text from `alphabet`, maybe with a UTF-8 BOM first.
fn text(alphabet: &'static [u8]) -> impl Strategy<Value = Vec<u8>> {
    (
        any::<bool>(),
        prop::collection::vec(prop::sample::select(alphabet), 0..400),
    )
        .prop_map(|(bom, body)| {
            let mut v = if bom {
                b"\xef\xbb\xbf".to_vec()
            } else {
                Vec::new()
            };
            v.extend(body);
            v
        })
}

const QUOTE_FREE: &[u8] = b"0123456789.-,,,;;\t\t   ab\n\n\n\r\xc3\xa9";
const WITH_QUOTES: &[u8] = b"0123.-,,,;;\t  a\n\n\r\"\"\"";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn quote_free_input_splits_as_the_csv_crate(
        data in text(QUOTE_FREE),
        delimiter in prop::sample::select(&b",;\t"[..]),
        block in prop::sample::select(&[1usize, 2, 3, 7, 16, 64, 1 << 20][..]),
    ) {
        prop_assert_eq!(ours(&data, delimiter, block), reference(&data, delimiter));
    }

    #[test]
    fn input_with_quotes_parses_as_the_csv_crate(
        data in text(WITH_QUOTES),
        delimiter in prop::sample::select(&b",;\t"[..]),
        block in prop::sample::select(&[1usize, 2, 5, 13, 64, 1 << 20][..]),
    ) {
        prop_assert_eq!(ours(&data, delimiter, block), reference(&data, delimiter));
    }
}

/// Long lines (wider than the read block, many eight-byte chunks) and a
/// quoted field spanning lines and blocks, one by one.
#[test]
fn long_lines_and_quoted_newlines_across_blocks() {
    let mut data = Vec::new();
    for row in 0..50 {
        let cells: Vec<String> = (0..37).map(|c| format!("{}.{}", row * c, c % 7)).collect();
        data.extend(cells.join(",").as_bytes());
        data.extend(if row % 3 == 0 { &b"\r\n"[..] } else { b"\n" });
        if row % 10 == 5 {
            data.extend(b"\"quoted,\n\"\"cell\"\"\r\nstill\",2,,\n\n");
        }
    }
    let want = reference(&data, b',');
    assert_eq!(want.len(), 55);
    for block in [1, 9, 100, 4096, 1 << 20] {
        assert_eq!(ours(&data, b',', block), want, "block {block}");
    }
}
