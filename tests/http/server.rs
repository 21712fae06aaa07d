//! The server itself: API keys (on the router, `TestApp`), probes, metrics and docs,
//! restarts and draining, a `kill -9` of the built binary, and load shedding.

use crate::support;

use std::time::Duration;

use axum::body::Body;
use axum::http::{Request, header};
use reqwest::StatusCode;
use serde_json::Value;
use support::{TestApp, TestServer, json_of, long_mission, problem, quick_mission};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn api_keys() {
    let s = TestApp::start(|a| a.api_keys = vec!["s3cret".into(), "other".into()]).await;
    let jobs = |key: &str| {
        let req = Request::get("/v1/jobs");
        let req = if key.is_empty() { req } else { req.header(header::AUTHORIZATION, format!("Bearer {key}")) };
        req.body(Body::empty()).unwrap()
    };
    let r = s.send(jobs("")).await;
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    assert!(r.headers()["www-authenticate"].to_str().unwrap().starts_with("Bearer"));
    problem(&json_of(r).await.1, 401, "unauthorized");
    assert_eq!(s.send(jobs("wrong")).await.status(), StatusCode::UNAUTHORIZED);
    assert_eq!(s.send(jobs("other")).await.status(), StatusCode::OK);
    let (code, _) = s.get("/livez").await;
    assert_eq!(code, StatusCode::OK, "probes stay open");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn probes_metrics_openapi_and_docs() {
    let s = TestServer::start(|_| {}).await;
    assert_eq!(s.get("/livez").await.0, StatusCode::OK);
    assert_eq!(s.get("/readyz").await.0, StatusCode::OK);
    let t = s.small_terrain().await;
    s.wait_done(&s.submit(&quick_mission(&t, 7)).await).await;
    // Another seed on the same terrain, threats and constraints: the surface the
    // first job built is taken from the replica's cache.
    s.wait_done(&s.submit(&quick_mission(&t, 8)).await).await;
    let text = s.client.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    for needle in [
        "uav_jobs{status=\"succeeded\"} 2",
        "uav_queue_depth 0",
        "uav_job_duration_seconds_count{status=\"succeeded\"} 2",
        "uav_job_phase_duration_seconds_count{phase=\"planning\"}",
        "uav_http_requests_total{method=\"POST\",route=\"/v1/missions\",status=\"202\"} 2",
        "uav_surfaces_total{outcome=\"reused\"} 1\nuav_surfaces_total{outcome=\"built\"} 1\n",
    ] {
        assert!(text.contains(needle), "{needle} missing from\n{text}");
    }
    let (code, spec) = s.get("/openapi.json").await;
    assert_eq!(code, StatusCode::OK);
    assert!(spec["paths"]["/v1/jobs/{id}/events"].is_object());
    let html = s.client.get(s.url("/docs")).send().await.unwrap().text().await.unwrap();
    assert!(html.contains("/docs/swagger-ui-bundle.js") && !html.contains("https://"), "offline page");
    let js = s.client.get(s.url("/docs/swagger-ui-bundle.js")).send().await.unwrap();
    assert_eq!(js.status(), StatusCode::OK);
    assert!(js.bytes().await.unwrap().len() > 100_000);
    let r = s.client.get(s.url("/livez")).send().await.unwrap();
    assert!(r.headers().contains_key("x-request-id"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn restart_keeps_terrains_and_jobs_and_requeues_unfinished() {
    let s = TestServer::start(|a| a.drain_budget = 0.0).await;
    let t = s.small_terrain().await;
    let done = s.submit(&quick_mission(&t, 8)).await;
    let done_job = s.wait_done(&done).await;
    let long = s.submit(&long_mission(30, 300)).await;
    s.wait_for(&long, &["running"], Duration::from_secs(30)).await;
    let dir = s.stop().await.unwrap();
    let s = TestServer::start_in(dir.path(), |_| {}).await;
    let (code, terrain) = s.get(&format!("/v1/terrains/{t}")).await;
    assert_eq!(code, StatusCode::OK, "{terrain}");
    let (_, again) = s.get(&format!("/v1/jobs/{done}")).await;
    assert_eq!(again["result"].to_string(), done_job["result"].to_string());
    let job = s.wait_done(&long).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["attempts"], 2, "requeued by the drain, run again");
    s.stop().await;
    drop(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn readyz_turns_503_while_draining() {
    let s = TestServer::start(|a| a.drain_budget = 3.0).await;
    let id = s.submit(&long_mission(100, 1000)).await;
    s.wait_for(&id, &["running"], Duration::from_secs(30)).await;
    let base = s.base.clone();
    let stopper = tokio::spawn(async move { s.stop().await });
    tokio::time::sleep(Duration::from_millis(300)).await;
    let r = reqwest::get(format!("{base}/readyz")).await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    let r = reqwest::Client::new().post(format!("{base}/v1/missions")).json(&long_mission(1, 1)).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert!(r.headers().contains_key("retry-after"));
    stopper.await.unwrap();
}

mod process {
    //! The built binary as a child process: `kill -9` and SIGTERM.
    use std::process::{Child, Command, Stdio};

    use super::*;

    fn free_port() -> u16 {
        std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
    }

    fn spawn(dir: &std::path::Path, port: u16) -> Child {
        Command::new(env!("CARGO_BIN_EXE_uav-planner"))
            .args(["serve", "--listen", &format!("127.0.0.1:{port}"), "--workers", "2", "--data-dir"])
            .arg(dir)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    }

    async fn wait_ready(base: &str) {
        for _ in 0..300 {
            if let Ok(r) = reqwest::get(format!("{base}/readyz")).await
                && r.status() == StatusCode::OK
            {
                return;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        panic!("server at {base} never became ready");
    }

    async fn job(base: &str, id: &str) -> Value {
        reqwest::get(format!("{base}/v1/jobs/{id}")).await.unwrap().json().await.unwrap()
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn kill_9_while_running_then_the_job_completes() {
        let dir = tempfile::tempdir().unwrap();
        let port = free_port();
        let base = format!("http://127.0.0.1:{port}");
        let mut child = spawn(dir.path(), port);
        wait_ready(&base).await;
        let r = reqwest::Client::new().post(format!("{base}/v1/missions")).json(&long_mission(30, 300)).send();
        let receipt: Value = r.await.unwrap().json().await.unwrap();
        let id = receipt["id"].as_str().unwrap().to_string();
        for _ in 0..600 {
            if job(&base, &id).await["status"] == "running" {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        assert_eq!(job(&base, &id).await["status"], "running");
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let mut child = spawn(dir.path(), port);
        wait_ready(&base).await;
        let mut last = Value::Null;
        for _ in 0..1200 {
            last = job(&base, &id).await;
            if last["status"] == "succeeded" {
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        assert_eq!(last["status"], "succeeded", "{last}");
        assert_eq!(last["attempts"], 2);
        // SIGTERM: graceful, exit 0.
        unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
        let status = child.wait().unwrap();
        assert!(status.success(), "{status:?}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn load_shedding_answers_429() {
    let s = TestServer::start(|a| a.max_inflight = 1).await;
    let (tx, rx) = tokio::sync::mpsc::channel::<Result<Vec<u8>, std::io::Error>>(1);
    tx.send(Ok(b"ncols 2\n".to_vec())).await.unwrap();
    let stream = futures_util::stream::unfold(rx, |mut rx| async move { rx.recv().await.map(|x| (x, rx)) });
    let slow = s.client.post(s.url("/v1/terrains")).body(reqwest::Body::wrap_stream(stream)).send();
    let slow = tokio::spawn(slow);
    // Before any poll: a poll served first would have the upload refused instead.
    support::until_all_taken(&s.state().inflight).await;
    let mut shed = None;
    for _ in 0..100 {
        tokio::time::sleep(Duration::from_millis(20)).await;
        let r = s.client.get(s.url("/v1/terrains")).send().await.unwrap();
        if r.status() == StatusCode::TOO_MANY_REQUESTS {
            shed = Some(r);
            break;
        }
    }
    let r = shed.expect("a second request while one is in flight is shed");
    assert_eq!(r.headers()["retry-after"], "1");
    let body: Value = r.json().await.unwrap();
    problem(&body, 429, "too_many_requests");
    assert_eq!(body["limit"], "max_inflight");
    assert_eq!(s.get("/livez").await.0, StatusCode::OK, "the probes are outside the limit");
    drop(tx);
    let done = slow.await.unwrap().unwrap();
    assert_eq!(
        done.status(),
        StatusCode::UNPROCESSABLE_ENTITY,
        "the held upload finished normally (a truncated header)"
    );
    assert_eq!(s.get("/livez").await.0, StatusCode::OK);
    s.stop().await;
}
