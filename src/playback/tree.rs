//! A situational tree in the playback (seed 000, Figure 8: the tree's
//! branches in space, coloured by safety category): one static 3D line strip
//! per branch under `/tree/<tree id>/<branch>`, and the events the branch
//! recognised as labelled points on its path under
//! `/tree/<tree id>/<branch>/events` ("E5 12.3 s").
//!
//! The path is the branch's [`crate::report::Track`] (one point every 0.5 s,
//! the same one the store keeps and the report draws), so memory stays
//! bounded whatever the tree's size, and the stream writes each branch out
//! as it arrives.

use super::{PlaybackError, Rrd, Written};
use crate::report::Track;
use crate::safety::SafetyCategory;
use crate::tree::BranchRecord;
use std::path::Path;

/// The path of a track in the playback frame (ENU, m; see [`super::frame`]);
/// empty when the track lacks its heights above the origin.
pub fn track_enu_m(track: &Track) -> Vec<[f32; 3]> {
    if track.up_m.len() != track.times_s.len() {
        return Vec::new();
    }
    (0..track.times_s.len())
        .map(|k| {
            [
                track.east_m[k] as f32,
                track.north_m[k] as f32,
                track.up_m[k] as f32,
            ]
        })
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect()
}

/// The track's position at `time_s` (ENU, m), linear between its samples;
/// `None` outside it.
fn track_enu_at(track: &Track, time_s: f64) -> Option<[f32; 3]> {
    let t = &track.times_s;
    if track.up_m.len() != t.len() || t.is_empty() || time_s < t[0] || time_s > t[t.len() - 1] {
        return None;
    }
    // first sample at or after `time_s`, and the one before it
    let k1 = t.partition_point(|x| *x < time_s).min(t.len() - 1);
    let k0 = k1.saturating_sub(1);
    let span = t[k1] - t[k0];
    let w = if span > 0.0 {
        (time_s - t[k0]) / span
    } else {
        0.0
    };
    let lerp = |v: &[f64]| (v[k0] + w * (v[k1] - v[k0])) as f32;
    Some([lerp(&track.east_m), lerp(&track.north_m), lerp(&track.up_m)])
}

/// The colour of a category (grey: no category, e.g. a diverged branch).
pub fn category_rgb(category: Option<SafetyCategory>) -> [u8; 3] {
    category.map_or(SafetyCategory::GREY_RGB, SafetyCategory::rgb)
}

/// The `.rrd` of a forest being grown: branches are added as they arrive.
pub struct TreePlayback {
    rrd: Rrd,
    /// Branches drawn.
    pub branches: usize,
    /// Branches without a path (not flown, or no position recorded).
    pub without_path: usize,
}

impl TreePlayback {
    pub fn create(path: &Path) -> Result<TreePlayback, PlaybackError> {
        Ok(TreePlayback {
            rrd: Rrd::create(path)?,
            branches: 0,
            without_path: 0,
        })
    }

    /// Logs one branch's path, coloured by its category, labelled with its
    /// id, category and factor values, and its recognised events on it.
    pub fn add_branch(&mut self, record: &BranchRecord) -> Result<(), PlaybackError> {
        let path = track_enu_m(&record.track);
        if path.len() < 2 {
            self.without_path += 1;
            return Ok(());
        }
        let c = category_rgb(record.category);
        let factors: Vec<String> = record
            .factors
            .iter()
            .map(|f| format!("{}={} {}", f.factor, f.value, f.unit))
            .collect();
        let label = format!(
            "{} #{}: {} ({})",
            record.tree,
            record.branch,
            record.category.map_or("grey", |c| c.code()),
            factors.join(", ")
        );
        self.branches += 1;
        let entity = format!("/tree/{}/{}", record.tree, record.branch);
        self.rrd.log_static(
            &entity,
            &rerun::LineStrips3D::new([path])
                .with_colors([rerun::Color::from_rgb(c[0], c[1], c[2])])
                .with_labels([label])
                .with_show_labels(false),
        )?;
        let (points, labels): (Vec<[f32; 3]>, Vec<String>) = record
            .event_times
            .iter()
            .filter_map(|(id, t)| {
                let t = (*t)?;
                Some((track_enu_at(&record.track, t)?, format!("{id} {t:.1} s")))
            })
            .unzip();
        if points.is_empty() {
            return Ok(());
        }
        self.rrd.log_static(
            &format!("{entity}/events"),
            &rerun::Points3D::new(points)
                .with_colors([rerun::Color::from_rgb(c[0], c[1], c[2])])
                .with_labels(labels)
                .with_show_labels(false),
        )
    }

    pub fn finish(self) -> Result<Written, PlaybackError> {
        self.rrd.finish()
    }
}
