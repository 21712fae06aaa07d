//! The maps and layers a job serves, drawn from its stored result and the fused
//! terrain the replica caches, are byte for byte the ones a planning space rebuilt
//! on the whole terrain gives (how the exports were made before): on a mission
//! cropped to a window, with a threat mountain inside the window and one outside
//! it, a radar and a no-fly zone; each export asked twice (the second time from
//! the cache).

use crate::support;

use reqwest::StatusCode;
use serde_json::json;
use support::TestServer;
use uav_planner::export::{layers, render};
use uav_planner::planning::{Mission, PlanResult, build_space};
use uav_planner::service::api::exports::MAP_FONT;
use uav_planner::terrain::formats::write_esri_ascii;
use uav_planner::terrain::synthetic::{SyntheticSpec, generate};

async fn fetch(s: &TestServer, path: &str) -> Vec<u8> {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK, "{path}");
    r.bytes().await.unwrap().to_vec()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exports_of_a_cropped_plan_are_the_whole_rebuilt_spaces() {
    let s = TestServer::start(|_| {}).await;
    let spec = json!({"cols": 300, "rows": 200, "cell_m": 30.0, "base": {"kind": "fractal", "height_m": 100.0,
        "relief_m": 120.0, "wavelength_m": 2000.0, "octaves": 4, "persistence": 0.5, "seed": 7}});
    let (code, body) = s.post_json("/v1/terrains", &json!({"name": "rolling", "synthetic": spec})).await;
    assert_eq!(code, StatusCode::CREATED, "{body}");
    let mut mission = json!({
        "target": {"x": 1500.0, "y": 1200.0},
        "uavs": [{"id": "a", "start": {"x": 300.0, "y": 300.0}, "speed_mps": {"min": 25.0, "max": 35.0}},
                 {"id": "b", "start": {"x": 400.0, "y": 1800.0}, "speed_mps": {"min": 25.0, "max": 35.0}}],
        "threats": [
            {"id": "M-in", "center": {"x": 900.0, "y": 900.0},
             "peak": {"height_m": 350.0, "spread_m": {"x": 300.0, "y": 250.0}}},
            {"id": "M-out", "center": {"x": 7500.0, "y": 4800.0},
             "peak": {"height_m": 400.0, "spread_m": {"x": 400.0, "y": 300.0}}},
            {"id": "R1", "center": {"x": 1100.0, "y": 600.0}, "radius_m": 300.0}
        ],
        "no_fly_zones": [{"center": {"x": 700.0, "y": 1500.0}, "radius_m": 150.0}],
        "planner": {"algorithm": "astar", "crop_to_mission": true}
    });
    let m: Mission = serde_json::from_value(mission.clone()).unwrap();
    mission["terrain_id"] = body["id"].clone();
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let window = &job["result"]["surface"]["window"];
    let (cols, rows) = (window["cols"].as_u64().unwrap(), window["rows"].as_u64().unwrap());
    assert!(cols < 250 && rows <= 200, "planned in a window: {window}");

    // The old way: the planning space of the whole terrain, rebuilt.
    let result: PlanResult = serde_json::from_value(job["result"].clone()).unwrap();
    let spec: SyntheticSpec = serde_json::from_value(spec).unwrap();
    let grid = generate(&spec, u64::MAX).unwrap();
    let space = build_space(&grid, &m).unwrap();
    let fused = &space.surface.fused;
    assert_ne!(layers::fused_asc(fused), write_esri_ascii(&grid), "the mountains are fused in");
    let expected: Vec<(&str, Vec<u8>)> = vec![
        ("render.svg", render::render_svg(&result, fused, &m).into_bytes()),
        ("render.png", render::render_png(&result, fused, &m, &[MAP_FONT]).unwrap()),
        ("layers/fused.asc", layers::fused_asc(fused).into_bytes()),
        ("layers/threat.asc", layers::threat_asc(fused, &space.threats).unwrap().into_bytes()),
        ("layers/surface.asc", layers::surface_asc(&space).unwrap().into_bytes()),
    ];
    for round in ["first", "cached"] {
        for (path, bytes) in &expected {
            let served = fetch(&s, &format!("/v1/jobs/{id}/{path}")).await;
            assert!(served == *bytes, "{path} ({round}): {} bytes served, {} rebuilt", served.len(), bytes.len());
        }
    }
    // The map shows the mountain outside the window.
    assert!(std::str::from_utf8(&expected[0].1).unwrap().contains(">M-out</text>"));
    s.stop().await;
}
