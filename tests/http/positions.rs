//! Mission points given as lat/lon, the request envelope around the core's mission,
//! jobs stored before it, and the demo terrain's position (over HTTP and the CLI).

use crate::support;

use std::io::Write;
use std::process::{Command, Stdio};
use std::time::Duration;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestApp, TestServer, example, long_mission, root};
use uav_planner::planning::{Georef, Point2};

/// The demo terrain's georeference at the default `--demo-position` (its centre is
/// planar (6300, 6300)).
fn demo_georef() -> Georef {
    Georef::anchored(Point2::new(6300.0, 6300.0), 47.397742, 8.545594)
}

/// Every point of a mission (`target`, starts, threat and zone centres), mutably.
fn points(m: &mut Value) -> Vec<&mut Value> {
    let mut out = Vec::new();
    let obj = m.as_object_mut().unwrap();
    let mut lists = Vec::new();
    for (key, v) in obj.iter_mut() {
        match key.as_str() {
            "target" => out.push(v),
            "uavs" | "threats" | "no_fly_zones" => lists.push((key.clone(), v)),
            _ => {}
        }
    }
    for (key, list) in lists {
        let inner = if key == "uavs" { "start" } else { "center" };
        out.extend(list.as_array_mut().unwrap().iter_mut().map(|e| &mut e[inner]));
    }
    out
}

/// The mission with every point given as the lat/lon of its planar point, and the
/// planar mission those lat/lon stand for (`planar_of` of them).
fn as_lat_lon(planar: &Value, georef: &Georef) -> (Value, Value) {
    let (mut geodetic, mut back) = (planar.clone(), planar.clone());
    for (g, b) in points(&mut geodetic).into_iter().zip(points(&mut back)) {
        let p = Point2::new(g["x"].as_f64().unwrap(), g["y"].as_f64().unwrap());
        let (lat, lon) = georef.lat_lon_of(p).unwrap();
        *g = json!({"lat": lat, "lon": lon});
        let q = georef.planar_of(lat, lon).unwrap();
        *b = json!({"x": q.x, "y": q.y});
    }
    (geodetic, back)
}

/// The flagship three-UAV example with a planner quick enough for a debug build.
fn flagship() -> Value {
    let mut m = example("paper-3uav-sequential.json").expect("examples/paper-3uav-sequential.json");
    m["planner"] = json!({"population": 10, "iterations": 5, "waypoints": 3, "runs": 2, "seed": 3});
    m
}

async fn tracks_of(s: &TestServer, mission: &Value) -> String {
    let job = s.wait_done(&s.submit(mission).await).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    serde_json::to_string(&job["result"]["tracks"]).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_mission_in_lat_lon_plans_the_tracks_of_the_same_mission_in_metres() {
    let s = TestServer::start(|_| {}).await;
    let (geodetic, planar) = as_lat_lon(&flagship(), &demo_georef());
    assert!(geodetic["uavs"][2]["start"]["lat"].is_f64() && geodetic["threats"][0]["center"]["lon"].is_f64());
    assert_eq!(tracks_of(&s, &geodetic).await, tracks_of(&s, &planar).await);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lat_lon_points_are_refused_naming_the_field() {
    // Refusals at submit: on the router without a socket.
    let s = TestApp::start(|_| {}).await;
    let (geodetic, _) = as_lat_lon(&flagship(), &demo_georef());
    let refused = |field: &str, value: Value| {
        let mut m = geodetic.clone();
        *m.pointer_mut(field).unwrap() = value;
        m
    };
    let cases = [
        (refused("/uavs/1/start", json!({"lat": 47.4, "x": 5.0})), "invalid_field", "uavs[1].start"),
        (refused("/uavs/1/start", json!({"lat": 47.4})), "invalid_field", "uavs[1].start"),
        (refused("/target", json!({"x": 1.0, "y": 2.0, "lon": 8.5})), "invalid_field", "target"),
        (refused("/target/lat", json!(90.5)), "invalid_field", "target.lat"),
        (refused("/threats/0/center/lon", json!(-180.5)), "invalid_field", "threats[0].center.lon"),
        (refused("/uavs/0/start", json!({"lat": 48.0, "lon": 8.5})), "out_of_bounds", "uavs[0].start"),
    ];
    for (m, code, field) in cases {
        let (st, body) = s.post_json("/v1/missions", &m).await;
        assert_eq!(
            (st, body["code"].as_str(), body["field"].as_str()),
            (StatusCode::UNPROCESSABLE_ENTITY, Some(code), Some(field)),
            "{body}"
        );
        if code == "out_of_bounds" {
            let detail = body["detail"].as_str().unwrap();
            assert!(
                detail.contains("lies outside the terrain") && detail.contains("given as lat 48, lon 8.5"),
                "{body}"
            );
        }
    }
    // A terrain without a position on Earth cannot take lat/lon.
    let small = s.small_terrain().await;
    let m = json!({"terrain_id": small, "target": {"x": 1100.0, "y": 1100.0},
        "uavs": [{"id": "a", "start": {"lat": 47.4, "lon": 8.5}}]});
    let (st, body) = s.post_json("/v1/missions", &m).await;
    assert_eq!(
        (st, body["code"].as_str(), body["field"].as_str()),
        (StatusCode::UNPROCESSABLE_ENTITY, Some("no_geodetic_origin"), Some("uavs[0].start")),
        "{body}"
    );
    let (_, jobs) = s.get("/v1/jobs?limit=100").await;
    assert_eq!(jobs["jobs"].as_array().unwrap().len(), 0, "refused missions are not queued: {jobs}");
    s.stop().await;
}

/// The job rows of a data directory written the way builds before the request
/// envelope wrote them: the service fields inside the payload, no budget column.
fn store_old_jobs(dir: &std::path::Path, jobs: &[(&str, Value)]) {
    let c = rusqlite::Connection::open(dir.join("uav-planner.sqlite3")).unwrap();
    // As the builds before positions on Earth left it: schema version 1, without the terrains'
    // CRS columns (migration 2), the jobs' budget column (migration 3) and the health
    // check's table (migration 4).
    c.execute_batch(
        "DROP TABLE health_probe;
         ALTER TABLE jobs DROP COLUMN time_budget_s;
         ALTER TABLE terrains DROP COLUMN vertical_crs;
         ALTER TABLE terrains DROP COLUMN height_unit;
         ALTER TABLE terrains DROP COLUMN planning_frame;
         PRAGMA user_version = 1;",
    )
    .unwrap();
    for (id, payload) in jobs {
        c.execute(
            "INSERT INTO jobs (id, kind, status, terrain_id, payload, created_at) VALUES (?1, 'plan', 'queued', 'demo', ?2, 1)",
            [*id, &payload.to_string()],
        )
        .unwrap();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_stored_before_the_envelope_still_run_after_an_upgrade() {
    let s = TestServer::start(|_| {}).await;
    let dir = s.stop().await.unwrap();
    let mut quick = flagship();
    quick["terrain_id"] = json!("demo");
    quick["time_budget_s"] = json!(600.0);
    let mut slow = long_mission(200, 2000);
    slow["terrain_id"] = json!("demo");
    slow["time_budget_s"] = json!(0.5);
    store_old_jobs(dir.path(), &[("j_old_quick", quick), ("j_old_slow", slow)]);
    let s = TestServer::start_in(dir.path(), |_| {}).await;
    let done = s.wait_done("j_old_quick").await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let timed_out = s.wait_for("j_old_slow", &["succeeded", "failed", "canceled"], Duration::from_secs(60)).await;
    assert_eq!(timed_out["error"]["code"], "job_timeout", "the budget from the old payload holds: {timed_out}");
    assert!(timed_out["error"]["detail"].as_str().unwrap().contains("0.5 s"), "{timed_out}");
    s.stop().await;
    drop(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_demo_terrain_is_placed_by_its_flag_and_its_flagship_plan_downloads() {
    let s = TestServer::start(|_| {}).await;
    let (_, demo) = s.get("/v1/terrains/demo").await;
    let anchor = &demo["geodetic_anchor"];
    assert_eq!((anchor["lat_deg"].as_f64(), anchor["lon_deg"].as_f64()), (Some(47.397742), Some(8.545594)), "{demo}");
    assert_eq!((anchor["x_m"].as_f64(), anchor["y_m"].as_f64()), (Some(6300.0), Some(6300.0)), "the centre: {demo}");
    let mut mission = flagship();
    mission.as_object_mut().unwrap().remove("terrain_id");
    let id = s.submit(&mission).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");
    // Forced: this test is about the demo's position, not the track's constraints
    // (a report that is not ok is `409 constraint_violation` otherwise).
    let r = s.client.get(s.url(&format!("/v1/jobs/{id}/uavs/uav-1/mission.plan?force=true"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let plan: Value = r.json().await.unwrap();
    assert_eq!(plan["fileType"], "Plan");
    let items = plan["mission"]["items"].as_array().unwrap();
    assert!(items.len() > 2, "{plan}");
    for item in items.iter().filter(|i| i["command"] == 16) {
        let p = item["params"].as_array().unwrap();
        let (lat, lon) = (p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
        // The demo is 12.6 km across, centred on the position.
        assert!((lat - 47.397742).abs() < 0.1 && (lon - 8.545594).abs() < 0.1, "{lat} {lon}");
    }
    // A changed flag moves the demo on the next start.
    let dir = s.stop().await.unwrap();
    let s = TestServer::start_in(dir.path(), |a| a.demo_position.lat_deg = -33.9).await;
    let (_, demo) = s.get("/v1/terrains/demo").await;
    assert_eq!(demo["geodetic_anchor"]["lat_deg"].as_f64(), Some(-33.9), "{demo}");
    s.stop().await;
    drop(dir);
}

/// Runs `plan` on the command line over `terrain` and returns the result's tracks.
fn cli_tracks(terrain: &str, mission: &Value) -> String {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uav-planner"))
        .args(["plan", "--terrain", terrain, "--mission", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(mission.to_string().as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    serde_json::to_string(&v["tracks"]).unwrap()
}

#[test]
fn the_command_line_plans_a_lat_lon_mission_as_the_same_one_in_metres() {
    // A geographic GeoTIFF: the file gives the terrain its position.
    let file = root().join("tests/fixtures/dem/ridge-wgs84.tif");
    let grid = uav_planner::cli::load_terrain(file.to_str().unwrap(), u64::MAX).unwrap();
    let (lo, hi) = (grid.origin(), grid.far_corner());
    let at = |fx: f64, fy: f64| json!({"x": lo.x + fx * (hi.x - lo.x), "y": lo.y + fy * (hi.y - lo.y)});
    let mission = json!({"target": at(0.8, 0.75), "uavs": [{"id": "a", "start": at(0.15, 0.2)},
        {"id": "b", "start": at(0.8, 0.15)}], "threats": [{"center": at(0.5, 0.5), "radius_m": 800.0}],
        "planner": {"algorithm": "optimal"}});
    let (geodetic, planar) = as_lat_lon(&mission, &grid.georef);
    let terrain = file.to_str().unwrap();
    assert_eq!(cli_tracks(terrain, &geodetic), cli_tracks(terrain, &planar));
    // Out of range, or on the paper preset (no position): refused naming the point.
    let mut far = geodetic.clone();
    far["target"]["lat"] = json!(95.0);
    let err = cli_error(terrain, &far);
    assert!(err.contains("target.lat"), "{err}");
    let err = cli_error("paper", &geodetic);
    assert!(err.contains("target: is given as lat/lon"), "{err}");
}

/// Runs `plan`, which must fail; its stderr.
fn cli_error(terrain: &str, mission: &Value) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_uav-planner"))
        .args(["plan", "--terrain", terrain, "--mission", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .and_then(|mut c| {
            c.stdin.take().unwrap().write_all(mission.to_string().as_bytes())?;
            c.wait_with_output()
        })
        .unwrap();
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}
