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
];

/// A pool of connections to one database.
pub type PgPool = r2d2::Pool<PostgresConnectionManager<tls::PgTls>>;

impl From<postgres::Error> for StoreError {
    fn from(e: postgres::Error) -> StoreError {
        StoreError::Backend(Box::new(e))
    }
}

impl From<r2d2::Error> for StoreError {
    fn from(e: r2d2::Error) -> StoreError {
        StoreError::Backend(Box::new(e))
    }
}

/// Opens a pool of at most `max_size` connections to `url` (one opened at once, the
/// others when needed).
///
/// # Errors
/// When the URL does not parse or the database does not answer within 10 s
/// (TLS as its `sslmode` and `sslrootcert` say: [`tls::target`]).
pub fn connect(url: &str, max_size: u32) -> Result<PgPool, StoreError> {
    let (config, tls) = tls::target(url)?;
    let manager = PostgresConnectionManager::new(config.clone(), tls.clone());
    r2d2::Pool::builder()
        .max_size(max_size.max(1))
        .min_idle(Some(1))
        .connection_timeout(Duration::from_secs(10))
        .build(manager)
        .map_err(|e| tls::explain_pool_error(e, &config, &tls))
}

/// A connection taken from a [`PgPool`].
pub type PgConnection = r2d2::PooledConnection<PostgresConnectionManager<tls::PgTls>>;

/// Lease and retention durations in the milliseconds the columns hold.
fn ms(d: Duration) -> i64 {
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
}

/// The PostgreSQL store: jobs and terrains shared by every replica.
pub struct PgStore {
    pool: PgPool,
}

impl PgStore {
    /// Connects (a pool of at most `max_connections`) and brings the schema up to
    /// date ([`migrate::migrate`] with [`MIGRATIONS`]).
    ///
    /// # Errors
    /// When the database does not answer or a migration fails.
    pub fn open(url: &str, max_connections: u32) -> Result<PgStore, StoreError> {
        let pool = connect(url, max_connections)?;
        migrate::migrate(&mut *pool.get()?, MIGRATIONS)?;
        Ok(PgStore { pool })
    }

    /// The pool, for the other PostgreSQL ports (events, terrain bytes) to share.
    pub fn pool(&self) -> &PgPool {
        &self.pool
    }

    fn conn(&self) -> Result<PgConnection, StoreError> {
        Ok(self.pool.get()?)
    }
}
