//! How a caller steers [`super::reproduce_steered`]: the planner's cancel flag and
//! progress for every plan, and a count of the plans done (a command line's bar).

use std::cell::Cell;
use std::time::Instant;

use crate::planning::{Grid, Mission, PlanError, PlanOptions, PlanResult, RunControl, plan_mission};

/// The plans the report runs: three planners (a), three ABC settings (b, c), two
/// three-UAV missions (d), the method and `optimal` on three missions (e).
pub const PLANS: usize = 14;

/// The cancel flag and progress of each plan, and what to call when one is done.
#[derive(Clone, Copy)]
pub struct ReproduceControl<'a> {
    /// Steers every plan (a set flag ends the report with [`PlanError::Canceled`]).
    pub ctl: RunControl<'a>,
    /// Called with the number of plans done (1 to [`PLANS`]) after each one.
    pub plan_done: &'a (dyn Fn(usize) + Sync),
}

impl std::fmt::Debug for ReproduceControl<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReproduceControl").field("ctl", &self.ctl).finish()
    }
}

fn nothing(_: usize) {}

impl ReproduceControl<'static> {
    /// Never canceled, reports nowhere.
    pub fn unattended() -> ReproduceControl<'static> {
        ReproduceControl { ctl: RunControl::unattended(), plan_done: &nothing }
    }
}

/// One plan and its wall time.
pub(super) struct Run {
    pub result: PlanResult,
    pub ms: f64,
}

/// Runs the report's plans under one control, counting them.
pub(super) struct Runner<'a> {
    pub steer: ReproduceControl<'a>,
    done: Cell<usize>,
}

impl<'a> Runner<'a> {
    pub fn new(steer: ReproduceControl<'a>) -> Runner<'a> {
        Runner { steer, done: Cell::new(0) }
    }

    /// Plans `mission` (the caller's flag stops it), then counts it.
    pub fn run(&self, terrain: &Grid, mission: &Mission) -> Result<Run, PlanError> {
        let t0 = Instant::now();
        let result = plan_mission(terrain, mission, &PlanOptions::default(), &self.steer.ctl)?;
        self.done.set(self.done.get() + 1);
        (self.steer.plan_done)(self.done.get());
        Ok(Run { result, ms: t0.elapsed().as_secs_f64() * 1e3 })
    }
}
