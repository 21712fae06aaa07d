//! `TestServer`: the real service on a loopback port with a temp data dir, and
//! helpers that submit missions and wait for jobs; `TestApp` ([`app`]): the same
//! router without a socket, for `tower::ServiceExt::oneshot`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::{Value, json};
use uav_planner::service::api::state::AppState;
use uav_planner::service::config::ServeArgs;
use uav_planner::service::{Running, start};

mod app;
#[allow(unused_imports)] // not every test binary sends requests in process
pub use app::{TestApp, json_of};

/// A running in-process server.
pub struct TestServer {
    pub base: String,
    pub client: reqwest::Client,
    pub dir: PathBuf,
    running: Option<Running>,
    _tmp: Option<tempfile::TempDir>,
}

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An example mission from `examples/`, if present.
pub fn example(name: &str) -> Option<Value> {
    let path = root().join("examples").join(name);
    std::fs::read(&path).ok().map(|b| serde_json::from_slice(&b).expect("example is JSON"))
}

/// Small defaults for tests: 2 workers.
pub fn test_args(dir: &Path) -> ServeArgs {
    let mut a = ServeArgs::new("127.0.0.1:0".parse().unwrap(), dir.to_path_buf());
    a.workers = Some(2);
    a.drain_budget = 5.0;
    a
}

impl TestServer {
    /// Starts on a fresh temp dir.
    pub async fn start(tune: impl FnOnce(&mut ServeArgs)) -> TestServer {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_path_buf();
        let mut s = TestServer::start_in(&dir, tune).await;
        s._tmp = Some(tmp);
        s
    }

    /// Starts on an existing data dir (kept by the caller).
    pub async fn start_in(dir: &Path, tune: impl FnOnce(&mut ServeArgs)) -> TestServer {
        let mut args = test_args(dir);
        tune(&mut args);
        let running = start(args, Some(666)).await.expect("server starts");
        TestServer {
            base: format!("http://{}", running.addr),
            client: reqwest::Client::new(),
            dir: dir.to_path_buf(),
            running: Some(running),
            _tmp: None,
        }
    }

    /// Graceful stop; returns the temp dir so the caller can restart on it.
    pub async fn stop(mut self) -> Option<tempfile::TempDir> {
        if let Some(r) = self.running.take() {
            r.shutdown().await;
        }
        self._tmp.take()
    }

    /// The running server's state (its limits, store, queue).
    pub fn state(&self) -> &AppState {
        &self.running.as_ref().expect("running").state
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    pub async fn get(&self, path: &str) -> (StatusCode, Value) {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    pub async fn post_json(&self, path: &str, body: &Value) -> (StatusCode, Value) {
        let r = self.client.post(self.url(path)).json(body).send().await.unwrap();
        let status = r.status();
        (status, r.json().await.unwrap_or(Value::Null))
    }

    /// Submits a mission; asserts 202 and returns the job id.
    pub async fn submit(&self, mission: &Value) -> String {
        let (status, body) = self.post_json("/v1/missions", mission).await;
        assert_eq!(status, StatusCode::ACCEPTED, "{body}");
        assert_eq!(body["status"], "queued", "{body}");
        body["id"].as_str().unwrap().to_string()
    }

    /// Polls until the job's status is one of `statuses`.
    pub async fn wait_for(&self, id: &str, statuses: &[&str], timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let (code, job) = self.get(&format!("/v1/jobs/{id}")).await;
            assert_eq!(code, StatusCode::OK, "{job}");
            if statuses.iter().any(|s| job["status"] == *s) {
                return job;
            }
            assert!(t0.elapsed() < timeout, "job {id} still {} after {timeout:?}", job["status"]);
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// Waits until the job has finished.
    pub async fn wait_done(&self, id: &str) -> Value {
        self.wait_for(id, &["succeeded", "failed", "canceled"], Duration::from_secs(120)).await
    }

    /// Registers a small flat synthetic terrain; returns its id.
    pub async fn small_terrain(&self) -> String {
        let (code, body) = self.post_json("/v1/terrains", &small_terrain_spec()).await;
        assert_eq!(code, StatusCode::CREATED, "{body}");
        body["id"].as_str().unwrap().to_string()
    }
}

/// Waits (at most 10 s) until every place of `limit` is taken (by requests that
/// stall), so that a request sent after it is refused and none sent before it took
/// a place a stalled one needed.
pub async fn until_all_taken(limit: &tokio::sync::Semaphore) {
    let t0 = Instant::now();
    while limit.available_permits() > 0 {
        assert!(t0.elapsed() < Duration::from_secs(10), "{} places still free", limit.available_permits());
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// A quick mission over a small terrain.
pub fn quick_mission(terrain_id: &str, seed: u64) -> Value {
    json!({
        "terrain_id": terrain_id,
        "target": {"x": 1100.0, "y": 1100.0},
        "uavs": [{"id": "a", "start": {"x": 50.0, "y": 60.0}}, {"id": "b", "start": {"x": 1100.0, "y": 80.0}}],
        "threats": [{"center": {"x": 600.0, "y": 600.0}, "radius_m": 200.0}],
        "planner": {"population": 10, "iterations": 10, "waypoints": 3, "runs": 2, "seed": seed}
    })
}

/// The paper mission made long (seconds), for cancel / timeout / restart tests.
pub fn long_mission(runs: u64, iterations: u64) -> Value {
    let mut m = example("paper-mission.json").expect("examples/paper-mission.json");
    m["planner"]["runs"] = json!(runs);
    m["planner"]["iterations"] = json!(iterations);
    m
}

/// The `(event, data)` pairs of an SSE body, in order.
pub fn sse_events(text: &str) -> Vec<(String, Value)> {
    text.split("\n\n")
        .filter_map(|block| {
            let event = block.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = block.lines().find_map(|l| l.strip_prefix("data: "))?;
            Some((event.to_string(), serde_json::from_str(data).unwrap()))
        })
        .collect()
}

/// Asserts that `body` is the RFC 9457 problem of `status` with `code`.
pub fn problem(body: &Value, status: u16, code: &str) {
    assert_eq!(body["status"], status, "{body}");
    assert_eq!(body["code"], code, "{body}");
    assert!(body["type"].as_str().unwrap().ends_with(code), "{body}");
    assert!(body["title"].is_string() && body["detail"].is_string(), "{body}");
}

/// The small flat synthetic terrain the HTTP tests register: 40 x 40 cells of 30 m at 100 m.
pub fn small_terrain_spec() -> Value {
    json!({"name": "small", "synthetic": {"cols": 40, "rows": 40, "cell_m": 30.0,
        "base": {"kind": "flat", "height_m": 100.0}}})
}
