//! Refused requests name what is wrong: malformed JSON, the wrong media type, each
//! invalid mission field, limits, unknown jobs and methods. On the router without a
//! socket (`TestApp`, `oneshot`): these are the handlers' and extractors' answers.

use crate::support;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use serde_json::{Value, json};
use support::{TestApp, problem, quick_mission};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mission_errors_name_the_field() {
    let s = TestApp::start(|a| a.limits.max_json_bytes = 4096).await;
    let t = s.small_terrain().await;
    let post_raw = |body: &'static str, ct: &'static str| s.post_raw("/v1/missions", ct, body);
    let (status, body) = post_raw("{\"target\": ", "application/json").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    problem(&body, 400, "malformed_json");
    let (status, body) = post_raw("{}", "text/plain").await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    problem(&body, 415, "unsupported_media_type");
    let (status, body) = post_raw(r#"{"target": {"x": 1, "y": NaN}, "uavs": []}"#, "application/json").await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "invalid_field");
    assert_eq!(body["field"], "target.y");

    let cases: Vec<(Value, &str, &str)> = vec![
        (
            {
                let mut m = quick_mission(&t, 1);
                m["speed"] = json!(3);
                m
            },
            "invalid_field",
            "speed",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["uavs"][1]["start"]["z"] = json!(3);
                m
            },
            "invalid_field",
            "uavs[1].start.z",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["uavs"][0]["start"]["x"] = json!(-5000.0);
                m
            },
            "out_of_bounds",
            "uavs[0].start",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["target"] = json!({"x": 1e7, "y": 0});
                m
            },
            "out_of_bounds",
            "target",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["uavs"] = json!([]);
                m
            },
            "invalid_field",
            "uavs",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["planner"]["runs"] = json!(100_000);
                m
            },
            "limit_exceeded",
            "planner.runs",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["terrain_id"] = json!("nope");
                m
            },
            "unknown_terrain",
            "terrain_id",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["cost"]["threat_weight"] = json!(2.0);
                m
            },
            "invalid_field",
            "cost.threat_weight",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["uavs"][0]["id"] = json!(7);
                m
            },
            "invalid_field",
            "uavs[0].id",
        ),
        (
            {
                let mut m = quick_mission(&t, 1);
                m["planner"]["algorithm"] = Value::Null;
                m
            },
            "invalid_field",
            "planner.algorithm",
        ),
    ];
    for (mission, code, field) in cases {
        let (status, body) = s.post_json("/v1/missions", &mission).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{field}: {body}");
        problem(&body, 422, code);
        assert_eq!(body["field"], field, "{body}");
    }
    let mut big = quick_mission(&t, 1);
    big["threats"] = json!(vec![json!({"center": {"x": 1, "y": 1}, "radius_m": 1}); 200]);
    let (status, body) = s.post_json("/v1/missions", &big).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
    problem(&body, 413, "payload_too_large");
    assert_eq!(body["limit"], "max_json_bytes");
    let (code, body) = s.get("/v1/jobs/j_nope").await;
    assert_eq!(code, StatusCode::NOT_FOUND);
    problem(&body, 404, "not_found");
    let (code, body) = s.get("/v1/jobs?limit=0").await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "invalid_field");
    assert_eq!(body["field"], "limit");
    let (code, _) = s.get("/v1/jobs?status=exploded").await;
    assert_eq!(code, StatusCode::BAD_REQUEST);
    let r = s.send(Request::put("/v1/missions").body(Body::empty()).unwrap()).await;
    assert_eq!(r.status(), StatusCode::METHOD_NOT_ALLOWED);
    s.stop().await;
}
