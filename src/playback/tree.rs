//! A situational tree in the playback (seed 000, Figure 8: the tree's
//! branches in space, coloured by safety category): one static 3D line strip
//! per branch under `/tree/<tree id>/<branch>`.
//!
//! Memory stays bounded whatever the tree's size: each branch's path is
//! thinned to one point per [`TREE_POINT_SPACING_S`] when it is flown
//! ([`trajectory_enu_m`], kept in its [`BranchRecord`] until the writer has
//! logged it) and the stream writes it out as it goes.

use super::frame::enu_from_north_east_alt;
use super::{PlaybackError, Rrd, Written};
use crate::safety::SafetyCategory;
use crate::simulate::Flight;
use crate::tree::BranchRecord;
use crate::vars::Var;
use std::path::Path;

/// Path points of a tree branch are at least this far apart in time, s
/// (at 70 m/s: 35 m, a tenth of a 40°-bank turn's radius).
pub const TREE_POINT_SPACING_S: f64 = 0.5;

/// The variables a branch's path needs.
pub const TRAJECTORY_VARS: [Var; 4] = [Var::Time, Var::North, Var::East, Var::AltMsl];

/// The thinned path of a flight (ENU, m; see [`super::frame`]); empty if the
/// flight does not record [`TRAJECTORY_VARS`]. The last sample is always kept.
pub fn trajectory_enu_m(flight: &Flight, origin_elevation_m: f64) -> Vec<[f32; 3]> {
    let (Some(t), Some(n), Some(e), Some(a)) = (
        flight.column(Var::Time),
        flight.column(Var::North),
        flight.column(Var::East),
        flight.column(Var::AltMsl),
    ) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for k in 0..t.len() {
        let p = enu_from_north_east_alt(n[k], e[k], a[k], origin_elevation_m);
        if !t[k].is_finite() || !p.iter().all(|x| x.is_finite()) {
            continue;
        }
        if t[k] - last_t >= TREE_POINT_SPACING_S - 1e-9 || k + 1 == t.len() {
            out.push(p);
            last_t = t[k];
        }
    }
    out
}

/// The colour of a category (grey: no category, e.g. a diverged branch).
pub fn category_rgb(category: Option<SafetyCategory>) -> [u8; 3] {
    category.map_or(SafetyCategory::GREY_RGB, SafetyCategory::rgb)
}

/// The `.rrd` of a forest being grown: branches are added as they arrive.
pub struct TreePlayback {
    rrd: Rrd,
    /// Branches without a path (not flown, or no position recorded).
    pub without_path: usize,
}

impl TreePlayback {
    pub fn create(path: &Path) -> Result<TreePlayback, PlaybackError> {
        Ok(TreePlayback {
            rrd: Rrd::create(path)?,
            without_path: 0,
        })
    }

    /// Logs one branch's path, coloured by its category, labelled with its
    /// id, category and factor values.
    pub fn add_branch(&mut self, record: &BranchRecord) -> Result<(), PlaybackError> {
        if record.trajectory_enu_m.len() < 2 {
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
        self.rrd.log_static(
            &format!("/tree/{}/{}", record.tree, record.branch),
            &rerun::LineStrips3D::new([record.trajectory_enu_m.iter().copied()])
                .with_colors([rerun::Color::from_rgb(c[0], c[1], c[2])])
                .with_labels([label])
                .with_show_labels(false),
        )
    }

    pub fn finish(self) -> Result<Written, PlaybackError> {
        self.rrd.finish()
    }
}
