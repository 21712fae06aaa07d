//! HTTP integration tests against the real server on a loopback port.
//!
//! Run in release (the planner is slow in debug): `cargo test --release --test http`.

mod support;

use std::time::Duration;

use futures_util::StreamExt;
use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, example, long_mission, quick_mission, root};

fn problem(body: &Value, status: u16, code: &str) {
    assert_eq!(body["status"], status, "{body}");
    assert_eq!(body["code"], code, "{body}");
    assert!(body["type"].as_str().unwrap().ends_with(code), "{body}");
    assert!(body["title"].is_string() && body["detail"].is_string(), "{body}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn uploads_every_fixture_format_and_deletes() {
    let s = TestServer::start(|_| {}).await;
    let manifest: Value =
        serde_json::from_slice(&std::fs::read(root().join("tests/fixtures/dem/manifest.json")).unwrap()).unwrap();
    let mut formats = std::collections::BTreeSet::new();
    for set in manifest["sets"].as_array().unwrap() {
        for (gdal, file) in set["files"].as_object().unwrap() {
            let bytes = std::fs::read(root().join("tests/fixtures/dem").join(file.as_str().unwrap())).unwrap();
            let r = s
                .client
                .post(s.url(&format!("/v1/terrains?name={gdal}")))
                .header("content-type", "application/octet-stream")
                .body(bytes.clone())
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), StatusCode::CREATED, "{file}");
            let location = r.headers()["location"].to_str().unwrap().to_string();
            let t: Value = r.json().await.unwrap();
            assert_eq!(location, format!("/v1/terrains/{}", t["id"].as_str().unwrap()));
            assert_eq!(t["name"], gdal.as_str());
            assert_eq!(t["sha256"], hex_sha256(&bytes));
            let (zmin, zmax) = (t["z_min"].as_f64().unwrap(), t["z_max"].as_f64().unwrap());
            let (want_min, want_max) = (set["z_min"].as_f64().unwrap(), set["z_max"].as_f64().unwrap());
            if set["crs"] == "EPSG:4326" {
                // resampled onto its transverse Mercator: bilinear stays within the file's heights
                assert!(zmin >= want_min - 1e-3 && zmax <= want_max + 1e-3, "{file}: {t}");
            } else {
                assert_eq!((&t["cols"], &t["rows"]), (&set["cols"], &set["rows"]), "{file}");
                assert!((zmin - want_min).abs() < 1e-3, "{file}: {t}");
                assert!((zmax - want_max).abs() < 1e-3, "{file}: {t}");
            }
            formats.insert(t["format"].as_str().unwrap().to_string());
            let (code, got) = s.get(&location).await;
            assert_eq!(code, StatusCode::OK);
            assert_eq!(got, t);
        }
    }
    let want: std::collections::BTreeSet<String> =
        ["esri_ascii", "surfer_dsaa", "surfer_dsbb", "surfer_dsrb", "geotiff"].iter().map(|s| s.to_string()).collect();
    assert_eq!(formats, want);
    let (_, list) = s.get("/v1/terrains").await;
    let ids: Vec<&str> = list["terrains"].as_array().unwrap().iter().map(|t| t["id"].as_str().unwrap()).collect();
    assert!(ids.contains(&"demo"));
    assert_eq!(ids.len(), 8, "7 fixtures + demo");
    let victim = ids.iter().find(|i| **i != "demo").unwrap().to_string();
    let r = s.client.delete(s.url(&format!("/v1/terrains/{victim}"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::NO_CONTENT);
    let (code, body) = s.get(&format!("/v1/terrains/{victim}")).await;
    assert_eq!(code, StatusCode::NOT_FOUND);
    problem(&body, 404, "not_found");
    assert!(std::fs::read_dir(s.dir.join("terrains")).unwrap().count() == 7, "the file went with the row");
    s.stop().await;
}

fn hex_sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex::encode(sha2::Sha256::digest(bytes))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_uploads_are_client_errors_and_leave_nothing() {
    let s = TestServer::start(|a| {
        a.limits.max_upload_bytes = 10_000;
        a.limits.max_terrain_cells = 1000;
    })
    .await;
    let post = |body: Vec<u8>| s.client.post(s.url("/v1/terrains")).body(body).send();
    let r = post(b"hello world".to_vec()).await.unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    problem(&r.json().await.unwrap(), 415, "unsupported_terrain_format");
    let r = post(vec![b' '; 20_000]).await.unwrap();
    assert_eq!(r.status(), StatusCode::PAYLOAD_TOO_LARGE);
    let body: Value = r.json().await.unwrap();
    problem(&body, 413, "payload_too_large");
    assert_eq!(body["limit"], "max_upload_bytes");
    let r = post(b"ncols 10\nnrows 10\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n".to_vec()).await.unwrap();
    assert_eq!(r.status(), StatusCode::UNPROCESSABLE_ENTITY);
    problem(&r.json().await.unwrap(), 422, "invalid_terrain");
    let big = json!({"synthetic": {"cols": 100, "rows": 100, "cell_m": 1.0, "base": {"kind": "flat", "height_m": 0}}});
    let (code, body) = s.post_json("/v1/terrains", &big).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    problem(&body, 422, "limit_exceeded");
    assert_eq!(body["limit"], "max_terrain_cells");
    let unknown = json!({"synthetic": {"cols": 10, "rows": 10, "cell_m": 1.0, "base": {"kind": "flat", "height_m": 0}},
        "colour": "red"});
    let (code, body) = s.post_json("/v1/terrains", &unknown).await;
    assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(body["field"], "colour", "{body}");
    let r = s
        .client
        .post(s.url("/v1/terrains"))
        .header("content-type", "multipart/form-data; boundary=x")
        .body("--x--")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let left = std::fs::read_dir(s.dir.join("terrains")).unwrap().count();
    assert_eq!(left, 1, "only the demo terrain, no temporary files");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn paper_mission_succeeds_deterministically() {
    let s = TestServer::start(|_| {}).await;
    let mission = example("paper-mission.json").unwrap();
    let a = s.submit(&mission).await;
    let b = s.submit(&mission).await;
    let (ja, jb) = (s.wait_done(&a).await, s.wait_done(&b).await);
    assert_eq!(ja["status"], "succeeded", "{ja}");
    assert_eq!(ja["kind"], "plan");
    assert_eq!(ja["terrain_id"], "demo");
    assert_eq!(ja["progress"]["fraction"], 1.0);
    assert!(ja["started_at"].is_string() && ja["finished_at"].is_string());
    let result = &ja["result"];
    assert_eq!(result["tracks"].as_array().unwrap().len(), 1);
    assert_eq!(result["tracks"][0]["uav_id"], "uav-1");
    assert_eq!(result["seed"], 1);
    assert_eq!(ja["result"].to_string(), jb["result"].to_string(), "same seed, same bytes");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn three_uav_examples_match_their_coordination_state() {
    let s = TestServer::start(|_| {}).await;
    let mut ran = 0;
    for state in ["sequential", "simultaneous"] {
        let Some(mission) = example(&format!("paper-3uav-{state}.json")) else {
            eprintln!("examples/paper-3uav-{state}.json not on this branch yet; skipped");
            continue;
        };
        let id = s.submit(&mission).await;
        let job = s.wait_done(&id).await;
        assert_eq!(job["status"], "succeeded", "{job}");
        assert_eq!(job["result"]["tracks"].as_array().unwrap().len(), 3);
        assert_eq!(job["result"]["coordination"]["state"], state);
        ran += 1;
    }
    eprintln!("{ran} three-UAV examples ran");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn coordination_endpoint() {
    let s = TestServer::start(|_| {}).await;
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
async fn mission_errors_name_the_field() {
    let s = TestServer::start(|a| a.limits.max_json_bytes = 4096).await;
    let t = s.small_terrain().await;
    let post_raw = |body: &'static str, ct: &'static str| {
        s.client.post(s.url("/v1/missions")).header("content-type", ct).body(body).send()
    };
    let r = post_raw("{\"target\": ", "application/json").await.unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
    problem(&r.json().await.unwrap(), 400, "malformed_json");
    let r = post_raw("{}", "text/plain").await.unwrap();
    assert_eq!(r.status(), StatusCode::UNSUPPORTED_MEDIA_TYPE);
    problem(&r.json().await.unwrap(), 415, "unsupported_media_type");
    let r = post_raw(r#"{"target": {"x": 1, "y": NaN}, "uavs": []}"#, "application/json").await.unwrap();
    assert_eq!(r.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let body: Value = r.json().await.unwrap();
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
    let r = s.client.put(s.url("/v1/missions")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::METHOD_NOT_ALLOWED);
    s.stop().await;
}

/// A target fenced in by no-fly zones.
fn fenced_target(terrain: &str) -> Value {
    let zones: Vec<Value> = (0..24)
        .map(|k| {
            let a = f64::from(k) * std::f64::consts::TAU / 24.0;
            json!({"center": {"x": 600.0 + 150.0 * a.cos(), "y": 600.0 + 150.0 * a.sin()}, "radius_m": 50.0})
        })
        .collect();
    let mut m = quick_mission(terrain, 1);
    m["target"] = json!({"x": 600.0, "y": 600.0});
    m["threats"] = json!([]);
    m["no_fly_zones"] = json!(zones);
    m
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn failed_jobs_store_the_same_problem_body() {
    let s = TestServer::start(|_| {}).await;
    let t = s.small_terrain().await;
    let id = s.submit(&fenced_target(&t)).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "failed", "{job}");
    problem(&job["error"], 422, "unreachable");
    assert_eq!(job["error"]["field"], "target");
    // Endpoints on impassable terrain are refused at submit, naming the field.
    let mut inside = quick_mission(&t, 1);
    inside["no_fly_zones"] = json!([{"id": "base", "center": {"x": 50.0, "y": 60.0}, "radius_m": 100.0}]);
    let (st, body) = s.post_json("/v1/missions", &inside).await;
    assert_eq!(st, 422);
    problem(&body, 422, "out_of_bounds");
    assert_eq!(body["field"], "uavs[0].start", "start inside a no-fly zone");
    assert!(body["detail"].as_str().unwrap().contains("no-fly zone base"), "{body}");
    let mut ceiling = quick_mission(&t, 1);
    ceiling["constraints"] = json!({"clearance_m": 50.0, "max_altitude_m": 120.0});
    let (st, body) = s.post_json("/v1/missions", &ceiling).await;
    assert_eq!((st, body["field"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("target")), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("max_altitude_m"), "{body}");
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let utm: Value = s.client.post(s.url("/v1/terrains")).body(dem).send().await.unwrap().json().await.unwrap();
    let on_nodata = json!({"terrain_id": utm["id"], "target": {"x": 403_015.0, "y": 4_062_745.0},
        "uavs": [{"id": "a", "start": {"x": 401_000.0, "y": 4_061_000.0}}]});
    let (st, body) = s.post_json("/v1/missions", &on_nodata).await;
    assert_eq!((st, body["field"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("target")), "{body}");
    assert!(body["detail"].as_str().unwrap().contains("no-data"), "{body}");
    let (_, jobs) = s.get("/v1/jobs?limit=100").await;
    assert_eq!(jobs["jobs"].as_array().unwrap().len(), 1, "refused missions are not queued: {jobs}");
    // A panic inside the planner fails the job; the server keeps serving.
    let job = s.wait_done(&s.submit(&quick_mission(&t, 666)).await).await;
    assert_eq!(job["status"], "failed");
    problem(&job["error"], 500, "job_panicked");
    let job = s.wait_done(&s.submit(&quick_mission(&t, 2)).await).await;
    assert_eq!(job["status"], "succeeded", "{job}");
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
async fn idempotency_key() {
    let s = TestServer::start(|_| {}).await;
    let t = s.small_terrain().await;
    let m = quick_mission(&t, 5);
    let send = |body: &Value| s.client.post(s.url("/v1/missions")).header("idempotency-key", "k-1").json(body).send();
    let r1 = send(&m).await.unwrap();
    assert_eq!(r1.status(), StatusCode::ACCEPTED);
    let b1: Value = r1.json().await.unwrap();
    let r2 = send(&m).await.unwrap();
    assert_eq!(r2.status(), StatusCode::ACCEPTED);
    assert_eq!(r2.headers()["idempotent-replayed"], "true");
    let b2: Value = r2.json().await.unwrap();
    assert_eq!(b1["id"], b2["id"]);
    let r3 = send(&quick_mission(&t, 6)).await.unwrap();
    assert_eq!(r3.status(), StatusCode::UNPROCESSABLE_ENTITY);
    problem(&r3.json().await.unwrap(), 422, "idempotency_key_reused");
    let (_, list) = s.get("/v1/jobs").await;
    assert_eq!(list["jobs"].as_array().unwrap().len(), 1);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn api_keys() {
    let s = TestServer::start(|a| a.api_keys = vec!["s3cret".into(), "other".into()]).await;
    let r = s.client.get(s.url("/v1/jobs")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    assert!(r.headers()["www-authenticate"].to_str().unwrap().starts_with("Bearer"));
    problem(&r.json().await.unwrap(), 401, "unauthorized");
    let r = s.client.get(s.url("/v1/jobs")).bearer_auth("wrong").send().await.unwrap();
    assert_eq!(r.status(), StatusCode::UNAUTHORIZED);
    let r = s.client.get(s.url("/v1/jobs")).bearer_auth("other").send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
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
    let text = s.client.get(s.url("/metrics")).send().await.unwrap().text().await.unwrap();
    for needle in [
        "uav_jobs{status=\"succeeded\"} 1",
        "uav_queue_depth 0",
        "uav_job_duration_seconds_count{status=\"succeeded\"} 1",
        "uav_job_phase_duration_seconds_count{phase=\"planning\"}",
        "uav_http_requests_total{method=\"POST\",route=\"/v1/missions\",status=\"202\"} 1",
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

#[test]
fn openapi_file_matches_the_code() {
    let generated = uav_planner::service::api::openapi_yaml();
    let path = root().join("openapi/openapi.yaml");
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.yaml is stale: run `UPDATE_OPENAPI=1 cargo test --test http openapi` \
         or `cargo run -- openapi > openapi/openapi.yaml`"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn load_shedding_answers_429() {
    let s = TestServer::start(|a| a.max_inflight = 1).await;
    let (tx, rx) = tokio::sync::mpsc::channel::<Result<Vec<u8>, std::io::Error>>(1);
    tx.send(Ok(b"ncols 2\n".to_vec())).await.unwrap();
    let stream = futures_util::stream::unfold(rx, |mut rx| async move { rx.recv().await.map(|x| (x, rx)) });
    let slow = s.client.post(s.url("/v1/terrains")).body(reqwest::Body::wrap_stream(stream)).send();
    let slow = tokio::spawn(slow);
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

/// Every field of the core's request types is documented in the OpenAPI schemas, and
/// nothing else is.
#[test]
fn request_schemas_match_the_core() {
    use uav_planner::planning::coordination::CoordinationRequest;
    use uav_planner::service::api::schemas::documented_fields;
    use utoipa::OpenApi;
    fn paths(v: &Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            Value::Object(map) => {
                for (k, x) in map {
                    let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    out.push(p.clone());
                    paths(x, &p, out);
                }
            }
            Value::Array(items) => {
                if let Some(first) = items.first() {
                    paths(first, &format!("{prefix}[0]"), out);
                }
            }
            _ => {}
        }
    }
    let spec = serde_json::to_value(uav_planner::service::api::ApiDoc::openapi()).unwrap();
    let defs = &spec["components"]["schemas"];
    let full = json!({
        "terrain_id": "demo", "time_budget_s": 10.0, "target": {"x": 1, "y": 1},
        "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}],
        "threats": [{"id": "T", "center": {"x": 1, "y": 1}, "radius_m": 1, "peak": {"height_m": 1, "spread_m": {"x": 1, "y": 1}}}],
        "no_fly_zones": [{"id": "Z", "center": {"x": 1, "y": 1}, "radius_m": 1}],
        "planner": {"abc_limit": 3, "coarsening": 2, "crop_to_mission": true}, "constraints": {"max_altitude_m": 1, "min_turn_radius_m": 1},
        "coordination": {"interval_s": {"min": 0, "max": 1}}
    });
    // The request: the envelope's fields around the core mission's, every point given
    // once in each shape (fields as a set: the shapes share their parent's path).
    let request = uav_planner::request::MissionRequest::from_document(full.clone()).unwrap();
    let mut want = std::collections::BTreeSet::new();
    for shape in [json!({"x": 1, "y": 1}), json!({"lat": 1, "lon": 2})] {
        let mut doc = serde_json::to_value(&request.mission).unwrap();
        doc["terrain_id"] = full["terrain_id"].clone();
        doc["time_budget_s"] = full["time_budget_s"].clone();
        for p in ["/target", "/uavs/0/start", "/threats/0/center", "/no_fly_zones/0/center"] {
            *doc.pointer_mut(p).unwrap() = shape.clone();
        }
        let mut found = Vec::new();
        paths(&doc, "", &mut found);
        want.extend(found);
    }
    let mut got = Vec::new();
    documented_fields(&defs["Mission"], defs, "", &mut got);
    let got: std::collections::BTreeSet<String> = got.into_iter().collect();
    assert_eq!(got, want, "documented fields differ from the mission request's serde fields");
    let coordination = serde_json::to_value(
        serde_json::from_value::<CoordinationRequest>(json!({"uavs": [{"id": "a", "track_length_m": 1}]})).unwrap(),
    )
    .unwrap();
    let mut want = Vec::new();
    paths(&coordination, "", &mut want);
    let mut got = Vec::new();
    documented_fields(&defs["CoordinationRequest"], defs, "", &mut got);
    want.sort();
    got.sort();
    assert_eq!(got, want, "documented fields differ from the core's serde fields");
    // A synthetic terrain: both base kinds, one peak (fields as a set: the kinds share some).
    let mut want = std::collections::BTreeSet::new();
    for base in [
        uav_planner::terrain::synthetic::paper_preset().base,
        uav_planner::terrain::synthetic::Base::Flat { height_m: 1.0 },
    ] {
        let mut spec = uav_planner::terrain::synthetic::paper_preset();
        spec.base = base;
        spec.peaks = vec![uav_planner::terrain::synthetic::SyntheticPeak {
            center: uav_planner::planning::mission::Xy { x: 1.0, y: 1.0 },
            height_m: 1.0,
            spread_m: uav_planner::planning::mission::Xy { x: 1.0, y: 1.0 },
        }];
        let mut found = Vec::new();
        paths(&json!({"name": "n", "synthetic": spec}), "", &mut found);
        want.extend(found);
    }
    let mut got = Vec::new();
    documented_fields(&defs["SyntheticRequest"], defs, "", &mut got);
    assert_eq!(got.into_iter().collect::<std::collections::BTreeSet<_>>(), want, "synthetic fields differ");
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
