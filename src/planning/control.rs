//! Cancellation and progress: how a caller steers a long plan.
//!
//! Every loop of a plan whose length depends on the input polls
//! [`RunControl::checkpoint`]: once per ABC bee move, every few thousand A*
//! expansions, every [`CANCEL_POLL_SAMPLES`] samples or cells of the constraint
//! check, the threat fusion and the layers, and once per row of every surface pass;
//! a set flag ends them with [`Canceled`]. The work between two polls is bounded by
//! the grid (at most one straight segment's profile, at most one grid row), never
//! by the input alone.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

/// Samples (or cells) a hot loop handles between two polls of the cancel flag.
pub const CANCEL_POLL_SAMPLES: usize = 4096;

/// The planner stopped because the caller's cancel flag was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("canceled")]
pub struct Canceled;

/// The phases of a plan, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Fusing threat mountains and building the minimum threat surface.
    Surface,
    /// ABC runs (hybrid) or grid searches (astar, optimal).
    Planning,
    /// A* refinement between ABC waypoints.
    Refining,
    /// Constraint reports and arrival coordination.
    Coordinating,
}

impl Phase {
    /// The snake_case name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Surface => "surface",
            Phase::Planning => "planning",
            Phase::Refining => "refining",
            Phase::Coordinating => "coordinating",
        }
    }
}

/// A progress report: the phase and the fraction of the whole plan done, in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Progress {
    /// What is running.
    pub phase: Phase,
    /// Fraction of the whole plan done, non-decreasing within a phase.
    pub fraction: f64,
}

/// A cancel flag and a progress callback, borrowed for one plan; optionally a
/// second flag that stops one piece of it ([`RunControl::stopped_also_by`]).
#[derive(Clone, Copy)]
pub struct RunControl<'a> {
    cancel: &'a AtomicBool,
    stop: Option<&'a AtomicBool>,
    progress: &'a (dyn Fn(Progress) + Sync),
}

impl std::fmt::Debug for RunControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunControl").field("canceled", &self.is_canceled()).finish()
    }
}

static NEVER: AtomicBool = AtomicBool::new(false);

fn ignore(_: Progress) {}

impl<'a> RunControl<'a> {
    /// Steers a plan with this flag and callback.
    pub fn new(cancel: &'a AtomicBool, progress: &'a (dyn Fn(Progress) + Sync)) -> RunControl<'a> {
        RunControl { cancel, stop: None, progress }
    }

    /// Never canceled, reports nowhere (tests, benches, the command line).
    pub fn unattended() -> RunControl<'static> {
        RunControl { cancel: &NEVER, stop: None, progress: &ignore }
    }

    /// This control, also stopped by `stop`: for work that the caller may find
    /// unneeded before it ends (a speculative search). Its reports go to the same
    /// callback. Replaces a stop flag `self` already had.
    pub fn stopped_also_by<'b>(&self, stop: &'b AtomicBool) -> RunControl<'b>
    where
        'a: 'b,
    {
        RunControl { cancel: self.cancel, stop: Some(stop), progress: self.progress }
    }

    /// Whether the flag (or the stop flag) is set.
    pub fn is_canceled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed) || self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// `Err(Canceled)` once the flag is set.
    ///
    /// # Errors
    /// [`Canceled`] when the caller asked to stop.
    #[inline]
    pub fn checkpoint(&self) -> Result<(), Canceled> {
        if self.is_canceled() { Err(Canceled) } else { Ok(()) }
    }

    /// Reports progress.
    pub fn report(&self, phase: Phase, fraction: f64) {
        (self.progress)(Progress { phase, fraction: fraction.clamp(0.0, 1.0) });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stopped_control_is_canceled_and_its_parent_is_not() {
        let (cancel, stop) = (AtomicBool::new(false), AtomicBool::new(false));
        let parent = RunControl::new(&cancel, &ignore);
        let child = parent.stopped_also_by(&stop);
        assert_eq!((parent.checkpoint(), child.checkpoint()), (Ok(()), Ok(())));
        stop.store(true, Ordering::Relaxed);
        assert_eq!((parent.checkpoint(), child.checkpoint()), (Ok(()), Err(Canceled)));
        stop.store(false, Ordering::Relaxed);
        cancel.store(true, Ordering::Relaxed);
        assert_eq!((parent.checkpoint(), child.checkpoint()), (Err(Canceled), Err(Canceled)));
    }
}
