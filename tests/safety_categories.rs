//! Table 1 categories on hand-made integral spectra that sit on either side
//! of each threshold. Spectra are 100 s long so the default thresholds are
//! round: yellow_short = 5 % = 5 s, yellow_long = 25 % = 25 s,
//! red_medium = 10 % = 10 s. The reference is Table 1's text as the rules in
//! src/safety/category.rs state it; "either side" is ±0.1 s, far outside
//! the 1e-9 s comparison tolerance.

use SafetyCategory::*;
use SafetyColor::*;
use recon::safety::{
    CategoryConfig, Residence, Run, SafetyCategory, SafetyColor, Spectrum, Threshold, categorize,
};

/// A 100 s spectrum: green, with `(colour, start, end)` stays painted over it.
fn spectrum(stays: &[(SafetyColor, f64, f64)]) -> Spectrum {
    let mut runs = Vec::new();
    let mut t = 0.0;
    for &(color, start, end) in stays {
        if start > t {
            runs.push(Run {
                color: Green,
                start_s: t,
                end_s: start,
            });
        }
        runs.push(Run {
            color,
            start_s: start,
            end_s: end,
        });
        t = end;
    }
    if t < 100.0 {
        runs.push(Run {
            color: Green,
            start_s: t,
            end_s: 100.0,
        });
    }
    Spectrum { runs }
}

fn cat(stays: &[(SafetyColor, f64, f64)]) -> Option<SafetyCategory> {
    categorize(&spectrum(stays), &CategoryConfig::default())
}

#[test]
fn category_i_and_ii_a_on_either_side_of_yellow_short() {
    assert_eq!(cat(&[]), Some(I));
    assert_eq!(cat(&[(Yellow, 10.0, 14.9)]), Some(I));
    assert_eq!(cat(&[(Yellow, 10.0, 15.0)]), Some(I)); // exactly 5 s: "short" is inclusive
    assert_eq!(cat(&[(Yellow, 10.0, 15.1)]), Some(IIa));
    // two short stays add up (residence = total)
    assert_eq!(
        cat(&[(Yellow, 10.0, 13.0), (Yellow, 50.0, 53.0)]),
        Some(IIa)
    );
}

#[test]
fn yellow_at_the_end_is_not_category_i() {
    assert_eq!(cat(&[(Yellow, 99.0, 100.0)]), Some(IIa));
    assert_eq!(cat(&[(Yellow, 98.0, 99.9)]), Some(I)); // left before the end
}

#[test]
fn category_ii_a_and_ii_b_on_either_side_of_yellow_long() {
    assert_eq!(cat(&[(Yellow, 10.0, 34.9)]), Some(IIa));
    assert_eq!(cat(&[(Yellow, 10.0, 35.0)]), Some(IIa)); // exactly 25 s
    assert_eq!(cat(&[(Yellow, 10.0, 35.1)]), Some(IIb));
    assert_eq!(cat(&[(Yellow, 60.0, 100.0)]), Some(IIb));
}

#[test]
fn category_iii_and_iv_on_either_side_of_red_medium() {
    assert_eq!(cat(&[(Red, 20.0, 20.0)]), Some(III)); // one zero-length red sample
    assert_eq!(cat(&[(Yellow, 10.0, 50.0), (Red, 50.0, 59.9)]), Some(III));
    assert_eq!(cat(&[(Red, 50.0, 60.0)]), Some(IV)); // exactly 10 s: "medium"
    assert_eq!(cat(&[(Red, 50.0, 60.1)]), Some(IV));
    assert_eq!(cat(&[(Red, 10.0, 15.0), (Red, 40.0, 45.1)]), Some(IV)); // total 10.1 s
}

#[test]
fn red_till_the_end_is_category_iv() {
    assert_eq!(cat(&[(Red, 99.0, 100.0)]), Some(IV));
    assert_eq!(cat(&[(Red, 98.0, 99.0), (Yellow, 99.0, 100.0)]), Some(III));
}

#[test]
fn any_black_is_category_v() {
    assert_eq!(cat(&[(Black, 50.0, 50.0)]), Some(V));
    assert_eq!(cat(&[(Yellow, 0.0, 100.0)]), Some(IIb));
    assert_eq!(cat(&[(Red, 0.0, 50.0), (Black, 99.9, 100.0)]), Some(V));
}

#[test]
fn grey_is_ignored_and_all_grey_has_no_category() {
    assert_eq!(cat(&[(Grey, 0.0, 90.0)]), Some(I));
    assert_eq!(cat(&[(Grey, 0.0, 100.0)]), None);
    // grey counts in the flight length: 4 s yellow of 100 s is short
    assert_eq!(cat(&[(Grey, 0.0, 80.0), (Yellow, 80.0, 84.0)]), Some(I));
}

#[test]
fn thresholds_are_user_settings() {
    let stays = [(Yellow, 10.0, 13.0), (Yellow, 50.0, 53.0)];
    let longest = CategoryConfig {
        residence: Residence::Longest,
        ..CategoryConfig::default()
    };
    assert_eq!(categorize(&spectrum(&stays), &longest), Some(I)); // longest stay 3 s ≤ 5 s
    let absolute = CategoryConfig {
        yellow_short: Threshold::Seconds(2.9),
        ..CategoryConfig::default()
    };
    assert_eq!(
        categorize(&spectrum(&[(Yellow, 10.0, 12.9)]), &absolute),
        Some(I)
    );
    assert_eq!(
        categorize(&spectrum(&[(Yellow, 10.0, 13.0)]), &absolute),
        Some(IIa)
    );
    let window = CategoryConfig {
        end_window: Threshold::Seconds(2.0),
        ..CategoryConfig::default()
    };
    assert_eq!(
        categorize(&spectrum(&[(Yellow, 97.0, 98.1)]), &window),
        Some(IIa)
    ); // inside the last 2 s
    assert_eq!(
        categorize(&spectrum(&[(Yellow, 97.0, 97.9)]), &window),
        Some(I)
    );
    assert_eq!(
        categorize(
            &spectrum(&[(Red, 50.0, 51.0), (Yellow, 97.0, 98.1)]),
            &window
        ),
        Some(III)
    );
    assert_eq!(
        categorize(&spectrum(&[(Red, 97.0, 98.1)]), &window),
        Some(IV)
    );
}
