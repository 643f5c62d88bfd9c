//! Shared prefixes: flying once what a tree's branches fly alike (seed 000,
//! formula (4): a tree 𝔗 = S·Γ is the baseline S flown with every combination
//! of factor values; the seed flew each branch from the start).
//!
//! Until a run first reads a factor's attribute ([`FirstRead`]: a process's
//! goal once its source event is recognised, an event's threshold once it is
//! looked for, the runway's µ from the start), every value of that factor
//! gives the same flight, bit for bit: the same numbers go through the same
//! operations. So a group of branches is flown as one run until the first step
//! at which one of the factors not yet fixed may be read; there the group
//! splits by the values of the factors that step reads, and each part goes on
//! from a copy of the run, under its own scenario values
//! ([`FlightRun::with_scenario`]). A part of one branch, or one whose factors are
//! all fixed, flies to its end; a group whose run ends before any of its
//! remaining factors is read is one flight for all its branches.
//!
//! Finding the step: the group's run is advanced with a watch on its executor,
//! which stops it after the command of the step at which a remaining factor
//! may first be read. That command may have read it already, so the run is
//! spent; a checkpoint copied at most [`CHECKPOINT_STEPS`] steps earlier is
//! advanced to just before that step instead, and the parts go on from there.
//!
//! What this keeps: each branch's record is what flying it alone from the
//! start gives ([`TreeRun::run_branch`]; tested over whole trees, compared
//! value by value), whatever the thread count and whichever other branches are
//! flown with it (a resumed tree groups fewer branches: same records).

use super::factor::FirstRead;
use super::forest::Branch;
use super::grow::{BranchRecord, IMPACT_READS, ImpactCheck, TreeRun};
use crate::scenario::Case;
use crate::simulate::{self, Advance, FlightRun};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// Steps between the checkpoints of a group's run (1 s at the 10 ms step): the
/// most a split flies again.
pub const CHECKPOINT_STEPS: u64 = 100;

/// Where the records go, and what stops the work.
pub(crate) struct Sharing<'a> {
    pub run: &'a TreeRun,
    pub keep_flights: bool,
    /// Set when the records' receiver has gone: no new work is started.
    pub cancel: &'a AtomicBool,
    /// Integration steps taken, all runs together (the shared ones once).
    pub steps: &'a AtomicU64,
    pub emit: &'a (dyn Fn(BranchRecord) + Sync),
}

impl Sharing<'_> {
    /// Flies and grades `branches`, sharing their common prefixes, each record
    /// handed to `emit` as it is done (in parallel on the current rayon pool).
    pub fn fly(&self, branches: &[&Branch]) {
        let first_reads: Vec<FirstRead> = self.run.targets.iter().map(|t| t.first_read()).collect();
        let at_start: Vec<usize> = (0..first_reads.len())
            .filter(|&f| first_reads[f] == FirstRead::Start)
            .collect();
        groups_by(branches, &at_start)
            .par_iter()
            .for_each(|group| self.start(group, &first_reads, at_start.clone()));
    }

    /// Starts a group whose values of the factors `fixed` are all the same (the
    /// environment, and so the model, is the group's).
    fn start(&self, group: &[&Branch], first_reads: &[FirstRead], fixed: Vec<usize>) {
        if self.cancel.load(Ordering::Relaxed) {
            return;
        }
        let started = Instant::now();
        let case = self.run.case_of(group[0]);
        let model = simulate::model_of(&case);
        let unfixed: Vec<usize> = (0..first_reads.len())
            .filter(|f| !fixed.contains(f))
            .collect();
        // a given initial state: the executor's first command sets the controls,
        // and may read factors
        let mut read_at_start = Vec::new();
        let begun = FlightRun::start(&case, &model, IMPACT_READS, &mut |e| {
            read_at_start = come(&unfixed, first_reads, e);
            false
        });
        let run = match begun {
            Ok(run) => run,
            Err(e) => {
                // no start: the same failure for every branch of the group
                for b in group {
                    self.emit_record(b, &case, Err(e.clone()), ImpactCheck::default(), started);
                }
                return;
            }
        };
        if !read_at_start.is_empty() {
            let fixed: Vec<usize> = fixed.iter().chain(&read_at_start).copied().collect();
            groups_by(group, &read_at_start)
                .par_iter()
                .for_each(|part| self.start(part, first_reads, fixed.clone()));
            return;
        }
        self.go_on(group, first_reads, &unfixed, &run);
    }

    /// Flies `group` on from `from` (flown so far under any of the group's
    /// scenarios: none has read the factors `unfixed` yet).
    fn go_on(
        &self,
        group: &[&Branch],
        first_reads: &[FirstRead],
        unfixed: &[usize],
        from: &FlightRun<'_, '_>,
    ) {
        if self.cancel.load(Ordering::Relaxed) {
            return;
        }
        if group.len() == 1 || unfixed.is_empty() {
            group.par_iter().for_each(|b| {
                if self.cancel.load(Ordering::Relaxed) {
                    return;
                }
                let started = Instant::now();
                let case = self.run.case_of(b);
                let mut run = from.with_scenario(&case.scenario);
                let mut impact = ImpactCheck::default();
                let before = run.steps();
                run.advance(u64::MAX, &mut |o| impact.ends(o), &mut |_| false);
                self.steps
                    .fetch_add(run.steps() - before, Ordering::Relaxed);
                let (flight, summary, _) = run.finish(&case);
                self.emit_record(b, &case, Ok((flight, summary)), impact, started);
            });
            return;
        }
        let started = Instant::now();
        let case = self.run.case_of(group[0]);
        let mut run = from.with_scenario(&case.scenario);
        let mut impact = ImpactCheck::default();
        let mut read_now = Vec::new();
        let before = run.steps();
        loop {
            let mut checkpoint = run.checkpoint();
            let advance = run.advance(CHECKPOINT_STEPS, &mut |o| impact.ends(o), &mut |e| {
                read_now = come(unfixed, first_reads, e);
                !read_now.is_empty()
            });
            match advance {
                Advance::Paused => continue,
                Advance::Ended => {
                    // none of the remaining factors was ever read: one flight for all
                    self.steps
                        .fetch_add(run.steps() - before, Ordering::Relaxed);
                    let (flight, summary, _) = run.finish(&case);
                    for b in group {
                        let flown = Ok((flight.clone(), summary.clone()));
                        self.emit_record(b, &case, flown, impact, started);
                    }
                    return;
                }
                Advance::Watched { step } => {
                    let replay = step - 1 - checkpoint.steps();
                    self.steps
                        .fetch_add(step - 1 - before + replay, Ordering::Relaxed);
                    checkpoint.restore_samples(run);
                    // to just before the step that may read them (no impact
                    // before it: the run went on)
                    checkpoint.advance(replay, &mut |_| false, &mut |_| false);
                    let still: Vec<usize> = unfixed
                        .iter()
                        .copied()
                        .filter(|f| !read_now.contains(f))
                        .collect();
                    groups_by(group, &read_now)
                        .par_iter()
                        .for_each(|part| self.go_on(part, first_reads, &still, &checkpoint));
                    return;
                }
            }
        }
    }

    fn emit_record(
        &self,
        branch: &Branch,
        case: &Case,
        flown: Result<(simulate::Flight, simulate::RunSummary), simulate::SimError>,
        impact: ImpactCheck,
        started: Instant,
    ) {
        if self.cancel.load(Ordering::Relaxed) {
            return;
        }
        let mut grader = self.run.grader();
        let record = self.run.record_of(
            branch,
            case,
            flown,
            impact,
            &mut grader,
            self.keep_flights,
            started,
        );
        (self.emit)(record);
    }
}

/// The factors of `candidates` whose attribute the run in the state `executor`
/// may have read.
fn come(
    candidates: &[usize],
    first_reads: &[FirstRead],
    executor: &crate::scenario::executor::Executor<'_>,
) -> Vec<usize> {
    candidates
        .iter()
        .copied()
        .filter(|&f| first_reads[f].has_come(executor))
        .collect()
}

/// `branches` in groups of equal values of the factors `factors` (bit for bit),
/// in the order of their first branch.
fn groups_by<'b>(branches: &[&'b Branch], factors: &[usize]) -> Vec<Vec<&'b Branch>> {
    let key = |b: &Branch| -> Vec<u64> {
        factors
            .iter()
            .map(|&f| b.values_si.get(f).map_or(0, |v| v.to_bits()))
            .collect()
    };
    let mut groups: Vec<(Vec<u64>, Vec<&'b Branch>)> = Vec::new();
    for &b in branches {
        let k = key(b);
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, members)) => members.push(b),
            None => groups.push((k, vec![b])),
        }
    }
    groups.into_iter().map(|(_, members)| members).collect()
}
