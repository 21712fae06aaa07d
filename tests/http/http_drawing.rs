//! The decimated grids the viewer draws, over HTTP: a job's fused terrain
//! (`/layers/fused.json`) and a terrain's heights keep every `stride`-th cell of
//! the asked window (the smallest stride that fits `max_cells`), clipped to the
//! terrain, with the full-resolution layer's own values at the kept cells; a
//! `max_cells` out of range or a window off the terrain is a `422`, an unknown job
//! a `404`.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, problem};
use uav_planner::terrain::Grid;
use uav_planner::terrain::formats::{ReadLimits, read_terrain};

/// A 300 x 200 terrain of 30 m cells with a threat mountain (so the fused terrain
/// is not the DEM), planned cheaply; its job id and full fused layer.
async fn planned(s: &TestServer) -> (String, Grid) {
    let spec = json!({"cols": 300, "rows": 200, "cell_m": 30.0, "base": {"kind": "fractal", "height_m": 100.0,
        "relief_m": 120.0, "wavelength_m": 2000.0, "octaves": 4, "persistence": 0.5, "seed": 3}});
    let (code, body) = s.post_json("/v1/terrains", &json!({"name": "rolling", "synthetic": spec})).await;
    assert_eq!(code, StatusCode::CREATED, "{body}");
    let mission = json!({"terrain_id": body["id"], "target": {"x": 8000.0, "y": 5000.0},
        "uavs": [{"id": "a", "start": {"x": 500.0, "y": 600.0}}],
        "threats": [{"id": "M", "center": {"x": 4000.0, "y": 3000.0},
            "peak": {"height_m": 400.0, "spread_m": {"x": 900.0, "y": 700.0}}}],
        "planner": {"population": 10, "iterations": 5, "waypoints": 3, "runs": 1, "seed": 1}});
    let id = s.submit(&mission).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");
    let r = s.client.get(s.url(&format!("/v1/jobs/{id}/layers/fused.asc"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let (full, _) = read_terrain(&r.bytes().await.unwrap(), &ReadLimits::default()).unwrap();
    (id, full)
}

/// The view's cells are `full`'s every `stride`-th from (`first_col`, `first_row`):
/// their centres and their values, bit for bit. Returns (stride, columns, rows).
fn same_cells(view: &Value, full: &Grid) -> (usize, usize, usize) {
    let s = view["stride"].as_u64().unwrap() as usize;
    let (c0, r0) = (view["first_col"].as_u64().unwrap() as usize, view["first_row"].as_u64().unwrap() as usize);
    let (x, y, z) = (view["x"].as_array().unwrap(), view["y"].as_array().unwrap(), view["z"].as_array().unwrap());
    assert_eq!(z.len(), y.len());
    for (j, row) in z.iter().enumerate() {
        let row = row.as_array().unwrap();
        assert_eq!(row.len(), x.len());
        let r = r0 + j * s;
        assert_eq!(y[j].as_f64().unwrap(), full.cell_center(0, r).y, "row {r}");
        for (k, v) in row.iter().enumerate() {
            let c = c0 + k * s;
            assert_eq!(v.as_f64(), full.get(c, r), "cell ({c}, {r})");
        }
    }
    for (k, v) in x.iter().enumerate() {
        assert_eq!(v.as_f64().unwrap(), full.cell_center(c0 + k * s, 0).x);
    }
    (s, x.len(), y.len())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fused_view_keeps_every_stride_th_cell_of_the_full_layer() {
    let s = TestServer::start(|_| {}).await;
    let (id, full) = planned(&s).await;
    // The fused terrain, not the DEM: the mountain stands on the terrain's heights.
    let terrain = s.get(&format!("/v1/jobs/{id}")).await.1["terrain_id"].as_str().unwrap().to_string();
    let (_, dem) = s.get(&format!("/v1/terrains/{terrain}/heights?max_cells=1000000")).await;
    let (_, fused) = s.get(&format!("/v1/jobs/{id}/layers/fused.json?max_cells=1000000")).await;
    let (dem_z, fused_z) = (dem["z"][100][133].as_f64().unwrap(), fused["z"][100][133].as_f64().unwrap());
    assert!(fused_z > dem_z + 50.0, "the mountain's top: fused {fused_z} m, DEM {dem_z} m");
    for max in [1u64, 100, 5000, 15_000, 60_000, 1_000_000] {
        let (code, view) = s.get(&format!("/v1/jobs/{id}/layers/fused.json?max_cells={max}")).await;
        assert_eq!(code, StatusCode::OK, "{view}");
        let (stride, nx, ny) = same_cells(&view, &full);
        assert_eq!((view["first_col"].as_u64(), view["first_row"].as_u64()), (Some(0), Some(0)));
        assert!((nx * ny) as u64 <= max, "{nx} x {ny} > {max}");
        assert_eq!((nx, ny), (300usize.div_ceil(stride), 200usize.div_ceil(stride)));
        if stride > 1 {
            // The smallest stride that fits: one less would not.
            assert!((300usize.div_ceil(stride - 1) * 200usize.div_ceil(stride - 1)) as u64 > max, "{max}");
        }
    }
    // The default is 40 000 cells.
    let (_, view) = s.get(&format!("/v1/jobs/{id}/layers/fused.json")).await;
    assert_eq!(view["stride"], 2, "300 x 200 needs a stride of 2 for 40 000");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_window_is_clipped_to_the_terrain_and_decimated_on_its_own() {
    let s = TestServer::start(|_| {}).await;
    let (id, full) = planned(&s).await;
    let fused = |q: &str| format!("/v1/jobs/{id}/layers/fused.json?{q}");
    // Cells 33..=66 by 16..=50: those whose centres are in the window and the cells
    // holding its corners, at full resolution.
    let (code, view) = s.get(&fused("max_cells=1000000&x_min=1000&x_max=2000&y_min=500&y_max=1500")).await;
    assert_eq!(code, StatusCode::OK, "{view}");
    assert_eq!((view["first_col"].as_u64(), view["first_row"].as_u64()), (Some(33), Some(16)));
    assert_eq!(same_cells(&view, &full), (1, 34, 35));
    // The same window in at most 100 cells: every 4th, from the window's corner.
    let (_, view) = s.get(&fused("max_cells=100&x_min=1000&x_max=2000&y_min=500&y_max=1500")).await;
    assert_eq!((view["first_col"].as_u64(), view["first_row"].as_u64()), (Some(33), Some(16)));
    assert_eq!(same_cells(&view, &full), (4, 9, 9));
    // A window past the terrain's edges is clipped to it; one edge alone is a window.
    let (_, view) = s.get(&fused("max_cells=1000000&x_min=-5000&x_max=99999&y_min=-1&y_max=1e9")).await;
    assert_eq!(same_cells(&view, &full), (1, 300, 200));
    let (_, view) = s.get(&fused("max_cells=1000000&x_min=8700")).await;
    assert_eq!(view["first_col"], 290);
    assert_eq!(same_cells(&view, &full), (1, 10, 200));
    // The terrain's heights take the same window.
    let terrain = s.get(&format!("/v1/jobs/{id}")).await.1["terrain_id"].as_str().unwrap().to_string();
    let (code, heights) = s
        .get(&format!("/v1/terrains/{terrain}/heights?max_cells=100&x_min=1000&x_max=2000&y_min=500&y_max=1500"))
        .await;
    assert_eq!(code, StatusCode::OK, "{heights}");
    let (_, view) = s.get(&fused("max_cells=100&x_min=1000&x_max=2000&y_min=500&y_max=1500")).await;
    for key in ["stride", "first_col", "first_row", "x", "y"] {
        assert_eq!(heights[key], view[key], "{key}: the same cells of the same lattice");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_sizes_and_windows_are_refused() {
    let s = TestServer::start(|_| {}).await;
    let (id, _) = planned(&s).await;
    for (q, field) in [
        ("max_cells=0", "max_cells"),
        ("max_cells=1000001", "max_cells"),
        ("x_min=500&x_max=500", "x_min"),
        ("y_min=900&y_max=100", "y_min"),
        ("x_min=100000&x_max=200000", "x_min"),
        ("y_max=-10", "x_min"),
        ("x_min=NaN", "x_min"),
        ("y_max=inf", "y_max"),
    ] {
        for path in [format!("/v1/jobs/{id}/layers/fused.json?{q}"), format!("/v1/terrains/demo/heights?{q}")] {
            let (code, body) = s.get(&path).await;
            assert_eq!(code, StatusCode::UNPROCESSABLE_ENTITY, "{path}: {body}");
            problem(&body, 422, "invalid_field");
            assert_eq!(body["field"], field, "{path}");
        }
    }
    let (code, body) = s.get(&format!("/v1/jobs/{id}/layers/fused.json?max_cells=ten")).await;
    assert_eq!(code, StatusCode::BAD_REQUEST, "{body}");
    let (code, body) = s.get("/v1/jobs/j_nope/layers/fused.json?max_cells=100").await;
    assert_eq!(code, StatusCode::NOT_FOUND, "{body}");
    problem(&body, 404, "not_found");
    s.stop().await;
}
