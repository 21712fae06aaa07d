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

use serde::{Deserialize, Serialize};

/// Samples (or cells) a hot loop handles between two polls of the cancel flag.
pub const CANCEL_POLL_SAMPLES: usize = 4096;

/// The planner stopped because the caller's cancel flag was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("canceled")]
pub struct Canceled;

/// The phases of a plan, in order (serialised, signalled and stored as [`Phase::name`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
    /// Every phase, in order.
    pub const ALL: [Phase; 4] = [Phase::Surface, Phase::Planning, Phase::Refining, Phase::Coordinating];

    /// The phase of a name, if it is one.
    pub fn parse(name: &str) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.name() == name)
    }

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

/// A cancel flag and a progress callback, borrowed for one plan.
#[derive(Clone, Copy)]
pub struct RunControl<'a> {
    cancel: &'a AtomicBool,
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
        RunControl { cancel, progress }
    }

    /// Never canceled, reports nowhere (tests, benches, the command line).
    pub fn unattended() -> RunControl<'static> {
        RunControl { cancel: &NEVER, progress: &ignore }
    }

    /// Whether the flag is set.
    pub fn is_canceled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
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
    fn a_control_is_canceled_once_its_flag_is_set() {
        let cancel = AtomicBool::new(false);
        let ctl = RunControl::new(&cancel, &ignore);
        assert_eq!(ctl.checkpoint(), Ok(()));
        cancel.store(true, Ordering::Relaxed);
        assert_eq!(ctl.checkpoint(), Err(Canceled));
        assert_eq!(RunControl::unattended().checkpoint(), Ok(()));
    }

    #[test]
    fn a_phase_is_its_serde_name() {
        for p in Phase::ALL {
            assert_eq!(serde_json::to_string(&p).unwrap(), format!("\"{}\"", p.name()));
            assert_eq!(Phase::parse(p.name()), Some(p));
        }
        assert_eq!(Phase::parse("search"), None);
    }
}
