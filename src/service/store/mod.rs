//! Durable storage of terrains and jobs, behind traits so that a shared
//! PostgreSQL backend can follow: jobs are claimed under a *lease* (owner, expiry,
//! attempt count), renewed while they run, and only the lease holder may finish
//! one; an expired lease lets another replica take the job over.
//!
//! Every method is blocking: the async layer calls them through
//! `tokio::task::spawn_blocking`, the worker threads call them directly.
//!
//! **Clocks and fencing.** Lease expiry and retention are computed by the backend
//! on *its* clock (`now() + lease` in the database), never from a replica's clock:
//! callers pass durations. The attempt number a claim returns is the job's
//! *fencing token*: `renew`, `progress` and `finish` succeed only for the current
//! [`Lease`] (owner and attempt), so a replica that stalls past its lease and
//! wakes up after another took the job cannot overwrite the new holder's work.
//!
//! **Atomicity of `claim`.** Two concurrent claims never return the same job: the
//! SQLite backend has one writer; PostgreSQL takes the row `FOR UPDATE SKIP LOCKED`.

pub mod blobs;
#[doc(hidden)]
pub mod contract;
mod error;
pub mod events;
pub mod health;
pub mod postgres;
pub mod sqlite;

use std::time::Duration;

use crate::planning::{GeodeticAnchor, Phase};
use serde::{Deserialize, Serialize};

pub use error::StoreError;

/// Milliseconds since the Unix epoch.
pub type Millis = i64;

/// Now, in [`Millis`].
pub fn now_ms() -> Millis {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_millis() as i64)
}

/// The closed set of job states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Waiting for a worker.
    Queued,
    /// On a worker.
    Running,
    /// Done, with a result.
    Succeeded,
    /// Done, with a problem body.
    Failed,
    /// Stopped by a client.
    Canceled,
}

impl JobStatus {
    /// Every status.
    pub const ALL: [JobStatus; 5] =
        [JobStatus::Queued, JobStatus::Running, JobStatus::Succeeded, JobStatus::Failed, JobStatus::Canceled];

    /// The snake_case name (as stored).
    pub fn name(self) -> &'static str {
        match self {
            JobStatus::Queued => "queued",
            JobStatus::Running => "running",
            JobStatus::Succeeded => "succeeded",
            JobStatus::Failed => "failed",
            JobStatus::Canceled => "canceled",
        }
    }

    /// Parses a stored name.
    pub fn parse(s: &str) -> Option<JobStatus> {
        JobStatus::ALL.into_iter().find(|x| x.name() == s)
    }

    /// Parses the stored `status` column: an unknown name is [`StoreError::UnknownStored`].
    pub fn from_stored(s: &str) -> Result<JobStatus, StoreError> {
        JobStatus::parse(s).ok_or_else(|| StoreError::UnknownStored { column: "status", value: s.to_string() })
    }

    /// Whether the job has ended.
    pub fn is_finished(self) -> bool {
        match self {
            JobStatus::Queued | JobStatus::Running => false,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Canceled => true,
        }
    }
}

/// What a job does (fieldless; the payload is in [`Job::payload`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobKind {
    /// Plan a mission.
    Plan,
}

impl JobKind {
    /// Every kind.
    pub const ALL: [JobKind; 1] = [JobKind::Plan];

    /// The stored name.
    pub fn name(self) -> &'static str {
        match self {
            JobKind::Plan => "plan",
        }
    }

    /// Parses the stored `kind` column: an unknown name is [`StoreError::UnknownStored`].
    pub fn from_stored(s: &str) -> Result<JobKind, StoreError> {
        JobKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| StoreError::UnknownStored { column: "kind", value: s.to_string() })
    }
}

/// Parses the stored `progress_phase` column: an unknown name is [`StoreError::UnknownStored`].
pub fn phase_from_stored(s: &str) -> Result<Phase, StoreError> {
    Phase::parse(s).ok_or_else(|| StoreError::UnknownStored { column: "progress_phase", value: s.to_string() })
}

/// A job as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Insertion order (the list cursor).
    pub seq: i64,
    /// Public id.
    pub id: String,
    /// What it does.
    pub kind: JobKind,
    /// Where it is.
    pub status: JobStatus,
    /// The terrain it plans over.
    pub terrain_id: String,
    /// The wall-clock budget the client asked for, seconds (capped by the server's).
    pub time_budget_s: Option<f64>,
    /// The planar mission JSON (the core's [`crate::planning::Mission`]).
    pub payload: String,
    /// Timestamps.
    pub created_at: Millis,
    /// Last start.
    pub started_at: Option<Millis>,
    /// End.
    pub finished_at: Option<Millis>,
    /// Last stored phase.
    pub progress_phase: Option<Phase>,
    /// Last stored fraction.
    pub progress_fraction: f64,
    /// The result JSON (succeeded).
    pub result: Option<String>,
    /// The problem JSON (failed).
    pub error: Option<String>,
    /// Times a worker took it.
    pub attempts: u32,
    /// Lease holder while running.
    pub lease_owner: Option<String>,
    /// Lease expiry while running.
    pub lease_expires_at: Option<Millis>,
    /// A client asked to cancel it.
    pub cancel_requested: bool,
}

/// A job to insert.
#[derive(Debug, Clone)]
pub struct NewJob {
    /// Public id.
    pub id: String,
    /// Kind.
    pub kind: JobKind,
    /// Terrain.
    pub terrain_id: String,
    /// The client's time budget, seconds.
    pub time_budget_s: Option<f64>,
    /// The planar mission JSON (the core's [`crate::planning::Mission`]).
    pub payload: String,
    /// Optional idempotency key and the body's digest.
    pub idempotency: Option<(String, String)>,
}

/// How a running job ended, as its lease holder reports it.
#[derive(Debug, Clone, PartialEq)]
pub enum Finish {
    /// With a result JSON.
    Succeeded(String),
    /// With a problem JSON.
    Failed(String),
    /// Canceled by a client.
    Canceled,
    /// Not finished (shutdown): back to the queue.
    Requeue,
}

/// The holder of a running job's lease: the replica and the attempt it claimed
/// (the fencing token). Only the current lease may renew, report or finish.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Lease {
    /// The replica id (`--replica-id`).
    pub owner: String,
    /// [`Job::attempts`] when it was claimed.
    pub attempt: u32,
}

impl Lease {
    /// The lease a claim just gave `owner` on `job`.
    pub fn of(owner: &str, job: &Job) -> Lease {
        Lease { owner: owner.to_string(), attempt: job.attempts }
    }
}

/// What renewing a replica's leases found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Renewal {
    /// Jobs still held whose cancel a client asked for.
    pub canceled: Vec<String>,
    /// Jobs whose lease this replica no longer holds (expired and taken over, or
    /// ended elsewhere): their workers must stop, their outcome would be refused.
    pub lost: Vec<String>,
}

/// Which running jobs [`JobStore::recover`] takes back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Recover {
    /// Those whose lease expired (on the backend's clock).
    Expired,
    /// Those whose lease expired, and those leased to this replica id (at start-up:
    /// a replica that restarts under its id knows its old leases are dead). Replica
    /// ids must be unique among live replicas.
    ExpiredOrOwnedBy(String),
}

/// What a cancel request found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CancelOutcome {
    /// It was queued and is now canceled.
    Canceled,
    /// It is running; the flag is set and its worker will stop it.
    Requested,
    /// It had finished already.
    AlreadyFinished(JobStatus),
    /// No such job.
    NotFound,
}

/// A listing filter.
#[derive(Debug, Clone, Default)]
pub struct JobFilter {
    /// Only this status.
    pub status: Option<JobStatus>,
    /// At most this many.
    pub limit: u32,
    /// Only jobs older than this `seq`.
    pub before_seq: Option<i64>,
}

/// The job queue.
pub trait JobStore: Send + Sync {
    /// Inserts a queued job in one transaction, honouring the idempotency key,
    /// refusing when `max_queued` jobs wait or its terrain does not exist (so a
    /// concurrent terrain delete cannot strand it). Returns the job and whether it is new.
    fn enqueue(&self, job: NewJob, max_queued: u64) -> Result<(Job, bool), StoreError>;
    /// One job.
    fn get_job(&self, id: &str) -> Result<Option<Job>, StoreError>;
    /// Newest first.
    fn list_jobs(&self, filter: &JobFilter) -> Result<Vec<Job>, StoreError>;
    /// Takes the oldest queued job: running, leased to `owner` for `lease` from the
    /// backend's now, attempts + 1 (its new [`Lease`]). Concurrent claims never
    /// return the same job.
    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Job>, StoreError>;
    /// Extends these leases by `lease` from the backend's now; reports which are
    /// lost and which have a cancel request.
    fn renew(&self, held: &[(String, Lease)], lease: Duration) -> Result<Renewal, StoreError>;
    /// Stores progress (only under the current lease); false when the lease is lost.
    fn progress(&self, id: &str, lease: &Lease, phase: Phase, fraction: f64) -> Result<bool, StoreError>;
    /// Ends a job (only under the current lease); false when the lease was lost.
    fn finish(&self, id: &str, lease: &Lease, how: &Finish) -> Result<bool, StoreError>;
    /// Cancels a queued job, or flags a running one.
    fn cancel(&self, id: &str) -> Result<CancelOutcome, StoreError>;
    /// Requeues the running jobs `which` names; those started `max_attempts` times
    /// fail with `problem`; a requeued job with a cancel request ends canceled.
    /// Returns (requeued, failed).
    fn recover(&self, which: &Recover, max_attempts: u32, problem: &str) -> Result<(usize, usize), StoreError>;
    /// Deletes finished jobs that ended more than `retention` ago (backend's clock); returns how many.
    fn purge_finished(&self, retention: Duration) -> Result<usize, StoreError>;
    /// Jobs per status.
    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError>;
    /// Whether the store answers.
    fn ping(&self) -> Result<(), StoreError>;
    /// A small write that touches no job (the health check's, while the storage is
    /// full: the first one that succeeds says writes work again).
    fn probe_write(&self) -> Result<(), StoreError>;
}

/// A terrain's metadata row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TerrainRecord {
    /// Id (`demo`, or generated).
    pub id: String,
    /// Display name.
    pub name: String,
    /// `esri_ascii`, `surfer_dsaa`, ..., `geotiff`, or `synthetic`.
    pub format: String,
    /// Columns.
    pub cols: i64,
    /// Rows.
    pub rows: i64,
    /// Cell size east, metres.
    pub cell_dx: f64,
    /// Cell size north, metres.
    pub cell_dy: f64,
    /// Lower-left corner east.
    pub origin_x: f64,
    /// Lower-left corner north.
    pub origin_y: f64,
    /// Upper-right corner east.
    pub max_x: f64,
    /// Upper-right corner north.
    pub max_y: f64,
    /// Lowest height.
    pub z_min: f64,
    /// Highest height.
    pub z_max: f64,
    /// No-data cells.
    pub nodata_cells: i64,
    /// The horizontal CRS, named by the file or given at upload (`?crs=`).
    pub crs: Option<String>,
    /// The heights' vertical CRS, when known.
    pub vertical_crs: Option<String>,
    /// The unit the file gave heights in (`metre`, `foot`, `us_survey_foot`;
    /// they are metres once loaded), when the terrain has a CRS.
    pub height_unit: Option<String>,
    /// The planning frame (a proj4 string in metres) positions convert through;
    /// absent on rows from before it was stored.
    pub planning_frame: Option<String>,
    /// A planar point with its WGS 84 position: the centre of a terrain with a CRS,
    /// or the point given at upload.
    pub geodetic_anchor: Option<GeodeticAnchor>,
    /// Where the position came from: `crs` (exact), `upload` (`?lat=&lon=`), or
    /// `file` (rows from before CRSs were read: a geographic GeoTIFF).
    pub anchor_source: Option<String>,
    /// Digest of the stored file.
    pub sha256: String,
    /// File name under the terrain directory.
    pub file: String,
    /// Created.
    pub created_at: Millis,
}

/// The terrain catalogue (the files themselves live beside it).
pub trait TerrainStore: Send + Sync {
    /// Inserts a row.
    fn insert_terrain(&self, t: &TerrainRecord) -> Result<(), StoreError>;
    /// One row.
    fn get_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError>;
    /// All rows, newest first.
    fn list_terrains(&self) -> Result<Vec<TerrainRecord>, StoreError>;
    /// Deletes a row unless a queued or running job uses it; the deleted row.
    fn delete_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError>;
}

/// Both stores in one object.
pub trait Store: JobStore + TerrainStore {}

impl<T: JobStore + TerrainStore> Store for T {}
