//! Why a store call failed: the one error of every port and backend.

/// Why a store call failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database cannot be reached within the caller's budget (no pooled
    /// connection in time, the connection refused or lost): retry later.
    #[error("database unavailable: {0}")]
    Unavailable(String),
    /// The storage is full (SQLite's disk, PostgreSQL's `disk_full`, `ENOSPC` on a
    /// terrain file): nothing was written; retry once space is freed.
    #[error("storage full: {0}")]
    Full(String),
    /// The backend (SQLite, PostgreSQL, its pool) failed.
    #[error("database: {0}")]
    Backend(Box<dyn std::error::Error + Send + Sync>),
    /// The file system failed.
    #[error("io: {0}")]
    Io(std::io::Error),
    /// A stored JSON document did not parse.
    #[error("stored json: {0}")]
    Json(#[from] serde_json::Error),
    /// A blocking task died.
    #[error("blocking task: {0}")]
    Task(String),
    /// The queue already holds `max` jobs.
    #[error("queue full ({max})")]
    QueueFull {
        /// The limit.
        max: u64,
    },
    /// The idempotency key exists with another body.
    #[error("idempotency key reused with another body")]
    IdempotencyMismatch,
    /// A queued or running job uses the terrain.
    #[error("terrain {0} in use")]
    TerrainInUse(String),
    /// The job names a terrain that does not exist (checked in the enqueue transaction).
    #[error("unknown terrain {0}")]
    UnknownTerrain(String),
    /// The id exists already.
    #[error("duplicate id {0}")]
    Duplicate(String),
    /// A stored column holds a value this build does not know (a job status or kind
    /// written by a newer build, or a damaged row): an error, never a guess.
    #[error("unknown stored {column} {value:?}")]
    UnknownStored {
        /// The column (`status`, `kind`, `progress_phase`).
        column: &'static str,
        /// What it holds.
        value: String,
    },
}

impl From<std::io::Error> for StoreError {
    fn from(e: std::io::Error) -> StoreError {
        StoreError::of_io(e)
    }
}

impl StoreError {
    /// An I/O error, as [`StoreError::Full`] when the disk is full.
    pub fn of_io(e: std::io::Error) -> StoreError {
        if e.kind() == std::io::ErrorKind::StorageFull || e.raw_os_error() == Some(libc::ENOSPC) {
            StoreError::Full(e.to_string())
        } else {
            StoreError::Io(e)
        }
    }

    /// Whether the failure is the store's state, not the request's: the database
    /// unreachable or the storage full (what health and back-off care about).
    pub fn is_outage(&self) -> bool {
        matches!(self, StoreError::Unavailable(_) | StoreError::Full(_))
    }
}
