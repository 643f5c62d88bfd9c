//! Playback in the Rerun viewer (issue 7, item 4; seed 001 steps 8–10: the
//! reconstructed flight shown against the recording, its chain of events, and
//! seed 000 Figure 8: the tree's branches coloured by safety category).
//!
//! `recon simulate`, `recon fit` and `recon tree` write an `.rrd` file with the
//! `rerun` crate; `rerun FILE.rrd` opens it. What is in it:
//!
//! | entity | archetype | content |
//! |---|---|---|
//! | `/recorded/<variable>` | Scalars (one row per valid sample) | a recorded channel, display unit of the vocabulary ([`crate::vars`]); the series name says the unit, e.g. `cas [kt]` |
//! | `/simulated/<variable>` | Scalars (one row per sample) | the simulated (or reconstructed) value of the same variable, same unit |
//! | `/recorded/trajectory`, `/simulated/trajectory` | LineStrips3D (static) | the 3D path, ENU metres ([`frame`]) |
//! | `/simulated/aircraft` | Transform3D (one row per sample) | position and attitude (quaternion ENU ← body) |
//! | `/simulated/aircraft/shape` | Boxes3D (static) | a schematic aircraft at true size (fuselage, wing, tailplane, fin) |
//! | `/simulated/wind` | Arrows3D (one row per sample) | the wind at the aircraft, drawn [`WIND_ARROW_S`] seconds long (an arrow is the distance the air moves in that time) |
//! | `/events` | TextLog | each recognised event (seed 001 "EVENT") at its time; `/processes`: process transitions |
//! | `/notes` | TextLog | the fit's diagnostics, and what could not be drawn (e.g. no position recorded) |
//! | `/tree/<tree id>/<branch>` | LineStrips3D (static) | a branch's path, coloured by its safety category ([`crate::safety::SafetyCategory::rgb`]) |
//! | `/tree/<tree id>/<branch>/events` | Points3D (static) | the branch's recognised events on its path, labelled with id and time |
//!
//! Time is one timeline, [`TIMELINE`] (`flight_time`, a duration in seconds:
//! the case's time for `simulate`, the time from the window start for `fit`,
//! as in `traces.csv`). Long series go in with columnar logging
//! (`send_columns`), one chunk per entity and component.

pub mod flight;
pub mod frame;
pub mod tree;

pub use flight::{write_fit, write_simulation};
pub use tree::{TreePlayback, track_enu_m};

use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};
use std::path::{Path, PathBuf};

/// The timeline of every temporal row: flight time, seconds.
pub const TIMELINE: &str = "flight_time";

/// Wind arrows are drawn this many seconds of air motion long (10 m/s → 200 m).
pub const WIND_ARROW_S: f64 = 20.0;

/// A playback file could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PlaybackError {
    pub path: PathBuf,
    pub message: String,
}

/// What went into a written file: entities and their temporal rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Written {
    pub path: PathBuf,
    /// (entity path, temporal rows; 0 for static-only entities), in the order written.
    pub entities: Vec<(String, usize)>,
}

impl Written {
    /// Total temporal rows.
    pub fn rows(&self) -> usize {
        self.entities.iter().map(|(_, n)| n).sum()
    }
}

/// Series colours: recorded blue, simulated red (as the report's plots).
pub const RECORDED_RGB: [u8; 3] = [30, 90, 200];
pub const SIMULATED_RGB: [u8; 3] = [210, 60, 30];

/// An `.rrd` file being written.
pub struct Rrd {
    stream: RecordingStream,
    written: Written,
}

impl Rrd {
    /// Creates `path` (and its folder) and tags the root with the ENU frame.
    pub fn create(path: &Path) -> Result<Rrd, PlaybackError> {
        let fail = |message: String| PlaybackError {
            path: path.to_path_buf(),
            message,
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| fail(format!("cannot create the folder: {e}")))?;
        }
        // enabled explicitly: a `RERUN=off` in the environment must not leave an empty file
        let stream = RecordingStreamBuilder::new("recon")
            .enabled(true)
            .save(path)
            .map_err(|e| fail(format!("cannot open for writing: {e}")))?;
        let rrd = Rrd {
            stream,
            written: Written {
                path: path.to_path_buf(),
                entities: Vec::new(),
            },
        };
        rrd.stream
            .log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(|e| rrd.fail(e))?;
        Ok(rrd)
    }

    fn fail(&self, e: impl std::fmt::Display) -> PlaybackError {
        PlaybackError {
            path: self.written.path.clone(),
            message: format!("cannot log: {e}"),
        }
    }

    /// The stream, for archetypes not covered by the helpers.
    pub fn stream(&self) -> &RecordingStream {
        &self.stream
    }

    /// Notes an entity and its temporal rows in [`Written`].
    pub fn note(&mut self, entity: &str, rows: usize) {
        self.written.entities.push((entity.to_string(), rows));
    }

    /// Logs a static archetype at `entity`.
    pub fn log_static(
        &mut self,
        entity: &str,
        value: &impl rerun::AsComponents,
    ) -> Result<(), PlaybackError> {
        self.stream
            .log_static(entity, value)
            .map_err(|e| self.fail(e))?;
        self.note(entity, 0);
        Ok(())
    }

    /// Sends columns of `n` rows at `times_s` to `entity`.
    pub fn send(
        &mut self,
        entity: &str,
        times_s: &[f64],
        columns: impl IntoIterator<Item = rerun::SerializedComponentColumn>,
    ) -> Result<(), PlaybackError> {
        let time = TimeColumn::new_duration_secs(TIMELINE, times_s.iter().copied());
        self.stream
            .send_columns(entity, [time], columns)
            .map_err(|e| self.fail(e))?;
        self.note(entity, times_s.len());
        Ok(())
    }

    /// A scalar series: the finite samples of `values` at `times_s`, with the
    /// series name `label` (e.g. `cas [kt]`) and colour. Returns the rows logged.
    pub fn series(
        &mut self,
        entity: &str,
        label: &str,
        rgb: [u8; 3],
        times_s: &[f64],
        values: &[f64],
    ) -> Result<usize, PlaybackError> {
        let (t, v): (Vec<f64>, Vec<f64>) = times_s
            .iter()
            .zip(values)
            .filter(|(t, v)| t.is_finite() && v.is_finite())
            .map(|(t, v)| (*t, *v))
            .unzip();
        if t.is_empty() {
            return Ok(0);
        }
        self.stream
            .log_static(
                entity,
                &rerun::SeriesLines::new()
                    .with_names([label])
                    .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])]),
            )
            .map_err(|e| self.fail(e))?;
        let columns = rerun::Scalars::new(v)
            .columns_of_unit_batches()
            .map_err(|e| self.fail(e))?;
        self.send(entity, &t, columns)?;
        Ok(t.len())
    }

    /// Text entries (e.g. events) at their times, on one entity.
    pub fn text_log(
        &mut self,
        entity: &str,
        entries: &[(f64, String)],
        level: &str,
    ) -> Result<(), PlaybackError> {
        let entries: Vec<&(f64, String)> = entries.iter().filter(|(t, _)| t.is_finite()).collect();
        if entries.is_empty() {
            return Ok(());
        }
        let times: Vec<f64> = entries.iter().map(|(t, _)| *t).collect();
        let columns = rerun::TextLog::update_fields()
            .with_many_text(entries.iter().map(|(_, s)| s.as_str()))
            .with_many_level(entries.iter().map(|_| level))
            .columns_of_unit_batches()
            .map_err(|e| self.fail(e))?;
        self.send(entity, &times, columns)
    }

    /// Flushes and closes the file (its footer is written on drop).
    pub fn finish(self) -> Result<Written, PlaybackError> {
        self.stream.flush_blocking().map_err(|e| self.fail(e))?;
        let Rrd { stream, written } = self;
        drop(stream);
        Ok(written)
    }
}
