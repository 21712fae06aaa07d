//! [`JobStore`] on PostgreSQL.
//!
//! - `claim` is one statement: the oldest queued row taken `FOR UPDATE SKIP LOCKED`,
//!   so concurrent claims (any replica) skip each other's rows instead of waiting.
//! - `renew`, `progress` and `finish` match the row on `(lease_owner, attempts)`:
//!   the attempt is the fencing token.
//! - `enqueue` takes no lock of its own. Idempotency is the unique key:
//!   `INSERT ... ON CONFLICT (idempotency_key) DO NOTHING` waits for a concurrent
//!   insert of the same key and then returns the row it committed. The queue bound
//!   is the `queue_depth` row a trigger keeps (migration 2): the insert's trigger
//!   updates it, so concurrent enqueues queue on that row only from their insert to
//!   their commit, and each reads the depth its own insert made: exact on any
//!   replica, without counting the queued rows. The terrain row is read `FOR SHARE`,
//!   which a `delete_terrain` (`FOR UPDATE`) waits for, and the other way round.
//! - Every timestamp and expiry is [`NOW_MS`], the database's clock.

use std::time::Duration;

use postgres::Row;
use postgres::error::SqlState;

use super::{NOW_MS, PgStore, ms};
use crate::planning::Phase;
use crate::service::store::{
    CancelOutcome, Finish, Job, JobFilter, JobKind, JobStatus, JobStore, Lease, NewJob, Recover, Renewal, StoreError,
    phase_from_stored,
};

const JOB_COLS: &str = "seq, id, kind, status, terrain_id, payload, created_at, started_at, finished_at, \
    progress_phase, progress_fraction, result, error, attempts, lease_owner, lease_expires_at, cancel_requested, \
    time_budget_s";

fn job_from_row(r: &Row) -> Result<Job, StoreError> {
    let attempts: i32 = r.try_get(13)?;
    Ok(Job {
        seq: r.try_get(0)?,
        id: r.try_get(1)?,
        kind: JobKind::from_stored(r.try_get(2)?)?,
        status: JobStatus::from_stored(r.try_get(3)?)?,
        terrain_id: r.try_get(4)?,
        payload: r.try_get(5)?,
        created_at: r.try_get(6)?,
        started_at: r.try_get(7)?,
        finished_at: r.try_get(8)?,
        progress_phase: r.try_get::<_, Option<&str>>(9)?.map(phase_from_stored).transpose()?,
        progress_fraction: r.try_get(10)?,
        result: r.try_get(11)?,
        error: r.try_get(12)?,
        attempts: u32::try_from(attempts).unwrap_or(0),
        lease_owner: r.try_get(14)?,
        lease_expires_at: r.try_get(15)?,
        cancel_requested: r.try_get(16)?,
        time_budget_s: r.try_get(17)?,
    })
}

/// The attempt as the `INTEGER` column holds it.
fn attempt_param(attempt: u32) -> i32 {
    i32::try_from(attempt).unwrap_or(i32::MAX)
}

fn get_job_on(c: &mut impl postgres::GenericClient, id: &str) -> Result<Option<Job>, StoreError> {
    let sql = format!("SELECT {JOB_COLS} FROM jobs WHERE id = $1");
    c.query_opt(&sql, &[&id])?.as_ref().map(job_from_row).transpose()
}

/// The job already stored under idempotency `key`, when there is one: `Err` when it
/// was stored with another body.
fn keyed_job(tx: &mut postgres::Transaction<'_>, key: &str, digest: &str) -> Result<Option<Job>, StoreError> {
    let Some(row) = tx.query_opt("SELECT id, body_sha256 FROM jobs WHERE idempotency_key = $1", &[&key])? else {
        return Ok(None);
    };
    let (id, stored): (String, Option<String>) = (row.try_get(0)?, row.try_get(1)?);
    if stored.as_deref() != Some(digest) {
        return Err(StoreError::IdempotencyMismatch);
    }
    get_job_on(tx, &id)?.ok_or(StoreError::Duplicate(id)).map(Some)
}

/// The enqueue transaction: the existing job of its key, or the new job within
/// the queue bound.
fn enqueue_on(tx: &mut postgres::Transaction<'_>, job: &NewJob, max_queued: u64) -> Result<(Job, bool), StoreError> {
    if let Some((key, digest)) = &job.idempotency
        && let Some(existing) = keyed_job(tx, key, digest)?
    {
        return Ok((existing, false));
    }
    if tx.query_opt("SELECT 1 FROM terrains WHERE id = $1 FOR SHARE", &[&job.terrain_id])?.is_none() {
        return Err(StoreError::UnknownTerrain(job.terrain_id.clone()));
    }
    let (key, digest) = job.idempotency.clone().unzip();
    let sql = format!(
        "INSERT INTO jobs (id, kind, status, terrain_id, payload, idempotency_key, body_sha256, created_at, \
         time_budget_s) VALUES ($1, $2, 'queued', $3, $4, $5, $6, {NOW_MS}, $7) \
         ON CONFLICT (idempotency_key) DO NOTHING RETURNING {JOB_COLS}"
    );
    let params: [&(dyn postgres::types::ToSql + Sync); 7] =
        [&job.id, &job.kind.name(), &job.terrain_id, &job.payload, &key, &digest, &job.time_budget_s];
    let inserted = match tx.query_opt(&sql, &params) {
        Ok(row) => row,
        Err(e) if e.code() == Some(&SqlState::UNIQUE_VIOLATION) => return Err(StoreError::Duplicate(job.id.clone())),
        Err(e) => return Err(e.into()),
    };
    let Some(row) = inserted else {
        // A concurrent submit with the same key committed first: its job is the answer.
        let (key, digest) = job.idempotency.as_ref().ok_or_else(|| StoreError::Duplicate(job.id.clone()))?;
        let existing = keyed_job(tx, key, digest)?.ok_or_else(|| StoreError::Duplicate(job.id.clone()))?;
        return Ok((existing, false));
    };
    let queued: i64 = tx.query_one("SELECT queued FROM queue_depth", &[])?.try_get(0)?;
    if u64::try_from(queued).unwrap_or(0) > max_queued {
        return Err(StoreError::QueueFull { max: max_queued });
    }
    Ok((job_from_row(&row)?, true))
}

impl JobStore for PgStore {
    fn enqueue(&self, job: NewJob, max_queued: u64) -> Result<(Job, bool), StoreError> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let out = enqueue_on(&mut tx, &job, max_queued)?;
        tx.commit()?;
        Ok(out)
    }

    fn get_job(&self, id: &str) -> Result<Option<Job>, StoreError> {
        get_job_on(&mut *self.conn()?, id)
    }

    fn list_jobs(&self, f: &JobFilter) -> Result<Vec<Job>, StoreError> {
        let sql = format!(
            "SELECT {JOB_COLS} FROM jobs WHERE ($1::text IS NULL OR status = $1) \
             AND ($2::bigint IS NULL OR seq < $2) ORDER BY seq DESC LIMIT $3"
        );
        let status = f.status.map(JobStatus::name);
        let rows = self.conn()?.query(&sql, &[&status, &f.before_seq, &i64::from(f.limit)])?;
        rows.iter().map(job_from_row).collect()
    }

    fn claim(&self, owner: &str, lease: Duration) -> Result<Option<Job>, StoreError> {
        let sql = format!(
            "UPDATE jobs SET status = 'running', started_at = {NOW_MS}, lease_owner = $1, \
             lease_expires_at = {NOW_MS} + $2, attempts = attempts + 1, progress_phase = NULL, progress_fraction = 0 \
             WHERE seq = (SELECT seq FROM jobs WHERE status = 'queued' ORDER BY seq LIMIT 1 FOR UPDATE SKIP LOCKED) \
             RETURNING {JOB_COLS}"
        );
        self.work_conn()?.query_opt(&sql, &[&owner, &ms(lease)])?.as_ref().map(job_from_row).transpose()
    }

    fn renew(&self, held: &[(String, Lease)], lease: Duration) -> Result<Renewal, StoreError> {
        if held.is_empty() {
            return Ok(Renewal::default());
        }
        let ids: Vec<&str> = held.iter().map(|(id, _)| id.as_str()).collect();
        let owners: Vec<&str> = held.iter().map(|(_, l)| l.owner.as_str()).collect();
        let attempts: Vec<i32> = held.iter().map(|(_, l)| attempt_param(l.attempt)).collect();
        let sql = format!(
            "UPDATE jobs AS j SET lease_expires_at = {NOW_MS} + $4 \
             FROM unnest($1::text[], $2::text[], $3::int[]) AS h(id, owner, attempt) \
             WHERE j.id = h.id AND j.lease_owner = h.owner AND j.attempts = h.attempt AND j.status = 'running' \
             RETURNING j.id, j.cancel_requested, h.owner, h.attempt"
        );
        let rows = self.work_conn()?.query(&sql, &[&ids, &owners, &attempts, &ms(lease)])?;
        let mut renewed: Vec<(String, String, i32)> = Vec::with_capacity(rows.len());
        let mut out = Renewal::default();
        for row in &rows {
            let id: String = row.try_get(0)?;
            if row.try_get::<_, bool>(1)? {
                out.canceled.push(id.clone());
            }
            renewed.push((id, row.try_get(2)?, row.try_get(3)?));
        }
        let held_now = |id: &String, l: &Lease| {
            renewed
                .iter()
                .any(|(r, owner, attempt)| r == id && *owner == l.owner && *attempt == attempt_param(l.attempt))
        };
        out.lost = held.iter().filter(|(id, l)| !held_now(id, l)).map(|(id, _)| id.clone()).collect();
        Ok(out)
    }

    fn progress(&self, id: &str, lease: &Lease, phase: Phase, fraction: f64) -> Result<bool, StoreError> {
        let n = self.work_conn()?.execute(
            "UPDATE jobs SET progress_phase = $4, progress_fraction = $5 \
             WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'",
            &[&id, &lease.owner, &attempt_param(lease.attempt), &phase.name(), &fraction],
        )?;
        Ok(n == 1)
    }

    fn finish(&self, id: &str, lease: &Lease, how: &Finish) -> Result<bool, StoreError> {
        let fenced = "WHERE id = $1 AND lease_owner = $2 AND attempts = $3 AND status = 'running'";
        let released = "lease_owner = NULL, lease_expires_at = NULL";
        let attempt = attempt_param(lease.attempt);
        let mut c = self.work_conn()?;
        let n = match how {
            Finish::Succeeded(result) => c.execute(
                &format!(
                    "UPDATE jobs SET status = 'succeeded', result = $4, finished_at = {NOW_MS}, \
                     progress_fraction = 1, {released} {fenced}"
                ),
                &[&id, &lease.owner, &attempt, result],
            )?,
            Finish::Failed(problem) => c.execute(
                &format!("UPDATE jobs SET status = 'failed', error = $4, finished_at = {NOW_MS}, {released} {fenced}"),
                &[&id, &lease.owner, &attempt, problem],
            )?,
            Finish::Canceled => c.execute(
                &format!("UPDATE jobs SET status = 'canceled', finished_at = {NOW_MS}, {released} {fenced}"),
                &[&id, &lease.owner, &attempt],
            )?,
            Finish::Requeue => c.execute(
                &format!(
                    "UPDATE jobs SET status = 'queued', started_at = NULL, progress_phase = NULL, \
                     progress_fraction = 0, {released} {fenced}"
                ),
                &[&id, &lease.owner, &attempt],
            )?,
        };
        Ok(n == 1)
    }

    fn cancel(&self, id: &str) -> Result<CancelOutcome, StoreError> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let status = tx.query_opt("SELECT status FROM jobs WHERE id = $1 FOR UPDATE", &[&id])?;
        let status = status.map(|r| r.try_get::<_, String>(0)).transpose()?;
        let outcome = match status.as_deref().map(JobStatus::from_stored).transpose()? {
            None => CancelOutcome::NotFound,
            Some(JobStatus::Queued) => {
                tx.execute(
                    &format!(
                        "UPDATE jobs SET status = 'canceled', cancel_requested = TRUE, finished_at = {NOW_MS} \
                         WHERE id = $1"
                    ),
                    &[&id],
                )?;
                CancelOutcome::Canceled
            }
            Some(JobStatus::Running) => {
                tx.execute("UPDATE jobs SET cancel_requested = TRUE WHERE id = $1", &[&id])?;
                CancelOutcome::Requested
            }
            Some(s @ (JobStatus::Succeeded | JobStatus::Failed | JobStatus::Canceled)) => {
                CancelOutcome::AlreadyFinished(s)
            }
        };
        tx.commit()?;
        Ok(outcome)
    }

    /// Two statements in one transaction; each re-checks a row it had to wait for
    /// (a concurrent renew or recover), so a live lease is never taken and a job is
    /// requeued once however many replicas recover at the same time.
    fn recover(&self, which: &Recover, max_attempts: u32, problem: &str) -> Result<(usize, usize), StoreError> {
        let owner = match which {
            Recover::Expired => None,
            Recover::ExpiredOrOwnedBy(o) => Some(o.as_str()),
        };
        let stale = format!("status = 'running' AND (lease_expires_at < {NOW_MS} OR lease_owner = $1)");
        let max = attempt_param(max_attempts);
        let mut c = self.work_conn()?;
        let mut tx = c.transaction()?;
        let failed = tx.execute(
            &format!(
                "UPDATE jobs SET status = 'failed', error = $3, finished_at = {NOW_MS}, lease_owner = NULL, \
                 lease_expires_at = NULL WHERE {stale} AND attempts >= $2"
            ),
            &[&owner, &max, &problem],
        )?;
        let requeued = tx.execute(
            &format!(
                "UPDATE jobs SET status = CASE WHEN cancel_requested THEN 'canceled' ELSE 'queued' END, \
                 finished_at = CASE WHEN cancel_requested THEN {NOW_MS} END, \
                 started_at = NULL, progress_phase = NULL, progress_fraction = 0, lease_owner = NULL, \
                 lease_expires_at = NULL WHERE {stale} AND attempts < $2"
            ),
            &[&owner, &max],
        )?;
        tx.commit()?;
        Ok((usize::try_from(requeued).unwrap_or(usize::MAX), usize::try_from(failed).unwrap_or(usize::MAX)))
    }

    fn purge_finished(&self, retention: Duration) -> Result<usize, StoreError> {
        let n = self.work_conn()?.execute(
            &format!(
                "DELETE FROM jobs WHERE status IN ('succeeded', 'failed', 'canceled') AND finished_at < {NOW_MS} - $1"
            ),
            &[&ms(retention)],
        )?;
        Ok(usize::try_from(n).unwrap_or(usize::MAX))
    }

    fn count_by_status(&self) -> Result<Vec<(JobStatus, u64)>, StoreError> {
        let rows = self.conn()?.query("SELECT status, COUNT(*) FROM jobs GROUP BY status", &[])?;
        let mut counts: Vec<(JobStatus, u64)> = JobStatus::ALL.iter().map(|s| (*s, 0)).collect();
        for row in &rows {
            let status = JobStatus::from_stored(row.try_get(0)?)?;
            let n: i64 = row.try_get(1)?;
            if let Some(slot) = counts.iter_mut().find(|(k, _)| *k == status) {
                slot.1 = u64::try_from(n).unwrap_or(0);
            }
        }
        Ok(counts)
    }

    fn ping(&self) -> Result<(), StoreError> {
        self.conn()?.query_one("SELECT 1", &[])?;
        Ok(())
    }

    /// PostgreSQL reports a full disk on the write that meets it; the probe is the ping.
    fn probe_write(&self) -> Result<(), StoreError> {
        self.ping()
    }
}
