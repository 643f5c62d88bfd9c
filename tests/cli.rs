//! The CLI as a user runs it (ripgrep's tests/util.rs style): the real binary in a temp folder.

mod common;

use common::repo;
use std::process::Command;

fn recon() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_recon"));
    c.current_dir(repo());
    c
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("recon-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn simulate_writes_the_flight_and_summary() {
    let out = temp("sim");
    let status = recon()
        .args(["simulate", "cases/commuter-doublet/case.toml", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(0));
    let csv = std::fs::read_to_string(out.join("flight.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("time [s],north [m],east [m],alt_msl [ft]"),
        "{header}"
    );
    // 20 s at 50 Hz plus the initial sample
    assert_eq!(csv.lines().count(), 1 + 1001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "completed");
    assert_eq!(summary["steps"], 2000);
    // the doublet's pitch excursion shows in the recorded range: θ moves by about ±0.7° (JSBSim: 0.66°)
    let theta = summary["variables"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["name"] == "theta")
        .unwrap();
    let span = theta["max"].as_f64().unwrap() - theta["min"].as_f64().unwrap();
    assert!((0.4..1.2).contains(&span), "theta span {span} deg");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A reader that has gone (`recon simulate … | head -0`): the run still completes,
/// writes its files and exits 0, without a panic on the closed pipe.
#[test]
fn simulate_into_a_closed_pipe_completes_and_writes_its_files() {
    let out = temp("pipe");
    let mut child = recon()
        .args(["simulate", "cases/commuter-doublet/case.toml", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // the reader goes before the run prints anything
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(output.status.code(), Some(0), "{stderr}");
    let csv = std::fs::read_to_string(out.join("flight.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1001);
}

#[test]
fn a_diverging_run_exits_1_with_its_reason() {
    let out = temp("dive");
    let o = recon()
        .args(["simulate", "tests/data/dive/case.toml", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("diverged") && err.contains("height_agl"),
        "{err}"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"status\": \"diverged\""), "{summary}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn check_reports_bad_files_with_position_and_exits_2() {
    let dir = temp("check");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("case.toml");
    std::fs::write(
        &bad,
        "[case]\naircraft = \"x.toml\"\n\n[initial]\nmode = \"trim\"\ncas = 100\n",
    )
    .unwrap();
    let o = recon().arg("check").arg(&bad).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("case.toml:6:7"), "{err}");
    let ok = recon()
        .args([
            "check",
            "cases/aircraft/commuter.toml",
            "cases/commuter-takeoff/case.toml",
        ])
        .output()
        .unwrap();
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_explains_the_commands_and_usage_errors_exit_2() {
    let o = recon().arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("simulate") && text.contains("check") && text.contains("Exit codes"),
        "{text}"
    );
    let o = recon().arg("simulat").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}
