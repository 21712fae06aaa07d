//! Missions over HTTP: the paper's examples plan as their names say, deterministically;
//! idempotency keys; refusals at submit and failed jobs carry the same problem body.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, example, problem, quick_mission, root};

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

/// Over HTTP: a heading out of `[0, 360]` is refused at submit naming its field; a
/// mission with a start heading (east, 45 degrees off the target's bearing) and an
/// approach heading (north) plans, every track says how it was flown (`flyable.method` with
/// the named candidate's `J` as its cost), and the UAV given a start heading leaves
/// within 15 degrees of it with the `start_heading` check holding.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn headings_out_of_range_are_refused_and_given_ones_are_flown() {
    let s = TestServer::start(|_| {}).await;
    let t = s.small_terrain().await;
    for (field, value) in [("uavs[0].start_heading_deg", 360.5), ("approach_heading_deg", -1.0)] {
        let mut m = quick_mission(&t, 1);
        if field == "approach_heading_deg" {
            m["approach_heading_deg"] = json!(value)
        } else {
            m["uavs"][0]["start_heading_deg"] = json!(value)
        }
        let (st, body) = s.post_json("/v1/missions", &m).await;
        assert_eq!((st, body["field"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some(field)), "{body}");
    }
    let mut m = quick_mission(&t, 1);
    m["coordination"] = json!({"holding": "none"});
    for u in m["uavs"].as_array_mut().unwrap() {
        u["speed_mps"] = json!({"min": 16.0, "max": 20.0});
    }
    m["uavs"][0]["start_heading_deg"] = json!(90.0);
    m["approach_heading_deg"] = json!(0.0);
    let job = s.wait_done(&s.submit(&m).await).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    for track in job["result"]["tracks"].as_array().unwrap() {
        let f = &track["flyable"];
        let method = f["method"].as_str().unwrap();
        assert!(["lattice", "fillet"].contains(&method), "{f}");
        assert_eq!(f[method]["cost"], track["cost"]["total"], "{f}");
    }
    let a = &job["result"]["tracks"][0];
    let p = |i: usize| (a["points"][i]["x"].as_f64().unwrap(), a["points"][i]["y"].as_f64().unwrap());
    let ((x0, y0), (x1, y1)) = (p(0), p(1));
    let heading = (x1 - x0).atan2(y1 - y0).to_degrees().rem_euclid(360.0);
    assert!((heading - 90.0).abs() <= 15.0, "leaves on {heading}: {}", a["flyable"]);
    let check =
        a["constraints"]["checks"].as_array().unwrap().iter().find(|c| c["constraint"] == "start_heading").cloned();
    assert_eq!(check.map(|c| c["holds"].clone()), Some(json!(true)), "{}", a["constraints"]);
    s.stop().await;
}
