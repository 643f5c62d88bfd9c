//! The `.rrd` playback files of `recon simulate`, `recon fit` and `recon tree`
//! read by the real Rerun tools of the crate's version (the `rerun-sdk==0.36.3`
//! pip package that tests/run.sh installs next to RECON_PYTHON): `rerun rrd
//! verify` must accept them, `rerun rrd print` must list the expected entities
//! with the number of rows derived from the case, and the values read back
//! through Rerun's own Python reader must match independent references (the
//! L410 recording's truth, the store's safety categories).

mod common;
mod report_common;

use common::repo;
use recon::dynamics::earth::{Origin, TangentPlane};
use recon::safety::SafetyCategory;
use recon::scenario::case::DEFAULT_OUTPUTS;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The `rerun` CLI next to RECON_PYTHON, or `None` (test skipped) if RECON_PYTHON is unset.
fn rerun_cli() -> Option<PathBuf> {
    let Ok(py) = std::env::var("RECON_PYTHON") else {
        eprintln!(
            "skipped: RECON_PYTHON is not set (tests/run.sh sets it to .venv/bin/python with rerun-sdk==0.36.3)"
        );
        return None;
    };
    let cli = Path::new(&py)
        .parent()
        .map(|d| d.join("rerun"))
        .unwrap_or_default();
    assert!(
        cli.exists(),
        "{} not found: tests/run.sh installs rerun-sdk==0.36.3 into the venv of RECON_PYTHON",
        cli.display()
    );
    let _ = Command::new(&cli).args(["analytics", "disable"]).output();
    Some(cli)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("recon-playback-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn recon(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_recon"))
        .current_dir(repo())
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "recon {args:?} failed: {stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// `rerun rrd verify`: it exits 0 even on garbage, so the text is checked.
fn verify(cli: &Path, rrd: &Path) {
    let out = Command::new(cli)
        .args(["rrd", "verify"])
        .arg(rrd)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("1 file verified without error"),
        "rerun rrd verify {}: {text}",
        rrd.display()
    );
}

/// Rows per (entity, component) from `rerun rrd print` (summed over chunks).
fn rows(cli: &Path, rrd: &Path) -> BTreeMap<(String, String), usize> {
    let out = Command::new(cli)
        .args(["rrd", "print"])
        .arg(rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "rerun rrd print failed");
    let mut map = BTreeMap::new();
    // Chunk(chunk_…) with 201 rows (6.8 KiB) - /simulated/aircraft - data columns: [Transform3D:quaternion Transform3D:translation]
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let Some(rest) = line.strip_prefix("Chunk(") else {
            continue;
        };
        let n: usize = rest
            .split(" with ")
            .nth(1)
            .and_then(|s| s.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("unexpected line: {line}"));
        let parts: Vec<&str> = rest.split(" - ").collect();
        let entity = parts[1].trim().to_string();
        let cols = parts[2]
            .trim()
            .trim_start_matches("data columns: [")
            .trim_end_matches(']');
        for c in cols.split_whitespace() {
            *map.entry((entity.clone(), c.to_string())).or_insert(0) += n;
        }
    }
    map
}

fn count(map: &BTreeMap<(String, String), usize>, entity: &str, component: &str) -> usize {
    map.get(&(entity.to_string(), component.to_string()))
        .copied()
        .unwrap_or(0)
}

/// The first row of `component` of every chunk of `entity`, read by rerun's Python reader.
fn read_back(rrd: &Path, entity: &str, component: &str) -> Vec<serde_json::Value> {
    let py = std::env::var("RECON_PYTHON").unwrap();
    let script = "import json, sys\nimport rerun.experimental as rx\nout = []\nfor c in rx.RrdReader(sys.argv[1]).stream().to_chunks():\n    if c.entity_path == sys.argv[2]:\n        b = c.to_record_batch()\n        if sys.argv[3] in b.schema.names:\n            out.extend(b.column(sys.argv[3]).to_pylist())\nprint(json.dumps(out))\n";
    let out = Command::new(py)
        .args(["-c", script])
        .arg(rrd)
        .args([entity, component])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Checked against: the case's output grid (10 s at 20 Hz: 201 samples, the
/// first at t = 0) and its output list (the default variables).
#[test]
fn simulate_writes_an_rrd_that_rerun_reads_with_one_row_per_sample() {
    let Some(cli) = rerun_cli() else { return };
    let dir = tmp("simulate");
    let out = dir.to_str().unwrap();
    recon(&[
        "simulate",
        "cases/commuter-engine-failure/case.toml",
        "--out",
        out,
        "--duration",
        "10",
    ]);
    let rrd = dir.join("commuter-engine-failure.rrd");
    verify(&cli, &rrd);
    let map = rows(&cli, &rrd);
    let samples = 201;
    for v in DEFAULT_OUTPUTS.iter().filter(|v| v.name() != "time") {
        let entity = format!("/simulated/{}", v.name());
        assert_eq!(count(&map, &entity, "Scalars:scalars"), samples, "{entity}");
    }
    let scalar_entities = map
        .keys()
        .filter(|(e, c)| e.starts_with("/simulated/") && c == "Scalars:scalars")
        .count();
    assert_eq!(scalar_entities, DEFAULT_OUTPUTS.len() - 1);
    assert_eq!(
        count(&map, "/simulated/aircraft", "Transform3D:translation"),
        samples
    );
    assert_eq!(
        count(&map, "/simulated/aircraft", "Transform3D:quaternion"),
        samples
    );
    assert_eq!(count(&map, "/simulated/wind", "Arrows3D:vectors"), samples);
    assert_eq!(
        count(&map, "/simulated/trajectory", "LineStrips3D:strips"),
        1
    );
    assert_eq!(
        count(&map, "/simulated/aircraft/shape", "Boxes3D:half_sizes"),
        1
    );
    assert_eq!(count(&map, "/", "ViewCoordinates:xyz"), 1);
    // no scenario, no events
    assert_eq!(count(&map, "/events", "TextLog:text"), 0);
    // the path as read back has one point per sample; the case starts at 2500 ft
    // above an origin at 120 m MSL, at the origin: ENU (0, 0, 762 − 120 m)
    let strip = read_back(&rrd, "/simulated/trajectory", "LineStrips3D:strips");
    let points = strip[0][0].as_array().unwrap();
    assert_eq!(points.len(), samples);
    let p0: Vec<f64> = points[0]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(p0[0].abs() < 0.01 && p0[1].abs() < 0.01, "{p0:?}");
    assert!((p0[2] - (2500.0 * 0.3048 - 120.0)).abs() < 0.5, "{p0:?}");
}

/// Checked against: the run's own event log (events.csv written beside the .rrd):
/// one text entry per recognised event, in time order, with its id.
#[test]
fn simulate_logs_each_recognised_event_as_a_text_entry() {
    let Some(cli) = rerun_cli() else { return };
    let dir = tmp("events");
    recon(&[
        "simulate",
        "cases/seed-000/s1-normal-takeoff/case.toml",
        "--out",
        dir.to_str().unwrap(),
        "--duration",
        "40",
    ]);
    let rrd = dir.join("s1-normal-takeoff.rrd");
    verify(&cli, &rrd);
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    let ids: Vec<&str> = events
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert!(ids.len() >= 3, "the takeoff recognises its events: {ids:?}");
    let map = rows(&cli, &rrd);
    assert_eq!(count(&map, "/events", "TextLog:text"), ids.len());
    let texts = read_back(&rrd, "/events", "TextLog:text");
    let texts: Vec<String> = texts
        .iter()
        .map(|t| t.as_array().unwrap()[0].as_str().unwrap().to_string())
        .collect();
    for (t, id) in texts.iter().zip(&ids) {
        assert!(t.starts_with(&format!("{id} ")), "{t} vs {id}");
    }
}

fn csv_column(path: &Path, name: &str) -> Vec<(f64, Option<f64>)> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .unwrap();
    let head: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let t = head
        .iter()
        .position(|h| h == "TIME" || h == "time_s")
        .unwrap();
    let c = head.iter().position(|h| h == name).unwrap();
    rdr.records()
        .filter_map(|r| {
            let r = r.unwrap();
            let time = r[t].parse::<f64>().ok()?;
            Some((time, r[c].parse::<f64>().ok()))
        })
        .collect()
}

/// Checked against: the recording itself (the CAS and latitude cells of
/// recorded.csv in the window [0, 75] s), the case's output grid for the
/// reconstructed flight (75 s at 10 Hz: 751 samples), and the independent
/// simulator's truth for the recorded path (truth.csv lat_deg, lon_deg on the
/// WGS-84 tangent plane at the case origin, and h_agl_m, at the recorded
/// position times; DATA.md: latitude and longitude with 2 m
/// of noise per axis and 1e-5° steps, pressure altitude with 2 ft of noise and
/// 1 ft steps).
#[test]
fn fit_writes_recorded_and_reconstructed_flight_side_by_side() {
    let Some(cli) = rerun_cli() else { return };
    let dir = tmp("fit");
    recon(&[
        "fit",
        "cases/l410-approach-crosswind/case.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let rrd = dir.join("l410-approach-crosswind.rrd");
    verify(&cli, &rrd);
    let map = rows(&cli, &rrd);
    let recorded = repo().join("cases/l410-approach-crosswind/recorded.csv");
    let in_window = |name: &str| {
        csv_column(&recorded, name)
            .into_iter()
            .filter(|(t, v)| (0.0..=75.0).contains(t) && v.is_some())
            .count()
    };
    let cas = in_window("COMPUTED AIRSPEED");
    assert!(cas > 100, "{cas}");
    assert_eq!(count(&map, "/recorded/cas", "Scalars:scalars"), cas);
    assert_eq!(
        count(&map, "/recorded/latitude", "Scalars:scalars"),
        in_window("LATITUDE")
    );
    assert_eq!(
        count(&map, "/recorded/pressure_altitude", "Scalars:scalars"),
        in_window("PRESSURE ALTITUDE")
    );
    for v in ["cas", "pressure_altitude", "alpha", "psi", "nz"] {
        assert_eq!(
            count(&map, &format!("/simulated/{v}"), "Scalars:scalars"),
            751,
            "{v}"
        );
    }
    assert_eq!(
        count(&map, "/simulated/aircraft", "Transform3D:translation"),
        751
    );
    assert_eq!(count(&map, "/simulated/wind", "Arrows3D:vectors"), 751);
    assert_eq!(
        count(&map, "/recorded/trajectory", "LineStrips3D:strips"),
        1
    );
    assert_eq!(
        count(&map, "/simulated/trajectory", "LineStrips3D:strips"),
        1
    );
    // the recorded path against the truth
    let lat_times: Vec<f64> = csv_column(&recorded, "LATITUDE")
        .into_iter()
        .filter(|(t, v)| (0.0..=75.0).contains(t) && v.is_some())
        .map(|(t, _)| t)
        .collect();
    let truth = repo().join("cases/l410-approach-crosswind/truth.csv");
    let (lat, lon, h) = (
        csv_column(&truth, "lat_deg"),
        csv_column(&truth, "lon_deg"),
        csv_column(&truth, "h_agl_m"),
    );
    let plane = TangentPlane::new(Origin {
        lat_deg: 45.72,
        lon_deg: 16.07,
        elevation_m: 106.68,
    });
    let at = |col: &[(f64, Option<f64>)], t: f64| {
        let k = col.iter().position(|(x, _)| (x - t).abs() < 1e-6).unwrap();
        col[k].1.unwrap()
    };
    let strip = read_back(&rrd, "/recorded/trajectory", "LineStrips3D:strips");
    let points = strip[0][0].as_array().unwrap();
    assert_eq!(points.len(), lat_times.len());
    let (mut sum_h2, mut worst_h, mut sum_v2, mut worst_v) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (p, t) in points.iter().zip(&lat_times) {
        let p: Vec<f64> = p
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let ned = plane.ned_from_geodetic(at(&lat, *t), at(&lon, *t), 0.0);
        let d_h = (p[0] - ned.y).hypot(p[1] - ned.x);
        let d_v = p[2] - at(&h, *t);
        sum_h2 += d_h * d_h;
        sum_v2 += d_v * d_v;
        worst_h = worst_h.max(d_h);
        worst_v = worst_v.max(d_v.abs());
    }
    let n = points.len() as f64;
    let (rms_h, rms_v) = ((sum_h2 / n).sqrt(), (sum_v2 / n).sqrt());
    eprintln!(
        "recorded path vs truth over {n} points: horizontal RMS {rms_h:.2} m (max {worst_h:.2}), vertical RMS {rms_v:.2} m (max {worst_v:.2})"
    );
    // the recorder's position noise is 2 m per axis: horizontal RMS 2.8 m expected
    assert!(
        rms_h < 4.0 && worst_h < 10.0,
        "horizontal {rms_h} / {worst_h} m"
    );
    // pressure altitude: 2 ft noise and 1 ft steps, 0.65 m RMS
    assert!(
        rms_v < 1.5 && worst_v < 3.0,
        "vertical {rms_v} / {worst_v} m"
    );
}

/// Checked against: the store of the same run (each branch's category, read
/// back from SQLite) and the seed's colour per category.
#[test]
fn tree_branches_are_line_strips_coloured_by_category() {
    let Some(cli) = rerun_cli() else { return };
    let dir = tmp("tree");
    let store = dir.join("forest.sqlite");
    recon(&[
        "tree",
        "cases/seed-000/forest.toml",
        "--tree",
        "T1",
        "--limit",
        "6",
        "--quiet",
        "--store",
        store.to_str().unwrap(),
    ]);
    let rrd = dir.join("seed-000.rrd");
    verify(&cli, &rrd);
    let map = rows(&cli, &rrd);
    let branches = recon::tree::Store::open(&store)
        .unwrap()
        .branches("T1")
        .unwrap();
    assert_eq!(branches.len(), 6);
    let tree_entities: Vec<&String> = map
        .keys()
        .filter(|(e, _)| e.starts_with("/tree/") && !e.ends_with("/events"))
        .map(|(e, _)| e)
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert_eq!(tree_entities.len(), 6, "{tree_entities:?}");
    for b in &branches {
        let entity = format!("/tree/T1/{}", b.branch);
        assert_eq!(count(&map, &entity, "LineStrips3D:strips"), 1, "{entity}");
        let colors = read_back(&rrd, &entity, "LineStrips3D:colors");
        let rgba = colors[0][0].as_u64().unwrap() as u32;
        let expected = b
            .category
            .map_or(SafetyCategory::GREY_RGB, SafetyCategory::rgb);
        assert_eq!(
            [(rgba >> 24) as u8, (rgba >> 16) as u8, (rgba >> 8) as u8],
            expected,
            "{entity} {:?}",
            b.category
        );
        // 120 s (or up to the stop event) thinned to 2 points a second
        let strip = read_back(&rrd, &entity, "LineStrips3D:strips");
        let n = strip[0][0].as_array().unwrap().len();
        let expected_points = (b.simulated_s / 0.5).floor() as usize + 1;
        assert!(
            n == expected_points || n == expected_points + 1,
            "{entity}: {n} points for {} s",
            b.simulated_s
        );
        // the branch's recognised events (from the store) as labelled points on it
        let (t0, t1) = (b.track.times_s[0], *b.track.times_s.last().unwrap());
        let recognised: Vec<(&String, f64)> = b
            .event_times
            .iter()
            .filter_map(|(id, t)| t.filter(|t| (t0..=t1).contains(t)).map(|t| (id, t)))
            .collect();
        assert!(recognised.len() >= 2, "{entity}: {:?}", b.event_times);
        let events = format!("{entity}/events");
        assert_eq!(count(&map, &events, "Points3D:positions"), 1, "{events}");
        let points = read_back(&rrd, &events, "Points3D:positions");
        assert_eq!(points[0].as_array().unwrap().len(), recognised.len());
        let labels = read_back(&rrd, &events, "Points3D:labels");
        let labels: Vec<&str> = labels[0]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap())
            .collect();
        for ((id, t), label) in recognised.iter().zip(&labels) {
            assert_eq!(*label, format!("{id} {t:.1} s"));
        }
    }
}

/// The README's main command writes the report and the `.rrd`. Checked
/// against: the README's text, the case's compared channels (fit.json: each
/// recorded and simulated in the `.rrd`, drawn in the report), the HTML's
/// links (every one a file that exists) and the real Rerun CLI.
#[test]
fn readme_main_command_writes_the_report_and_the_rrd() {
    let Some(cli) = rerun_cli() else { return };
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    assert!(readme.contains("cargo run --release -- fit cases/microburst-takeoff/case.toml"));
    let dir = tmp("readme");
    recon(&[
        "fit",
        "cases/microburst-takeoff/case.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let rrd = dir.join("microburst-takeoff.rrd");
    verify(&cli, &rrd);
    let map = rows(&cli, &rrd);
    let fit: recon::fit::FitReport =
        recon::report::facts::read_json(&dir.join("fit.json")).unwrap();
    let channels: Vec<&str> = fit.channels.iter().map(|c| c.channel.as_str()).collect();
    assert_eq!(channels.len(), 10, "{channels:?}");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for c in &channels {
        let samples = count(&map, &format!("/recorded/{c}"), "Scalars:scalars");
        assert!(samples > 60, "/recorded/{c}: {samples} rows");
        assert!(count(&map, &format!("/simulated/{c}"), "Scalars:scalars") > 60);
        assert!(dir.join(format!("plots/{c}.png")).is_file(), "{c}.png");
        assert!(dir.join(format!("plots/{c}.svg")).is_file(), "{c}.svg");
        assert!(html.contains(&format!("<td>{c}</td>")), "{c} in the report");
    }
    let links = report_common::links(&html);
    assert!(links.len() > 2 * channels.len(), "{} links", links.len());
    for l in &links {
        assert!(
            dir.join(l).is_file(),
            "the report links {l}, which does not exist"
        );
    }
    assert!(dir.join("s0.toml").is_file() && dir.join("traces.csv").is_file());
}
