//! The separation check: every pair of timed tracks, at every track point time of
//! either UAV and every second while both are in the air.

use super::timing::Flight;
use crate::planning::control::{Canceled, RunControl};
use crate::planning::mission::Separation;

/// Sampling step of the check, seconds (besides every track point time).
pub const SAMPLE_STEP_S: f64 = 1.0;

/// Two UAVs' distances at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encounter {
    /// When, seconds.
    pub t_s: f64,
    /// Horizontal distance, metres.
    pub horizontal_m: f64,
    /// Vertical distance, metres.
    pub vertical_m: f64,
    /// Where the first UAV is.
    pub at: [f64; 3],
}

impl Encounter {
    /// The separation metric: `max(dh / horizontal_m, dv / vertical_m)`; below 1
    /// is a loss of separation.
    pub fn ratio(&self, sep: &Separation) -> f64 {
        (self.horizontal_m / sep.horizontal_m).max(self.vertical_m / sep.vertical_m)
    }
}

/// What the check found for one pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCheck {
    /// The closest instant (least ratio), `None` when never both in the air.
    pub closest: Option<Encounter>,
    /// The first and last instants of conflict, when any.
    pub conflict: Option<(Encounter, Encounter)>,
}

/// The sample times of a pair: every point time of either flight and every
/// [`SAMPLE_STEP_S`] while both are in the air, sorted.
pub fn sample_times(a: &Flight, b: &Flight) -> Vec<f64> {
    let (lo, hi) = (a.start().max(b.start()), a.end().min(b.end()));
    if lo > hi {
        return Vec::new();
    }
    let inside = |t: &&f64| **t >= lo && **t <= hi;
    let mut ts: Vec<f64> = a.times().iter().filter(inside).chain(b.times().iter().filter(inside)).copied().collect();
    let steps = ((hi - lo) / SAMPLE_STEP_S).floor() as usize;
    ts.extend((0..=steps).map(|k| lo + k as f64 * SAMPLE_STEP_S));
    ts.push(hi);
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    ts
}

/// The encounter of two flights at `t`, when both are in the air.
pub fn encounter(a: &Flight, b: &Flight, t: f64) -> Option<Encounter> {
    let (p, q) = (a.position(t)?, b.position(t)?);
    Some(Encounter {
        t_s: t,
        horizontal_m: ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt(),
        vertical_m: (p[2] - q[2]).abs(),
        at: p,
    })
}

/// Whether an encounter breaks the separation: closer than `horizontal_m`
/// horizontally and closer than `vertical_m` vertically.
pub fn in_conflict(e: &Encounter, sep: &Separation) -> bool {
    e.horizontal_m < sep.horizontal_m && e.vertical_m < sep.vertical_m
}

/// Checks one pair over [`sample_times`], polling `ctl` every 4096 samples.
///
/// # Errors
/// [`Canceled`].
pub fn check_pair(a: &Flight, b: &Flight, sep: &Separation, ctl: &RunControl) -> Result<PairCheck, Canceled> {
    let mut out = PairCheck { closest: None, conflict: None };
    for (k, t) in sample_times(a, b).into_iter().enumerate() {
        if k % 4096 == 0 {
            ctl.checkpoint()?;
        }
        let Some(e) = encounter(a, b, t) else { continue };
        if out.closest.is_none_or(|c| e.ratio(sep) < c.ratio(sep)) {
            out.closest = Some(e);
        }
        if in_conflict(&e, sep) {
            out.conflict = Some(out.conflict.map_or((e, e), |(first, _)| (first, e)));
        }
    }
    Ok(out)
}

/// One pair `(i, j)`, `i < j`, and its check.
pub type PairResult = ((usize, usize), PairCheck);

/// Every pair `(i, j)`, `i < j`, of `flights` with its check.
///
/// # Errors
/// [`Canceled`].
pub fn check_all(flights: &[Flight], sep: &Separation, ctl: &RunControl) -> Result<Vec<PairResult>, Canceled> {
    let mut out = Vec::new();
    for i in 0..flights.len() {
        for j in i + 1..flights.len() {
            out.push(((i, j), check_pair(&flights[i], &flights[j], sep, ctl)?));
        }
    }
    Ok(out)
}
