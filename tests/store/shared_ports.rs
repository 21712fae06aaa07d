//! The ports replicas share: job signals over PostgreSQL `LISTEN/NOTIFY`, and
//! terrain bytes in PostgreSQL chunks or the terrain directory, under the
//! terrain catalogue. The PostgreSQL tests need `UAV_TEST_DATABASE_URL` and are
//! `#[ignore]`d: `cargo test --test store -- --ignored` runs them (and fails them
//! without the URL). Each uses its own channel or schema.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use postgres::NoTls;
use r2d2_postgres::PostgresConnectionManager;
use tokio::sync::broadcast;
use uav_planner::planning::Phase;
use uav_planner::service::store::blobs::{BlobStore, FsBlobs, file_digest};
use uav_planner::service::store::events::{JobEvents, Signal};
use uav_planner::service::store::postgres::blobs::{CHUNK_BYTES, PgBlobs};
use uav_planner::service::store::postgres::events::PgEvents;
use uav_planner::service::store::postgres::{MIGRATIONS, PgPool};
use uav_planner::service::store::sqlite::SqliteStore;
use uav_planner::service::store::{JobStatus, StoreError, TerrainStore};
use uav_planner::service::terrains::TerrainFiles;
use uav_planner::terrain::synthetic::SyntheticSpec;

/// `UAV_TEST_DATABASE_URL`; panics without it, naming `suite`.
fn database_url(suite: &str) -> String {
    let url = std::env::var("UAV_TEST_DATABASE_URL").ok().filter(|u| !u.trim().is_empty());
    url.unwrap_or_else(|| panic!("{suite} needs a PostgreSQL server: set UAV_TEST_DATABASE_URL"))
}

fn unique(prefix: &str) -> String {
    format!("{prefix}_{}", uuid::Uuid::new_v4().simple())
}

/// The next signal within `wait`.
fn next(rx: &mut broadcast::Receiver<Signal>, wait: Duration) -> Option<Signal> {
    let until = Instant::now() + wait;
    loop {
        match rx.try_recv() {
            Ok(s) => return Some(s),
            Err(broadcast::error::TryRecvError::Empty) if Instant::now() < until => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(broadcast::error::TryRecvError::Lagged(_)) => {}
            Err(_) => return None,
        }
    }
}

const WAIT: Duration = Duration::from_secs(10);

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn two_buses_on_one_database_hear_each_others_signals_once() {
    let url = database_url("pg events");
    let channel = unique("t");
    let a = PgEvents::open_on(&url, &channel).expect("bus a");
    let b = PgEvents::open_on(&url, &channel).expect("bus b");
    let (mut on_a, mut on_b) = (a.subscribe(), b.subscribe());
    let cancel = Signal::Cancel { job_id: "j_1".into() };
    let done = Signal::Status { job_id: "j_1".into(), status: JobStatus::Canceled };
    a.publish(cancel.clone());
    a.publish(done.clone());
    for rx in [&mut on_a, &mut on_b] {
        // In order, each once: a bus hears its own signals through the database only.
        assert_eq!(next(rx, WAIT).as_ref(), Some(&cancel));
        assert_eq!(next(rx, WAIT).as_ref(), Some(&done));
    }
    let progress = Signal::Progress { job_id: "j_2".into(), phase: Phase::Planning, fraction: 0.25 };
    b.publish(progress.clone());
    assert_eq!(next(&mut on_a, WAIT), Some(progress.clone()));
    assert_eq!(next(&mut on_b, WAIT), Some(progress));
    assert_eq!(next(&mut on_a, Duration::from_millis(300)), None, "no duplicate on a");
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_signal_over_the_payload_limit_is_dropped_and_the_bus_goes_on() {
    let url = database_url("pg events");
    let bus = PgEvents::open_on(&url, &unique("t")).expect("bus");
    let mut rx = bus.subscribe();
    bus.publish(Signal::Cancel { job_id: "x".repeat(9000) });
    bus.publish(Signal::Queued);
    assert_eq!(next(&mut rx, WAIT), Some(Signal::Queued));
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn a_dropped_listener_connection_reconnects_and_resyncs() {
    let url = database_url("pg events");
    let channel = unique("t");
    let a = PgEvents::open_on(&url, &channel).expect("bus a");
    let b = PgEvents::open_on(&url, &channel).expect("bus b");
    let (mut on_a, mut on_b) = (a.subscribe(), b.subscribe());
    let mut admin = postgres::Client::connect(&url, NoTls).expect("admin connection");
    let killed = admin
        .query(
            "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE application_name = $1",
            &[&format!("uav-planner events {channel}")],
        )
        .expect("terminate the listeners");
    assert_eq!(killed.len(), 2, "both listeners found");
    assert_eq!(next(&mut on_a, WAIT), Some(Signal::Resync), "a reconnected");
    assert_eq!(next(&mut on_b, WAIT), Some(Signal::Resync), "b reconnected");
    b.publish(Signal::Queued);
    assert_eq!(next(&mut on_a, WAIT), Some(Signal::Queued), "a listens again");
}

/// A pool on a fresh schema holding the service's tables, and a guard dropping it.
struct Schema {
    pool: PgPool,
    name: String,
    url: String,
}

impl Schema {
    fn create(url: &str) -> Schema {
        let name = unique("blobs");
        let mut admin = postgres::Client::connect(url, NoTls).expect("admin connection");
        admin.batch_execute(&format!("CREATE SCHEMA {name}")).expect("schema");
        let (mut config, tls) = uav_planner::service::store::postgres::tls::target(url).expect("url");
        config.options(&format!("-c search_path={name}"));
        let pool = r2d2::Pool::builder().max_size(2).build(PostgresConnectionManager::new(config, tls)).expect("pool");
        pool.get().expect("connection").batch_execute(MIGRATIONS[0]).expect("tables");
        Schema { pool, name, url: url.to_string() }
    }

    fn chunks(&self, digest: &str) -> i64 {
        let mut c = self.pool.get().expect("connection");
        c.query_one("SELECT count(*) FROM terrain_chunks WHERE sha256 = $1", &[&digest]).expect("count").get(0)
    }
}

impl Drop for Schema {
    fn drop(&mut self) {
        if let Ok(mut admin) = postgres::Client::connect(&self.url, NoTls) {
            let _ = admin.batch_execute(&format!("DROP SCHEMA {} CASCADE", self.name));
        }
    }
}

fn patterned_file(path: &Path, len: usize) -> Vec<u8> {
    let bytes: Vec<u8> = (0..len).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    std::fs::write(path, &bytes).expect("write");
    bytes
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn pg_blobs_round_trip_a_file_larger_than_a_chunk_byte_for_byte() {
    let url = database_url("pg blobs");
    let schema = Schema::create(&url);
    let blobs = PgBlobs::new(schema.pool.clone());
    let dir = tempfile::tempdir().expect("dir");
    let src = dir.path().join("src");
    let bytes = patterned_file(&src, 2 * CHUNK_BYTES + 12_345);
    let digest = file_digest(&src).expect("digest");
    blobs.put(&digest, &src).expect("put");
    blobs.put(&digest, &src).expect("put again is a no-op");
    assert_eq!(schema.chunks(&digest), 3, "three chunks");
    let dest = dir.path().join("dest");
    blobs.fetch(&digest, &dest).expect("fetch");
    assert!(std::fs::read(&dest).expect("read") == bytes, "the same bytes");
    blobs.delete(&digest).expect("delete");
    blobs.delete(&digest).expect("delete again");
    assert_eq!(schema.chunks(&digest), 0);
    let gone = blobs.fetch(&digest, &dest).expect_err("deleted");
    assert!(matches!(gone, StoreError::Io(ref e) if e.kind() == std::io::ErrorKind::NotFound), "{gone}");
    assert!(!dest.exists(), "nothing left at the destination");
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn pg_blobs_refuse_bytes_that_do_not_match_their_digest() {
    let url = database_url("pg blobs");
    let schema = Schema::create(&url);
    let blobs = PgBlobs::with_chunk_bytes(schema.pool.clone(), 1000);
    let dir = tempfile::tempdir().expect("dir");
    let src = dir.path().join("src");
    patterned_file(&src, 2500);
    let wrong = "0".repeat(64);
    blobs.put(&wrong, &src).expect("put under a wrong digest");
    let err = blobs.fetch(&wrong, &dir.path().join("dest")).expect_err("mismatch");
    assert!(matches!(err, StoreError::Io(ref e) if e.kind() == std::io::ErrorKind::InvalidData), "{err}");
}

fn spec() -> SyntheticSpec {
    serde_json::from_value(serde_json::json!({
        "cols": 40, "rows": 30, "cell_m": 10.0, "base": {"kind": "flat", "height_m": 100.0}
    }))
    .expect("spec")
}

/// Two replicas (two data dirs) on one catalogue and one blob store: a terrain
/// registered on one loads on the other, and its bytes go with the last row
/// that uses them.
fn terrain_bytes_are_shared_and_released_with_the_last_row(blobs: Arc<dyn BlobStore>) {
    let (a_dir, b_dir, db_dir) =
        (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let store = SqliteStore::open(&db_dir.path().join("db.sqlite3")).expect("store");
    let a = TerrainFiles::open(a_dir.path(), blobs.clone()).expect("a");
    let b = TerrainFiles::open(b_dir.path(), blobs.clone()).expect("b");
    let first = a.register_synthetic(&store, None, "one", &spec(), None, u64::MAX).expect("register");
    let second = a.register_synthetic(&store, None, "two", &spec(), None, u64::MAX).expect("register");
    assert_eq!(first.sha256, second.sha256, "the same bytes");
    let grid = b.load(&first).expect("loads on b");
    assert_eq!((grid.cols(), grid.rows()), (40, 30));
    let probe = tempfile::tempdir().unwrap();
    let fetched = |name: &str| blobs.fetch(&first.sha256, &probe.path().join(name)).is_ok();
    let row = store.delete_terrain(&first.id).expect("delete").expect("row");
    a.forget(&store, &row);
    assert!(fetched("kept"), "the other row still uses the bytes");
    let row = store.delete_terrain(&second.id).expect("delete").expect("row");
    a.forget(&store, &row);
    assert!(!fetched("gone"), "the bytes went with the last row");
}

#[test]
fn terrain_bytes_in_the_terrain_directory_are_shared_and_released() {
    let shared = tempfile::tempdir().unwrap();
    terrain_bytes_are_shared_and_released_with_the_last_row(Arc::new(FsBlobs::new(shared.path())));
}

#[test]
#[ignore = "needs UAV_TEST_DATABASE_URL (a PostgreSQL server; .ci/run sets it)"]
fn terrain_bytes_in_postgres_are_shared_and_released() {
    let url = database_url("pg blobs");
    let schema = Schema::create(&url);
    terrain_bytes_are_shared_and_released_with_the_last_row(Arc::new(PgBlobs::new(schema.pool.clone())));
}
