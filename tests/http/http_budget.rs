//! Hostile input over HTTP: a job on the worst grid an upload may have, or with
//! the most threat mountains a mission may have, ends within its time budget and on cancel; a
//! coordination answer stays linear in the UAV count; a job failing inside its
//! coordination names a field the client sent; an export ends at its deadline.

use crate::support;

use std::time::{Duration, Instant};

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::TestServer;

/// Slack over a job's time budget for it to reach a terminal state (the work
/// between two polls of the cancel flag, storing the outcome, a loaded machine).
const SLACK: Duration = Duration::from_secs(10);

/// The thinnest cells an upload may have (0.01 m, aspect ratio 100; a hair above
/// 0.01 m so that the grid's own rounding of the Surfer extents keeps it in bounds)
/// on a strip `cols` long and 2 rows high, as Surfer text (two bytes a cell).
fn thin_strip_dsaa(cols: usize) -> Vec<u8> {
    let (dx, dy) = (1.0, 0.010_000_000_1);
    let mut text = format!(
        "DSAA\n{cols} 2\n{} {}\n{} {}\n0 0\n",
        dx / 2.0,
        dx / 2.0 + dx * (cols - 1) as f64,
        dy / 2.0,
        dy / 2.0 + dy
    );
    text.reserve(cols * 4);
    for _ in 0..2 {
        for _ in 0..cols {
            text.push_str("0\n");
        }
    }
    text.into_bytes()
}

async fn upload(s: &TestServer, name: &str, bytes: Vec<u8>) -> Value {
    let r = s.client.post(s.url(&format!("/v1/terrains?name={name}"))).body(bytes).send().await.unwrap();
    let status = r.status();
    let body: Value = r.json().await.unwrap();
    assert_eq!(status, StatusCode::CREATED, "{body}");
    body
}

/// A mission from one end of the strip to the other.
fn strip_mission(terrain_id: &str, cols: usize, planner: Value, budget_s: f64) -> Value {
    json!({
        "terrain_id": terrain_id,
        "target": {"x": cols as f64 - 0.5, "y": 0.015},
        "uavs": [{"id": "a", "start": {"x": 0.5, "y": 0.005}}],
        "constraints": {"smoothing_cells": 0},
        "planner": planner,
        "time_budget_s": budget_s,
    })
}

/// Waits for the end of a job that must end by `by`; returns it.
async fn ends_by(s: &TestServer, id: &str, by: Duration) -> Value {
    s.wait_for(id, &["succeeded", "failed", "canceled"], by).await
}

fn timed_out_or_succeeded(job: &Value) {
    match job["status"].as_str() {
        Some("succeeded") => {}
        Some("failed") => assert_eq!(job["error"]["code"], "job_timeout", "{job}"),
        _ => panic!("unexpected end: {job}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_on_the_thinnest_grid_ends_within_its_time_budget_and_on_cancel() {
    let s = TestServer::start(|a| a.limits.max_upload_bytes = 64 << 20).await;
    let cols = 4_000_000;
    let terrain = upload(&s, "thin", thin_strip_dsaa(cols)).await;
    let tid = terrain["id"].as_str().unwrap();
    let hybrid = json!({"algorithm": "hybrid", "population": 1000, "iterations": 5000, "waypoints": 1,
        "runs": 2, "seed": 3});
    for planner in [json!({"algorithm": "astar"}), hybrid.clone()] {
        let budget = 1.0;
        let t0 = Instant::now();
        let id = s.submit(&strip_mission(tid, cols, planner.clone(), budget)).await;
        let job = ends_by(&s, &id, Duration::from_secs_f64(budget) + SLACK).await;
        eprintln!("{planner}: {} after {:?}", job["status"], t0.elapsed());
        timed_out_or_succeeded(&job);
    }
    // Cancel: a long budget, canceled while it runs, ends promptly.
    let id = s.submit(&strip_mission(tid, cols, hybrid, 600.0)).await;
    s.wait_for(&id, &["running"], Duration::from_secs(30)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let t0 = Instant::now();
    let (code, body) = s.post_json(&format!("/v1/jobs/{id}/cancel"), &json!({})).await;
    assert_eq!(code, StatusCode::ACCEPTED, "{body}");
    let job = ends_by(&s, &id, SLACK).await;
    eprintln!("canceled after {:?}", t0.elapsed());
    assert_eq!(job["status"], "canceled", "{job}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_most_threat_mountains_on_the_largest_synthetic_terrain_do_not_outlast_the_budget() {
    let s = TestServer::start(|a| a.limits.max_json_bytes = 8 << 20).await;
    let spec = json!({"name": "square", "synthetic": {"cols": 2000, "rows": 2000, "cell_m": 5.0,
        "base": {"kind": "flat", "height_m": 100.0}}});
    let (code, body) = s.post_json("/v1/terrains", &spec).await;
    assert_eq!(code, StatusCode::CREATED, "{body}");
    let tid = body["id"].as_str().unwrap();
    // The most threats a mission may have (100; 20,000 outlasted the budget before
    // the fusion polled the flag, and are now refused at submit), as low wide peaks
    // of weight 0: only their fusion costs time (cells x peaks).
    let threats: Vec<Value> = (0..100)
        .map(|k| {
            let (x, y) = ((k % 10) as f64 * 1000.0 + 5.0, (k / 10) as f64 * 1000.0 + 5.0);
            json!({"center": {"x": x, "y": y}, "weight": 0,
                "peak": {"height_m": 1.0, "spread_m": {"x": 2000.0, "y": 2000.0}}})
        })
        .collect();
    let mission = json!({
        "terrain_id": tid,
        "target": {"x": 9000.0, "y": 9000.0},
        "uavs": [{"id": "a", "start": {"x": 500.0, "y": 500.0}}],
        "threats": threats,
        "planner": {"algorithm": "astar"},
        "time_budget_s": 1.0,
    });
    let t0 = Instant::now();
    let id = s.submit(&mission).await;
    let job = ends_by(&s, &id, Duration::from_secs(1) + SLACK).await;
    eprintln!("{} after {:?}", job["status"], t0.elapsed());
    timed_out_or_succeeded(&job);
    s.stop().await;
}

/// `n` UAVs at one fixed speed each, arriving 10 s apart: every pair of windows
/// is disjoint, and with `dt <= 1` no sequence works either.
fn disjoint_fleet(n: usize) -> Value {
    let uavs: Vec<Value> = (0..n)
        .map(|k| {
            json!({"id": format!("u{k}"), "track_length_m": 1000.0 * (k + 1) as f64,
            "speed_mps": {"min": 100.0, "max": 100.0}})
        })
        .collect();
    json!({"uavs": uavs, "interval_s": {"min": 0.0, "max": 1.0}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn coordination_answers_in_space_linear_in_the_uavs_and_names_the_limit() {
    let n = 2000;
    let s = TestServer::start(|a| a.limits.max_uavs = n).await;
    let r = s.client.post(s.url("/v1/coordination")).json(&disjoint_fleet(n)).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let bytes = r.bytes().await.unwrap();
    let body: Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(body["state"], "infeasible");
    let conflicts = body["conflicts"].as_array().unwrap();
    assert!(conflicts.len() <= 2 * n, "{} conflicts", conflicts.len());
    let pairs: u64 = conflicts.iter().filter_map(|c| c["pair_count"].as_u64()).sum();
    assert_eq!(pairs, (n * (n - 1) / 2) as u64, "every disjoint pair is counted");
    assert!(bytes.len() < 1000 * n, "{} bytes for {n} UAVs", bytes.len());

    let (code, body) = s.post_json("/v1/coordination", &disjoint_fleet(n + 1)).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    assert_eq!(body["code"], "limit_exceeded");
    assert_eq!(body["limit"], "max_uavs");
    assert_eq!(body["field"], "uavs");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_start_on_the_target_fails_the_job_naming_the_start() {
    let s = TestServer::start(|_| {}).await;
    let tid = s.small_terrain().await;
    let mission = json!({
        "terrain_id": tid,
        "target": {"x": 600.0, "y": 600.0},
        "uavs": [{"id": "a", "start": {"x": 50.0, "y": 60.0}}, {"id": "b", "start": {"x": 600.0, "y": 600.0}}],
        "planner": {"algorithm": "astar"}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "failed", "{job}");
    assert_eq!(job["error"]["code"], "invalid_field", "{job}");
    assert_eq!(job["error"]["field"], "uavs[1].start", "{job}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_export_past_its_deadline_answers_export_timeout() {
    // No time at all for exports: each one ends with the problem, none runs on.
    let s = TestServer::start(|a| a.export_timeout = 0.0).await;
    let tid = s.small_terrain().await;
    let id = s.submit(&support::quick_mission(&tid, 1)).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    for path in ["render.svg", "render.png", "tracks.geojson", "layers/threat.asc", "layers/surface.asc"] {
        let (code, body) = s.get(&format!("/v1/jobs/{id}/{path}")).await;
        assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY, "{path}: {body}");
        assert_eq!(body["code"], "export_timeout", "{path}: {body}");
        assert_eq!(body["limit"], "export_timeout", "{path}: {body}");
    }
    s.stop().await;
    // The default deadline leaves ordinary exports alone.
    let s = TestServer::start(|_| {}).await;
    let tid = s.small_terrain().await;
    let id = s.submit(&support::quick_mission(&tid, 1)).await;
    s.wait_done(&id).await;
    let (code, _) = s.get(&format!("/v1/jobs/{id}/layers/threat.asc")).await;
    assert_eq!(code, StatusCode::OK);
    s.stop().await;
}
