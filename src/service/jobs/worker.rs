//! Runs one job on a worker thread: load, plan (inside the shared rayon pool, under
//! `catch_unwind`), store the outcome under the lease.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::{Jobs, RunningJob, StopReason};
use crate::planning::{Mission, Phase, PlanError, PlanOptions, Progress, RunControl, plan_reusing};
use crate::service::problem::{Code, Failure};
use crate::service::store::events::Signal;
use crate::service::store::{Finish, Job, JobStatus, Lease, StoreError};

/// Progress is written to the store at most this often.
const STORE_EVERY: Duration = Duration::from_millis(250);
/// Waits between tries of an outcome the store could not take (first, longest).
const FINISH_BACKOFF: (Duration, Duration) = (Duration::from_millis(500), Duration::from_secs(10));
/// After a failed progress write, none for this long (doubling to the second).
const PROGRESS_BACKOFF: (Duration, Duration) = (Duration::from_secs(1), Duration::from_secs(30));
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
    /// No progress is stored before this (after a failed write: the store is
    /// down or full, and a planner thread must not wait on it again at once).
    store_after: Instant,
    /// The next back-off after a failed write (doubles, reset by a good one).
    store_backoff: Duration,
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
        let store = (changed || s.stored.elapsed() >= STORE_EVERY) && Instant::now() >= s.store_after;
        if store {
            s.stored = Instant::now();
        }
        drop(s);
        if send {
            let job_id = self.id.to_string();
            self.jobs.events.publish(Signal::Progress { job_id, phase, fraction });
        }
        if store {
            let stored = self.jobs.store.progress(self.id, self.lease, phase, fraction);
            self.after_store(&stored);
        }
    }

    /// After a progress write: a failure sets the back-off, a success resets it.
    fn after_store(&self, stored: &Result<bool, StoreError>) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        match stored {
            Ok(held) => {
                if !held {
                    tracing::debug!(job = self.id, "progress refused: the lease is lost");
                }
                s.store_backoff = PROGRESS_BACKOFF.0;
            }
            Err(e) => {
                self.jobs.health.record(e);
                tracing::warn!(job = self.id, error = %e, retry_in_ms = s.store_backoff.as_millis() as u64,
                    "progress not stored");
                s.store_after = Instant::now() + s.store_backoff;
                s.store_backoff = (s.store_backoff * 2).min(PROGRESS_BACKOFF.1);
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
    let (grid, terrain) = match jobs.store.get_terrain(&job.terrain_id).map(|r| r.map(|r| (jobs.files.load(&r), r))) {
        Ok(Some((Ok(g), r))) => (g, r),
        Ok(None) => {
            let e = Failure::new(Code::UnknownTerrain, format!("terrain {:?} no longer exists", job.terrain_id));
            return failed(&e.field("terrain_id"));
        }
        Ok(Some((Err(e), _))) => return failed(&Failure::internal(format!("terrain: {e}"))),
        Err(e) => return failed(&Failure::internal(e)),
    };
    let now = Instant::now();
    let reporter = Reporter {
        jobs,
        id: &job.id,
        lease: &handle.lease,
        state: Mutex::new(ReportState {
            stored: now,
            store_after: now,
            store_backoff: PROGRESS_BACKOFF.0,
            sent: now,
            phase: None,
            phase_started: now,
            fraction: 0.0,
        }),
    };
    let progress = |p: Progress| reporter.report(p);
    let ctl = RunControl::new(&handle.cancel, &progress);
    let panic_on = jobs.cfg.panic_on_seed;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if panic_on == Some(mission.planner.seed) {
            panic!("injected fault: planner.seed = {}", mission.planner.seed);
        }
        // Checked at submission (validated, endpoints on this terrain): planned as
        // is, on a surface a mission before it built when it is the same.
        let surfaces = jobs.files.surfaces(&terrain);
        pool.install(|| plan_reusing(&grid, &mission, &PlanOptions::default(), &surfaces, &ctl))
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

/// Stores a job's outcome under its lease. While the store is down or full the
/// write is retried with back-off ([`FINISH_BACKOFF`]): the job stays on this
/// worker, so the scheduler keeps renewing its lease and nothing else takes it.
/// Draining gives up (the job is recovered from its lease on the next start).
fn store_outcome(jobs: &Jobs, id: &str, handle: &RunningJob, finish: &Finish) -> Result<bool, StoreError> {
    let mut wait = FINISH_BACKOFF.0;
    loop {
        match jobs.store.finish(id, &handle.lease, finish) {
            Err(e) if e.is_outage() && !jobs.draining() && handle.reason() != StopReason::LeaseLost => {
                jobs.health.record(&e);
                tracing::warn!(job = id, error = %e, retry_in_ms = wait.as_millis() as u64,
                    "outcome not stored yet; retrying");
                std::thread::sleep(wait);
                wait = (wait * 2).min(FINISH_BACKOFF.1);
            }
            other => return other,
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
    handle.begin_finish();
    let stored = match store_outcome(jobs, &job.id, handle, &finish) {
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
