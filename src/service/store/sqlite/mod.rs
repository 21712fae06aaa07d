//! The embedded store: SQLite in WAL mode with `synchronous=FULL` for every job
//! state change (progress alone skips the `fsync`, see [`jobs`]), one writer
//! connection, a few readers, and a background connection that checkpoints the WAL.
//! [`jobs`] and [`terrains`] implement the two store traits on it.

mod jobs;
mod terrains;

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rusqlite::Connection;

use super::StoreError;

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS terrains (
    id TEXT PRIMARY KEY, name TEXT NOT NULL, format TEXT NOT NULL,
    cols INTEGER NOT NULL, rows INTEGER NOT NULL, cell_dx REAL NOT NULL, cell_dy REAL NOT NULL,
    origin_x REAL NOT NULL, origin_y REAL NOT NULL, max_x REAL NOT NULL, max_y REAL NOT NULL,
    z_min REAL NOT NULL, z_max REAL NOT NULL, nodata_cells INTEGER NOT NULL, crs TEXT,
    sha256 TEXT NOT NULL, file TEXT NOT NULL, created_at INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS jobs (
    seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL UNIQUE, kind TEXT NOT NULL,
    status TEXT NOT NULL, terrain_id TEXT NOT NULL, payload TEXT NOT NULL,
    idempotency_key TEXT UNIQUE, body_sha256 TEXT,
    created_at INTEGER NOT NULL, started_at INTEGER, finished_at INTEGER,
    progress_phase TEXT, progress_fraction REAL NOT NULL DEFAULT 0,
    result TEXT, error TEXT, attempts INTEGER NOT NULL DEFAULT 0,
    lease_owner TEXT, lease_expires_at INTEGER, cancel_requested INTEGER NOT NULL DEFAULT 0);
CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status, seq);
CREATE INDEX IF NOT EXISTS jobs_terrain ON jobs(terrain_id, status);
";

/// Schema changes after [`SCHEMA`], applied in order; `PRAGMA user_version` counts
/// those already applied, so a database written by an older build is brought up to
/// date on open.
const MIGRATIONS: &[&str] = &[
    // 1: the geodetic anchor of a terrain (read from a geographic file or given at upload)
    "ALTER TABLE terrains ADD COLUMN anchor_x REAL;
     ALTER TABLE terrains ADD COLUMN anchor_y REAL;
     ALTER TABLE terrains ADD COLUMN anchor_lat REAL;
     ALTER TABLE terrains ADD COLUMN anchor_lon REAL;
     ALTER TABLE terrains ADD COLUMN anchor_source TEXT;",
    // 2: what the terrain's CRS says about heights, and its planning frame
    "ALTER TABLE terrains ADD COLUMN vertical_crs TEXT;
     ALTER TABLE terrains ADD COLUMN height_unit TEXT;
     ALTER TABLE terrains ADD COLUMN planning_frame TEXT;",
    // 3 (jobs): the client's time budget becomes a column, and the stored payload the
    // planar core mission: jobs stored before carry `terrain_id` (a column already)
    // and `time_budget_s` inside the payload; they are moved out here.
    "ALTER TABLE jobs ADD COLUMN time_budget_s REAL;
     UPDATE jobs SET
         time_budget_s = CASE WHEN json_type(payload, '$.time_budget_s') IN ('integer', 'real')
                              THEN json_extract(payload, '$.time_budget_s') END,
         payload = json_remove(payload, '$.terrain_id', '$.time_budget_s')
     WHERE json_valid(payload)
       AND (json_type(payload, '$.terrain_id') IS NOT NULL OR json_type(payload, '$.time_budget_s') IS NOT NULL);",
    // 4: one row the health check rewrites while the disk is full, to see writes work again.
    "CREATE TABLE IF NOT EXISTS health_probe (id INTEGER PRIMARY KEY CHECK (id = 1), at INTEGER NOT NULL);",
];

const READERS: usize = 3;

impl From<rusqlite::Error> for StoreError {
    /// A backend error, except a [`StoreError`] a row mapping raised itself and a
    /// full disk ([`StoreError::Full`]).
    fn from(e: rusqlite::Error) -> StoreError {
        match e {
            rusqlite::Error::FromSqlConversionFailure(column, kind, inner) => match inner.downcast::<StoreError>() {
                Ok(own) => *own,
                Err(inner) => {
                    StoreError::Backend(Box::new(rusqlite::Error::FromSqlConversionFailure(column, kind, inner)))
                }
            },
            rusqlite::Error::SqliteFailure(f, msg) if f.code == rusqlite::ErrorCode::DiskFull => {
                StoreError::Full(msg.unwrap_or_else(|| f.to_string()))
            }
            other => StoreError::Backend(Box::new(other)),
        }
    }
}

/// How often the background thread checkpoints the WAL into the database file.
const CHECKPOINT_EVERY: std::time::Duration = std::time::Duration::from_millis(500);

/// The SQLite store.
pub struct SqliteStore {
    writer: Mutex<Connection>,
    readers: Vec<Mutex<Connection>>,
    next: AtomicUsize,
    /// Dropping it stops the checkpoint thread.
    _checkpointer: Checkpointer,
}

/// Checkpoints the WAL from its own connection every [`CHECKPOINT_EVERY`]
/// (`PASSIVE`: never blocks a writer). The writer's automatic checkpoint is off, so a
/// commit never pays for copying the WAL into the database and syncing it: that
/// landed on an unlucky submit and was the tail of `POST /v1/missions`.
struct Checkpointer {
    stop: Option<std::sync::mpsc::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Checkpointer {
    fn start(path: &Path) -> Result<Checkpointer, StoreError> {
        let c = open(path)?;
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let thread = std::thread::Builder::new().name("sqlite-checkpoint".into()).spawn(move || {
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(CHECKPOINT_EVERY) {
                if let Err(e) = c.query_row("PRAGMA wal_checkpoint(PASSIVE)", [], |_| Ok(())) {
                    tracing::warn!(error = %e, "WAL checkpoint failed");
                }
            }
        })?;
        Ok(Checkpointer { stop: Some(stop), thread: Some(thread) })
    }
}

impl Drop for Checkpointer {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn open(path: &Path) -> Result<Connection, StoreError> {
    let c = Connection::open(path)?;
    c.busy_timeout(std::time::Duration::from_secs(10))?;
    c.pragma_update(None, "journal_mode", "WAL")?;
    c.pragma_update(None, "synchronous", "FULL")?;
    c.pragma_update(None, "foreign_keys", "ON")?;
    Ok(c)
}

/// Applies the [`MIGRATIONS`] not yet applied, each in its own transaction.
fn migrate(c: &mut Connection) -> Result<(), StoreError> {
    let done: usize = c.query_row("PRAGMA user_version", [], |r| r.get::<_, i64>(0))?.try_into().unwrap_or(0);
    for (k, sql) in MIGRATIONS.iter().enumerate().skip(done) {
        let tx = c.transaction()?;
        tx.execute_batch(sql)?;
        tx.pragma_update(None, "user_version", (k + 1) as i64)?;
        tx.commit()?;
    }
    Ok(())
}
impl SqliteStore {
    /// Opens (creating) `path` and its schema.
    ///
    /// # Errors
    /// When the database cannot be opened or migrated.
    pub fn open(path: &Path) -> Result<SqliteStore, StoreError> {
        let mut writer = open(path)?;
        writer.execute_batch(SCHEMA)?;
        migrate(&mut writer)?;
        writer.pragma_update(None, "wal_autocheckpoint", 0)?;
        let readers = (0..READERS).map(|_| open(path).map(Mutex::new)).collect::<Result<_, _>>()?;
        let checkpointer = Checkpointer::start(path)?;
        Ok(SqliteStore { writer: Mutex::new(writer), readers, next: AtomicUsize::new(0), _checkpointer: checkpointer })
    }

    fn write<T>(&self, f: impl FnOnce(&mut Connection) -> Result<T, StoreError>) -> Result<T, StoreError> {
        let mut c = self.writer.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut c)
    }

    fn read<T>(&self, f: impl FnOnce(&Connection) -> Result<T, StoreError>) -> Result<T, StoreError> {
        let start = self.next.fetch_add(1, Ordering::Relaxed);
        for k in 0..self.readers.len() {
            if let Ok(c) = self.readers[(start + k) % self.readers.len()].try_lock() {
                return f(&c);
            }
        }
        let c = self.readers[start % self.readers.len()].lock().unwrap_or_else(|p| p.into_inner());
        f(&c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::Phase;
    use crate::service::store::{JobKind, JobStore, NewJob, TerrainRecord, TerrainStore};

    fn terrain(id: &str) -> TerrainRecord {
        TerrainRecord {
            id: id.into(),
            name: id.into(),
            format: "esri_ascii".into(),
            cols: 2,
            rows: 2,
            cell_dx: 1.0,
            cell_dy: 1.0,
            origin_x: 0.0,
            origin_y: 0.0,
            max_x: 2.0,
            max_y: 2.0,
            z_min: 0.0,
            z_max: 1.0,
            nodata_cells: 0,
            crs: None,
            geodetic_anchor: None,
            anchor_source: None,
            vertical_crs: None,
            height_unit: None,
            planning_frame: None,
            sha256: "ab".into(),
            file: format!("{id}.asc"),
            created_at: 1,
        }
    }

    #[test]
    fn progress_is_stored_and_the_writer_stays_fully_synchronous() {
        let dir = tempfile::tempdir().unwrap();
        let store = SqliteStore::open(&dir.path().join("jobs.sqlite")).unwrap();
        store.insert_terrain(&terrain("t")).unwrap();
        let job = NewJob {
            id: "j".into(),
            kind: JobKind::Plan,
            terrain_id: "t".into(),
            time_budget_s: Some(2.5),
            payload: "{}".into(),
            idempotency: None,
        };
        store.enqueue(job, 10).unwrap();
        let claimed = store.claim("w", std::time::Duration::from_secs(60)).unwrap().expect("claimed");
        assert!(store.progress("j", &crate::service::store::Lease::of("w", &claimed), Phase::Planning, 0.5).unwrap());
        let job = store.get_job("j").unwrap().unwrap();
        assert_eq!((job.progress_phase, job.progress_fraction), (Some(Phase::Planning), 0.5));
        assert_eq!(job.time_budget_s, Some(2.5));
        let mode: i64 = store.write(|c| Ok(c.query_row("PRAGMA synchronous", [], |r| r.get(0))?)).unwrap();
        assert_eq!(mode, 2, "FULL again after a progress write");
    }

    #[test]
    fn a_database_from_before_the_migrations_is_brought_up_to_date() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("jobs.sqlite");
        {
            // What a build without the migrations left behind: the base schema and a row.
            let c = open(&path).unwrap();
            c.execute_batch(SCHEMA).unwrap();
            c.execute(
                "INSERT INTO terrains (id, name, format, cols, rows, cell_dx, cell_dy, origin_x, origin_y, max_x, \
                 max_y, z_min, z_max, nodata_cells, crs, sha256, file, created_at) \
                 VALUES ('old', 'old', 'esri_ascii', 2, 2, 1, 1, 0, 0, 2, 2, 0, 1, 0, NULL, 'ab', 'old.asc', 7)",
                [],
            )
            .unwrap();
        }
        let store = SqliteStore::open(&path).unwrap();
        let old = store.get_terrain("old").unwrap().expect("the row survives");
        assert_eq!((old.geodetic_anchor, old.anchor_source), (None, None));
        let version = |s: &SqliteStore| s.read(|c| Ok(c.query_row("PRAGMA user_version", [], |r| r.get::<_, i64>(0))?));
        assert_eq!(version(&store).unwrap(), MIGRATIONS.len() as i64);
        drop(store);
        // Opening again applies nothing twice.
        let again = SqliteStore::open(&path).unwrap();
        assert_eq!(version(&again).unwrap(), MIGRATIONS.len() as i64);
        assert_eq!(again.list_terrains().unwrap().len(), 1);
    }

    #[test]
    fn jobs_stored_with_the_service_fields_in_their_payload_are_split_on_upgrade() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("jobs.sqlite");
        {
            // What the build before migration 2 left: the service fields inside the payload.
            let mut c = open(&path).unwrap();
            c.execute_batch(SCHEMA).unwrap();
            let tx = c.transaction().unwrap();
            tx.execute_batch(MIGRATIONS[0]).unwrap();
            tx.pragma_update(None, "user_version", 1).unwrap();
            tx.commit().unwrap();
            let old = [
                ("a", r#"{"terrain_id":"t","time_budget_s":2.5,"target":{"x":1.5,"y":2}}"#),
                ("b", r#"{"terrain_id":"t","target":{"x":1,"y":2}}"#),
            ];
            for (id, payload) in old {
                c.execute(
                    "INSERT INTO jobs (id, kind, status, terrain_id, payload, created_at) \
                     VALUES (?1, 'plan', 'queued', 't', ?2, 1)",
                    [id, payload],
                )
                .unwrap();
            }
        }
        let store = SqliteStore::open(&path).unwrap();
        let a = store.get_job("a").unwrap().unwrap();
        assert_eq!((a.payload.as_str(), a.time_budget_s), (r#"{"target":{"x":1.5,"y":2}}"#, Some(2.5)));
        let b = store.get_job("b").unwrap().unwrap();
        assert_eq!((b.payload.as_str(), b.time_budget_s), (r#"{"target":{"x":1,"y":2}}"#, None));
    }
}
