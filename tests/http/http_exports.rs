//! Pictures and exports of a job over HTTP: SVG/PNG maps, GeoJSON, KML, QGC
//! missions and layers, and the errors when a job has no result, the terrain has no
//! geodetic origin, or the UAV or layer does not exist.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, long_mission, quick_mission, root};

async fn fetch(s: &TestServer, path: &str) -> (StatusCode, String, Vec<u8>) {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    let status = r.status();
    let ct = r.headers().get("content-type").map(|v| v.to_str().unwrap().to_string()).unwrap_or_default();
    (status, ct, r.bytes().await.unwrap().to_vec())
}

fn problem(bytes: &[u8]) -> Value {
    serde_json::from_slice(bytes).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn planar_terrain_exports_and_their_errors() {
    let s = TestServer::start(|_| {}).await;
    let terrain = s.small_terrain().await;
    let id = s.submit(&quick_mission(&terrain, 1)).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");

    let (st, ct, svg) = fetch(&s, &format!("/v1/jobs/{id}/render.svg")).await;
    assert_eq!((st, ct.as_str()), (StatusCode::OK, "image/svg+xml"));
    let svg = String::from_utf8(svg).unwrap();
    assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"));
    assert_eq!(svg.matches("class=\"track\"").count(), 2, "one track path per UAV");

    let (st, ct, png) = fetch(&s, &format!("/v1/jobs/{id}/render.png")).await;
    assert_eq!((st, ct.as_str()), (StatusCode::OK, "image/png"));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // Planar tracks for a terrain without a position: their own route, not GeoJSON.
    let (st, ct, planar) = fetch(&s, &format!("/v1/jobs/{id}/tracks.planar.json")).await;
    assert_eq!((st, ct.as_str()), (StatusCode::OK, "application/json"));
    let planar: Value = serde_json::from_slice(&planar).unwrap();
    assert_eq!((planar["type"].as_str(), planar["coordinates"].as_str()), (Some("FeatureCollection"), Some("planar")));
    let flights = planar["features"].as_array().unwrap().iter().filter(|f| f["properties"]["kind"] == "track");
    assert_eq!(flights.count(), 2);
    assert_eq!(planar["features"][0]["geometry"]["type"], "LineString");

    for path in ["tracks.geojson", "tracks.kml", "uavs/a/mission.plan", "uavs/a/mission.waypoints"] {
        let (st, ct, b) = fetch(&s, &format!("/v1/jobs/{id}/{path}")).await;
        assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{path}");
        assert!(ct.starts_with("application/problem+json"));
        assert_eq!(problem(&b)["code"], "no_geodetic_origin", "{path}");
    }
    for layer in ["fused", "surface", "threat"] {
        let (st, _, b) = fetch(&s, &format!("/v1/jobs/{id}/layers/{layer}.asc")).await;
        assert_eq!(st, StatusCode::OK, "{layer}");
        let text = String::from_utf8(b).unwrap();
        assert!(text.to_lowercase().starts_with("ncols"), "{layer}: {}", &text[..40]);
        assert_eq!(text.lines().filter(|l| !l.starts_with(char::is_alphabetic)).count(), 40, "{layer}: 40 rows");
    }
    let (st, _, b) = fetch(&s, &format!("/v1/jobs/{id}/layers/slope.asc")).await;
    assert_eq!((st, problem(&b)["code"].as_str()), (StatusCode::NOT_FOUND, Some("not_found")));
    let (st, _, _) = fetch(&s, &format!("/v1/jobs/{id}/uavs/zz/mission.plan")).await;
    assert_eq!(st, StatusCode::NOT_FOUND);
    let (st, _, _) = fetch(&s, "/v1/jobs/j_nope/render.svg").await;
    assert_eq!(st, StatusCode::NOT_FOUND);

    // A job without a result yet: 409.
    let mut long = long_mission(50, 400);
    long["terrain_id"] = json!("demo");
    let running = s.submit(&long).await;
    let (st, _, b) = fetch(&s, &format!("/v1/jobs/{running}/tracks.geojson")).await;
    assert_eq!((st, problem(&b)["code"].as_str()), (StatusCode::CONFLICT, Some("job_not_succeeded")));
    s.client.post(s.url(&format!("/v1/jobs/{running}/cancel"))).send().await.unwrap();
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn geographic_terrain_gives_flyable_missions() {
    let s = TestServer::start(|_| {}).await;
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-wgs84.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=wgs84")).body(bytes).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mission = json!({
        "terrain_id": terrain["id"], "target": {"x": 2000.0, "y": 1800.0},
        "uavs": [{"id": "u1", "start": {"x": -2000.0, "y": -1500.0}, "speed_mps": {"min": 20.0, "max": 25.0}}],
        // A turn radius of about 1 m: every turn of the track keeps it.
        "constraints": {"max_bank_deg": 89.0},
        "planner": {"algorithm": "optimal"}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["result"]["tracks"][0]["constraints"]["ok"], true, "{job}");
    let points = job["result"]["tracks"][0]["points"].as_array().unwrap().len();

    let (st, _, kml) = fetch(&s, &format!("/v1/jobs/{id}/tracks.kml")).await;
    assert_eq!(st, StatusCode::OK);
    let kml = String::from_utf8(kml).unwrap();
    assert!(kml.contains("<altitudeMode>absolute</altitudeMode>"));
    assert_eq!(kml.matches("<Placemark").count(), 1);

    let (st, _, plan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/mission.plan")).await;
    assert_eq!(st, StatusCode::OK);
    let plan: Value = serde_json::from_slice(&plan).unwrap();
    assert_eq!(plan["fileType"], "Plan");
    let items = plan["mission"]["items"].as_array().unwrap();
    let n = items.len();
    assert_eq!((items[0]["command"].as_u64(), items[1]["command"].as_u64()), (Some(22), Some(178)), "take-off, speed");
    assert!(items[2..n - 1].iter().all(|i| i["command"] == 16), "then NAV_WAYPOINTs");
    assert_eq!(items[n - 1]["command"], 20, "RTL, the default end");
    assert!(n - 3 <= points, "the route, not the dense track");
    for i in items.iter().filter(|i| i["frame"] == 0) {
        let p = i["params"].as_array().unwrap();
        let (lat, lon) = (p[4].as_f64().unwrap(), p[5].as_f64().unwrap());
        assert!((36.32..36.37).contains(&lat) && (-84.25..-84.18).contains(&lon), "{lat} {lon}");
    }
    let (st, _, wpl) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/mission.waypoints")).await;
    assert_eq!(st, StatusCode::OK);
    let wpl = String::from_utf8(wpl).unwrap();
    assert!(wpl.starts_with("QGC WPL 110"));
    s.stop().await;
}

/// Uploads the UTM fixture with a geodetic position for one of its points.
async fn upload_utm(s: &TestServer, query: &str) -> (StatusCode, Value) {
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let r = s.client.post(s.url(&format!("/v1/terrains{query}"))).body(bytes).send().await.unwrap();
    (r.status(), r.json().await.unwrap())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_position_given_at_upload_places_a_projected_terrain() {
    let s = TestServer::start(|_| {}).await;
    // Wrong or partial positions are named.
    for (query, field) in [
        ("?lat=36.68", "lon"),
        ("?lon=-88.12", "lat"),
        ("?anchor=center", "anchor"),
        ("?lat=91&lon=0", "lat"),
        ("?lat=36.68&lon=-188.12", "lon"),
    ] {
        let (st, body) = upload_utm(&s, query).await;
        assert_eq!((st, body["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("invalid_field")), "{query}");
        assert_eq!(body["field"], field, "{query}: {body}");
    }
    let (st, _) = upload_utm(&s, "?lat=36.68&lon=-88.12&anchor=middle").await;
    assert_eq!(st, StatusCode::BAD_REQUEST, "an unknown anchor is a malformed query");
    let wgs84 = std::fs::read(root().join("tests/fixtures/dem/ridge-wgs84.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?lat=36.3&lon=-84.2")).body(wgs84).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::UNPROCESSABLE_ENTITY, "a geographic file carries its own position");
    let (st, plain) = upload_utm(&s, "").await;
    assert_eq!((st, &plain["geodetic_anchor"]), (StatusCode::CREATED, &Value::Null));

    // The lower-left corner of the UTM 16N fixture, (400000, 4060000).
    let (lat0, lon0) = (36.680_38, -88.119_21);
    let (st, terrain) = upload_utm(&s, &format!("?name=utm&lat={lat0}&lon={lon0}")).await;
    assert_eq!(st, StatusCode::CREATED, "{terrain}");
    let anchor = &terrain["geodetic_anchor"];
    assert_eq!((anchor["x_m"].as_f64(), anchor["y_m"].as_f64()), (Some(400_000.0), Some(4_060_000.0)));
    assert_eq!(
        (anchor["lat_deg"].as_f64(), anchor["lon_deg"].as_f64(), anchor["source"].as_str()),
        (Some(lat0), Some(lon0), Some("upload"))
    );
    let error_m = terrain["position"]["max_position_error_m"].as_f64().unwrap();
    assert!(error_m > 0.0 && error_m < 0.1, "{error_m} m over a 6.6 x 4.6 km terrain");
    let (_, centred) = upload_utm(&s, &format!("?lat={lat0}&lon={lon0}&anchor=center")).await;
    assert_eq!(centred["geodetic_anchor"]["x_m"], 400_000.0 + 73.0 * 90.0 / 2.0);
    assert!(centred["position"]["max_position_error_m"].as_f64().unwrap() < error_m);

    let mission = json!({
        "terrain_id": terrain["id"], "target": {"x": 405_800.0, "y": 4_063_900.0},
        "uavs": [{"id": "u1", "start": {"x": 400_500.0, "y": 4_060_400.0}}],
        "planner": {"algorithm": "optimal"}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    // Forced: this test is about the position, not the track's constraints.
    let (st, _, plan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/mission.plan?force=true")).await;
    assert_eq!(st, StatusCode::OK);
    let plan: Value = serde_json::from_slice(&plan).unwrap();
    let home = plan["mission"]["plannedHomePosition"].as_array().unwrap();
    let (lat, lon) = (home[0].as_f64().unwrap(), home[1].as_f64().unwrap());
    // The start (the plan's home) is 640 m from the anchor: the geodesic distance
    // to the exported position is the planar one within the reported error.
    let start = &job["result"]["tracks"][0]["points"][0];
    let planar = (start["x"].as_f64().unwrap() - 400_000.0).hypot(start["y"].as_f64().unwrap() - 4_060_000.0);
    let geodesic = uav_planner::terrain::vincenty_distance_m(lat0, lon0, lat, lon);
    assert!((planar - geodesic).abs() <= error_m, "planar {planar} m, geodesic {geodesic} m");
    assert!(lat > lat0 && lon > lon0, "north-east of the corner: {lat} {lon}");

    // The position is stored: after a restart (no cached grid) the export is the same.
    let dir = s.stop().await.unwrap();
    let s = TestServer::start_in(dir.path(), |_| {}).await;
    let (st, again) = s.get(&format!("/v1/terrains/{}", terrain["id"].as_str().unwrap())).await;
    assert_eq!((st, &again["geodetic_anchor"]), (StatusCode::OK, anchor));
    let (st, _, replan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/mission.plan?force=true")).await;
    assert_eq!((st, serde_json::from_slice::<Value>(&replan).unwrap()), (StatusCode::OK, plan));
    s.stop().await;
}

/// A track whose constraint report is not ok: `409 constraint_violation` naming every
/// violation for `mission.plan` and `mission.waypoints`, unless `?force=true`; the
/// other exports are not refused.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_track_that_breaks_its_constraints_is_refused_unless_forced() {
    let s = TestServer::start(|_| {}).await;
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-wgs84.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=wgs84")).body(bytes).send().await.unwrap();
    let terrain: Value = r.json().await.unwrap();
    let mission = json!({
        "terrain_id": terrain["id"], "target": {"x": 2000.0, "y": 1800.0},
        "uavs": [{"id": "u1", "start": {"x": -2000.0, "y": -1500.0}}],
        // A no-fly zone across the straight line makes the track turn; no turn of
        // 100 km fits on the terrain.
        "no_fly_zones": [{"center": {"x": 0.0, "y": 150.0}, "radius_m": 600.0}],
        "constraints": {"max_turn_deg": 1.0, "min_turn_radius_m": 100000.0},
        "planner": {"algorithm": "optimal"}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let report = &job["result"]["tracks"][0]["constraints"];
    assert_eq!(report["ok"], false, "the mission must break a limit: {report}");
    let want = report["violations"].as_array().unwrap();
    assert!(!want.is_empty());

    for file in ["mission.plan", "mission.waypoints"] {
        let (st, ct, b) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/{file}")).await;
        assert_eq!((st, ct.as_str()), (StatusCode::CONFLICT, "application/problem+json"), "{file}");
        let p = problem(&b);
        assert_eq!(p["code"], "constraint_violation");
        assert_eq!(p["type"], "urn:uav-planner:problem:constraint_violation");
        let got = p["violations"].as_array().unwrap();
        assert_eq!(got.len(), want.len(), "every violation: {p}");
        for (g, w) in got.iter().zip(want) {
            assert_eq!(g["uav_id"], "u1");
            for k in ["constraint", "worst", "limit", "count", "at_point"] {
                assert_eq!(g[k], w[k], "{k} of {g}");
            }
            assert!(p["detail"].as_str().unwrap().contains(w["constraint"].as_str().unwrap()), "{p}");
        }
        let (st, _, b) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/{file}?force=true")).await;
        assert_eq!(st, StatusCode::OK, "{file} forced");
        if file == "mission.plan" {
            let plan: Value = serde_json::from_slice(&b).unwrap();
            assert_eq!(plan["uav_planner"]["constraints_ok"], false);
            assert_eq!(plan["uav_planner"]["violations"].as_array().unwrap(), want);
        }
        let (st, _, b) = fetch(&s, &format!("/v1/jobs/{id}/uavs/u1/{file}?force=maybe")).await;
        assert_eq!((st, problem(&b)["code"].as_str()), (StatusCode::BAD_REQUEST, Some("bad_request")));
    }
    for path in ["tracks.geojson", "tracks.kml", "render.svg"] {
        let (st, _, _) = fetch(&s, &format!("/v1/jobs/{id}/{path}")).await;
        assert_eq!(st, StatusCode::OK, "{path} is not refused");
    }
    s.stop().await;
}
