//! Execution: one scheduler thread claims queued jobs from the store and hands them
//! to a dedicated pool of worker threads; planning never runs on the async runtime.
//!
//! A job is stopped through its cancel flag, which the core polls; *why* it was
//! stopped ([`StopReason`]) decides what is stored: canceled, failed with
//! `job_timeout`, or back to queued on shutdown.

pub mod scheduler;
pub mod worker;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::sync::broadcast;

use crate::service::store::files::TerrainFiles;
use crate::service::store::{JobStatus, Lease, Store};
use crate::service::telemetry::Metrics;

/// A change of a job, broadcast to SSE subscribers.
#[derive(Debug, Clone, Serialize)]
pub struct JobEvent {
    /// Which job.
    pub job_id: String,
    /// What changed.
    pub change: Change,
}

/// The change in a [`JobEvent`].
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Change {
    /// New progress.
    Progress {
        /// Phase name.
        phase: String,
        /// Fraction done.
        fraction: f64,
    },
    /// New status.
    Status(JobStatus),
}

/// Why a running job's cancel flag was set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum StopReason {
    /// Not stopped.
    None = 0,
    /// A client canceled it.
    Client = 1,
    /// It ran out of time.
    Timeout = 2,
    /// The server is shutting down.
    Shutdown = 3,
    /// This replica lost the job's lease (it stalled past it and another replica
    /// took the job over): its outcome would be refused, so it stops at once.
    LeaseLost = 4,
}

/// A job on a worker of this process.
#[derive(Debug)]
pub struct RunningJob {
    /// The lease it runs under (the fencing token for progress and finish).
    pub lease: Lease,
    /// Polled by the core.
    pub cancel: AtomicBool,
    reason: AtomicU8,
    /// When it must end.
    pub deadline: Instant,
    /// When it started here.
    pub started: Instant,
}

impl RunningJob {
    fn new(lease: Lease, budget: Duration) -> RunningJob {
        let now = Instant::now();
        RunningJob {
            lease,
            cancel: AtomicBool::new(false),
            reason: AtomicU8::new(0),
            deadline: now + budget,
            started: now,
        }
    }

    /// Sets the flag, keeping the first reason given.
    pub fn stop(&self, reason: StopReason) {
        let _ = self.reason.compare_exchange(0, reason as u8, Ordering::SeqCst, Ordering::SeqCst);
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Why it was stopped.
    pub fn reason(&self) -> StopReason {
        match self.reason.load(Ordering::SeqCst) {
            1 => StopReason::Client,
            2 => StopReason::Timeout,
            3 => StopReason::Shutdown,
            4 => StopReason::LeaseLost,
            _ => StopReason::None,
        }
    }
}

/// Settings of the execution side.
#[derive(Debug, Clone)]
pub struct JobsConfig {
    /// Worker threads.
    pub workers: usize,
    /// Server-side budget per job.
    pub job_timeout: Duration,
    /// Lease length.
    pub lease: Duration,
    /// Keep finished jobs this long.
    pub retention: Duration,
    /// Fault injection for tests: a job whose `planner.seed` equals this panics.
    pub panic_on_seed: Option<u64>,
}

/// A wake-up signal for the scheduler.
#[derive(Debug, Default)]
pub struct Wake {
    flag: Mutex<bool>,
    cv: Condvar,
}

impl Wake {
    /// Wakes the waiter.
    pub fn notify(&self) {
        *self.flag.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.cv.notify_all();
    }

    /// Waits for a wake-up or the timeout.
    pub fn wait(&self, timeout: Duration) {
        let g = self.flag.lock().unwrap_or_else(|p| p.into_inner());
        let (mut g, _) = self.cv.wait_timeout_while(g, timeout, |woken| !*woken).unwrap_or_else(|p| p.into_inner());
        *g = false;
    }
}

/// The shared execution state (scheduler, workers, handlers).
pub struct Jobs {
    /// The store.
    pub store: Arc<dyn Store>,
    /// Terrain files.
    pub files: Arc<TerrainFiles>,
    /// Metrics.
    pub metrics: Arc<Metrics>,
    /// Broadcast of job changes.
    pub events: broadcast::Sender<JobEvent>,
    /// This replica's id (`--replica-id`), the lease owner name.
    pub owner: String,
    /// Settings.
    pub cfg: JobsConfig,
    /// Wakes the scheduler.
    pub wake: Wake,
    /// Jobs on this process's workers.
    pub running: Mutex<HashMap<String, Arc<RunningJob>>>,
    /// No new jobs are taken.
    pub draining: AtomicBool,
    /// Workers busy.
    pub busy: AtomicUsize,
}

impl Jobs {
    /// Sends an event (no subscribers is fine).
    pub fn emit(&self, job_id: &str, change: Change) {
        let _ = self.events.send(JobEvent { job_id: job_id.to_string(), change });
    }

    /// Stops a job if it runs here.
    pub fn stop(&self, id: &str, reason: StopReason) -> bool {
        let running = self.running.lock().unwrap_or_else(|p| p.into_inner());
        running.get(id).map(|j| j.stop(reason)).is_some()
    }

    /// How many jobs run here.
    pub fn running_count(&self) -> usize {
        self.running.lock().unwrap_or_else(|p| p.into_inner()).len()
    }
}
