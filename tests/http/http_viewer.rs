//! The viewer over HTTP: the page and its assets are served from the binary, the
//! decimated heights fit the asked size, and a job shows the mission it ran.

use crate::support;

use reqwest::StatusCode;
use support::{TestServer, quick_mission};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn page_and_assets_are_embedded() {
    let s = TestServer::start(|_| {}).await;
    for (path, kind, needle) in [
        ("/", "text/html", "coordination-state"),
        ("/viewer/app.js", "text/javascript", "followEvents"),
        ("/viewer/api.js", "text/javascript", "keyedFetch"),
        ("/viewer/flight.js", "text/javascript", "positionAt"),
        ("/viewer/fleet.js", "text/javascript", "drawSeparation"),
        ("/viewer/plots.js", "text/javascript", "draw3d"),
        ("/viewer/form.js", "text/javascript", "showProblem"),
        ("/viewer/exports.js", "text/javascript", "drawDownloads"),
        ("/viewer/map.js", "text/javascript", "missionHandles"),
        ("/viewer/zoom.js", "text/javascript", "refineMap"),
        ("/viewer/points.js", "text/javascript", "drawPoints"),
        ("/viewer/basemap.js", "text/javascript", "basemapUnder"),
        ("/viewer/infeasible.js", "text/javascript", "drawInfeasible"),
        ("/viewer/upload.js", "text/javascript", "uploadFile"),
        ("/viewer/style.css", "text/css", "#controls"),
        ("/viewer/plotly.min.js", "text/javascript", "plotly"),
        ("/viewer/examples/paper-3uav-sequential.json", "application/json", "uav-3"),
    ] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{path}");
        let ct = r.headers()["content-type"].to_str().unwrap().to_string();
        assert!(ct.starts_with(kind), "{path}: {ct}");
        assert!(r.text().await.unwrap().contains(needle), "{path}");
    }
    let (status, body) = s.get("/viewer/examples/nope.json").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(body["status"], 404);
    s.stop().await;
}

/// The Example list's ridge mission comes with its terrain: the page uploads
/// `/viewer/examples/ridge-utm.tif` (the fixture's bytes), and the mission planned on
/// it is the README's: three UAVs, simultaneous.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_ridge_example_is_served_with_its_terrain_and_plans_on_it() {
    let s = TestServer::start(|_| {}).await;
    let r = s.client.get(s.url("/viewer/examples/ridge-utm.tif")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert_eq!(r.headers()["content-type"], "image/tiff");
    let dem = r.bytes().await.unwrap();
    let fixture = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/dem/ridge-utm.tif")).unwrap();
    assert_eq!(dem.as_ref(), fixture.as_slice());
    let uploaded = s
        .client
        .post(s.url("/v1/terrains?name=ridge"))
        .header("content-type", "application/octet-stream")
        .body(dem)
        .send()
        .await
        .unwrap();
    assert_eq!(uploaded.status(), StatusCode::CREATED);
    let terrain: serde_json::Value = uploaded.json().await.unwrap();
    let (_, mut mission) = s.get("/viewer/examples/ridge-3uav.json").await;
    mission["terrain_id"] = terrain["id"].clone();
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["result"]["tracks"].as_array().unwrap().len(), 3);
    assert_eq!(job["result"]["coordination"]["state"], "simultaneous");
    s.stop().await;
}

/// The page's track colours are the renders' and the KML's: `/viewer/colours.js`
/// lists the render palette in order.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_colours_the_uavs_as_the_exports_do() {
    let s = TestServer::start(|_| {}).await;
    let r = s.client.get(s.url("/viewer/colours.js")).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(r.headers()["content-type"].to_str().unwrap().starts_with("text/javascript"));
    let js = r.text().await.unwrap();
    let list = js.split_once("const COLOURS = [").and_then(|(_, rest)| rest.split_once("];")).expect("COLOURS").0;
    let colours: Vec<&str> = list.split(", ").map(|c| c.trim_matches('"')).collect();
    let palette: Vec<&str> = (0..8).map(uav_planner::export::render::track_colour).collect();
    assert_eq!(colours, palette);
    let page = s.client.get(s.url("/")).send().await.unwrap().text().await.unwrap();
    let (colours_at, app_at) = (page.find("/viewer/colours.js").unwrap(), page.find("/viewer/app.js").unwrap());
    assert!(colours_at < app_at, "colours.js loads before the scripts that use it");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn heights_are_decimated_to_fit() {
    let s = TestServer::start(|_| {}).await;
    for max in [1u64, 100, 5000, 176_400, 1_000_000] {
        let (status, h) = s.get(&format!("/v1/terrains/demo/heights?max_cells={max}")).await;
        assert_eq!(status, StatusCode::OK);
        let (nx, ny) = (h["x"].as_array().unwrap().len(), h["y"].as_array().unwrap().len());
        assert!((nx * ny) as u64 <= max, "{nx} x {ny} > {max}");
        let stride = h["stride"].as_u64().unwrap() as usize;
        assert_eq!(nx, 420usize.div_ceil(stride));
        assert_eq!(h["z"].as_array().unwrap().len(), ny);
        assert_eq!(h["x"][0], 15.0);
        if stride > 1 {
            // the smallest stride that fits: one less would not
            assert!((420usize.div_ceil(stride - 1).pow(2) as u64) > max);
        }
    }
    let (status, body) = s.get("/v1/terrains/demo/heights?max_cells=0").await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(body["field"], "max_cells");
    let (status, _) = s.get("/v1/terrains/nope/heights").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_shows_its_mission() {
    let s = TestServer::start(|_| {}).await;
    let terrain = s.small_terrain().await;
    let mission = quick_mission(&terrain, 3);
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    // The stored mission is the submitted one with every default filled in.
    for (stored, sent) in job["mission"]["uavs"].as_array().unwrap().iter().zip(mission["uavs"].as_array().unwrap()) {
        assert_eq!(stored["id"], sent["id"]);
        assert_eq!(stored["start"], sent["start"]);
        assert_eq!(stored["speed_mps"]["min"], 100.0);
    }
    // The terrain is the job's field; the stored mission is the core's, without it.
    assert_eq!(job["terrain_id"], terrain.as_str());
    assert!(job["mission"].get("terrain_id").is_none(), "{job}");
    s.stop().await;
}
