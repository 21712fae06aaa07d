//! What clients see while the server shuts down: the container health check
//! (`uav-planner healthcheck`, which asks `/livez`) stays healthy while `/readyz`
//! is 503, and an event stream on a job that goes back to the queue ends with a
//! `status` `queued` event that says the job will resume.

use crate::support;

use std::time::Duration;

use futures_util::StreamExt;
use reqwest::StatusCode;
use support::{TestServer, long_mission};
use uav_planner::service::api::jobs::RESUME_NOTE;

/// Runs `uav-planner healthcheck --listen addr`; true when it exits 0.
async fn healthcheck(addr: String) -> bool {
    tokio::task::spawn_blocking(move || {
        std::process::Command::new(env!("CARGO_BIN_EXE_uav-planner"))
            .args(["healthcheck", "--listen", &addr])
            .output()
            .unwrap()
            .status
            .success()
    })
    .await
    .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_drained_job_ends_its_stream_with_queued_and_the_health_check_stays_up() {
    let s = TestServer::start(|a| a.drain_budget = 1.5).await;
    let addr = s.base.trim_start_matches("http://").to_string();
    assert!(healthcheck(addr.clone()).await, "healthy while serving");
    let id = s.submit(&long_mission(100, 1000)).await;
    s.wait_for(&id, &["running"], Duration::from_secs(30)).await;
    let r = s.client.get(s.url(&format!("/v1/jobs/{id}/events"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let reader = tokio::spawn(async move {
        let mut text = String::new();
        let mut stream = r.bytes_stream();
        while let Some(Ok(chunk)) = stream.next().await {
            text.push_str(&String::from_utf8_lossy(&chunk));
        }
        text
    });
    let base = s.base.clone();
    let stopper = tokio::spawn(async move { s.stop().await });
    tokio::time::sleep(Duration::from_millis(300)).await;
    let ready = reqwest::get(format!("{base}/readyz")).await.unwrap();
    assert_eq!(ready.status(), StatusCode::SERVICE_UNAVAILABLE, "draining");
    assert!(healthcheck(addr.clone()).await, "a draining server is alive: the container must not restart it");

    let text = tokio::time::timeout(Duration::from_secs(30), reader).await.expect("the stream ends").unwrap();
    let events = support::sse_events(&text);
    let (last, data) = events.last().unwrap_or_else(|| panic!("no events: {text}"));
    assert_eq!(last, "status", "{text}");
    assert_eq!(data["status"], "queued", "{text}");
    assert_eq!(data["id"], id.as_str());
    assert_eq!(data["note"], RESUME_NOTE, "{text}");
    stopper.await.unwrap();
    assert!(!healthcheck(addr).await, "nothing listens after the stop");
}
