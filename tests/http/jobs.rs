//! Jobs over HTTP: cancel, the event stream, time budgets, the queue limit, listing
//! and retention.

use crate::support;

use std::time::Duration;

use futures_util::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, long_mission, problem, quick_mission};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_queued_and_running() {
    let s = TestServer::start(|a| a.workers = Some(1)).await;
    let running = s.submit(&long_mission(100, 1000)).await;
    s.wait_for(&running, &["running"], Duration::from_secs(30)).await;
    let queued = s.submit(&long_mission(100, 1000)).await;
    let (code, body) = s.post_json(&format!("/v1/jobs/{queued}/cancel"), &json!({})).await;
    assert_eq!(code, StatusCode::ACCEPTED, "{body}");
    assert_eq!(body["status"], "canceled");
    let (code, body) = s.post_json(&format!("/v1/jobs/{running}/cancel"), &json!({})).await;
    assert_eq!(code, StatusCode::ACCEPTED, "{body}");
    assert_eq!(body["cancel_requested"], true);
    let job = s.wait_for(&running, &["canceled"], Duration::from_secs(10)).await;
    assert!(job["finished_at"].is_string());
    let (code, body) = s.post_json(&format!("/v1/jobs/{running}/cancel"), &json!({})).await;
    assert_eq!(code, StatusCode::CONFLICT);
    problem(&body, 409, "job_finished");
    let (code, _) = s.post_json("/v1/jobs/nope/cancel", &json!({})).await;
    assert_eq!(code, StatusCode::NOT_FOUND);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sse_streams_progress_and_ends_with_the_final_status() {
    let s = TestServer::start(|_| {}).await;
    let id = s.submit(&long_mission(20, 100)).await;
    let r = s.client.get(s.url(&format!("/v1/jobs/{id}/events"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/event-stream"));
    let mut text = String::new();
    let mut stream = r.bytes_stream();
    let read = tokio::time::timeout(Duration::from_secs(60), async {
        while let Some(chunk) = stream.next().await {
            text.push_str(&String::from_utf8_lossy(&chunk.unwrap()));
        }
    });
    read.await.expect("the stream ends when the job ends");
    let events = support::sse_events(&text);
    let progress: Vec<f64> =
        events.iter().filter(|(e, _)| *e == "progress").map(|(_, d)| d["fraction"].as_f64().unwrap()).collect();
    assert!(!progress.is_empty(), "{text}");
    assert!(progress.windows(2).all(|w| w[0] <= w[1] + 1e-9), "{progress:?}");
    let (last, data) = events.last().unwrap();
    assert_eq!(*last, "status");
    assert_eq!(data["status"], "succeeded");
    let (code, _) = s.get("/v1/jobs/nope/events").await;
    assert_eq!(code, StatusCode::NOT_FOUND);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn time_budgets_end_jobs_as_failed() {
    let s = TestServer::start(|a| a.job_timeout = 0.5).await;
    let job = s.wait_done(&s.submit(&long_mission(100, 1000)).await).await;
    assert_eq!(job["status"], "failed");
    problem(&job["error"], 422, "job_timeout");
    let mut m = long_mission(100, 1000);
    m["time_budget_s"] = json!(0.1);
    let job = s.wait_done(&s.submit(&m).await).await;
    problem(&job["error"], 422, "job_timeout");
    assert!(job["error"]["detail"].as_str().unwrap().contains("0.1"), "{job}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_full_terrain_in_use_and_listing() {
    let s = TestServer::start(|a| {
        a.workers = Some(1);
        a.max_queued = 1;
    })
    .await;
    let t = s.small_terrain().await;
    let mut long = long_mission(100, 1000);
    long["terrain_id"] = json!("demo");
    let first = s.submit(&long).await;
    s.wait_for(&first, &["running"], Duration::from_secs(30)).await;
    let second = s.submit(&quick_mission(&t, 3)).await;
    let r = s.client.post(s.url("/v1/missions")).json(&quick_mission(&t, 4)).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::SERVICE_UNAVAILABLE);
    assert!(r.headers().contains_key("retry-after"));
    let body: Value = r.json().await.unwrap();
    problem(&body, 503, "queue_full");
    let r = s.client.delete(s.url(&format!("/v1/terrains/{t}"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CONFLICT);
    problem(&r.json().await.unwrap(), 409, "terrain_in_use");
    let (_, list) = s.get("/v1/jobs?limit=1").await;
    assert_eq!(list["jobs"][0]["id"], second.as_str(), "newest first");
    let cursor = list["next_cursor"].as_str().unwrap().to_string();
    let (_, page2) = s.get(&format!("/v1/jobs?limit=1&cursor={cursor}")).await;
    assert_eq!(page2["jobs"][0]["id"], first.as_str());
    assert!(page2["next_cursor"].is_null());
    let (_, running) = s.get("/v1/jobs?status=running").await;
    assert_eq!(running["jobs"].as_array().unwrap().len(), 1);
    s.post_json(&format!("/v1/jobs/{first}/cancel"), &json!({})).await;
    s.wait_done(&second).await;
    let r = s.client.delete(s.url(&format!("/v1/terrains/{t}"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn finished_jobs_are_deleted_after_retention() {
    let s = TestServer::start(|a| a.retention = 0.3).await;
    let t = s.small_terrain().await;
    let id = s.submit(&quick_mission(&t, 9)).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded");
    let mut gone = false;
    for _ in 0..100 {
        tokio::time::sleep(Duration::from_millis(50)).await;
        if s.get(&format!("/v1/jobs/{id}")).await.0 == StatusCode::NOT_FOUND {
            gone = true;
            break;
        }
    }
    assert!(gone, "a finished job outlived its retention");
    assert_eq!(s.get(&format!("/v1/terrains/{t}")).await.0, StatusCode::OK, "terrains are not purged");
    s.stop().await;
}
