//! Runs one job on a worker thread: load, plan (inside the shared rayon pool, under
//! `catch_unwind`), store the outcome under the lease.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::{Change, Jobs, RunningJob, StopReason};
use crate::planning::{Mission, PlanError, PlanOptions, Progress, RunControl, plan_mission};
use crate::service::error::{ApiError, Code};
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

/// The problem body of a core failure (the same as a synchronous 422).
pub fn plan_error(e: &PlanError) -> ApiError {
    match e {
        PlanError::Invalid(f) => ApiError::new(Code::InvalidField, f.to_string()).field(&f.field),
        PlanError::OffTerrain(f) => ApiError::new(Code::OutOfBounds, f.to_string()).field(&f.field),
        PlanError::Unreachable(f) => ApiError::new(Code::Unreachable, f.to_string()).field(&f.field),
        PlanError::Canceled => ApiError::new(Code::Internal, "canceled"),
        PlanError::Terrain(g) => ApiError::new(Code::InvalidTerrain, g.to_string()),
    }
}

fn problem_json(e: &ApiError) -> String {
    serde_json::to_string(&e.problem()).unwrap_or_default()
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
    phase: Option<&'static str>,
    phase_started: Instant,
    /// Highest fraction seen: what clients see never goes back.
    fraction: f64,
}

impl Reporter<'_> {
    fn report(&self, p: Progress) {
        // Many planner threads report at once: a busy lock means someone else is
        // reporting, and progress is throttled anyway, so skip rather than wait.
        let Ok(mut s) = self.state.try_lock() else { return };
        let phase = p.phase.name();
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
            self.jobs.emit(self.id, Change::Progress { phase: phase.to_string(), fraction });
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
        Err(e) => return Finish::Failed(problem_json(&ApiError::internal(format!("stored mission: {e}")))),
    };
    let grid = match jobs.store.get_terrain(&job.terrain_id).map(|r| r.map(|r| jobs.files.load(&r))) {
        Ok(Some(Ok(g))) => g,
        Ok(None) => {
            let e = ApiError::new(Code::UnknownTerrain, format!("terrain {:?} no longer exists", job.terrain_id));
            return Finish::Failed(problem_json(&e.field("terrain_id")));
        }
        Ok(Some(Err(e))) => return Finish::Failed(problem_json(&ApiError::internal(format!("terrain: {e}")))),
        Err(e) => return Finish::Failed(problem_json(&ApiError::internal(e))),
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
        pool.install(|| plan_mission(&grid, &mission, &PlanOptions::default(), &ctl))
    }));
    reporter.end();
    match outcome {
        Ok(Ok(result)) => match serde_json::to_string(&result) {
            Ok(json) => Finish::Succeeded(json),
            Err(e) => Finish::Failed(problem_json(&ApiError::internal(e))),
        },
        Ok(Err(PlanError::Canceled)) => match handle.reason() {
            StopReason::Client => Finish::Canceled,
            StopReason::Shutdown | StopReason::LeaseLost => Finish::Requeue,
            StopReason::Timeout | StopReason::None => {
                let secs = (handle.deadline - handle.started).as_secs_f64();
                let e = ApiError::new(Code::JobTimeout, format!("the job ran out of its time budget of {secs} s"));
                Finish::Failed(problem_json(&e.limit("job_timeout")))
            }
        },
        Ok(Err(e)) => Finish::Failed(problem_json(&plan_error(&e))),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            tracing::error!(job = %job.id, panic = %msg, "job panicked");
            let e = ApiError::new(Code::JobPanicked, "the planner failed on this job; it was logged");
            Finish::Failed(problem_json(&e))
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
    match jobs.store.finish(&job.id, &handle.lease, &finish) {
        Ok(true) => {}
        Ok(false) => tracing::warn!(job = %job.id, "lease lost before the job finished; outcome dropped"),
        Err(e) => tracing::error!(job = %job.id, error = %e, "outcome not stored"),
    }
    jobs.running.lock().unwrap_or_else(|p| p.into_inner()).remove(&job.id);
    let secs = t0.elapsed().as_secs_f64();
    if status.is_finished() {
        jobs.metrics.job_finished(status, secs);
    }
    tracing::info!(job = %job.id, status = status.name(), secs, attempts = job.attempts, "job ended");
    jobs.emit(&job.id, Change::Status(status));
}
