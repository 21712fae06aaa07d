//! Versioned schema changes, applied under a session advisory lock so that replicas
//! starting together migrate once: the first takes the lock and applies what is
//! missing, the others wait for it and then find nothing to do.

use postgres::Client;

use super::NOW_MS;
use crate::service::store::StoreError;

/// The advisory lock key of migrations (`uav_migr` in ASCII). Advisory locks are
/// per database, so schemas of one database migrate one at a time.
pub const MIGRATION_LOCK: i64 = 0x7561_765f_6d69_6772;

/// Applies the `migrations` not yet recorded in `schema_version` (one row per
/// applied version, 1-based), each in its own transaction with its row, while
/// holding [`MIGRATION_LOCK`]. Returns how many it applied.
///
/// A database at a version this build does not know (newer) is left as it is,
/// with a warning: migrations are additive, so an older replica of a rolling
/// upgrade keeps working on it.
///
/// # Errors
/// When the database fails or a migration does not apply (nothing of it stays).
pub fn migrate(client: &mut Client, migrations: &[&str]) -> Result<usize, StoreError> {
    client.execute("SELECT pg_advisory_lock($1)", &[&MIGRATION_LOCK])?;
    let applied = apply_pending(client, migrations);
    let unlocked = client.execute("SELECT pg_advisory_unlock($1)", &[&MIGRATION_LOCK]);
    let applied = applied?;
    unlocked?;
    Ok(applied)
}

/// The version `schema_version` records (0 when it is empty or missing).
///
/// # Errors
/// When the database fails.
pub fn schema_version(client: &mut Client) -> Result<usize, StoreError> {
    let exists: bool = client.query_one("SELECT to_regclass('schema_version') IS NOT NULL", &[])?.try_get(0)?;
    if !exists {
        return Ok(0);
    }
    let version: i32 = client.query_one("SELECT COALESCE(MAX(version), 0) FROM schema_version", &[])?.try_get(0)?;
    Ok(usize::try_from(version).unwrap_or(0))
}

fn apply_pending(client: &mut Client, migrations: &[&str]) -> Result<usize, StoreError> {
    client.batch_execute(
        "CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, applied_at BIGINT NOT NULL)",
    )?;
    let done = schema_version(client)?;
    if done > migrations.len() {
        tracing::warn!(database = done, build = migrations.len(), "the database schema is newer than this build");
    }
    let insert = format!("INSERT INTO schema_version (version, applied_at) VALUES ($1, {NOW_MS})");
    let mut applied = 0;
    for (k, sql) in migrations.iter().enumerate().skip(done) {
        let version = i32::try_from(k + 1).unwrap_or(i32::MAX);
        let mut tx = client.transaction()?;
        tx.batch_execute(sql)?;
        tx.execute(&insert, &[&version])?;
        tx.commit()?;
        tracing::info!(version, "applied a schema migration");
        applied += 1;
    }
    Ok(applied)
}
