//! One flight in the playback: the `.rrd` of `recon simulate` (the flight F_k
//! and its run log) and of `recon fit` (the recording against the
//! reconstructed flight, seed 001 steps 8–9). Entities and units: see the
//! module docs of [`crate::playback`].

use super::frame::{
    aircraft_shape, enu_from_geodetic, enu_from_north_east_alt, enu_vector_from_ned,
    quat_enu_from_body,
};
use super::{PlaybackError, RECORDED_RGB, Rrd, SIMULATED_RGB, WIND_ARROW_S, Written};
use crate::dynamics::atmosphere;
use crate::fit::{FitOutcome, kinematic};
use crate::recording::Recording;
use crate::scenario::Case;
use crate::scenario::case::DEFAULT_OUTPUTS;
use crate::simulate::{Flight, RunLog};
use crate::vars::Var;
use std::path::Path;

/// Times with two per-sample columns (e.g. positions and rotations).
type TimedPairs<A, B> = (Vec<f64>, (Vec<A>, Vec<B>));

/// Writes the `.rrd` of a simulated run: its variables under `/simulated/…`,
/// its path, pose and wind, its events and process transitions.
pub fn write_simulation(
    path: &Path,
    case: &Case,
    flight: &Flight,
    log: &RunLog,
) -> Result<Written, PlaybackError> {
    let mut rrd = Rrd::create(path)?;
    let times = flight_times_s(flight, case.output_rate_hz);
    log_flight(&mut rrd, case, flight, &times, [0.0; 3])?;
    log_run_log(&mut rrd, log)?;
    rrd.finish()
}

/// Writes the `.rrd` of a reconstruction: the recorded channels of the window
/// under `/recorded/…`, the reconstructed flight (identified wind and tuning,
/// flown at the case's output rate) under `/simulated/…`, both paths, and the
/// fit's diagnostics. Times are from the window start, as in `traces.csv`.
///
/// The fit flies from the case origin; its path is shifted horizontally so
/// that it starts where the recorded path is at the same time (the fitted
/// model's wind is a function of time alone, so the shift changes nothing in
/// the flight).
pub fn write_fit(path: &Path, case: &Case, outcome: &FitOutcome) -> Result<Written, PlaybackError> {
    let mut vars: Vec<Var> = DEFAULT_OUTPUTS.to_vec();
    for r in &outcome.problem.references {
        if !vars.contains(&r.var) {
            vars.push(r.var);
        }
    }
    let flight = outcome
        .problem
        .flight(&outcome.params, &vars, case.output_rate_hz);
    let times = flight_times_s(&flight, case.output_rate_hz);
    let t0 = outcome.report.window_s[0];
    let mut rrd = Rrd::create(path)?;
    let mut notes = Vec::new();
    log_recorded(&mut rrd, &outcome.recording, outcome.report.window_s)?;
    let recorded_path = recorded_path_enu(case, &outcome.recording, outcome.report.window_s);
    let mut offset = [0.0f32; 3];
    match &recorded_path {
        Some((rec_times, points)) if points.len() >= 2 => {
            if let Some(sim_start) = flight_path_at(case, &flight, &times, rec_times[0]) {
                offset = [
                    points[0][0] - sim_start[0],
                    points[0][1] - sim_start[1],
                    0.0,
                ];
            }
            rrd.log_static(
                "/recorded/trajectory",
                &rerun::LineStrips3D::new([points.clone()])
                    .with_colors([rgb(RECORDED_RGB)])
                    .with_labels(["recorded"]),
            )?;
        }
        _ => notes.push((
            0.0,
            "no recorded path: the recording lacks latitude, longitude or altitude in the window"
                .to_string(),
        )),
    }
    notes.extend(log_flight(&mut rrd, case, &flight, &times, offset)?);
    notes.extend(
        outcome
            .report
            .diagnostics
            .iter()
            .map(|d| (0.0, format!("fit: {d}"))),
    );
    notes.push((
        0.0,
        format!(
            "recording {} window [{}, {}] s; flight_time 0 = recorder time {t0} s",
            outcome.report.recording, outcome.report.window_s[0], outcome.report.window_s[1]
        ),
    ));
    rrd.text_log("/notes", &notes, rerun::TextLogLevel::INFO)?;
    rrd.finish()
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// The sample times of a flight: its `time` column, or k / rate.
pub fn flight_times_s(flight: &Flight, rate_hz: f64) -> Vec<f64> {
    flight
        .column(Var::Time)
        .unwrap_or_else(|| (0..flight.rows.len()).map(|k| k as f64 / rate_hz).collect())
}

/// The "series name" of a variable: `name [unit]`.
pub fn label(var: Var) -> String {
    format!("{} [{}]", var.name(), var.spec().unit)
}

/// Logs a flight under `/simulated`: every variable (display units), the path,
/// the pose with the aircraft's shape, and the wind. `offset` shifts the 3D
/// items (m, ENU). Returns notes on what could not be drawn.
fn log_flight(
    rrd: &mut Rrd,
    case: &Case,
    flight: &Flight,
    times: &[f64],
    offset: [f32; 3],
) -> Result<Vec<(f64, String)>, PlaybackError> {
    let mut notes = Vec::new();
    for (j, var) in flight.vars.iter().enumerate() {
        if *var == Var::Time {
            continue;
        }
        let values: Vec<f64> = flight.rows.iter().map(|r| var.display(r[j])).collect();
        rrd.series(
            &format!("/simulated/{}", var.name()),
            &label(*var),
            SIMULATED_RGB,
            times,
            &values,
        )?;
    }
    let Some(points) = flight_path(case, flight, offset) else {
        notes.push((
            0.0,
            "no simulated path: the flight does not record north, east and alt_msl".to_string(),
        ));
        return Ok(notes);
    };
    let p: Vec<[f32; 3]> = points
        .iter()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .copied()
        .collect();
    if p.len() >= 2 {
        rrd.log_static(
            "/simulated/trajectory",
            &rerun::LineStrips3D::new([p.clone()])
                .with_colors([rgb(SIMULATED_RGB)])
                .with_labels(["simulated"]),
        )?;
    }
    let col = |v: Var| flight.column(v);
    if let (Some(phi), Some(theta), Some(psi)) = (col(Var::Phi), col(Var::Theta), col(Var::Psi)) {
        let (tt, (tr, q)): TimedPairs<[f32; 3], [f32; 4]> = (0..flight.rows.len())
            .filter(|k| {
                times[*k].is_finite()
                    && points[*k].iter().all(|x| x.is_finite())
                    && [phi[*k], theta[*k], psi[*k]].iter().all(|x| x.is_finite())
            })
            .map(|k| {
                (
                    times[k],
                    (points[k], quat_enu_from_body(phi[k], theta[k], psi[k])),
                )
            })
            .unzip();
        let columns = rerun::Transform3D::update_fields()
            .with_many_translation(tr)
            .with_many_quaternion(q.into_iter().map(rerun::Quaternion::from_xyzw))
            .columns_of_unit_batches()
            .map_err(|e| rrd.fail(e))?;
        rrd.send("/simulated/aircraft", &tt, columns)?;
        let shape = aircraft_shape(case.aircraft.span_m, case.aircraft.chord_m);
        rrd.log_static(
            "/simulated/aircraft/shape",
            &rerun::Boxes3D::from_centers_and_half_sizes(
                shape.iter().map(|b| b.center_m),
                shape.iter().map(|b| b.half_size_m),
            )
            .with_labels(shape.iter().map(|b| b.name))
            .with_colors([rgb([220, 220, 220])])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
    } else {
        notes.push((
            0.0,
            "no aircraft pose: the flight does not record phi, theta and psi".to_string(),
        ));
    }
    if let (Some(wn), Some(we), Some(wd)) =
        (col(Var::WindNorth), col(Var::WindEast), col(Var::WindDown))
    {
        let (tt, (origins, vectors)): TimedPairs<[f32; 3], [f32; 3]> = (0..flight.rows.len())
            .map(|k| {
                let w = enu_vector_from_ned(wn[k], we[k], wd[k]);
                let s = WIND_ARROW_S as f32;
                (times[k], (points[k], [w[0] * s, w[1] * s, w[2] * s]))
            })
            .filter(|(t, (o, v))| t.is_finite() && o.iter().chain(v.iter()).all(|x| x.is_finite()))
            .unzip();
        let columns = rerun::Arrows3D::update_fields()
            .with_origins(origins)
            .with_vectors(vectors)
            .columns_of_unit_batches()
            .map_err(|e| rrd.fail(e))?;
        rrd.send("/simulated/wind", &tt, columns)?;
    } else {
        notes.push((
            0.0,
            "no wind arrows: the flight does not record wind_north, wind_east and wind_down"
                .to_string(),
        ));
    }
    Ok(notes)
}

/// The flight's path (ENU, m, shifted by `offset`), if it records position.
fn flight_path(case: &Case, flight: &Flight, offset: [f32; 3]) -> Option<Vec<[f32; 3]>> {
    let north = flight.column(Var::North)?;
    let east = flight.column(Var::East)?;
    let alt = flight.column(Var::AltMsl)?;
    let elevation = case.environment.plane.origin.elevation_m;
    Some(
        north
            .iter()
            .zip(&east)
            .zip(&alt)
            .map(|((n, e), a)| {
                let p = enu_from_north_east_alt(*n, *e, *a, elevation);
                [p[0] + offset[0], p[1] + offset[1], p[2] + offset[2]]
            })
            .collect(),
    )
}

/// The flight's position at time `t` (linear between samples), unshifted.
fn flight_path_at(case: &Case, flight: &Flight, times: &[f64], t: f64) -> Option<[f32; 3]> {
    let points = flight_path(case, flight, [0.0; 3])?;
    let i = times.partition_point(|x| *x <= t);
    if i == 0 || i >= times.len() {
        return points.get(i.min(points.len().saturating_sub(1))).copied();
    }
    let f = ((t - times[i - 1]) / (times[i] - times[i - 1])) as f32;
    let (a, b) = (points[i - 1], points[i]);
    Some([
        a[0] + f * (b[0] - a[0]),
        a[1] + f * (b[1] - a[1]),
        a[2] + f * (b[2] - a[2]),
    ])
}

/// Logs every recorded variable of the window `[t0, t1]` under `/recorded`,
/// times from t0, display units of the vocabulary.
fn log_recorded(
    rrd: &mut Rrd,
    recording: &Recording,
    window_s: [f64; 2],
) -> Result<(), PlaybackError> {
    let [t0, t1] = window_s;
    for ch in &recording.channels {
        let Some(var) = ch.var else { continue };
        let w = ch.window(t0, t1);
        let times: Vec<f64> = w.times.iter().map(|t| t - t0).collect();
        let values: Vec<f64> = w.values.iter().map(|v| var.display(*v)).collect();
        rrd.series(
            &format!("/recorded/{}", var.name()),
            &label(var),
            RECORDED_RGB,
            &times,
            &values,
        )?;
    }
    Ok(())
}

/// The recorded path in the window: at each latitude sample with a longitude
/// and an altitude (alt_msl if recorded, else the geometric altitude of the
/// recorded pressure altitude in the case's atmosphere, as the fit does).
/// Times from the window start.
fn recorded_path_enu(
    case: &Case,
    recording: &Recording,
    window_s: [f64; 2],
) -> Option<(Vec<f64>, Vec<[f32; 3]>)> {
    let [t0, t1] = window_s;
    let lat = recording.by_var(Var::Latitude)?.window(t0, t1);
    let lon = recording.by_var(Var::Longitude)?;
    let alt_msl = recording.by_var(Var::AltMsl);
    let hp = recording.by_var(Var::PressureAlt);
    let atm = &case.environment.atmosphere;
    let plane = &case.environment.plane;
    let altitude_at = |t: f64| {
        alt_msl.and_then(|c| c.value_at(t)).or_else(|| {
            hp.and_then(|c| c.value_at(t)).map(|h| {
                kinematic::geometric_altitude(atm, atmosphere::pressure_at_pressure_altitude(h))
            })
        })
    };
    let (times, points) = lat
        .times
        .iter()
        .zip(&lat.values)
        .filter_map(|(t, la)| {
            let lo = lon.value_at(*t)?;
            let h = altitude_at(*t)?;
            la.is_finite().then(|| {
                (
                    t - t0,
                    enu_from_geodetic(
                        plane,
                        Var::Latitude.display(*la),
                        Var::Longitude.display(lo),
                        h,
                    ),
                )
            })
        })
        .unzip();
    Some((times, points))
}

/// The run log: events (seed 001 "EVENT") and process transitions as text entries.
fn log_run_log(rrd: &mut Rrd, log: &RunLog) -> Result<(), PlaybackError> {
    let events: Vec<(f64, String)> = log
        .events
        .iter()
        .map(|r| (r.time_s, format!("{} {}", r.event, r.name)))
        .collect();
    rrd.text_log("/events", &events, rerun::TextLogLevel::INFO)?;
    let processes: Vec<(f64, String)> = log
        .processes
        .iter()
        .map(|p| {
            (
                p.time_s,
                format!(
                    "{} ({}): {:?} → {:?}, {}",
                    p.process, p.kind, p.from, p.to, p.reason
                ),
            )
        })
        .collect();
    rrd.text_log("/processes", &processes, rerun::TextLogLevel::DEBUG)
}
