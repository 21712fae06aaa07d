//! Execution: one scheduler thread claims queued jobs from the store and hands them
//! to a dedicated pool of worker threads; planning never runs on the async runtime.
//!
//! A job is stopped through its cancel flag, which the core polls; *why* it was
//! stopped ([`StopReason`]) decides what is stored: canceled, failed with
//! `job_timeout`, or back to queued on shutdown.

pub mod queue;
pub mod scheduler;
pub mod worker;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use crate::service::store::events::{JobEvents, Signal};
use crate::service::store::health::StoreHealth;
use crate::service::store::{JobStatus, Lease, Store};
use crate::service::telemetry::Metrics;
use crate::service::terrains::TerrainFiles;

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
    /// Its worker is storing the outcome (which releases the lease).
    finishing: AtomicBool,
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
            finishing: AtomicBool::new(false),
        }
    }

    /// Marks the outcome as being stored: from now on a renewal that misses the
    /// lease saw this finish, not a takeover.
    pub fn begin_finish(&self) {
        self.finishing.store(true, Ordering::SeqCst);
    }

    /// Whether the outcome is being (or was) stored.
    pub fn finishing(&self) -> bool {
        self.finishing.load(Ordering::SeqCst)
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
    /// How often the scheduler looks at the store without a wake-up (deadlines,
    /// and jobs whose signal was lost): [`POLL_LOCAL`] or [`POLL_SHARED`].
    pub poll: Duration,
}

/// The scheduler's poll interval on the embedded store: every wake-up is local.
pub const POLL_LOCAL: Duration = Duration::from_millis(50);
/// The scheduler's poll interval on a shared database: `NOTIFY` wakes it when a
/// job is queued anywhere, so the poll is only the fallback for a lost signal.
pub const POLL_SHARED: Duration = Duration::from_secs(1);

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

/// The ports the jobs run against.
pub struct JobPorts {
    /// The job queue and terrain rows.
    pub store: Arc<dyn Store>,
    /// Terrain bytes and the grid cache.
    pub files: Arc<TerrainFiles>,
    /// Metrics.
    pub metrics: Arc<Metrics>,
    /// Job signals (local or every replica's).
    pub events: Arc<dyn JobEvents>,
}

/// The shared execution state of the scheduler, the workers and the [`queue::JobQueue`].
pub struct Jobs {
    store: Arc<dyn Store>,
    files: Arc<TerrainFiles>,
    metrics: Arc<Metrics>,
    events: Arc<dyn JobEvents>,
    /// Where the scheduler records the store outages it meets (for `/readyz`).
    health: Arc<StoreHealth>,
    /// This replica's id (`--replica-id`), the lease owner name.
    owner: String,
    cfg: JobsConfig,
    /// Wakes the scheduler.
    wake: Wake,
    /// Jobs on this process's workers.
    running: Mutex<HashMap<String, Arc<RunningJob>>>,
    /// No new jobs are taken.
    draining: AtomicBool,
    /// Workers busy.
    busy: AtomicUsize,
}

impl Jobs {
    /// The execution state of replica `owner`.
    pub fn new(ports: JobPorts, health: Arc<StoreHealth>, owner: String, cfg: JobsConfig) -> Jobs {
        let JobPorts { store, files, metrics, events } = ports;
        Jobs {
            store,
            files,
            metrics,
            events,
            health,
            owner,
            cfg,
            wake: Wake::default(),
            running: Mutex::default(),
            draining: AtomicBool::new(false),
            busy: AtomicUsize::new(0),
        }
    }

    /// The settings.
    pub fn cfg(&self) -> &JobsConfig {
        &self.cfg
    }

    /// Whether the replica is shutting down (takes no new jobs).
    pub fn draining(&self) -> bool {
        self.draining.load(Ordering::SeqCst)
    }

    /// Tells every replica that a job's status changed.
    fn signal_status(&self, job_id: &str, status: JobStatus) {
        self.events.publish(Signal::Status { job_id: job_id.to_string(), status });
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
