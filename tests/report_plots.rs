//! The report's plots against their data, read back from the PNG pixels and
//! the SVG elements: a spectrum's colour widths are its residence times on
//! the time scale (within one pixel per run boundary), a window's cells have
//! their category's colour, a family's bars show each spectrum's colour at
//! each time, event markers sit at the recognised times, and the chain of
//! events holds every event and process of the scenario.

mod report_common;

use recon::report::EventMark;
use recon::report::chain::chain_svg;
use recon::report::comparison::Comparison;
use recon::report::figure::{EVENT_RGB, cell_rgb, color_rgb, write_figure};
use recon::report::spectra::{FamilyBar, FlightSpectra, SpectrumFamily, WindowFigure, sort_family};
use recon::report::track::{EnergyFigure, TRACK_STEP_S, Track, TreeFlight, TreeProjection};
use recon::safety::{
    BranchGrade, CategoryConfig, OthersMode, Run, SafetyCategory, SafetyColor, Spectrum,
    WindowSpec, load_constraints, safety_windows,
};
use recon::scenario::Case;
use recon::tree::{Branch, BranchRecord, Forest, TreeRun};
use recon::vars::Var;
use report_common::{Image, repo, rgb, tmp};

/// The baseline S1 (normal takeoff) flown and graded as tree T1 grades it.
fn s1_baseline() -> (TreeRun, BranchRecord) {
    let d = repo().join("cases/seed-000");
    let forest = Forest::load(&d.join("forest.toml")).unwrap();
    let plan = forest.trees[0].clone();
    let case = Case::load(&plan.case_path).unwrap();
    let constraints = load_constraints(&forest.constraints_path).unwrap();
    let config = CategoryConfig::load(forest.categories_path.as_ref().unwrap()).unwrap();
    let run = TreeRun::new(&plan, &case, &constraints, &config).unwrap();
    let mut grader = run.grader();
    let record = run.run_branch(
        &Branch {
            id: 0,
            values_si: vec![],
        },
        &mut grader,
        false,
    );
    (run, record)
}

/// Pixels of each safety colour along row `y` inside `x`.
fn colour_widths(img: &Image, y: i32, x: std::ops::Range<i32>) -> Vec<(SafetyColor, usize)> {
    SafetyColor::ALL
        .iter()
        .map(|c| {
            let want = rgb(color_rgb(*c));
            (*c, x.clone().filter(|&px| img.pixel(px, y) == want).count())
        })
        .collect()
}

#[test]
fn flight_spectra_widths_are_the_residence_times() {
    let (_, record) = s1_baseline();
    assert!(!record.integral.runs.is_empty() && !record.partial.is_empty());
    let dir = tmp("spectra");
    let figure = FlightSpectra {
        title: "S1 baseline".into(),
        partial: &record.partial,
        integral: &record.integral,
        category: record.category,
    };
    let (files, g) = write_figure(&figure, &dir, "s1").unwrap();
    let img = Image::load(&files[0]);
    assert_eq!((img.width, img.height), figure_size(&figure));
    assert_eq!(g.rows.len(), record.partial.len() + 1);
    let scale = g.px_per_s();
    let spectra: Vec<&Spectrum> = record
        .partial
        .iter()
        .map(|p| &p.spectrum)
        .chain(std::iter::once(&record.integral))
        .collect();
    let mut checked = 0;
    for ((label, y), spectrum) in g.rows.iter().zip(&spectra) {
        for (color, px) in colour_widths(&img, *y, g.x_px.clone()) {
            let runs = spectrum.runs.iter().filter(|r| r.color == color).count();
            let expected = spectrum.residence_s(color) * scale;
            // each run's two ends round to a pixel: within one pixel per run (and one more)
            let tolerance = runs as f64 + 1.0;
            assert!(
                (px as f64 - expected).abs() <= tolerance,
                "{label} {color:?}: {px} px drawn, {expected:.1} px expected ({runs} runs)"
            );
            if runs > 0 {
                checked += 1;
            }
        }
    }
    assert!(checked >= 2, "at least two coloured runs compared");
    // the SVG has one rectangle per run of positive length
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    let runs: usize = spectra
        .iter()
        .map(|s| s.runs.iter().filter(|r| r.end_s > r.start_s).count())
        .sum();
    assert!(svg.matches("<rect").count() >= runs, "{runs} runs");
    assert!(svg.contains("integral Σ") && svg.contains("time [s]"));
}

fn figure_size<F: recon::report::figure::Figure>(f: &F) -> (u32, u32) {
    f.size_px()
}

#[test]
fn window_cells_have_their_category_colour() {
    // a 3 x 4 window with every category, an uncertain cell and an empty one
    let cats = [
        Some(SafetyCategory::I),
        Some(SafetyCategory::IIa),
        Some(SafetyCategory::IIb),
        Some(SafetyCategory::III),
        Some(SafetyCategory::IV),
        Some(SafetyCategory::V),
        None,
    ];
    let mut grades = Vec::new();
    let mut k = 0;
    for a in [2.0, 4.0, 6.0] {
        for b in [-10.0, 0.0, 10.0, 20.0] {
            if (a, b) == (6.0, 20.0) {
                continue; // no flight: an empty cell
            }
            grades.push(BranchGrade {
                factors: vec![a, b],
                category: cats[k % cats.len()],
            });
            k += 1;
        }
    }
    let spec = WindowSpec {
        rows: "theta_g".into(),
        columns: "gamma_g".into(),
        others: OthersMode::PerValue,
    };
    let windows = safety_windows(&["theta_g", "gamma_g"], &grades, &spec).unwrap();
    assert_eq!(windows.len(), 1);
    let w = &windows[0];
    let dir = tmp("window");
    let (files, g) = write_figure(
        &WindowFigure {
            title: "W(theta_g, gamma_g)".into(),
            window: w,
        },
        &dir,
        "w",
    )
    .unwrap();
    let img = Image::load(&files[0]);
    assert_eq!(g.centers_px.len(), 3);
    let mut cells = 0;
    for (i, row) in w.cells.iter().enumerate() {
        for (j, cell) in row.iter().enumerate() {
            let (x, y) = g.centers_px[i][j];
            assert_eq!(
                img.pixel(x, y - 6),
                rgb(cell_rgb(cell.grade)),
                "cell ({}, {}) = {:?}",
                w.row_values[i],
                w.column_values[j],
                cell.grade
            );
            cells += 1;
        }
    }
    assert_eq!(cells, 12);
    // the rows run top to bottom Φa(1) > … > Φa(m)
    assert!(g.centers_px[0][0].1 < g.centers_px[2][0].1);
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.contains("theta_g (rows)") && svg.contains("gamma_g (columns)"));
}

fn spectrum(runs: &[(SafetyColor, f64, f64)]) -> Spectrum {
    Spectrum {
        runs: runs
            .iter()
            .map(|&(color, start_s, end_s)| Run {
                color,
                start_s,
                end_s,
            })
            .collect(),
    }
}

#[test]
fn family_bars_show_each_spectrum_sorted_by_category() {
    use SafetyColor::*;
    let a = spectrum(&[(Green, 0.0, 40.0), (Red, 40.0, 50.0), (Black, 50.0, 60.0)]);
    let b = spectrum(&[(Green, 0.0, 60.0)]);
    let c = spectrum(&[
        (Green, 0.0, 20.0),
        (Yellow, 20.0, 45.0),
        (Green, 45.0, 60.0),
    ]);
    let mut bars = vec![
        FamilyBar {
            branch: 1,
            category: Some(SafetyCategory::V),
            integral: &a,
        },
        FamilyBar {
            branch: 2,
            category: Some(SafetyCategory::I),
            integral: &b,
        },
        FamilyBar {
            branch: 3,
            category: Some(SafetyCategory::IIb),
            integral: &c,
        },
    ];
    sort_family(&mut bars);
    assert_eq!(
        bars.iter().map(|b| b.branch).collect::<Vec<_>>(),
        vec![2, 3, 1]
    );
    let dir = tmp("family");
    let (files, g) = write_figure(
        &SpectrumFamily {
            title: "family".into(),
            bars: &bars,
        },
        &dir,
        "f",
    )
    .unwrap();
    let img = Image::load(&files[0]);
    assert_eq!(g.rows.len(), 3);
    for ((label, y), bar) in g.rows.iter().zip(&bars) {
        for t in [5.0, 25.0, 44.0, 47.0, 55.0] {
            let x = g.x_px.start + ((t - g.time_s.start) * g.px_per_s()).round() as i32;
            let want = rgb(color_rgb(bar.integral.color_at(t).unwrap()));
            assert_eq!(img.pixel(x, *y), want, "{label} at {t} s");
        }
    }
}

#[test]
fn comparison_marks_events_at_their_times() {
    let times: Vec<f64> = (0..200).map(|k| k as f64 * 0.25).collect();
    let sim: Vec<f64> = times
        .iter()
        .map(|t| 1000.0 + 50.0 * (t / 8.0).sin())
        .collect();
    let rec: Vec<f64> = sim
        .iter()
        .enumerate()
        .map(|(k, s)| s + if k % 2 == 0 { 2.0 } else { -2.0 })
        .collect();
    let trace = (Var::PressureAlt, times, rec, sim);
    let events = vec![
        EventMark {
            time_s: 12.0,
            label: "E3 rotation".into(),
        },
        EventMark {
            time_s: 31.5,
            label: "E5 lift-off".into(),
        },
    ];
    let dir = tmp("comparison");
    let figure = Comparison {
        trace: &trace,
        events: &events,
        title: "synthetic".into(),
    };
    let (files, g) = write_figure(&figure, &dir, "alt").unwrap();
    let img = Image::load(&files[0]);
    assert_eq!((img.width, img.height), (1000, 600));
    let marker = rgb(EVENT_RGB);
    let panel = g.residual_y_px.end - g.residual_y_px.start;
    for e in &events {
        let x = g.x_of(e.time_s);
        // the marker line is one pixel wide; allow it to land on a neighbour
        let hits = (x - 1..=x + 1)
            .map(|x| {
                g.residual_y_px
                    .clone()
                    .filter(|&y| img.pixel(x, y) == marker)
                    .count()
            })
            .max()
            .unwrap();
        assert!(
            hits as f64 >= 0.6 * panel as f64,
            "{}: {hits} marker pixels over a {panel}-pixel panel at x = {x}",
            e.label
        );
    }
    // away from the events, no marker column
    let x = g.x_of(22.0);
    let stray = g
        .residual_y_px
        .clone()
        .filter(|&y| img.pixel(x, y) == marker)
        .count();
    assert!(stray < 5, "{stray} marker pixels at 22 s");
    let svg = std::fs::read_to_string(&files[1]).unwrap();
    assert!(svg.contains("E3 rotation") && svg.contains("E5 lift-off"));
    assert!(svg.contains("residual [ft]") && svg.contains("pressure_altitude [ft]"));
}

#[test]
fn chain_of_events_holds_every_event_and_process() {
    let (run, record) = s1_baseline();
    let scenario = &run.baseline.scenario;
    let (svg, s) = chain_svg(scenario, &record.event_times, "S1");
    assert_eq!(
        svg.matches("<g class=\"event\">").count(),
        scenario.events.len()
    );
    assert_eq!(
        svg.matches("<path class=\"process\"").count(),
        scenario.processes.len()
    );
    let if_links = scenario
        .events
        .iter()
        .filter(|e| e.if_event.is_some())
        .count();
    assert_eq!(svg.matches("<path class=\"if-event\"").count(), if_links);
    assert_eq!(s.processes, scenario.processes.len());
    // every process labelled with its id; every recognised event with its time
    for p in &scenario.processes {
        assert!(
            svg.contains(&format!(">{} {} ·", p.id, p.letter)),
            "{}",
            p.id
        );
    }
    let recognised: Vec<(String, f64)> = record
        .event_times
        .iter()
        .filter_map(|(id, t)| t.map(|t| (id.clone(), t)))
        .collect();
    assert!(recognised.len() >= 3, "{recognised:?}");
    for (_, t) in &recognised {
        assert!(svg.contains(&format!("t = {t:.2} s")));
    }
    // drawn in the order of recognition
    let order: Vec<f64> = s.order.iter().filter_map(|(_, t)| *t).collect();
    assert!(order.windows(2).all(|w| w[0] <= w[1]), "{order:?}");
    assert_eq!(order.len(), recognised.len());
}

#[test]
fn track_is_decimated_and_drawn_with_its_energy() {
    let (_, record) = s1_baseline();
    let t = &record.track;
    assert!(t.times_s.len() > 50, "{} samples", t.times_s.len());
    let steps: Vec<f64> = t.times_s.windows(2).map(|w| w[1] - w[0]).collect();
    let n = steps.len();
    assert!(
        steps[..n - 1]
            .iter()
            .all(|d| (d - TRACK_STEP_S).abs() < 0.011),
        "{steps:?}"
    );
    // energy height of a track at rest on the runway is the height of the CG (V = 0)
    assert!((t.energy_height_m[0] - t.height_agl_m[0]).abs() < 0.2);
    // its rate is the derivative: integrated back it gives the energy change (trapezoid)
    let rate = t.energy_rate_m_s();
    let integral: f64 = (1..t.times_s.len())
        .map(|k| 0.5 * (rate[k] + rate[k - 1]) * (t.times_s[k] - t.times_s[k - 1]))
        .sum();
    let change = t.energy_height_m.last().unwrap() - t.energy_height_m[0];
    assert!(
        (integral - change).abs() < 0.05 * change.abs() + 2.0,
        "∫ rate dt = {integral:.1} m, change {change:.1} m"
    );
    // two shifted copies make a small tree
    let shifted = Track {
        east_m: t.east_m.iter().map(|x| x + 300.0).collect(),
        height_agl_m: t.height_agl_m.iter().map(|x| x * 0.8).collect(),
        energy_height_m: t.energy_height_m.iter().map(|x| x * 0.8).collect(),
        ..t.clone()
    };
    let flights = [
        TreeFlight {
            branch: 1,
            category: Some(SafetyCategory::I),
            track: t,
        },
        TreeFlight {
            branch: 2,
            category: Some(SafetyCategory::IV),
            track: &shifted,
        },
    ];
    let dir = tmp("tree");
    for (stem, files) in [
        (
            "tree",
            write_figure(
                &TreeProjection {
                    title: "tree".into(),
                    flights: &flights,
                    baseline: Some(t),
                },
                &dir,
                "tree",
            )
            .unwrap()
            .0,
        ),
        (
            "energy",
            write_figure(
                &EnergyFigure {
                    title: "energy".into(),
                    flights: &flights,
                    baseline: Some(t),
                },
                &dir,
                "energy",
            )
            .unwrap()
            .0,
        ),
    ] {
        let img = Image::load(&files[0]);
        let red = rgb(recon::report::figure::category_rgb(Some(
            SafetyCategory::IV,
        )));
        let near = img.count(red);
        assert!(near > 200, "{stem}: {near} red pixels");
        assert!(
            img.non_white() > 20_000,
            "{stem}: {} non-white",
            img.non_white()
        );
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(svg.matches("<polyline").count() >= 3, "{stem}");
    }
}
