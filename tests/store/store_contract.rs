//! The store contract (`uav_planner::service::store::contract`) against every
//! backend: SQLite on a temporary directory always; PostgreSQL on the server of
//! `UAV_TEST_DATABASE_URL`, each test in a fresh schema it drops. Also the
//! PostgreSQL migrations. The PostgreSQL tests are `#[ignore]`d (`cargo test` lists
//! them as ignored); `cargo test --test store -- --ignored` runs them, and fails
//! them without the URL.

use std::path::Path;

use uav_planner::service::store::postgres::{MIGRATIONS, PgStore, PoolSizes, migrate};
use uav_planner::service::store::sqlite::SqliteStore;
use uav_planner::service::store::{Store, TerrainStore, contract};

fn on_sqlite(check: impl FnOnce(&dyn Store, &Path)) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("store.sqlite3");
    let store = SqliteStore::open(&path).unwrap();
    check(&store, &path);
}

/// A schema of its own in the test database, dropped with it.
struct PgSchema {
    admin_url: String,
    name: String,
    /// The test database with this schema as the search path.
    url: String,
}

impl PgSchema {
    /// A fresh schema for `test`; panics without a database URL.
    fn create(test: &str) -> PgSchema {
        let admin_url = std::env::var("UAV_TEST_DATABASE_URL")
            .ok()
            .filter(|u| !u.trim().is_empty())
            .unwrap_or_else(|| panic!("{test} needs a PostgreSQL server: set UAV_TEST_DATABASE_URL"));
        let name = format!("contract_{}", uuid::Uuid::new_v4().simple());
        let mut admin = postgres::Client::connect(&admin_url, postgres::NoTls).expect("UAV_TEST_DATABASE_URL answers");
        admin.batch_execute(&format!("CREATE SCHEMA {name}")).unwrap();
        let sep = if admin_url.contains('?') { '&' } else { '?' };
        let url = format!("{admin_url}{sep}options=-csearch_path%3D{name}");
        PgSchema { admin_url, name, url }
    }

    fn client(&self) -> postgres::Client {
        postgres::Client::connect(&self.url, postgres::NoTls).unwrap()
    }
}

impl Drop for PgSchema {
    fn drop(&mut self) {
        if let Ok(mut admin) = postgres::Client::connect(&self.admin_url, postgres::NoTls) {
            let _ = admin.batch_execute(&format!("DROP SCHEMA {} CASCADE", self.name));
        }
    }
}

fn on_postgres(test: &str, check: impl FnOnce(&dyn Store, &PgSchema)) {
    let schema = PgSchema::create(test);
    let store = PgStore::open(&schema.url, PoolSizes::for_workers(6)).expect("PgStore::open");
    check(&store, &schema);
}

macro_rules! contract_tests {
    ($($check:ident),* $(,)?) => {
        mod sqlite {
            $(#[test]
            fn $check() {
                super::on_sqlite(|store, _| uav_planner::service::store::contract::$check(store));
            })*
        }
        mod postgres_backend {
            $(#[test]
            #[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
            fn $check() {
                super::on_postgres(stringify!($check), |store, _| uav_planner::service::store::contract::$check(store));
            })*
        }
    };
}

contract_tests!(
    enqueue_stores_the_job_and_honours_idempotency_keys,
    concurrent_submits_with_one_key_make_one_job,
    the_queue_limit_refuses_beyond_max_queued,
    the_queue_limit_is_exact_under_concurrent_submits,
    the_queue_bound_follows_claims_cancels_and_recovery,
    a_job_over_an_unknown_terrain_is_refused,
    count_by_status_counts_every_status,
    list_filters_by_status_and_pages_by_cursor,
    purge_deletes_only_finished_jobs_past_retention,
    a_terrain_in_use_is_not_deleted,
    enqueue_and_terrain_delete_racing_never_strand_a_job,
    claim_takes_the_oldest_job_and_reads_its_kind,
    concurrent_claims_take_every_job_exactly_once,
    a_short_lease_expires_and_is_recovered,
    the_old_lease_is_fenced_after_a_takeover,
    cancel_of_queued_and_running_jobs,
    recover_owned_by_never_takes_a_live_siblings_job,
    too_many_attempts_fail_the_job,
    a_canceled_running_job_is_canceled_when_recovered,
);

#[test]
fn sqlite_unknown_stored_values_are_errors() {
    on_sqlite(|store, path| {
        let raw = rusqlite::Connection::open(path).unwrap();
        raw.busy_timeout(std::time::Duration::from_secs(10)).unwrap();
        contract::unknown_stored_values_are_errors(store, &|sql| {
            raw.execute_batch(sql).unwrap();
        });
    });
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn postgres_unknown_stored_values_are_errors() {
    on_postgres("postgres_unknown_stored_values_are_errors", |store, schema| {
        let raw = std::sync::Mutex::new(schema.client());
        contract::unknown_stored_values_are_errors(store, &|sql| {
            raw.lock().unwrap().batch_execute(sql).unwrap();
        });
    });
}

fn applied_versions(client: &mut postgres::Client) -> Vec<i32> {
    let rows = client.query("SELECT version FROM schema_version ORDER BY version", &[]).unwrap();
    rows.iter().map(|r| r.get(0)).collect()
}

/// Two replicas starting at once on a fresh schema: both open, the schema is
/// migrated once (without the advisory lock the second's `CREATE TABLE` fails).
#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn postgres_two_stores_opening_at_once_migrate_once() {
    let schema = PgSchema::create("postgres_two_stores_opening_at_once_migrate_once");
    let barrier = std::sync::Barrier::new(2);
    let opened: Vec<_> = std::thread::scope(|s| {
        let openers: Vec<_> = (0..2)
            .map(|_| {
                s.spawn(|| {
                    barrier.wait();
                    PgStore::open(&schema.url, PoolSizes::for_workers(1))
                })
            })
            .collect();
        openers.into_iter().map(|h| h.join().expect("opener")).collect()
    });
    for store in &opened {
        let store = store.as_ref().expect("both open");
        assert!(store.list_terrains().unwrap().is_empty());
    }
    let mut client = schema.client();
    let expected: Vec<i32> = (1..=MIGRATIONS.len() as i32).collect();
    assert_eq!(applied_versions(&mut client), expected);
    assert_eq!(migrate::migrate(&mut client, MIGRATIONS).unwrap(), 0, "nothing left to apply");
}

/// A database at version N gets the migrations after N, once, and keeps its rows.
#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn postgres_a_database_at_an_older_version_is_brought_to_the_latest() {
    let schema = PgSchema::create("postgres_a_database_at_an_older_version_is_brought_to_the_latest");
    let mut client = schema.client();
    assert_eq!(migrate::schema_version(&mut client).unwrap(), 0, "a fresh schema");
    assert_eq!(migrate::migrate(&mut client, MIGRATIONS).unwrap(), MIGRATIONS.len());
    let store = PgStore::open(&schema.url, PoolSizes::for_workers(1)).unwrap();
    store.insert_terrain(&contract::terrain("kept")).unwrap();
    // A later build with one more migration.
    let mut newer: Vec<&str> = MIGRATIONS.to_vec();
    newer.push("ALTER TABLE terrains ADD COLUMN later_column TEXT NOT NULL DEFAULT 'added'");
    assert_eq!(migrate::migrate(&mut client, &newer).unwrap(), 1, "only the new one");
    assert_eq!(migrate::schema_version(&mut client).unwrap(), newer.len());
    let later: String = client.query_one("SELECT later_column FROM terrains WHERE id = 'kept'", &[]).unwrap().get(0);
    assert_eq!(later, "added");
    assert_eq!(store.get_terrain("kept").unwrap(), Some(contract::terrain("kept")));
    assert_eq!(migrate::migrate(&mut client, &newer).unwrap(), 0);
    // An older build on the newer database leaves it as it is and keeps working.
    assert_eq!(migrate::migrate(&mut client, MIGRATIONS).unwrap(), 0);
    assert_eq!(applied_versions(&mut client).len(), newer.len());
}
