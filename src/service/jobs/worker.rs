//! Runs one job on a worker thread: load, plan (inside the shared rayon pool, under
//! `catch_unwind`), store the outcome under the lease.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::{Jobs, RunningJob, StopReason};
use crate::planning::{Mission, Phase, PlanError, PlanOptions, Progress, RunControl, plan_checked};
use crate::service::problem::{Code, Failure};
use crate::service::store::events::Signal;
use crate::service::store::{Finish, Job, JobStatus, Lease};

/// Progress is written to the store at most this often.
const STORE_EVERY: Duration = Duration::from_millis(250);
/// Progress is broadcast at most this often.
const BROADCAST_EVERY: Duration = Duration::from_millis(50);

/// The job's time budget: the server's, or the request's `time_budget_s` if smaller.
pub fn budget(job: &Job, server: Duration) -> Duration {
    match job.time_budget_s {
        Some(s) if s.is_finite() && s > 0.0 => server.min(Duration::from_secs_f64(s.min(1e9))),
        _ => server,
    }
}

/// The job fails with `f`; an internal failure's cause is logged here (the
/// stored problem only says that the server failed).
fn failed(f: &Failure) -> Finish {
    if let Some(cause) = &f.cause {
        tracing::error!(error = %cause, "internal error");
    }
    Finish::Failed(f.to_json())
}

struct Reporter<'a> {
    jobs: &'a Jobs,
    id: &'a str,
    lease: &'a Lease,
    state: Mutex<ReportState>,
}

struct ReportState {
    stored: Instant,
    sent: Instant,
    phase: Option<Phase>,
    phase_started: Instant,
    /// Highest fraction seen: what clients see never goes back.
    fraction: f64,
}

impl Reporter<'_> {
    fn report(&self, p: Progress) {
        // Many planner threads report at once: a busy lock means someone else is
        // reporting, and progress is throttled anyway, so skip rather than wait.
        let Ok(mut s) = self.state.try_lock() else { return };
        let phase = p.phase;
        let changed = s.phase != Some(phase);
        if changed {
            if let Some(old) = s.phase {
                self.jobs.metrics.phase(old, s.phase_started.elapsed().as_secs_f64());
            }
            s.phase = Some(phase);
            s.phase_started = Instant::now();
        }
        s.fraction = s.fraction.max(p.fraction);
        let fraction = s.fraction;
        let send = changed || s.sent.elapsed() >= BROADCAST_EVERY;
        if send {
            s.sent = Instant::now();
        }
        let store = changed || s.stored.elapsed() >= STORE_EVERY;
        if store {
            s.stored = Instant::now();
        }
        drop(s);
        if send {
            let job_id = self.id.to_string();
            self.jobs.events.publish(Signal::Progress { job_id, phase, fraction });
        }
        if store {
            match self.jobs.store.progress(self.id, self.lease, phase, fraction) {
                Ok(true) => {}
                Ok(false) => tracing::debug!(job = self.id, "progress refused: the lease is lost"),
                Err(e) => tracing::warn!(job = self.id, error = %e, "progress not stored"),
            }
        }
    }

    fn end(&self) {
        let s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(old) = s.phase {
            self.jobs.metrics.phase(old, s.phase_started.elapsed().as_secs_f64());
        }
    }
}

fn execute(jobs: &Jobs, pool: &rayon::ThreadPool, job: &Job, handle: &RunningJob) -> Finish {
    let mission: Mission = match serde_json::from_str(&job.payload) {
        Ok(m) => m,
        Err(e) => return failed(&Failure::internal(format!("stored mission: {e}"))),
    };
    let grid = match jobs.store.get_terrain(&job.terrain_id).map(|r| r.map(|r| jobs.files.load(&r))) {
        Ok(Some(Ok(g))) => g,
        Ok(None) => {
            let e = Failure::new(Code::UnknownTerrain, format!("terrain {:?} no longer exists", job.terrain_id));
            return failed(&e.field("terrain_id"));
        }
        Ok(Some(Err(e))) => return failed(&Failure::internal(format!("terrain: {e}"))),
        Err(e) => return failed(&Failure::internal(e)),
    };
    let now = Instant::now();
    let reporter = Reporter {
        jobs,
        id: &job.id,
        lease: &handle.lease,
        state: Mutex::new(ReportState { stored: now, sent: now, phase: None, phase_started: now, fraction: 0.0 }),
    };
    let progress = |p: Progress| reporter.report(p);
    let ctl = RunControl::new(&handle.cancel, &progress);
    let panic_on = jobs.cfg.panic_on_seed;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if panic_on == Some(mission.planner.seed) {
            panic!("injected fault: planner.seed = {}", mission.planner.seed);
        }
        // Checked at submission (validated, endpoints on this terrain): planned as is.
        pool.install(|| plan_checked(&grid, &mission, &PlanOptions::default(), &ctl))
    }));
    reporter.end();
    match outcome {
        Ok(Ok(result)) => match serde_json::to_string(&result) {
            Ok(json) => Finish::Succeeded(json),
            Err(e) => failed(&Failure::internal(e)),
        },
        Ok(Err(PlanError::Canceled)) => match handle.reason() {
            StopReason::Client => Finish::Canceled,
            StopReason::Shutdown | StopReason::LeaseLost => Finish::Requeue,
            StopReason::Timeout | StopReason::None => {
                let secs = (handle.deadline - handle.started).as_secs_f64();
                let e = Failure::new(Code::JobTimeout, format!("the job ran out of its time budget of {secs} s"));
                failed(&e.limit("job_timeout"))
            }
        },
        Ok(Err(e)) => failed(&Failure::of_plan(&e)),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            tracing::error!(job = %job.id, panic = %msg, "job panicked");
            failed(&Failure::new(Code::JobPanicked, "the planner failed on this job; it was logged"))
        }
    }
}

/// Runs a claimed job to its end and stores the outcome.
pub fn run(jobs: &Jobs, pool: &rayon::ThreadPool, job: Job, handle: &RunningJob) {
    let t0 = Instant::now();
    let finish = execute(jobs, pool, &job, handle);
    let status = match &finish {
        Finish::Succeeded(_) => JobStatus::Succeeded,
        Finish::Failed(_) => JobStatus::Failed,
        Finish::Canceled => JobStatus::Canceled,
        Finish::Requeue => JobStatus::Queued,
    };
    // Stored only under the lease: a lost lease means another replica owns the job
    // now, and only the owner tells the job's status.
    let stored = match jobs.store.finish(&job.id, &handle.lease, &finish) {
        Ok(true) => handle.reason() != StopReason::LeaseLost,
        Ok(false) => {
            tracing::warn!(job = %job.id, "lease lost before the job finished; outcome dropped");
            false
        }
        Err(e) => {
            tracing::error!(job = %job.id, error = %e, "outcome not stored");
            false
        }
    };
    jobs.running.lock().unwrap_or_else(|p| p.into_inner()).remove(&job.id);
    let secs = t0.elapsed().as_secs_f64();
    if !stored {
        tracing::info!(job = %job.id, secs, attempts = job.attempts, "job stopped here; its outcome is not ours");
        return;
    }
    if status.is_finished() {
        jobs.metrics.job_finished(status, secs);
    }
    tracing::info!(job = %job.id, status = status.name(), secs, attempts = job.attempts, "job ended");
    jobs.signal_status(&job.id, status);
}
