//! `recon report` as a user runs it (the real binary in temporary folders):
//! a fit (the L410 case) writes the report with every plot, the HTML
//! links only files that exist, the provenance hashes are the files'
//! SHA-256, a tree's report holds its plots, and a folder without results
//! says which step to run first (exit code 2).

mod report_common;

use recon::report::figure::{RECORDED_RGB, SIMULATED_RGB};
use report_common::{Image, links, repo, rgb, tmp};
use sha2::{Digest, Sha256};
use std::path::Path;
use std::process::Command;

fn recon(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_recon"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn check_links(dir: &Path, html: &str) -> usize {
    let links = links(html);
    for l in &links {
        assert!(
            !l.starts_with('/') && !l.contains("://"),
            "not relative: {l}"
        );
        assert!(
            dir.join(l).is_file(),
            "the report links {l}, which does not exist"
        );
    }
    links.len()
}

fn sha256(path: &Path) -> String {
    Sha256::digest(std::fs::read(path).unwrap())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn fit_writes_the_report_along_seed_001_steps() {
    let cwd = tmp("fit");
    let case = repo().join("cases/l410-approach-crosswind/case.toml");
    let o = recon(&cwd, &["fit", case.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let dir = cwd.join("reports/l410-approach-crosswind");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let n = check_links(&dir, &html);
    let fit: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap();
    let channels: Vec<&str> = fit["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["channel"].as_str().unwrap())
        .collect();
    assert_eq!(channels.len(), 9);
    // one figure per channel (PNG linked twice: image and its link; SVG once) and the wind
    assert!(n >= 3 * (channels.len() + 1), "{n} links");
    for c in &channels {
        let png = dir.join(format!("plots/{c}.png"));
        let img = Image::load(&png);
        assert_eq!((img.width, img.height), (1000, 600), "{c}");
        assert!(
            img.non_white() > 30_000,
            "{c}: {} non-white pixels",
            img.non_white()
        );
        assert!(img.count(rgb(RECORDED_RGB)) > 200, "{c}: recorded points");
        assert!(img.count(rgb(SIMULATED_RGB)) > 500, "{c}: simulated line");
        assert!(
            html.contains(&format!("<td>{c}</td>")),
            "{c} in the metrics table"
        );
        assert!(dir.join(format!("plots/{c}.svg")).is_file());
    }
    let wind = Image::load(&dir.join("plots/wind.png"));
    assert_eq!(wind.width, 1000);
    assert!(wind.height >= 3 * 260, "three axes");
    assert!(wind.count((250, 190, 170)) > 1_000, "the ±1σ band is drawn");
    let (ident, kin) = (
        wind.count(rgb(SIMULATED_RGB)),
        wind.count(rgb(RECORDED_RGB)),
    );
    assert!(
        ident > 1_000 && kin > 300,
        "identified {ident} px, kinematic {kin} px"
    );
    // the seed 001 steps, in order
    let at = |s: &str| html.find(s).unwrap_or_else(|| panic!("no '{s}'"));
    assert!(at("1. Source data") < at("2. Work hypotheses"));
    assert!(at("2. Work hypotheses") < at("3. Reconstruction"));
    assert!(at("3. Reconstruction") < at("4. Chain of events"));
    assert!(at("4. Chain of events") < at("5. Neighbourhood tree"));
    assert!(at("5. Neighbourhood tree") < at("6. Provenance"));
    // the import table: every recorded channel with its samples
    assert!(html.contains("<th>rate [Hz]</th>"));
    // sections without data say what to run
    assert!(html.contains("run `recon tree FOREST.toml`"));
    // provenance: the hashes are the files' SHA-256
    for f in ["case.toml", "recorded.csv"] {
        let p = repo().join("cases/l410-approach-crosswind").join(f);
        assert!(html.contains(&sha256(&p)), "{f} hash");
    }
    assert!(html.contains(&format!("recon {}", env!("CARGO_PKG_VERSION"))));
    // identified parameters with σ, as in fit.json
    for t in fit["tuning"].as_array().unwrap() {
        let name = t["name"].as_str().unwrap();
        let value = t["value"].as_f64().unwrap();
        assert!(
            html.contains(&format!("<td>{name}</td><td>{value:.6}</td>")),
            "{name} = {value}"
        );
    }
    // `recon report` on the folder rebuilds the same page
    let o = recon(&cwd, &["report", "reports/l410-approach-crosswind"]);
    assert!(o.status.success(), "{}", text(&o));
    let again = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let strip = |h: &str| h.split("Command line:").next().unwrap().to_string();
    assert_eq!(strip(&again), strip(&html));
    // a channel with no recorded data is skipped with a note, not drawn empty
    let traces = dir.join("traces.csv");
    let mut csv = std::fs::read_to_string(&traces).unwrap();
    csv.push_str("mach,-,0,NaN,0.2\nmach,-,1,NaN,0.2\n");
    std::fs::write(&traces, csv).unwrap();
    let o = recon(&cwd, &["report", "reports/l410-approach-crosswind"]);
    assert!(o.status.success(), "{}", text(&o));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("no plot for mach: fewer than two recorded samples in the window"),
        "the skipped channel is noted"
    );
    assert!(!dir.join("plots/mach.png").exists());
    check_links(&dir, &html);
    std::fs::remove_dir_all(&cwd).unwrap();
}

#[test]
fn a_report_without_results_says_which_step_to_run_first() {
    let cwd = tmp("nothing");
    let case = repo().join("cases/l410-approach-crosswind/case.toml");
    let o = recon(&cwd, &["report", case.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains(&format!("run `recon fit {}` first", case.display())),
        "{}",
        text(&o)
    );
    let forest = repo().join("cases/seed-000/forest.toml");
    let o = recon(&cwd, &["report", forest.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("run `recon tree"), "{}", text(&o));
    std::fs::create_dir_all(cwd.join("empty")).unwrap();
    let o = recon(&cwd, &["report", "empty"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).contains("holds no results") && text(&o).contains("recon fit"),
        "{}",
        text(&o)
    );
    let o = recon(&cwd, &["report", "missing-folder"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("no such report folder"), "{}", text(&o));
    std::fs::write(cwd.join("bad.toml"), "[case\nname = 1").unwrap();
    let o = recon(&cwd, &["report", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("bad.toml"), "{}", text(&o));
    assert!(!text(&o).contains("panicked"));
    std::fs::remove_dir_all(&cwd).unwrap();
}

#[test]
fn a_tree_report_holds_its_maps() {
    let cwd = tmp("tree");
    let seed = repo().join("cases/seed-000");
    let forest = format!(
        r#"name = "small"
description = "tree 1 of the seed forest on a 3 x 3 grid"
constraints = "{c}"
categories = "{k}"
[[trees]]
id = "T1"
name = "S1: commanded flight-path and bank angles <small>"
case = "{s}"
hypothesis = "theta_g x gamma_g"
branches = 9
windows = [{{ rows = "theta_g", columns = "gamma_g" }}]
[[trees.factors]]
id = "theta_g"
symbol = "θ_G"
element = "O2"
attribute = "goal"
variable = "gamma"
sweep = ["4 deg", "12 deg", "4 deg"]
[[trees.factors]]
id = "gamma_g"
symbol = "γ_G"
element = "O3"
attribute = "goal"
variable = "phi"
sweep = ["-30 deg", "30 deg", "30 deg"]
"#,
        c = seed.join("constraints.toml").display(),
        k = seed.join("categories.toml").display(),
        s = seed.join("s1-normal-takeoff/case.toml").display()
    );
    std::fs::write(cwd.join("forest.toml"), forest).unwrap();
    let o = recon(&cwd, &["tree", "forest.toml", "--quiet"]);
    assert!(o.status.code().unwrap() <= 1, "{}", text(&o));
    let dir = cwd.join("reports/small");
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    check_links(&dir, &html);
    // user text is escaped
    assert!(html.contains("&lt;small&gt;") && !html.contains("<small>"));
    for stem in [
        "t1-window-1",
        "t1-spectra",
        "t1-baseline-spectra",
        "t1-tree",
        "t1-energy",
    ] {
        let png = dir.join(format!("plots/{stem}.png"));
        let img = Image::load(&png);
        assert!(
            img.non_white() > 5_000,
            "{stem}: {} non-white",
            img.non_white()
        );
        assert!(html.contains(&format!("plots/{stem}.png")), "{stem} linked");
        assert!(dir.join(format!("plots/{stem}.svg")).is_file());
    }
    // the family has one bar per branch: 9 category strips in the SVG's rectangles
    let family = std::fs::read_to_string(dir.join("plots/t1-spectra.svg")).unwrap();
    for b in 1..=9 {
        assert!(family.contains(&format!("\nF{b} ")), "F{b} labelled");
    }
    let chain = std::fs::read_to_string(dir.join("plots/t1-chain.svg")).unwrap();
    let case = recon::scenario::Case::load(&seed.join("s1-normal-takeoff/case.toml")).unwrap();
    assert_eq!(
        chain.matches("<g class=\"event\">").count(),
        case.scenario.events.len()
    );
    assert!(html.contains("plots/t1-chain.svg"));
    // the category counts in the page are the store's
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let counts = &summary["trees"][0]["counts"];
    let total: u64 = counts
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(total, 9);
    for (code, n) in counts.as_object().unwrap() {
        assert!(
            html.contains(&format!("<td>{code}</td>")) && html.contains(&format!("<td>{n}</td>")),
            "{code}: {n}"
        );
    }
    // no recording: the source-data section says what to run
    assert!(html.contains("run `recon fit CASE.toml` on a case with a [recording] section"));
    std::fs::remove_dir_all(&cwd).unwrap();
}
