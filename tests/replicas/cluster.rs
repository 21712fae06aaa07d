#![allow(dead_code)]

//! Replicas as child processes of the built binary on a scratch PostgreSQL
//! database, and the database rows the tests check (read directly: the lease
//! owner and attempt of a job are not in the HTTP view).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::Value;

/// The lease the replicas run with, seconds (`--lease`).
pub const LEASE_S: f64 = 2.0;

/// `UAV_TEST_DATABASE_URL`, or `None` after printing that `suite` is skipped.
pub fn database_url(suite: &str) -> Option<String> {
    match std::env::var("UAV_TEST_DATABASE_URL") {
        Ok(url) if !url.trim().is_empty() => Some(url),
        _ => {
            eprintln!("skipped: {suite} (set UAV_TEST_DATABASE_URL)");
            None
        }
    }
}

/// `UAV_TEST_DATABASE_URL` for the tests of `suite`, which are `#[ignore]`d without
/// it; panics when it is not set (they were asked for with `--ignored`).
pub fn required_database_url(suite: &str) -> String {
    match std::env::var("UAV_TEST_DATABASE_URL") {
        Ok(url) if !url.trim().is_empty() => url,
        _ => panic!("{suite} needs a PostgreSQL server: set UAV_TEST_DATABASE_URL"),
    }
}

/// Runs `f` on a plain thread: the synchronous `postgres` client must not run on
/// a tokio runtime thread.
pub fn off_runtime<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    std::thread::scope(|s| s.spawn(f).join().expect("database thread"))
}

/// `url` with its database name replaced by `name`.
fn with_database(url: &str, name: &str) -> String {
    let (head, query) = url.split_once('?').map_or((url, None), |(h, q)| (h, Some(q)));
    let scheme_end = head.find("://").map_or(0, |i| i + 3);
    let base = match head[scheme_end..].find('/') {
        Some(slash) => &head[..scheme_end + slash],
        None => head,
    };
    match query {
        Some(q) => format!("{base}/{name}?{q}"),
        None => format!("{base}/{name}"),
    }
}

fn client(url: &str) -> postgres::Client {
    postgres::Client::connect(url, postgres::NoTls).unwrap_or_else(|e| panic!("connecting to {url}: {e}"))
}

/// A database created for one test and dropped (with its connections) when dropped.
pub struct ScratchDb {
    admin: String,
    name: String,
    /// Its URL.
    pub url: String,
}

impl ScratchDb {
    /// Creates `replicas_<random>` on the server of `admin_url`.
    pub fn create(admin_url: &str) -> ScratchDb {
        let name = format!("replicas_{}", uuid::Uuid::new_v4().simple());
        off_runtime(|| client(admin_url).batch_execute(&format!("CREATE DATABASE {name}")).unwrap());
        ScratchDb { admin: admin_url.to_string(), url: with_database(admin_url, &name), name }
    }

    /// Rows of `sql` (run on a plain thread).
    pub fn query(&self, sql: &str) -> Vec<postgres::Row> {
        off_runtime(|| client(&self.url).query(sql, &[]).unwrap_or_else(|e| panic!("{sql}: {e}")))
    }

    /// Every job's row.
    pub fn jobs(&self) -> HashMap<String, JobRow> {
        let sql = "SELECT id, status, attempts, lease_owner, lease_expires_at, started_at, finished_at, result \
                   FROM jobs";
        self.query(sql).iter().map(|r| (r.get::<_, String>(0), JobRow::from_row(r))).collect()
    }

    /// The database's clock, ms (the clock of leases and job timestamps).
    pub fn now_ms(&self) -> i64 {
        let sql = format!("SELECT {}", uav_planner::service::store::postgres::NOW_MS);
        self.query(&sql)[0].get(0)
    }

    /// One job's row.
    pub fn job(&self, id: &str) -> JobRow {
        let mut all = self.jobs();
        all.remove(id).unwrap_or_else(|| panic!("no job {id} in the database"))
    }
}

impl Drop for ScratchDb {
    fn drop(&mut self) {
        let sql = format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name);
        let admin = self.admin.clone();
        let dropped = off_runtime(move || client(&admin).batch_execute(&sql));
        if let Err(e) = dropped {
            eprintln!("could not drop the scratch database {}: {e}", self.name);
        }
    }
}

/// The columns of a job row the tests look at.
#[derive(Debug, Clone, PartialEq)]
pub struct JobRow {
    pub status: String,
    pub attempts: i32,
    pub lease_owner: Option<String>,
    /// On the database's clock, ms.
    pub lease_expires_at: Option<i64>,
    pub started_at: Option<i64>,
    pub finished_at: Option<i64>,
    pub result: Option<String>,
}

impl JobRow {
    fn from_row(r: &postgres::Row) -> JobRow {
        JobRow {
            status: r.get(1),
            attempts: r.get(2),
            lease_owner: r.get(3),
            lease_expires_at: r.get(4),
            started_at: r.get(5),
            finished_at: r.get(6),
            result: r.get(7),
        }
    }
}

/// A `serve` process: its own data dir (the local terrain copy) and log file.
pub struct Replica {
    pub id: String,
    pub base: String,
    child: Child,
    log: PathBuf,
    _dir: tempfile::TempDir,
}

/// The `addr` of the `listening` line of a JSON log, once it is there.
fn listening_addr(log: &Path) -> Option<String> {
    let text = std::fs::read_to_string(log).ok()?;
    text.lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .find(|v| v["message"] == "listening")
        .and_then(|v| v["addr"].as_str().map(str::to_string))
}

/// How a replica is started beyond its id.
#[derive(Debug, Clone)]
pub struct Options {
    /// PostgreSQL (`--database-url`); `None`: SQLite under its own data dir.
    pub database_url: Option<String>,
    /// `--workers`.
    pub workers: usize,
    /// `--lease`, seconds.
    pub lease_s: f64,
    /// More flags.
    pub extra: Vec<String>,
}

impl Options {
    /// On `db_url` with `workers` workers and the [`LEASE_S`] lease.
    pub fn on(db_url: &str, workers: usize) -> Options {
        Options { database_url: Some(db_url.to_string()), workers, lease_s: LEASE_S, extra: Vec::new() }
    }
}

impl Replica {
    /// Starts `serve` on `db_url` as replica `id` with `workers` workers and waits
    /// until `/readyz` answers 200.
    pub async fn start(id: &str, db_url: &str, workers: usize) -> Replica {
        Replica::start_with(id, &Options::on(db_url, workers)).await
    }

    /// Starts `serve` as replica `id` with `opts` and waits until `/readyz` answers 200.
    pub async fn start_with(id: &str, opts: &Options) -> Replica {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("replica.log");
        let out = std::fs::File::create(&log).unwrap();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_uav-planner"));
        cmd.args(["serve", "--listen", "127.0.0.1:0", "--json-logs", "--replica-id", id])
            .args(["--workers", &opts.workers.to_string(), "--lease", &opts.lease_s.to_string()])
            .args(&opts.extra)
            .arg("--data-dir")
            .arg(dir.path().join("data"));
        if let Some(url) = &opts.database_url {
            cmd.args(["--database-url", url]);
        }
        let child = cmd
            .env("RUST_LOG", "info")
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap();
        let mut replica = Replica { id: id.to_string(), base: String::new(), child, log, _dir: dir };
        let t0 = Instant::now();
        let addr = loop {
            if let Some(addr) = listening_addr(&replica.log) {
                break addr;
            }
            if let Ok(Some(status)) = replica.child.try_wait() {
                panic!("replica {id} exited with {status}:\n{}", replica.log_text());
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "replica {id} never listened:\n{}", replica.log_text());
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        replica.base = format!("http://{addr}");
        let client = reqwest::Client::new();
        while !client.get(replica.url("/readyz")).send().await.is_ok_and(|r| r.status() == StatusCode::OK) {
            assert!(t0.elapsed() < Duration::from_secs(60), "replica {id} never ready:\n{}", replica.log_text());
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        replica
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    /// Sends `signal` (SIGKILL, SIGSTOP, SIGCONT, SIGTERM) to the process.
    pub fn signal(&self, signal: i32) {
        // SAFETY: signals the child process this test started (still unreaped).
        let rc = unsafe { libc::kill(self.child.id() as i32, signal) };
        assert_eq!(rc, 0, "kill({}, {signal})", self.child.id());
    }

    /// Waits for the process to exit (after SIGKILL or SIGTERM); its exit status.
    pub async fn wait_exit(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let t0 = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(t0.elapsed() < timeout, "replica {} still running after {timeout:?}", self.id);
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Stops it with SIGTERM and asserts a clean exit (status 0, no panic logged).
    pub async fn stop_cleanly(mut self, timeout: Duration) {
        self.signal(libc::SIGTERM);
        let status = self.wait_exit(timeout).await;
        let log = self.log_text();
        assert!(status.success(), "replica {} exited with {status} after SIGTERM:\n{log}", self.id);
        assert!(!log.contains("panicked"), "replica {} panicked while stopping:\n{log}", self.id);
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// The JSON log lines so far.
    pub fn log_lines(&self) -> Vec<Value> {
        self.log_text().lines().filter_map(|l| serde_json::from_str(l).ok()).collect()
    }

    /// The log lines with `message` containing `text` about job `id`.
    pub fn log_about(&self, id: &str, text: &str) -> Vec<Value> {
        let about = |v: &Value| v["job"] == id && v["message"].as_str().is_some_and(|m| m.contains(text));
        self.log_lines().into_iter().filter(about).collect()
    }
}

impl Drop for Replica {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            // SAFETY: as in `signal`; a stopped process must run again to die.
            unsafe { libc::kill(self.child.id() as i32, libc::SIGCONT) };
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Accepted completions of each job across `replicas`' logs: the worker's `job
/// ended` line with `status` `succeeded`, logged only once the store accepted that
/// finish under the run's lease (a run under a lost lease logs `job stopped here`).
pub fn completions(replicas: &[&Replica]) -> HashMap<String, i64> {
    let mut n: HashMap<String, i64> = HashMap::new();
    for r in replicas {
        for line in r.log_lines() {
            if line["message"] == "job ended" && line["status"] == "succeeded" {
                *n.entry(line["job"].as_str().unwrap_or_default().to_string()).or_default() += 1;
            }
        }
    }
    n
}

/// The log lines of `replicas` where a worker's finish was refused (its lease was lost).
pub fn refused_finishes(replicas: &[&Replica]) -> Vec<Value> {
    let refused = |v: &Value| v["message"].as_str().is_some_and(|m| m.contains("outcome dropped"));
    replicas.iter().flat_map(|r| r.log_lines()).filter(refused).collect()
}

/// Submits a mission to `base`; returns the job id.
pub async fn submit(client: &reqwest::Client, base: &str, mission: &Value) -> String {
    let r = client.post(format!("{base}/v1/missions")).json(mission).send().await.unwrap();
    let status = r.status();
    let body: Value = r.json().await.unwrap_or(Value::Null);
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    body["id"].as_str().unwrap().to_string()
}

/// `GET path` on `base`: status and JSON body.
pub async fn get(client: &reqwest::Client, base: &str, path: &str) -> (StatusCode, Value) {
    let r = client.get(format!("{base}{path}")).send().await.unwrap();
    (r.status(), r.json().await.unwrap_or(Value::Null))
}

/// Polls `until` every 50 ms for at most `timeout`; panics with `what` after it.
pub async fn eventually<T>(what: &str, timeout: Duration, mut until: impl AsyncFnMut() -> Option<T>) -> T {
    let t0 = Instant::now();
    loop {
        if let Some(v) = until().await {
            return v;
        }
        assert!(t0.elapsed() < timeout, "{what}: not within {timeout:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Serialises the replica tests of this binary: each runs two processes with
/// short leases, and running them together on a small machine starves renewals.
pub fn one_cluster_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|p| p.into_inner())
}

#[test]
fn a_database_name_replaces_the_urls() {
    assert_eq!(with_database("postgres://u:p@h/db", "x"), "postgres://u:p@h/x");
    assert_eq!(with_database("postgres://u:p@h:5433", "x"), "postgres://u:p@h:5433/x");
    assert_eq!(with_database("postgres://h/db?sslmode=disable", "x"), "postgres://h/x?sslmode=disable");
}
