//! The newcomer's walkthrough over HTTP: the real ridge DEM fixture, the
//! `examples/ridge-3uav.json` mission planned on it, its layers (no-data kept) and
//! its PNG map (text drawn with the embedded font).

use crate::support;

use reqwest::StatusCode;
use resvg::tiny_skia::Pixmap;
use serde_json::{Value, json};
use support::{TestServer, example, root};
use uav_planner::export::render::svg_to_png;
use uav_planner::service::api::exports::MAP_FONT;
use uav_planner::terrain::formats::{ReadLimits, read_terrain};

async fn fetch(s: &TestServer, path: &str) -> (StatusCode, Vec<u8>) {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    (r.status(), r.bytes().await.unwrap().to_vec())
}

/// Uploads the fixture, plans the example on it; returns the job id.
async fn plan_ridge_example(s: &TestServer) -> (String, Value) {
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=ridge")).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mut mission = example("ridge-3uav.json").expect("examples/ridge-3uav.json");
    mission["terrain_id"] = terrain["id"].clone();
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    (id, job)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_ridge_example_plans_on_the_fixture_with_layers_and_a_labelled_map() {
    let s = TestServer::start(|_| {}).await;
    let (id, job) = plan_ridge_example(&s).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let tracks = job["result"]["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 3);
    for t in tracks {
        assert!(t["length_m"].as_f64().unwrap() > 1000.0, "{}", t["uav_id"]);
    }
    assert!(["simultaneous", "sequential"].contains(&job["result"]["coordination"]["state"].as_str().unwrap()));

    // Every layer writes NODATA_value at the DEM's five no-data cells, and only there.
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let limits = ReadLimits { max_cells: 1 << 20 };
    let (dem, _) = read_terrain(&dem, &limits).unwrap();
    assert_eq!(dem.nodata_count(), 5);
    for layer in ["fused", "surface", "threat"] {
        let (st, body) = fetch(&s, &format!("/v1/jobs/{id}/layers/{layer}.asc")).await;
        assert_eq!(st, StatusCode::OK, "{layer}");
        let text = String::from_utf8(body).unwrap();
        let nodata = text.lines().find_map(|l| l.strip_prefix("NODATA_value ")).unwrap().trim().to_string();
        let written = text.lines().skip(6).flat_map(str::split_whitespace).filter(|v| *v == nodata).count();
        assert_eq!(written, 5, "{layer}: NODATA_value {nodata} written {written} times");
        let (grid, _) = read_terrain(text.as_bytes(), &limits).unwrap();
        for i in 0..dem.len() {
            assert_eq!(grid.is_nodata(i), dem.is_nodata(i), "{layer}: cell {i}");
        }
    }

    // The PNG is the SVG drawn with the embedded font, and its text makes pixels that
    // a render without any font lacks.
    let (st, svg) = fetch(&s, &format!("/v1/jobs/{id}/render.svg")).await;
    assert_eq!(st, StatusCode::OK);
    let svg = String::from_utf8(svg).unwrap();
    let (st, png) = fetch(&s, &format!("/v1/jobs/{id}/render.png")).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(png, svg_to_png(&svg, &[MAP_FONT]).unwrap(), "render.png uses the embedded font");
    let with_text = Pixmap::decode_png(&png).unwrap();
    let without = Pixmap::decode_png(&svg_to_png(&svg, &[]).unwrap()).unwrap();
    let dark = |p: &Pixmap| p.pixels().iter().filter(|c| u32::from(c.red()) + u32::from(c.green()) < 160).count();
    let differing = with_text.pixels().iter().zip(without.pixels()).filter(|(a, b)| a != b).count();
    assert!(dark(&with_text) > dark(&without) + 500, "{} vs {} dark pixels", dark(&with_text), dark(&without));
    assert!(differing > 2000, "{differing} pixels differ with text");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_position_advice_and_the_example_agree() {
    // The fixture names its CRS (EPSG:32616): its anchor is the centre of its extent.
    let s = TestServer::start(|_| {}).await;
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let url = "/v1/terrains?name=ridge";
    let r = s.client.post(s.url(url)).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let t: Value = r.json().await.unwrap();
    let a = &t["geodetic_anchor"];
    assert_eq!((a["x_m"].as_f64(), a["y_m"].as_f64()), (Some(403285.0), Some(4062295.0)), "{t}");
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = t["id"].clone();
    let id = s.submit(&mission).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");
    let (st, plan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/uav-1/mission.plan")).await;
    assert_eq!(st, StatusCode::OK);
    let plan: Value = serde_json::from_slice(&plan).unwrap();
    assert_eq!(plan["fileType"], json!("Plan"));
    s.stop().await;
}
