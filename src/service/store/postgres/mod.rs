//! The shared store: PostgreSQL for jobs, terrains and terrain bytes, so that
//! several replicas behind a load balancer serve one queue.
//!
//! - Connections come from an `r2d2` pool ([`PgPool`]); every method is blocking,
//!   like the SQLite store's.
//! - Time is the database's: leases expire at `now() + lease` on the server, and
//!   timestamps are stored as milliseconds since the epoch computed there
//!   ([`NOW_MS`]), so replicas with skewed clocks agree.
//! - The schema is versioned ([`MIGRATIONS`]) and applied at start-up under an
//!   advisory lock, so replicas starting together migrate once ([`migrate`]).
//! - [`jobs`] and [`terrains`] implement the two store traits on [`PgStore`].

mod jobs;
pub mod migrate;
mod terrains;

pub mod blobs;
pub mod events;
pub mod tls;

use std::time::Duration;

use r2d2_postgres::PostgresConnectionManager;

use super::StoreError;

/// The database's clock in [`super::Millis`].
pub const NOW_MS: &str = "(extract(epoch from clock_timestamp()) * 1000)::bigint";

/// The schema, one entry per version; `schema_version` holds how many are applied.
pub const MIGRATIONS: &[&str] = &[
    // 1: jobs, terrains and the terrain bytes as content-addressed chunks.
    "CREATE TABLE terrains (
        id TEXT PRIMARY KEY, name TEXT NOT NULL, format TEXT NOT NULL,
        cols BIGINT NOT NULL, rows BIGINT NOT NULL, cell_dx DOUBLE PRECISION NOT NULL,
        cell_dy DOUBLE PRECISION NOT NULL, origin_x DOUBLE PRECISION NOT NULL,
        origin_y DOUBLE PRECISION NOT NULL, max_x DOUBLE PRECISION NOT NULL, max_y DOUBLE PRECISION NOT NULL,
        z_min DOUBLE PRECISION NOT NULL, z_max DOUBLE PRECISION NOT NULL, nodata_cells BIGINT NOT NULL,
        crs TEXT, vertical_crs TEXT, height_unit TEXT, planning_frame TEXT,
        anchor_x DOUBLE PRECISION, anchor_y DOUBLE PRECISION, anchor_lat DOUBLE PRECISION,
        anchor_lon DOUBLE PRECISION, anchor_source TEXT,
        sha256 TEXT NOT NULL, file TEXT NOT NULL, created_at BIGINT NOT NULL);
     CREATE TABLE jobs (
        seq BIGSERIAL PRIMARY KEY, id TEXT NOT NULL UNIQUE, kind TEXT NOT NULL,
        status TEXT NOT NULL, terrain_id TEXT NOT NULL, payload TEXT NOT NULL,
        time_budget_s DOUBLE PRECISION,
        idempotency_key TEXT UNIQUE, body_sha256 TEXT,
        created_at BIGINT NOT NULL, started_at BIGINT, finished_at BIGINT,
        progress_phase TEXT, progress_fraction DOUBLE PRECISION NOT NULL DEFAULT 0,
        result TEXT, error TEXT, attempts INTEGER NOT NULL DEFAULT 0,
        lease_owner TEXT, lease_expires_at BIGINT, cancel_requested BOOLEAN NOT NULL DEFAULT FALSE);
     CREATE INDEX jobs_status ON jobs(status, seq);
     CREATE INDEX jobs_terrain ON jobs(terrain_id, status);
     CREATE TABLE terrain_chunks (
        sha256 TEXT NOT NULL, chunk INTEGER NOT NULL, bytes BYTEA NOT NULL,
        PRIMARY KEY (sha256, chunk));",
    // 2: the number of queued jobs, kept by a trigger on every insert, status change
    // and delete, so an enqueue checks the queue bound without counting rows or a
    // lock of its own (the row's lock, held from the insert to the commit, is it).
    "CREATE TABLE queue_depth (one BOOLEAN PRIMARY KEY DEFAULT TRUE CHECK (one), queued BIGINT NOT NULL);
     INSERT INTO queue_depth (queued) SELECT COUNT(*) FROM jobs WHERE status = 'queued';
     CREATE FUNCTION uav_queue_depth() RETURNS trigger LANGUAGE plpgsql AS $$
     DECLARE delta BIGINT := 0;
     BEGIN
         IF TG_OP IN ('INSERT', 'UPDATE') AND NEW.status = 'queued' THEN delta := delta + 1; END IF;
         IF TG_OP IN ('UPDATE', 'DELETE') AND OLD.status = 'queued' THEN delta := delta - 1; END IF;
         IF delta <> 0 THEN UPDATE queue_depth SET queued = queued + delta; END IF;
         RETURN NULL;
     END $$;
     CREATE TRIGGER jobs_queue_depth AFTER INSERT OR UPDATE OF status OR DELETE ON jobs
         FOR EACH ROW EXECUTE FUNCTION uav_queue_depth();",
];

/// A pool of connections to one database.
pub type PgPool = r2d2::Pool<PostgresConnectionManager<tls::PgTls>>;

impl From<postgres::Error> for StoreError {
    /// [`StoreError::Unavailable`] when the connection is lost or refused or the
    /// server is shutting down, [`StoreError::Full`] on `disk_full`, else a backend error.
    fn from(e: postgres::Error) -> StoreError {
        use postgres::error::SqlState;
        match e.code() {
            Some(c) if *c == SqlState::DISK_FULL => StoreError::Full(e.to_string()),
            Some(c) if c.code().starts_with("08") || c.code().starts_with("57P") => {
                StoreError::Unavailable(e.to_string())
            }
            Some(_) => StoreError::Backend(Box::new(e)),
            None if e.is_closed() || io_source(&e) => StoreError::Unavailable(e.to_string()),
            None => StoreError::Backend(Box::new(e)),
        }
    }
}

/// Whether an error without a SQL state comes from the socket (refused, reset, timed out).
fn io_source(e: &postgres::Error) -> bool {
    let mut source = std::error::Error::source(e);
    while let Some(s) = source {
        if s.is::<std::io::Error>() {
            return true;
        }
        source = s.source();
    }
    false
}

impl From<r2d2::Error> for StoreError {
    /// The pool's only error: no connection within its acquire timeout.
    fn from(e: r2d2::Error) -> StoreError {
        StoreError::Unavailable(e.to_string())
    }
}

/// How long a request waits for a pooled connection before it answers
/// `503 store_unavailable`: a database outage costs a client a second, not a stall.
pub const REQUEST_ACQUIRE: Duration = Duration::from_secs(1);
/// How long the scheduler and the workers wait for a connection of their own pool.
pub const WORK_ACQUIRE: Duration = Duration::from_secs(2);
/// How long start-up waits for the database (a replica may start with it).
pub const OPEN_ACQUIRE: Duration = Duration::from_secs(10);
/// The TCP connect timeout when the URL gives none (`connect_timeout`).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(2);

/// Opens a pool of at most `max_size` connections to `url` (one opened at once, the
/// others when needed) whose `get` waits at most `acquire`.
///
/// # Errors
/// When the URL does not parse or the database does not answer within
/// [`OPEN_ACQUIRE`] (TLS as its `sslmode` and `sslrootcert` say: [`tls::target`]),
/// naming the cause (a certificate that does not verify, a refused connection).
pub fn connect(url: &str, max_size: u32, acquire: Duration) -> Result<PgPool, StoreError> {
    let (mut config, tls) = tls::target(url)?;
    if config.get_connect_timeout().is_none() {
        config.connect_timeout(CONNECT_TIMEOUT);
    }
    config.keepalives(true).keepalives_idle(Duration::from_secs(10));
    let manager = PostgresConnectionManager::new(config.clone(), tls.clone());
    let pool = r2d2::Pool::builder()
        .max_size(max_size.max(1))
        .min_idle(Some(1))
        .connection_timeout(acquire)
        .build_unchecked(manager);
    drop(pool.get_timeout(OPEN_ACQUIRE).map_err(|e| tls::explain_pool_error(e, &config, &tls))?);
    Ok(pool)
}

/// A value dropped off the async runtime. The sync `postgres` client runs a
/// runtime of its own and blocks on it to close: dropped on a tokio thread (the
/// last `Arc` of a store can go anywhere at shutdown) it panics ("Cannot start a
/// runtime from within a runtime"), so there it is dropped on a plain thread.
pub struct OffRuntime<T: Send + 'static>(Option<T>);

impl<T: Send + 'static> OffRuntime<T> {
    /// Wraps `value`.
    pub fn new(value: T) -> OffRuntime<T> {
        OffRuntime(Some(value))
    }
}

impl<T: Send + 'static> std::ops::Deref for OffRuntime<T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.0.as_ref().expect("taken only in drop")
    }
}

impl<T: Send + 'static> Drop for OffRuntime<T> {
    fn drop(&mut self) {
        let Some(value) = self.0.take() else { return };
        if tokio::runtime::Handle::try_current().is_err() {
            return drop(value);
        }
        let dropper = std::thread::Builder::new().name("pg-close".into()).spawn(move || drop(value));
        match dropper {
            Ok(thread) => {
                let _ = thread.join();
            }
            Err(e) => tracing::error!(error = %e, "no thread to close connections on; leaking them"),
        }
    }
}

/// A connection taken from a [`PgPool`].
pub type PgConnection = r2d2::PooledConnection<PostgresConnectionManager<tls::PgTls>>;

/// Lease and retention durations in the milliseconds the columns hold.
fn ms(d: Duration) -> i64 {
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
}

/// The PostgreSQL store: jobs and terrains shared by every replica.
///
/// Two pools, so that HTTP load cannot starve the leases: `requests` for the
/// handlers (waits [`REQUEST_ACQUIRE`]) and `work` for the scheduler's claims,
/// renewals, recovery and purge and the workers' progress and finish (waits
/// [`WORK_ACQUIRE`]; sized so each worker and the scheduler always find one).
pub struct PgStore {
    requests: OffRuntime<PgPool>,
    work: OffRuntime<PgPool>,
}

/// The connections of a [`PgStore`]: for requests, and for the scheduler and workers.
#[derive(Debug, Clone, Copy)]
pub struct PoolSizes {
    /// Handlers' connections.
    pub requests: u32,
    /// Scheduler and workers' connections.
    pub work: u32,
}

impl PoolSizes {
    /// The pools of a replica with `workers` workers: the scheduler's and each
    /// worker's connection, and [`REQUEST_CONNECTIONS`] for the handlers.
    pub fn for_workers(workers: usize) -> PoolSizes {
        let work = u32::try_from(workers.saturating_add(2)).unwrap_or(u32::MAX);
        PoolSizes { requests: REQUEST_CONNECTIONS, work }
    }
}

/// The handlers' connections of a replica; more wait up to [`REQUEST_ACQUIRE`].
pub const REQUEST_CONNECTIONS: u32 = 8;

impl PgStore {
    /// Connects (two pools of `sizes`) and brings the schema up to date
    /// ([`migrate::migrate`] with [`MIGRATIONS`]), waiting up to [`OPEN_ACQUIRE`].
    ///
    /// # Errors
    /// When the database does not answer or a migration fails.
    pub fn open(url: &str, sizes: PoolSizes) -> Result<PgStore, StoreError> {
        let requests = connect(url, sizes.requests, REQUEST_ACQUIRE)?;
        let work = connect(url, sizes.work, WORK_ACQUIRE)?;
        migrate::migrate(&mut *work.get_timeout(OPEN_ACQUIRE)?, MIGRATIONS)?;
        Ok(PgStore { requests: OffRuntime::new(requests), work: OffRuntime::new(work) })
    }

    fn conn(&self) -> Result<PgConnection, StoreError> {
        Ok(self.requests.get()?)
    }

    fn work_conn(&self) -> Result<PgConnection, StoreError> {
        Ok(self.work.get()?)
    }
}
