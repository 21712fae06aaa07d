//! `POST /v1/coordination`: the arrival states, and a bad request naming the field
//! (on the router without a socket: `TestApp`, `oneshot`).

use crate::support;

use axum::http::StatusCode;
use serde_json::json;
use support::{TestApp, problem};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn coordination_endpoint() {
    let s = TestApp::start(|_| {}).await;
    let req = json!({"uavs": [{"id": "a", "track_length_m": 1000}, {"id": "b", "track_length_m": 1200}]});
    let (code, body) = s.post_json("/v1/coordination", &req).await;
    assert_eq!(code, StatusCode::OK, "{body}");
    assert_eq!(body["state"], "simultaneous");
    assert_eq!(body["arrivals"].as_array().unwrap().len(), 2);
    let far = json!({"uavs": [{"id": "a", "track_length_m": 1000}, {"id": "b", "track_length_m": 5000}],
        "interval_s": {"min": 10, "max": 100}});
    let (_, body) = s.post_json("/v1/coordination", &far).await;
    assert_eq!(body["state"], "sequential", "{body}");
    let bad = json!({"uavs": [{"id": "a", "track_length_m": -1}]});
    let (code, body) = s.post_json("/v1/coordination", &bad).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "invalid_field");
    assert_eq!(body["field"], "uavs[0].track_length_m");
    s.stop().await;
}
