//! The scheduler loop: one thread, one `Loop::tick` at a time, each ending in a named
//! [`Tick`] outcome.

use std::sync::atomic::Ordering;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tokio::sync::broadcast::error::RecvError;

use super::{Jobs, RunningJob, StopReason, worker};
use crate::service::problem::{Code, Failure};
use crate::service::store::events::Signal;
use crate::service::store::{Job, JobStatus, Lease, Recover, StoreError};

/// Longest gap between purges of finished jobs past retention (shorter when the
/// retention itself is short: a quarter of it, at least 50 ms).
const PURGE_EVERY: Duration = Duration::from_secs(30);
/// Nice value of the planning threads: the lowest, far below the HTTP threads' 0,
/// so that under saturation the kernel schedules request handling first (planning
/// loses next to nothing: it only waits while a request runs).
const PLANNER_NICE: i32 = 19;

/// Lowers the calling thread's priority (Linux: `nice` and the policy are per
/// thread): `SCHED_BATCH`, so a planning thread never preempts a woken request
/// thread, at nice [`PLANNER_NICE`].
fn lower_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: both calls act on the calling thread (pid/who = 0) and only read the
    // parameter struct passed by reference.
    unsafe {
        let batch = libc::sched_param { sched_priority: 0 };
        let _ = libc::sched_setscheduler(0, libc::SCHED_BATCH, &batch);
        let _ = libc::setpriority(libc::PRIO_PROCESS, 0, PLANNER_NICE);
    }
}

/// A job started this often without finishing (the server died each time) fails.
pub const MAX_ATTEMPTS: u32 = 5;

/// What one tick did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tick {
    /// A job went to a worker.
    Dispatched(String),
    /// Every worker is busy.
    NoFreeWorker,
    /// Nothing is queued.
    QueueEmpty,
    /// Shutting down: nothing is taken.
    Draining,
    /// The store failed (logged; retried next tick).
    StoreFailed,
}

struct Loop {
    jobs: Arc<Jobs>,
    to_workers: SyncSender<(Job, Arc<RunningJob>)>,
    last_renew: Instant,
    last_purge: Instant,
    /// The wait after a failed tick: doubles while the store keeps failing.
    store_backoff: Backoff,
}

/// How long the scheduler waits after a store failure: [`Backoff::FIRST`], doubling
/// to [`Backoff::LONGEST`] while failures follow each other, reset by a good tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backoff {
    next: Duration,
    /// Failures in a row.
    pub failures: u32,
}

impl Default for Backoff {
    fn default() -> Backoff {
        Backoff { next: Backoff::FIRST, failures: 0 }
    }
}

impl Backoff {
    /// The wait after the first failure.
    pub const FIRST: Duration = Duration::from_millis(100);
    /// The longest wait.
    pub const LONGEST: Duration = Duration::from_secs(5);

    /// A failure: the wait before the next try.
    pub fn failed(&mut self) -> Duration {
        let wait = self.next;
        self.next = (self.next * 2).min(Backoff::LONGEST);
        self.failures += 1;
        wait
    }

    /// A success: back to the first wait; returns the failures that preceded it.
    pub fn succeeded(&mut self) -> u32 {
        std::mem::take(self).failures
    }
}

/// The running scheduler and workers.
pub struct Scheduler {
    jobs: Arc<Jobs>,
    threads: Vec<JoinHandle<()>>,
    stop: Arc<std::sync::atomic::AtomicBool>,
    signals: Option<tokio::task::AbortHandle>,
}

/// The problem stored on a job abandoned after [`MAX_ATTEMPTS`] starts.
pub fn abandoned_problem() -> String {
    Failure::new(Code::JobAbandoned, format!("the job was started {MAX_ATTEMPTS} times without finishing")).to_json()
}

/// Follows the signals of every replica on the runtime: a job queued anywhere (or
/// a resync after lost signals) wakes the loop; a cancel stops the job if it runs
/// here. `None` without a runtime (the poll still finds queued jobs).
fn follow_signals(jobs: &Arc<Jobs>) -> Option<tokio::task::AbortHandle> {
    let runtime = tokio::runtime::Handle::try_current().ok()?;
    let mut rx = jobs.events.subscribe();
    let jobs = jobs.clone();
    let task = runtime.spawn(async move {
        loop {
            match rx.recv().await {
                Ok(Signal::Queued | Signal::Resync) | Err(RecvError::Lagged(_)) => jobs.wake.notify(),
                Ok(Signal::Cancel { job_id }) => {
                    if jobs.stop(&job_id, StopReason::Client) {
                        tracing::info!(job = %job_id, "cancel signal: stopping the job");
                    }
                }
                Ok(Signal::Progress { .. } | Signal::Status { .. }) => {}
                Err(RecvError::Closed) => break,
            }
        }
    });
    Some(task.abort_handle())
}

impl Loop {
    /// A tick, then the wait its outcome calls for: none after a dispatch, the
    /// poll (or a wake-up) when idle, the back-off after a store failure.
    fn step(&mut self) {
        let tick = self.tick();
        if tick == Tick::StoreFailed {
            let wait = self.store_backoff.failed();
            self.jobs.wake.wait(wait);
            return;
        }
        let failures = self.store_backoff.succeeded();
        if failures > 0 {
            tracing::info!(failures, "store calls succeed again");
        }
        match tick {
            Tick::Dispatched(id) => tracing::debug!(job = %id, "dispatched"),
            Tick::NoFreeWorker | Tick::QueueEmpty | Tick::Draining | Tick::StoreFailed => {
                self.jobs.wake.wait(self.jobs.cfg.poll);
            }
        }
    }

    /// One step of the loop, in order.
    fn tick(&mut self) -> Tick {
        let jobs = &self.jobs;
        // 1. Stop jobs past their deadline.
        let now = Instant::now();
        for job in jobs.running.lock().unwrap_or_else(|p| p.into_inner()).values() {
            if now >= job.deadline {
                job.stop(StopReason::Timeout);
            }
        }
        // 2. Renew leases; pick up cancels asked through the store; take over expired leases.
        if self.last_renew.elapsed() >= jobs.cfg.lease / 3 {
            self.last_renew = Instant::now();
            if self.renew().is_err() {
                return Tick::StoreFailed;
            }
        }
        // 3. Purge finished jobs past retention.
        let purge_every = (jobs.cfg.retention / 4).clamp(Duration::from_millis(50), PURGE_EVERY);
        if self.last_purge.elapsed() >= purge_every {
            self.last_purge = Instant::now();
            match jobs.store.purge_finished(jobs.cfg.retention) {
                Ok(0) => {}
                Ok(n) => tracing::info!(purged = n, "deleted finished jobs past retention"),
                Err(e) => tracing::error!(error = %e, "purge failed"),
            }
        }
        // 4. Take nothing while draining.
        if jobs.draining.load(Ordering::SeqCst) {
            return Tick::Draining;
        }
        // 5. Dispatch when a worker is free.
        if jobs.busy.load(Ordering::SeqCst) >= jobs.cfg.workers {
            return Tick::NoFreeWorker;
        }
        let job = match jobs.store.claim(&jobs.owner, jobs.cfg.lease) {
            Ok(Some(job)) => job,
            Ok(None) => return Tick::QueueEmpty,
            Err(e) => {
                self.store_failed("claim", &e);
                return Tick::StoreFailed;
            }
        };
        let budget = worker::budget(&job, jobs.cfg.job_timeout);
        let handle = Arc::new(RunningJob::new(Lease::of(&jobs.owner, &job), budget));
        jobs.running.lock().unwrap_or_else(|p| p.into_inner()).insert(job.id.clone(), handle.clone());
        jobs.busy.fetch_add(1, Ordering::SeqCst);
        jobs.signal_status(&job.id, JobStatus::Running);
        let id = job.id.clone();
        if self.to_workers.send((job, handle)).is_err() {
            return Tick::StoreFailed;
        }
        Tick::Dispatched(id)
    }

    /// Logs a failed store call (the first of a run of failures as an error, the
    /// others at debug level: the back-off retries them) and records an outage.
    fn store_failed(&self, what: &str, e: &StoreError) {
        self.jobs.health.record(e);
        if self.store_backoff.failures == 0 {
            tracing::error!(error = %e, call = what, "store call failed; backing off");
        } else {
            tracing::debug!(error = %e, call = what, failures = self.store_backoff.failures, "store still failing");
        }
    }

    fn renew(&self) -> Result<(), ()> {
        let jobs = &self.jobs;
        let handles: Vec<(String, Arc<RunningJob>)> = jobs
            .running
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .map(|(id, j)| (id.clone(), j.clone()))
            .collect();
        let held: Vec<(String, Lease)> = handles.iter().map(|(id, j)| (id.clone(), j.lease.clone())).collect();
        let renewal = jobs.store.renew(&held, jobs.cfg.lease).map_err(|e| self.store_failed("renew", &e))?;
        for id in renewal.canceled {
            jobs.stop(&id, StopReason::Client);
        }
        for id in renewal.lost {
            // A job whose worker was storing its outcome ended here: its finish
            // released the lease the renewal looked for. Not a takeover.
            if handles.iter().any(|(held, j)| *held == id && j.finishing()) {
                continue;
            }
            tracing::warn!(job = %id, "lease lost (taken over by another replica); stopping the job here");
            jobs.stop(&id, StopReason::LeaseLost);
        }
        match jobs.store.recover(&Recover::Expired, MAX_ATTEMPTS, &abandoned_problem()) {
            Ok((0, 0)) => {}
            Ok((requeued, failed)) => tracing::warn!(requeued, failed, "took over jobs with expired leases"),
            Err(e) => tracing::error!(error = %e, "lease recovery failed"),
        }
        Ok(())
    }
}

impl Scheduler {
    /// Requeues what a previous run of this replica left running (and any expired
    /// lease; never a live sibling's), then starts the
    /// scheduler thread and `cfg.workers` worker threads.
    ///
    /// # Errors
    /// When the store cannot be recovered or a thread cannot be spawned.
    pub fn start(jobs: Arc<Jobs>) -> Result<Scheduler, std::io::Error> {
        let which = Recover::ExpiredOrOwnedBy(jobs.owner.clone());
        match jobs.store.recover(&which, MAX_ATTEMPTS, &abandoned_problem()) {
            Ok((0, 0)) => {}
            Ok((requeued, failed)) => tracing::warn!(requeued, failed, "recovered jobs left running"),
            Err(e) => return Err(std::io::Error::other(e.to_string())),
        }
        let pool = Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(jobs.cfg.workers)
                .thread_name(|i| format!("plan-{i}"))
                .start_handler(|_| lower_priority())
                .build()
                .map_err(std::io::Error::other)?,
        );
        let (tx, rx) = sync_channel::<(Job, Arc<RunningJob>)>(jobs.cfg.workers);
        let rx = Arc::new(Mutex::new(rx));
        let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let mut threads = Vec::new();
        for i in 0..jobs.cfg.workers {
            let (jobs, rx, pool) = (jobs.clone(), rx.clone(), pool.clone());
            threads.push(std::thread::Builder::new().name(format!("worker-{i}")).spawn(move || {
                lower_priority();
                loop {
                    let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
                    let Ok((job, handle)) = next else { break };
                    worker::run(&jobs, &pool, job, &handle);
                    jobs.busy.fetch_sub(1, Ordering::SeqCst);
                    jobs.wake.notify();
                }
            })?);
        }
        let mut lp = Loop {
            jobs: jobs.clone(),
            to_workers: tx,
            last_renew: Instant::now(),
            last_purge: Instant::now(),
            store_backoff: Backoff::default(),
        };
        let stop2 = stop.clone();
        threads.push(std::thread::Builder::new().name("scheduler".into()).spawn(move || {
            while !stop2.load(Ordering::SeqCst) {
                lp.step();
            }
        })?);
        let signals = follow_signals(&jobs);
        Ok(Scheduler { jobs, threads, stop, signals })
    }

    /// Graceful stop: take no new jobs, give running ones `budget` to finish, then
    /// stop them (they go back to queued) and join every thread. Blocking.
    pub fn shutdown(self, budget: Duration) {
        let jobs = &self.jobs;
        jobs.draining.store(true, Ordering::SeqCst);
        jobs.wake.notify();
        let deadline = Instant::now() + budget;
        while jobs.busy.load(Ordering::SeqCst) > 0 && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        let left: Vec<String> = jobs.running.lock().unwrap_or_else(|p| p.into_inner()).keys().cloned().collect();
        for id in &left {
            jobs.stop(id, StopReason::Shutdown);
        }
        if !left.is_empty() {
            tracing::info!(jobs = left.len(), "drain budget spent; requeuing running jobs");
        }
        self.stop.store(true, Ordering::SeqCst);
        if let Some(signals) = &self.signals {
            signals.abort();
        }
        jobs.wake.notify();
        // Dropping the loop's sender (when the scheduler thread ends) ends the workers.
        for t in self.threads {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_back_off_doubles_to_its_longest_and_a_success_resets_it() {
        let mut b = Backoff::default();
        let waits: Vec<Duration> = (0..8).map(|_| b.failed()).collect();
        let ms: Vec<u128> = waits.iter().map(Duration::as_millis).collect();
        assert_eq!(ms, [100, 200, 400, 800, 1600, 3200, 5000, 5000]);
        assert_eq!(b.succeeded(), 8, "the failures in a row");
        assert_eq!(b, Backoff::default());
        assert_eq!(b.failed(), Backoff::FIRST);
    }
}
