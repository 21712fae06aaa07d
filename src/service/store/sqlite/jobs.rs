//! [`JobStore`] on SQLite.

use rusqlite::{Connection, OptionalExtension, Row, params};

use super::SqliteStore;
use crate::planning::Phase;
use std::time::Duration;

use crate::service::store::{
    CancelOutcome, Finish, Job, JobFilter, JobKind, JobStatus, JobStore, Lease, NewJob, Recover, Renewal, StoreError,
    now_ms, phase_from_stored,
};

/// The one SQLite process's clock is the backend's clock.
fn ms(d: Duration) -> i64 {
    i64::try_from(d.as_millis()).unwrap_or(i64::MAX)
}

const JOB_COLS: &str = "seq, id, kind, status, terrain_id, payload, created_at, started_at, finished_at, \
    progress_phase, progress_fraction, result, error, attempts, lease_owner, lease_expires_at, cancel_requested, \
    time_budget_s";

/// A [`StoreError`] from reading a column, carried through rusqlite's row mapping
/// (and unwrapped again by `From<rusqlite::Error> for StoreError`).
fn stored<T>(column: usize, parsed: Result<T, StoreError>) -> rusqlite::Result<T> {
    parsed.map_err(|e| rusqlite::Error::FromSqlConversionFailure(column, rusqlite::types::Type::Text, Box::new(e)))
}

fn job_from_row(r: &Row) -> rusqlite::Result<Job> {
    Ok(Job {
        seq: r.get(0)?,
        id: r.get(1)?,
        kind: stored(2, JobKind::from_stored(&r.get::<_, String>(2)?))?,
        status: stored(3, JobStatus::from_stored(&r.get::<_, String>(3)?))?,
        terrain_id: r.get(4)?,
        payload: r.get(5)?,
        created_at: r.get(6)?,
        started_at: r.get(7)?,
        finished_at: r.get(8)?,
        progress_phase: r.get::<_, Option<String>>(9)?.map(|s| stored(9, phase_from_stored(&s))).transpose()?,
        progress_fraction: r.get(10)?,
        result: r.get(11)?,
        error: r.get(12)?,
        attempts: r.get(13)?,
        lease_owner: r.get(14)?,
        lease_expires_at: r.get(15)?,
        cancel_requested: r.get::<_, i64>(16)? != 0,
        time_budget_s: r.get(17)?,
    })
}

fn get_job_on(c: &Connection, id: &str) -> Result<Option<Job>, StoreError> {
    let sql = format!("SELECT {JOB_COLS} FROM jobs WHERE id = ?1");
    Ok(c.prepare_cached(&sql)?.query_row([id], job_from_row).optional()?)
}

impl JobStore for SqliteStore {
    fn enqueue(&self, job: NewJob, max_queued: u64) -> Result<(Job, bool), StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            if let Some((key, digest)) = &job.idempotency {
                let found: Option<(String, Option<String>)> = tx
                    .query_row("SELECT id, body_sha256 FROM jobs WHERE idempotency_key = ?1", [key], |r| {
                        Ok((r.get(0)?, r.get(1)?))
                    })
                    .optional()?;
                if let Some((id, stored)) = found {
                    if stored.as_deref() != Some(digest.as_str()) {
                        return Err(StoreError::IdempotencyMismatch);
                    }
                    let existing = get_job_on(&tx, &id)?.ok_or_else(|| StoreError::Duplicate(id))?;
                    return Ok((existing, false));
                }
            }
            let terrain: i64 =
                tx.query_row("SELECT EXISTS (SELECT 1 FROM terrains WHERE id = ?1)", [&job.terrain_id], |r| r.get(0))?;
            if terrain == 0 {
                return Err(StoreError::UnknownTerrain(job.terrain_id.clone()));
            }
            let queued: i64 = tx.query_row("SELECT COUNT(*) FROM jobs WHERE status = 'queued'", [], |r| r.get(0))?;
            if queued as u64 >= max_queued {
                return Err(StoreError::QueueFull { max: max_queued });
            }
            let (key, digest) = job.idempotency.clone().unzip();
            let inserted = tx.execute(
                "INSERT INTO jobs (id, kind, status, terrain_id, payload, idempotency_key, body_sha256, created_at, \
                 time_budget_s) VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6, ?7, ?8)",
                params![job.id, job.kind.name(), job.terrain_id, job.payload, key, digest, now_ms(), job.time_budget_s],
            );
            match inserted {
                Err(rusqlite::Error::SqliteFailure(e, _)) if e.code == rusqlite::ErrorCode::ConstraintViolation => {
                    return Err(StoreError::Duplicate(job.id.clone()));
                }
                other => other?,
            };
            let stored = get_job_on(&tx, &job.id)?.ok_or_else(|| StoreError::Duplicate(job.id.clone()))?;
            tx.commit()?;
            Ok((stored, true))
        })
    }

    fn get_job(&self, id: &str) -> Result<Option<Job>, StoreError> {
        self.read(|c| get_job_on(c, id))
    }

    fn list_jobs(&self, f: &JobFilter) -> Result<Vec<Job>, StoreError> {
        self.read(|c| {
            let sql = format!(
                "SELECT {JOB_COLS} FROM jobs WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR seq < ?2) \
                 ORDER BY seq DESC LIMIT ?3"
            );
            let mut st = c.prepare_cached(&sql)?;
            let rows = st.query_map(params![f.status.map(JobStatus::name), f.before_seq, f.limit], job_from_row)?;
            Ok(rows.collect::<Result<Vec<_>, _>>()?)
        })
    }

    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Job>, StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            let id: Option<String> = tx
                .query_row("SELECT id FROM jobs WHERE status = 'queued' ORDER BY seq LIMIT 1", [], |r| r.get(0))
                .optional()?;
            let Some(id) = id else { return Ok(None) };
            let now = now_ms();
            tx.execute(
                "UPDATE jobs SET status = 'running', started_at = ?2, lease_owner = ?3, lease_expires_at = ?4, \
                 attempts = attempts + 1, progress_phase = NULL, progress_fraction = 0 WHERE id = ?1",
                params![id, now, owner, now.saturating_add(ms(lease))],
            )?;
            let job = get_job_on(&tx, &id)?;
            tx.commit()?;
            Ok(job)
        })
    }

    fn renew(&self, held: &[(String, Lease)], lease: Duration) -> Result<Renewal, StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            let mut out = Renewal::default();
            let expires = now_ms().saturating_add(ms(lease));
            for (id, l) in held {
                let n = tx.execute(
                    "UPDATE jobs SET lease_expires_at = ?4 \
                     WHERE id = ?1 AND lease_owner = ?2 AND attempts = ?3 AND status = 'running'",
                    params![id, l.owner, l.attempt, expires],
                )?;
                if n == 0 {
                    out.lost.push(id.clone());
                    continue;
                }
                let flag: Option<i64> =
                    tx.query_row("SELECT cancel_requested FROM jobs WHERE id = ?1", [id], |r| r.get(0)).optional()?;
                if flag == Some(1) {
                    out.canceled.push(id.clone());
                }
            }
            tx.commit()?;
            Ok(out)
        })
    }

    /// Progress is advisory and re-sent every quarter second, so it is committed
    /// with `synchronous=NORMAL`: appended to the WAL without waiting for the disk
    /// (durable with the next full commit; a crash loses at most the latest
    /// figures). A submit then never queues behind a progress `fsync`.
    fn progress(&self, id: &str, lease: &Lease, phase: Phase, fraction: f64) -> Result<bool, StoreError> {
        self.write(|c| {
            c.pragma_update(None, "synchronous", "NORMAL")?;
            let updated = c
                .prepare_cached(
                    "UPDATE jobs SET progress_phase = ?4, progress_fraction = ?5 \
                     WHERE id = ?1 AND lease_owner = ?2 AND attempts = ?3 AND status = 'running'",
                )
                .and_then(|mut st| st.execute(params![id, lease.owner, lease.attempt, phase.name(), fraction]));
            c.pragma_update(None, "synchronous", "FULL")?;
            Ok(updated? == 1)
        })
    }

    fn finish(&self, id: &str, lease: &Lease, how: &Finish) -> Result<bool, StoreError> {
        self.write(|c| {
            let now = now_ms();
            let cond = "WHERE id = ?1 AND lease_owner = ?2 AND attempts = ?3 AND status = 'running'";
            let (owner, attempt) = (&lease.owner, lease.attempt);
            let n = match how {
                Finish::Succeeded(result) => c.execute(
                    &format!(
                        "UPDATE jobs SET status = 'succeeded', result = ?4, finished_at = ?5, progress_fraction = 1, \
                         lease_owner = NULL, lease_expires_at = NULL {cond}"
                    ),
                    params![id, owner, attempt, result, now],
                )?,
                Finish::Failed(problem) => c.execute(
                    &format!(
                        "UPDATE jobs SET status = 'failed', error = ?4, finished_at = ?5, \
                         lease_owner = NULL, lease_expires_at = NULL {cond}"
                    ),
                    params![id, owner, attempt, problem, now],
                )?,
                Finish::Canceled => c.execute(
                    &format!(
                        "UPDATE jobs SET status = 'canceled', finished_at = ?4, \
                         lease_owner = NULL, lease_expires_at = NULL {cond}"
                    ),
                    params![id, owner, attempt, now],
                )?,
                Finish::Requeue => c.execute(
                    &format!(
                        "UPDATE jobs SET status = 'queued', started_at = NULL, progress_phase = NULL, \
                         progress_fraction = 0, lease_owner = NULL, lease_expires_at = NULL {cond}"
                    ),
                    params![id, owner, attempt],
                )?,
            };
            Ok(n == 1)
        })
    }

    fn cancel(&self, id: &str) -> Result<CancelOutcome, StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            let status: Option<String> =
                tx.query_row("SELECT status FROM jobs WHERE id = ?1", [id], |r| r.get(0)).optional()?;
            let outcome = match status.as_deref().map(JobStatus::from_stored).transpose()? {
                None => CancelOutcome::NotFound,
                Some(JobStatus::Queued) => {
                    tx.execute(
                        "UPDATE jobs SET status = 'canceled', cancel_requested = 1, finished_at = ?2 WHERE id = ?1",
                        params![id, now_ms()],
                    )?;
                    CancelOutcome::Canceled
                }
                Some(JobStatus::Running) => {
                    tx.execute("UPDATE jobs SET cancel_requested = 1 WHERE id = ?1", [id])?;
                    CancelOutcome::Requested
                }
                Some(s @ (JobStatus::Succeeded | JobStatus::Failed | JobStatus::Canceled)) => {
                    CancelOutcome::AlreadyFinished(s)
                }
            };
            tx.commit()?;
            Ok(outcome)
        })
    }

    fn recover(&self, which: &Recover, max_attempts: u32, problem: &str) -> Result<(usize, usize), StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            let now = now_ms();
            let owner = match which {
                Recover::Expired => None,
                Recover::ExpiredOrOwnedBy(o) => Some(o.as_str()),
            };
            let stale = "status = 'running' AND (lease_expires_at < ?2 OR lease_owner = ?1)";
            let failed = tx.execute(
                &format!(
                    "UPDATE jobs SET status = 'failed', error = ?4, finished_at = ?2, lease_owner = NULL, \
                     lease_expires_at = NULL WHERE {stale} AND attempts >= ?3"
                ),
                params![owner, now, max_attempts, problem],
            )?;
            let requeued = tx.execute(
                &format!(
                    "UPDATE jobs SET status = CASE WHEN cancel_requested = 1 THEN 'canceled' ELSE 'queued' END, \
                     finished_at = CASE WHEN cancel_requested = 1 THEN ?2 ELSE NULL END, \
                     started_at = NULL, progress_phase = NULL, progress_fraction = 0, lease_owner = NULL, \
                     lease_expires_at = NULL WHERE {stale}"
                ),
                params![owner, now],
            )?;
            tx.commit()?;
            Ok((requeued, failed))
        })
    }

    fn purge_finished(&self, retention: Duration) -> Result<usize, StoreError> {
        self.write(|c| {
            Ok(c.execute(
                "DELETE FROM jobs WHERE status IN ('succeeded', 'failed', 'canceled') AND finished_at < ?1",
                [now_ms().saturating_sub(ms(retention))],
            )?)
        })
    }

    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError> {
        self.read(|c| {
            let mut st = c.prepare_cached("SELECT status, COUNT(*) FROM jobs GROUP BY status")?;
            let rows = st.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, i64>(1)? as u64)))?;
            let mut counts: Vec<(JobStatus, u64)> = JobStatus::ALL.iter().map(|s| (*s, 0)).collect();
            for row in rows {
                let (s, n) = row?;
                let status = JobStatus::from_stored(&s)?;
                if let Some(slot) = counts.iter_mut().find(|(k, _)| *k == status) {
                    slot.1 = n;
                }
            }
            Ok(counts)
        })
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.read(|c| Ok(c.query_row("SELECT 1", [], |r| r.get::<_, i64>(0)).map(|_| ())?))
    }

    fn probe_write(&self) -> Result<(), StoreError> {
        self.write(|c| {
            let sql =
                "INSERT INTO health_probe (id, at) VALUES (1, ?1) ON CONFLICT (id) DO UPDATE SET at = excluded.at";
            c.execute(sql, [now_ms()])?;
            Ok(())
        })
    }
}
