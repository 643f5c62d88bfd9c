//! The importers' fast paths against their general paths (issue 4,
//! "Speed"): the CSV cell's decimal fast path (through `parse_f64`, which
//! falls back to `str::parse`) against `str::parse` alone, and the ARINC 717
//! plain slot decode against the general one, on random and on exhaustive
//! inputs.

use proptest::prelude::*;
use recon::recording::arinc717::{Calibration, Encoding, Parameter, decode_both_ways};
use recon::recording::csv::parse_f64;

/// `parse_f64` gives `str::parse`'s bits (or both fail).
fn check_decimal(s: &[u8]) {
    if let Ok(text) = std::str::from_utf8(s) {
        assert_eq!(
            parse_f64(text).map(f64::to_bits),
            text.parse::<f64>().ok().map(f64::to_bits),
            "{text:?}"
        );
    }
}

#[test]
fn decimal_fast_path_agrees_with_std_on_every_short_string() {
    // every string of up to 5 bytes over digits, point, signs, a space, 'e'
    let alphabet = b"0123456789.-+ e";
    let mut s = Vec::new();
    let mut n_checked = 0;
    for len in 0..=5u32 {
        for code in 0..alphabet.len().pow(len) {
            s.clear();
            let mut c = code;
            for _ in 0..len {
                s.push(alphabet[c % alphabet.len()]);
                c /= alphabet.len();
            }
            check_decimal(&s);
            n_checked += 1;
        }
    }
    assert_eq!(n_checked, 813_616); // 1 + 15 + ... + 15^5
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20_000))]

    #[test]
    fn decimal_fast_path_agrees_with_std_on_decimal_like_strings(
        s in "[+-]?[0-9]{0,12}[.]?[0-9]{0,12}",
    ) {
        check_decimal(s.as_bytes());
    }

    #[test]
    fn decimal_fast_path_agrees_with_std_on_any_bytes(
        b in proptest::collection::vec(any::<u8>(), 0..12),
    ) {
        check_decimal(&b);
    }

    #[test]
    fn decimal_fast_path_agrees_with_std_on_printed_numbers(
        v in any::<f64>(), decimals in 0usize..9,
    ) {
        check_decimal(format!("{v:.decimals$}").as_bytes());
        check_decimal(format!("{v}").as_bytes());
    }
}

fn parameter(encoding: Encoding, signed: bool, calibration: Option<Calibration>) -> Parameter {
    Parameter {
        name: "P".into(),
        unit: "1".into(),
        encoding,
        signed,
        subframes: None,
        words: vec![2],
        bits: None,
        parts: Vec::new(),
        superframe_frame: None,
        calibration,
        range: None,
    }
}

/// Every 12-bit word and bit range: the plain decode gives the general
/// one's number exactly, for BNR (signed or not) and discretes with the
/// identity and linear calibrations, and declines the others.
#[test]
fn plain_arinc_slots_decode_as_the_general_path_on_every_word() {
    let calibrations = [
        None,
        Some(Calibration::Polynomial(vec![0.0, 0.087890625])),
        Some(Calibration::Polynomial(vec![-1.5, 0.3])),
    ];
    let mut n_plain = 0u64;
    for (encoding, signed) in [
        (Encoding::Bnr, false),
        (Encoding::Bnr, true),
        (Encoding::Discrete, false),
        (Encoding::Discrete, true),
    ] {
        for cal in &calibrations {
            let p = parameter(encoding, signed, cal.clone());
            for lo in 1..=12u8 {
                for hi in lo..=12u8 {
                    for word in 0..4096u16 {
                        let (plain, general) = decode_both_ways(&p, [lo, hi], word);
                        let plain = plain.expect("a plain slot");
                        assert_eq!(
                            Some(plain.to_bits()),
                            general.map(f64::to_bits),
                            "{encoding:?} signed {signed} {cal:?} bits [{lo}, {hi}] word {word:#x}"
                        );
                        n_plain += 1;
                    }
                }
            }
        }
    }
    assert_eq!(n_plain, 4 * 3 * 78 * 4096);
    // not plain: BCD, a cubic, a table, a superframe slot
    let mut others = vec![
        parameter(Encoding::Bcd, false, None),
        parameter(
            Encoding::Bnr,
            false,
            Some(Calibration::Polynomial(vec![0.0, 1.0, 0.01])),
        ),
        parameter(
            Encoding::Bnr,
            false,
            Some(Calibration::Table(vec![[0.0, 0.0], [4095.0, 10.0]])),
        ),
    ];
    let mut sf = parameter(Encoding::Bnr, false, None);
    sf.superframe_frame = Some(3);
    others.push(sf);
    for p in &others {
        assert_eq!(decode_both_ways(p, [1, 12], 0x123).0, None, "{p:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5_000))]

    /// Random linear calibrations: the same bits both ways.
    #[test]
    fn plain_arinc_slots_decode_as_the_general_path_on_random_calibrations(
        c0 in -1e6f64..1e6, c1 in -1e3f64..1e3, signed in any::<bool>(),
        lo in 1u8..=12, width in 1u8..=12, word in 0u16..4096,
    ) {
        let hi = (lo + width - 1).min(12);
        let p = parameter(Encoding::Bnr, signed, Some(Calibration::Polynomial(vec![c0, c1])));
        let (plain, general) = decode_both_ways(&p, [lo, hi], word);
        prop_assert_eq!(plain.map(f64::to_bits), general.map(f64::to_bits));
        prop_assert!(plain.is_some());
    }
}
