//! Hostile and lenient input over HTTP: every numeric field has a range, ids are
//! path-safe and unique, and the JSON is read strictly (no trailing data, no arrays
//! for objects). Each refusal names the field. On the router without a socket
//! (`TestApp`, `oneshot`): these are the handlers' and extractors' answers.

use crate::support;

use std::time::Duration;

use axum::http::StatusCode;
use serde_json::{Value, json};
use support::{TestApp, quick_mission};

fn assert_invalid(status: StatusCode, body: &Value, field: &str) {
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    assert_eq!(body["code"], "invalid_field", "{body}");
    assert_eq!(body["field"], field, "{body}");
}

async fn post_raw(s: &TestApp, path: &str, body: &str) -> (StatusCode, Value) {
    s.post_raw(path, "application/json", body.to_string()).await
}

/// Sets the value at a JSON pointer whose parent exists (`planner` is added when missing).
fn set(doc: &mut Value, pointer: &str, value: Value) {
    let (parent, key) = pointer.rsplit_once('/').unwrap();
    let parent = if parent.is_empty() {
        doc
    } else {
        if doc.pointer(parent).is_none() {
            doc[parent.trim_start_matches('/')] = json!({});
        }
        doc.pointer_mut(parent).unwrap()
    };
    parent[key] = value;
}

fn synthetic(base: Value) -> Value {
    json!({"name": "s", "synthetic": {"cols": 20, "rows": 20, "cell_m": 30.0, "base": base}})
}

fn fractal(octaves: u64) -> Value {
    json!({"kind": "fractal", "height_m": 0, "relief_m": 100, "wavelength_m": 1000,
        "octaves": octaves, "persistence": 0.5, "seed": 1})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn synthetic_parameters_are_bounded() {
    let s = TestApp::start(|_| {}).await;
    // 4e9 octaves pinned a CPU for good; now a quick 422 naming the field.
    let hostile = synthetic(fractal(4_000_000_000));
    let answer = tokio::time::timeout(Duration::from_secs(30), s.post_json("/v1/terrains", &hostile));
    let (status, body) = answer.await.expect("answered, not stuck generating");
    assert_invalid(status, &body, "synthetic.base.octaves");
    let (status, body) = s.post_json("/v1/terrains", &synthetic(fractal(17))).await;
    assert_invalid(status, &body, "synthetic.base.octaves");
    let (status, body) = s.post_json("/v1/terrains", &synthetic(fractal(16))).await;
    assert_eq!(status, StatusCode::CREATED, "{body}");
    // A blank ?name= is refused with a JSON body too (schemathesis found it ignored).
    let (status, body) = s.post_json("/v1/terrains?name=%0C", &synthetic(fractal(2))).await;
    assert_invalid(status, &body, "name");
    let mut peaks = synthetic(json!({"kind": "flat", "height_m": 0}));
    peaks["synthetic"]["peaks"] =
        json!(vec![json!({"center": {"x": 1, "y": 1}, "height_m": 5, "spread_m": {"x": 9, "y": 9}}); 101]);
    let (status, body) = s.post_json("/v1/terrains", &peaks).await;
    assert_invalid(status, &body, "synthetic.peaks");
    let mut wide = synthetic(json!({"kind": "flat", "height_m": 0}));
    wide["synthetic"]["cols"] = json!(2001);
    let (status, body) = s.post_json("/v1/terrains", &wide).await;
    assert_invalid(status, &body, "synthetic.cols");
    let mut tiny = synthetic(json!({"kind": "flat", "height_m": 0}));
    tiny["synthetic"]["cell_m"] = json!(5e-324);
    let (status, body) = s.post_json("/v1/terrains", &tiny).await;
    assert_invalid(status, &body, "synthetic.cell_m");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mission_numbers_outside_their_range_are_named() {
    let s = TestApp::start(|_| {}).await;
    let t = s.small_terrain().await;
    for (path, value, field) in [
        ("/time_budget_s", json!(0), "time_budget_s"),
        ("/planner/seed", json!(1u64 << 53), "planner.seed"),
        ("/planner/abc_limit", json!(1_000_001), "planner.abc_limit"),
        ("/uavs/1/speed_mps", json!({"min": 0.01, "max": 1}), "uavs[1].speed_mps.min"),
        ("/uavs/0/start", json!({"x": 50, "y": 2e8}), "uavs[0].start.y"),
        ("/threats/0/radius_m", json!(1e7), "threats[0].radius_m"),
        ("/constraints/max_altitude_m", json!(1e9), "constraints.max_altitude_m"),
        ("/coordination/interval_s", json!({"min": 0, "max": 1e6}), "coordination.interval_s.max"),
    ] {
        let mut m = quick_mission(&t, 1);
        set(&mut m, path, value);
        let (status, body) = s.post_json("/v1/missions", &m).await;
        assert_invalid(status, &body, field);
    }
    let mut m = quick_mission(&t, 1);
    m["threats"] = json!(vec![json!({"center": {"x": 600, "y": 600}, "radius_m": 50}); 101]);
    let (status, body) = s.post_json("/v1/missions", &m).await;
    assert_invalid(status, &body, "threats");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ids_are_path_safe_and_unique() {
    let s = TestApp::start(|_| {}).await;
    let t = s.small_terrain().await;
    let zone = |id: &str| json!({"id": id, "center": {"x": 600, "y": 900}, "radius_m": 50});
    let threat = |id: Option<&str>| json!({"id": id, "center": {"x": 600, "y": 600}, "radius_m": 50});
    let cases = [
        ("/uavs/1/id", json!("b/../../x"), "uavs[1].id"),
        ("/uavs/1/id", json!(".."), "uavs[1].id"),
        ("/uavs/1/id", json!("x".repeat(65)), "uavs[1].id"),
        ("/threats", json!([threat(Some("a b"))]), "threats[0].id"),
        ("/threats", json!([threat(Some("T1")), threat(Some("T1"))]), "threats[1].id"),
        // The second threat's default id is T2, which the first one took.
        ("/threats", json!([threat(Some("T2")), threat(None)]), "threats[1].id"),
        ("/no_fly_zones", json!([zone("z%2F")]), "no_fly_zones[0].id"),
        ("/no_fly_zones", json!([zone("z"), zone("z")]), "no_fly_zones[1].id"),
    ];
    for (path, value, field) in cases {
        let mut m = quick_mission(&t, 1);
        set(&mut m, path, value);
        let (status, body) = s.post_json("/v1/missions", &m).await;
        assert_invalid(status, &body, field);
    }
    let bad = json!({"uavs": [{"id": "a/b", "track_length_m": 1000}]});
    let (status, body) = s.post_json("/v1/coordination", &bad).await;
    assert_invalid(status, &body, "uavs[0].id");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn json_is_read_strictly() {
    let s = TestApp::start(|_| {}).await;
    let t = s.small_terrain().await;
    let m = quick_mission(&t, 1).to_string();
    let (status, body) = post_raw(&s, "/v1/missions", &format!("{m}}}}} garbage")).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_eq!(body["code"], "malformed_json");
    let (status, body) = post_raw(&s, "/v1/coordination", r#"{"uavs":[{"id":"a","track_length_m":9}]} {}"#).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    assert_eq!(body["code"], "malformed_json");
    // Trailing whitespace is no data.
    let (status, body) = post_raw(&s, "/v1/coordination", "{\"uavs\":[{\"id\":\"a\",\"track_length_m\":9}]}\n ").await;
    assert_eq!(status, StatusCode::OK, "{body}");

    let mut m = quick_mission(&t, 1);
    m["target"] = json!([1100, 1100]);
    let (status, body) = s.post_json("/v1/missions", &m).await;
    assert_invalid(status, &body, "target");
    let mut m = quick_mission(&t, 1);
    m["uavs"][1] = json!(["b", [1100, 80]]);
    let (status, body) = s.post_json("/v1/missions", &m).await;
    assert_invalid(status, &body, "uavs[1]");
    let mut m = quick_mission(&t, 1);
    m["coordination"] = json!([{"min": 0, "max": 60}]);
    let (status, body) = s.post_json("/v1/missions", &m).await;
    assert_invalid(status, &body, "coordination");
    let c = json!({"uavs": [{"id": "a", "track_length_m": 9, "speed_mps": [1, 2]}]});
    let (status, body) = s.post_json("/v1/coordination", &c).await;
    assert_invalid(status, &body, "uavs[0].speed_mps");
    let mut t = synthetic(json!({"kind": "flat", "height_m": 0}));
    t["synthetic"]["origin"] = json!([0, 0]);
    let (status, body) = s.post_json("/v1/terrains", &t).await;
    assert_invalid(status, &body, "synthetic.origin");
    s.stop().await;
}

/// `{"a": 1, "a": 2}` reads as `a = 2` in serde: a proxy reading the first would see
/// another mission. Every JSON body refuses a key named twice, naming its path.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_key_named_twice_in_one_object_is_refused_naming_it() {
    let s = TestApp::start(|_| {}).await;
    let t = s.small_terrain().await;
    let m = quick_mission(&t, 1).to_string();
    let twice = m.replacen(r#""x":50.0"#, r#""x":50.0,"x":900.0"#, 1);
    assert_ne!(twice, m, "the mission has uavs[0].start.x");
    let (status, body) = post_raw(&s, "/v1/missions", &twice).await;
    assert_invalid(status, &body, "uavs[0].start.x");
    let escaped = m.replacen(r#""terrain_id":"#, r#""terrain_id":"demo","terrain_\u0069d":"#, 1);
    let (status, body) = post_raw(&s, "/v1/missions", &escaped).await;
    assert_invalid(status, &body, "terrain_id");
    let mut zones = quick_mission(&t, 1);
    zones["no_fly_zones"] = json!({"type": "FeatureCollection", "features": [{"type": "Feature",
        "properties": {"id": "z"}, "geometry": {"type": "Polygon",
        "coordinates": [[[8.5, 47.3], [8.6, 47.3], [8.6, 47.4], [8.5, 47.3]]]}}]});
    let zones = zones.to_string().replacen(r#""id":"z""#, r#""id":"z","id":"w""#, 1);
    let (status, body) = post_raw(&s, "/v1/missions", &zones).await;
    assert_invalid(status, &body, "no_fly_zones.features[0].properties.id");
    let (_, jobs) = s.get("/v1/jobs").await;
    assert_eq!(jobs["jobs"].as_array().map(Vec::len), Some(0), "no job was queued: {jobs}");

    let terrain = r#"{"name":"s","synthetic":{"cols":20,"rows":20,"cols":4000,"cell_m":30.0,"base":{"kind":"flat","height_m":0}}}"#;
    let (status, body) = post_raw(&s, "/v1/terrains", terrain).await;
    assert_invalid(status, &body, "synthetic.cols");
    let c = r#"{"uavs":[{"id":"a","track_length_m":9},{"id":"b","track_length_m":9,"id":"a"}]}"#;
    let (status, body) = post_raw(&s, "/v1/coordination", c).await;
    assert_invalid(status, &body, "uavs[1].id");
    // The same key in sibling objects is no duplicate.
    let c = r#"{"uavs":[{"id":"a","track_length_m":9},{"id":"b","track_length_m":9}]}"#;
    let (status, body) = post_raw(&s, "/v1/coordination", c).await;
    assert_eq!(status, StatusCode::OK, "{body}");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_served_schema_gives_this_servers_limits() {
    let s = TestApp::start(|a| {
        a.limits.max_population = 100;
        a.limits.max_uavs = 3;
    })
    .await;
    let (status, doc) = s.get("/openapi.json").await;
    assert_eq!(status, StatusCode::OK);
    let schemas = &doc["components"]["schemas"];
    assert_eq!(schemas["Planner"]["properties"]["population"]["maximum"], 100);
    assert_eq!(schemas["Planner"]["properties"]["runs"]["maximum"], 200);
    assert_eq!(schemas["Mission"]["properties"]["uavs"]["maxItems"], 3);
    s.stop().await;
}
