//! Every shipped aircraft and case file loads (JSBSim's CheckAircrafts.py idea), and
//! malformed or physically invalid definitions are rejected with file, line and key.

mod common;

use common::*;
use recon::aircraft::Aircraft;
use recon::files::FileError;
use recon::scenario::Case;
use recon::simulate;
use std::path::{Path, PathBuf};

fn files_named(dir: &Path, pred: &dyn Fn(&Path) -> bool, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            files_named(&p, pred, out);
        } else if pred(&p) {
            out.push(p);
        }
    }
}

#[test]
fn every_shipped_aircraft_and_case_loads_and_starts() {
    let mut aircraft = Vec::new();
    files_named(
        &repo().join("cases/aircraft"),
        &|p| p.extension().is_some_and(|e| e == "toml"),
        &mut aircraft,
    );
    assert!(!aircraft.is_empty());
    for a in &aircraft {
        let ac = Aircraft::load(a).unwrap_or_else(|e| panic!("{e}"));
        assert!(ac.empty_mass_kg > 0.0);
    }
    let mut cases = Vec::new();
    files_named(
        &repo().join("cases"),
        &|p| p.file_name().is_some_and(|n| n == "case.toml"),
        &mut cases,
    );
    assert!(cases.len() >= 3, "shipped cases: {cases:?}");
    for c in &cases {
        let case = Case::load(c).unwrap_or_else(|e| panic!("{e}"));
        let model = simulate::model_of(&case);
        simulate::initial_state(&case, &model).unwrap_or_else(|e| panic!("{}: {e}", c.display()));
    }
}

fn aircraft_error(edit: impl Fn(String) -> String) -> FileError {
    let path = repo().join("cases/aircraft/commuter.toml");
    let text = edit(std::fs::read_to_string(&path).unwrap());
    Aircraft::from_toml(Path::new("bad.toml"), &text).unwrap_err()
}

#[test]
fn malformed_aircraft_files_name_line_column_and_key() {
    // unknown key: serde's error with its position
    let e = aircraft_error(|t| t.replacen("empty_mass_kg =", "empty_mass_kilos =", 1));
    assert_eq!(e.path, PathBuf::from("bad.toml"));
    assert!(e.line.is_some() && e.column.is_some(), "{e}");
    assert!(e.message.contains("empty_mass_kilos"), "{e}");
    // a value of the wrong type
    let e = aircraft_error(|t| t.replacen("span_m = ", "span_m = \"twenty\" #", 1));
    assert!(e.to_string().starts_with("bad.toml:"), "{e}");
    assert!(
        e.message.contains("float") || e.message.contains("invalid type"),
        "{e}"
    );
}

#[test]
fn physically_invalid_aircraft_are_rejected_with_the_reason() {
    let cases: [(&str, &str, &str, &str); 5] = [
        (
            "empty_mass_kg = 3840.56659679",
            "empty_mass_kg = -10.0",
            "mass.empty_mass_kg",
            "positive",
        ),
        (
            "ixx = 81349.076899884",
            "ixx = -5.0",
            "mass.inertia_kg_m2",
            "positive definite",
        ),
        (
            "breakpoints = [[-0.2, 0.0, 0.22, 0.6]]",
            "breakpoints = [[-0.2, 0.3, 0.22, 0.6]]",
            "aerodynamics.lift[0].table",
            "strictly increasing",
        ),
        (
            "range = [-20.0535228296, 10.0267614148]",
            "range = [10.0, -20.0]",
            "controls.elevator.range",
            "min < max",
        ),
        (
            "spring_n_m = 288328.8215497987",
            "spring_n_m = -1.0",
            "gear[0].spring_n_m",
            "positive",
        ),
    ];
    let text = std::fs::read_to_string(repo().join("cases/aircraft/commuter.toml")).unwrap();
    for (from, to, key, reason) in cases {
        assert!(
            text.contains(from),
            "fixture text '{from}' not in the commuter file"
        );
        let e = aircraft_error(|t| t.replacen(from, to, 1));
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        assert!(e.message.contains(reason), "{e}");
        let line = e.line.expect("line of the key");
        let bad_line = text.lines().position(|l| l.contains(from)).unwrap() + 1;
        // the key's own line, or its table's line for inline tables
        assert!(
            line <= bad_line && bad_line - line <= 3,
            "{e}: expected near line {bad_line}"
        );
    }
}

fn case_error(text: &str) -> String {
    let dir =
        std::env::temp_dir().join(format!("recon-case-{}-{}", std::process::id(), text.len()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(
        &path,
        text.replace(
            "AIRCRAFT",
            &repo()
                .join("cases/aircraft/commuter.toml")
                .display()
                .to_string(),
        ),
    )
    .unwrap();
    let e = Case::load(&path).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    e
}

#[test]
fn case_errors_name_the_key_line_and_what_was_expected() {
    let base = "[case]\naircraft = \"AIRCRAFT\"\n\n[initial]\nmode = \"trim\"\ncas = \"100 kt\"\naltitude = \"1500 ft\"\n";
    let e = case_error(&base.replace("\"100 kt\"", "\"100 deg\""));
    assert!(
        e.contains(":6:1: key 'initial.cas'") && e.contains("velocity"),
        "{e}"
    );
    let e = case_error(&base.replace("mode = \"trim\"", "mode = \"hover\""));
    assert!(
        e.contains("key 'initial.mode'") && e.contains("\"trim\", \"ground\" or \"state\""),
        "{e}"
    );
    let e = case_error(&format!(
        "{base}\n[[controls]]\ncontrol = \"elevatr\"\nat_s = 1.0\nto = \"1 deg\"\n"
    ));
    assert!(
        e.contains("key 'controls[0].control'") && e.contains("unknown control 'elevatr'"),
        "{e}"
    );
    let e = case_error(&format!("{base}\n[output]\nvariables = [\"alfa\"]\n"));
    assert!(e.contains("unknown flight variable 'alfa'"), "{e}");
    let e = case_error(&base.replace("AIRCRAFT", "nowhere.toml"));
    assert!(e.contains("does not exist"), "{e}");
}

/// A diverging run stops with its reason and time; it never panics.
#[test]
fn a_diving_run_stops_with_its_reason() {
    let path = repo().join("tests/data/dive/case.toml");
    let case = Case::load(&path).unwrap();
    let (flight, summary) = simulate::run(&case).unwrap();
    match &summary.status {
        simulate::RunStatus::Diverged { reason, time_s } => {
            assert!(
                reason.contains("height_agl") || reason.contains("outside"),
                "{reason}"
            );
            assert!(*time_s > 1.0 && *time_s < case.duration_s, "{time_s}");
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    assert!(flight.rows.len() > 10);
}
