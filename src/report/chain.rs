//! The chain of events (seed 001 step 9, "identify main components (events
//! and processes) of a 'chain reaction' mechanism ... depict this mechanism
//! in a graphic format"; seed 000 Figures 1 and 4–7): the scenario graph S
//! with events as vertices and processes as arcs from their source event to
//! their target event, annotated with the times at which the flight
//! recognised each event. Rendered to SVG by hand (no external programs).
//!
//! Layout: one column per event, recognised events first in the order of
//! their recognition time, then the events the flight never recognised in
//! the order of the scenario; processes without a target event end at a
//! final "end of flight" vertex. Process arcs run above the vertices, nested
//! so that an arc never shares a level with one it overlaps (shorter arcs
//! lower); each is labelled with the process id, its type letter and name.
//! If-event links (an event armed by another) run below as dashed arcs.

use super::html::escape;
use crate::scenario::Scenario;
use std::fmt::Write as _;

const COLUMN_PX: f64 = 170.0;
const BOX_W_PX: f64 = 146.0;
const BOX_H_PX: f64 = 60.0;
const LEVEL_PX: f64 = 34.0;

/// The seed's name for a process type letter.
pub fn process_type(letter: &str) -> &'static str {
    match letter {
        "T" => "piloting task",
        "O" => "state observer",
        "P" => "control procedure",
        "F" => "failure",
        "W" => "wind",
        "R" => "rain",
        "Y" => "runway surface",
        "H" => "time history",
        "B" => "onboard function",
        "Z" => "freeze",
        _ => "process",
    }
}

fn clip(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let mut s: String = text.chars().take(max.saturating_sub(1)).collect();
        s.push('…');
        s
    }
}

/// What the chain drawing holds (for the report's text and for checks).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSummary {
    /// Event ids in drawing order with their recognised time.
    pub order: Vec<(String, Option<f64>)>,
    pub processes: usize,
    pub if_links: usize,
}

/// Renders the chain of events of `scenario` with the recognised `times`
/// (event id → first recognition, s) as an SVG document.
pub fn chain_svg(
    scenario: &Scenario,
    times: &[(String, Option<f64>)],
    title: &str,
) -> (String, ChainSummary) {
    let time_of = |id: &str| {
        times
            .iter()
            .find(|(e, _)| e == id)
            .and_then(|(_, t)| *t)
            .filter(|t| t.is_finite())
    };
    // column of each event
    let mut order: Vec<usize> = (0..scenario.events.len()).collect();
    order.sort_by(|&a, &b| {
        let (ta, tb) = (
            time_of(&scenario.events[a].id),
            time_of(&scenario.events[b].id),
        );
        match (ta, tb) {
            (Some(x), Some(y)) => x.total_cmp(&y).then(a.cmp(&b)),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => a.cmp(&b),
        }
    });
    let mut column = vec![0usize; scenario.events.len()];
    for (c, &e) in order.iter().enumerate() {
        column[e] = c;
    }
    let needs_end = scenario.processes.iter().any(|p| p.to.is_none());
    let end_column = order.len();
    let columns = order.len() + usize::from(needs_end);
    // arc levels: shorter arcs first, lowest free level
    let spans: Vec<(usize, usize)> = scenario
        .processes
        .iter()
        .map(|p| {
            let a = column.get(p.from).copied().unwrap_or(0);
            let b =
                p.to.and_then(|t| column.get(t).copied())
                    .unwrap_or(end_column);
            (a.min(b), a.max(b))
        })
        .collect();
    let mut by_span: Vec<usize> = (0..spans.len()).collect();
    by_span.sort_by_key(|&k| (spans[k].1 - spans[k].0, spans[k].0, k));
    let mut level = vec![0usize; spans.len()];
    let mut taken: Vec<Vec<(usize, usize)>> = Vec::new();
    for &k in &by_span {
        let (a, b) = spans[k];
        let free = taken.iter().position(|l| {
            l.iter()
                .all(|&(x, y)| b <= x || a >= y || (a == b && (a < x || a > y)))
        });
        let lv = match free {
            Some(lv) => lv,
            None => {
                taken.push(Vec::new());
                taken.len() - 1
            }
        };
        taken[lv].push((a, b));
        level[k] = lv;
    }
    let levels = taken.len();
    let if_links: Vec<(usize, usize)> = scenario
        .events
        .iter()
        .enumerate()
        .filter_map(|(k, e)| e.if_event.map(|i| (i, k)))
        .collect();
    let top_px = 70.0 + LEVEL_PX * (levels as f64 + 1.0);
    let box_top = top_px;
    let bottom_px = box_top + BOX_H_PX + 40.0 + if if_links.is_empty() { 0.0 } else { 60.0 };
    let width = 40.0 + COLUMN_PX * columns.max(1) as f64;
    let height = bottom_px + 20.0;
    let x_of = |c: usize| 20.0 + COLUMN_PX * c as f64 + COLUMN_PX / 2.0;

    let mut s = String::new();
    let _ = writeln!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="DejaVu Sans, Verdana, sans-serif">"##
    );
    let _ = writeln!(
        s,
        r##"<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="7" markerHeight="7" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="#444"/></marker></defs>"##
    );
    let _ = writeln!(
        s,
        r##"<rect x="0" y="0" width="{width:.0}" height="{height:.0}" fill="white"/>"##
    );
    let _ = writeln!(
        s,
        r##"<text x="20" y="28" font-size="18" font-weight="bold">{}</text>"##,
        escape(title)
    );
    let _ = writeln!(
        s,
        r##"<text x="20" y="48" font-size="12" fill="#555">events (boxes) in the order the flight recognised them; processes (arcs) from their start event to their end event; dashed: if-event links</text>"##
    );
    // process arcs
    for (k, p) in scenario.processes.iter().enumerate() {
        let a = column.get(p.from).copied().unwrap_or(0);
        let b =
            p.to.and_then(|t| column.get(t).copied())
                .unwrap_or(end_column);
        let apex = box_top - LEVEL_PX * (level[k] as f64 + 1.0);
        let (x0, x1) = (x_of(a), x_of(b));
        let (x0, x1) = if a == b {
            (x0 - BOX_W_PX / 4.0, x1 + BOX_W_PX / 4.0)
        } else {
            (x0 + 10.0, x1 - 10.0)
        };
        // a quadratic curve whose apex is at `apex`: control = 2·apex − base
        let control_y = 2.0 * apex - box_top;
        let mid_x = (x0 + x1) / 2.0;
        let hue = (k * 47) % 360;
        let _ = writeln!(
            s,
            r##"<path class="process" d="M {x0:.1} {box_top:.1} Q {mid_x:.1} {control_y:.1} {x1:.1} {box_top:.1}" fill="none" stroke="hsl({hue},60%,38%)" stroke-width="1.6" marker-end="url(#arrow)"><title>{}</title></path>"##,
            escape(&format!(
                "{} {} ({}): {}",
                p.id,
                p.letter,
                process_type(p.letter),
                p.name
            ))
        );
        let _ = writeln!(
            s,
            r##"<text class="process-label" x="{mid_x:.1}" y="{:.1}" font-size="11" text-anchor="middle" fill="hsl({hue},60%,30%)">{} {} · {}</text>"##,
            apex - 3.0,
            escape(&p.id),
            escape(p.letter),
            escape(&clip(&format!("{} {}", process_type(p.letter), p.name), 28))
        );
    }
    // if-event links below the boxes
    let link_base = box_top + BOX_H_PX;
    for (i, (from, to)) in if_links.iter().enumerate() {
        let (x0, x1) = (x_of(column[*from]), x_of(column[*to]));
        let dip = link_base + 22.0 + 10.0 * (i % 4) as f64;
        let control_y = 2.0 * dip - link_base;
        let _ = writeln!(
            s,
            r##"<path class="if-event" d="M {x0:.1} {link_base:.1} Q {:.1} {control_y:.1} {x1:.1} {link_base:.1}" fill="none" stroke="#888" stroke-dasharray="4 3" stroke-width="1" marker-end="url(#arrow)"><title>{} arms {}</title></path>"##,
            (x0 + x1) / 2.0,
            escape(&scenario.events[*from].id),
            escape(&scenario.events[*to].id)
        );
    }
    // event vertices
    let mut summary_order = Vec::new();
    for (c, &e) in order.iter().enumerate() {
        let ev = &scenario.events[e];
        let t = time_of(&ev.id);
        summary_order.push((ev.id.clone(), t));
        let x = x_of(c) - BOX_W_PX / 2.0;
        let (fill, stroke) = if t.is_some() {
            ("#eef4ff", "#1e5ac8")
        } else {
            ("#f4f4f4", "#999")
        };
        let when = t.map_or("not recognised".to_string(), |t| format!("t = {t:.2} s"));
        let _ = writeln!(
            s,
            r##"<g class="event"><title>{}</title><rect x="{x:.1}" y="{box_top:.1}" width="{BOX_W_PX}" height="{BOX_H_PX}" rx="6" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/><text x="{:.1}" y="{:.1}" font-size="13" font-weight="bold" text-anchor="middle">{}{}</text><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text><text class="time" x="{:.1}" y="{:.1}" font-size="11" text-anchor="middle" fill="{stroke}">{}</text></g>"##,
            escape(&format!("{} {}", ev.id, ev.name)),
            x_of(c),
            box_top + 17.0,
            escape(&ev.id),
            if ev.stop { " (stop)" } else { "" },
            x_of(c),
            box_top + 33.0,
            escape(&clip(&ev.name, 24)),
            x_of(c),
            box_top + 50.0,
            escape(&when)
        );
    }
    if needs_end {
        let x = x_of(end_column) - BOX_W_PX / 2.0;
        let _ = writeln!(
            s,
            r##"<g class="end"><rect x="{x:.1}" y="{box_top:.1}" width="{BOX_W_PX}" height="{BOX_H_PX}" rx="6" fill="white" stroke="#444" stroke-dasharray="5 3"/><text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">end of flight</text></g>"##,
            x_of(end_column),
            box_top + 34.0
        );
    }
    s.push_str("</svg>\n");
    (
        s,
        ChainSummary {
            order: summary_order,
            processes: scenario.processes.len(),
            if_links: if_links.len(),
        },
    )
}
