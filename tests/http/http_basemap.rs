//! The basemap over HTTP: tiles of `--basemap-mbtiles` by XYZ address (the file's
//! TMS rows flipped), what `/v1/basemap` says, the page policy with and without
//! `--basemap-url`, and the lon/lat grid the viewer warps tiles with.

use crate::support;

use reqwest::StatusCode;
use serde_json::Value;
use support::{TestServer, problem, root};
use uav_planner::service::api::guards::PAGE_POLICY;

fn fixture() -> std::path::PathBuf {
    root().join("tests/fixtures/basemap/ridge-utm.mbtiles")
}

/// Every tile of the fixture: `(zoom, column, TMS row, bytes)`, read with SQLite itself.
fn fixture_tiles() -> Vec<(u32, u32, u32, Vec<u8>)> {
    let db = rusqlite::Connection::open_with_flags(fixture(), rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    let mut stmt = db.prepare("SELECT zoom_level, tile_column, tile_row, tile_data FROM tiles").unwrap();
    let rows = stmt.query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?, r.get(3)?))).unwrap();
    rows.collect::<Result<Vec<_>, _>>().unwrap()
}

fn fixture_metadata(name: &str) -> String {
    let db = rusqlite::Connection::open_with_flags(fixture(), rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY).unwrap();
    db.query_row("SELECT value FROM metadata WHERE name = ?1", [name], |r| r.get(0)).unwrap()
}

async fn with_fixture() -> TestServer {
    TestServer::start(|a| a.basemap.mbtiles = Some(fixture())).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_tile_by_xyz_is_the_files_tile_at_the_flipped_row() {
    let s = with_fixture().await;
    let tiles = fixture_tiles();
    assert!(tiles.len() >= 10, "the fixture has {} tiles", tiles.len());
    for (z, x, tms_row, bytes) in &tiles {
        let y = (1u32 << z) - 1 - tms_row;
        assert_ne!(y, *tms_row, "the flip matters for {z}/{x}/{y}");
        let r = s.client.get(s.url(&format!("/v1/basemap/tiles/{z}/{x}/{y}"))).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::OK, "{z}/{x}/{y}");
        assert_eq!(r.headers()["content-type"], "image/png");
        assert!(r.headers()["cache-control"].to_str().unwrap().contains("max-age="));
        assert_eq!(r.bytes().await.unwrap().as_ref(), bytes.as_slice(), "{z}/{x}/{y}");
    }
    // The unflipped row of a tile is another place, where the file has none.
    let (z, x, tms_row, _) = &tiles[0];
    let (status, body) = s.get(&format!("/v1/basemap/tiles/{z}/{x}/{tms_row}")).await;
    problem(&body, 404, "not_found");
    assert_eq!(status, StatusCode::NOT_FOUND);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tile_addresses_off_the_grid_are_refused_by_field() {
    let s = with_fixture().await;
    for (path, status, code, field) in [
        ("/v1/basemap/tiles/31/0/0", 422, "invalid_field", "z"),
        ("/v1/basemap/tiles/2/4/0", 422, "invalid_field", "x"),
        ("/v1/basemap/tiles/2/0/4", 422, "invalid_field", "y"),
        ("/v1/basemap/tiles/0/0/-1", 400, "bad_request", "y"),
        ("/v1/basemap/tiles/z/0/0", 400, "bad_request", "z"),
        ("/v1/basemap/tiles/99999999999/0/0", 400, "bad_request", "z"),
    ] {
        let (got, body) = s.get(path).await;
        assert_eq!(got.as_u16(), status, "{path}: {body}");
        problem(&body, status, code);
        assert_eq!(body["field"], field, "{path}");
    }
    let (_, body) = s.get("/v1/basemap/tiles/0/0/0").await;
    problem(&body, 404, "not_found");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_basemap_route_gives_the_files_metadata() {
    let s = with_fixture().await;
    let (status, b) = s.get("/v1/basemap").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(b["configured"], true);
    assert_eq!(b["source"], "mbtiles");
    assert_eq!(b["tiles"], "/v1/basemap/tiles/{z}/{x}/{y}");
    assert_eq!(b["format"], "png");
    assert_eq!(b["attribution"], fixture_metadata("attribution"));
    assert_eq!(b["name"], fixture_metadata("name"));
    let zooms: Vec<u32> = fixture_tiles().iter().map(|t| t.0).collect();
    assert_eq!(b["min_zoom"], *zooms.iter().min().unwrap());
    assert_eq!(b["max_zoom"], *zooms.iter().max().unwrap());
    let bounds: Vec<f64> = fixture_metadata("bounds").split(',').map(|v| v.parse().unwrap()).collect();
    let served: Vec<f64> = b["bounds"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(served, bounds);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_basemap_the_route_says_so_and_the_policy_adds_nothing() {
    let s = TestServer::start(|_| {}).await;
    let (status, b) = s.get("/v1/basemap").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(b["configured"], false);
    assert!(b["tiles"].is_null() && b["source"].is_null(), "{b}");
    let (status, body) = s.get("/v1/basemap/tiles/0/0/0").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    problem(&body, 404, "not_found");
    let page = s.client.get(s.url("/")).send().await.unwrap();
    assert_eq!(page.headers()["content-security-policy"], PAGE_POLICY);
    s.stop().await;
}

/// The directive of a policy that starts with `name`.
fn directive(policy: &str, name: &str) -> Vec<String> {
    let d = policy.split(';').map(str::trim).find(|d| d.split(' ').next() == Some(name)).unwrap();
    d.split(' ').skip(1).map(String::from).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_online_basemap_adds_its_origin_to_the_page_policy_only() {
    let template = "https://tile.example.org/{z}/{x}/{y}.png";
    let s = TestServer::start(|a| {
        a.basemap.url = Some(template.into());
        a.basemap.attribution = Some("Example tiles".into());
    })
    .await;
    for path in ["/", "/docs"] {
        let r = s.client.get(s.url(path)).send().await.unwrap();
        let policy = r.headers()["content-security-policy"].to_str().unwrap().to_string();
        for name in ["img-src", "connect-src"] {
            let mut want = directive(PAGE_POLICY, name);
            want.push("https://tile.example.org".into());
            assert_eq!(directive(&policy, name), want, "{path} {name}");
        }
        for name in ["default-src", "script-src", "style-src", "frame-ancestors"] {
            assert_eq!(directive(&policy, name), directive(PAGE_POLICY, name), "{path} {name}");
        }
    }
    let (_, b) = s.get("/v1/basemap").await;
    assert_eq!((b["source"].as_str(), b["tiles"].as_str()), (Some("url"), Some(template)), "{b}");
    assert_eq!(b["attribution"], "Example tiles");
    // The server serves no tiles of an online basemap.
    let (status, _) = s.get("/v1/basemap/tiles/0/0/0").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    s.stop().await;
}

async fn upload_ridge(s: &TestServer) -> Value {
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=ridge")).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    r.json().await.unwrap()
}

/// The grid's corners are the terrain's extent's, placed as `/position` places
/// them (and as GDAL does: `gdalinfo` gives the lower left as 88°7'9.16" W,
/// 36°40'49.36" N); the demo's grid is approximate.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_lon_lat_grid_spans_the_extent_by_the_terrains_own_transform() {
    let s = TestServer::start(|_| {}).await;
    let t = upload_ridge(&s).await;
    let id = t["id"].as_str().unwrap();
    let (status, g) = s.get(&format!("/v1/terrains/{id}/lonlat?n=5")).await;
    assert_eq!(status, StatusCode::OK, "{g}");
    assert_eq!(
        (g["n"].as_u64(), g["accuracy"].as_str(), g["crs"].as_str()),
        (Some(5), Some("exact"), Some("EPSG:32616"))
    );
    assert_eq!(g["x_min_m"], 400000.0);
    assert_eq!(g["y_max_m"], 4064590.0);
    assert_eq!(g["lat_deg"].as_array().unwrap().len(), 5);
    let (ll_lon, ll_lat) = (g["lon_deg"][0][0].as_f64().unwrap(), g["lat_deg"][0][0].as_f64().unwrap());
    assert!((ll_lon - -(88.0 + 7.0 / 60.0 + 9.16 / 3600.0)).abs() < 1e-5, "{ll_lon}");
    assert!((ll_lat - (36.0 + 40.0 / 60.0 + 49.36 / 3600.0)).abs() < 1e-5, "{ll_lat}");
    for (row, col) in [(0, 0), (4, 4), (2, 3), (4, 0)] {
        let x = 400000.0 + 6570.0 * col as f64 / 4.0;
        let y = 4060000.0 + 4590.0 * row as f64 / 4.0;
        let (_, p) = s.get(&format!("/v1/terrains/{id}/position?x={x}&y={y}")).await;
        assert_eq!(g["lat_deg"][row][col], p["lat_deg"], "{row} {col}");
        assert_eq!(g["lon_deg"][row][col], p["lon_deg"], "{row} {col}");
    }
    let (_, demo) = s.get("/v1/terrains/demo/lonlat").await;
    assert_eq!((demo["n"].as_u64(), demo["accuracy"].as_str()), (Some(17), Some("approximate")), "{demo}");
    assert!(demo["crs"].is_null());
    for bad in ["n=1", "n=66"] {
        let (_, body) = s.get(&format!("/v1/terrains/{id}/lonlat?{bad}")).await;
        problem(&body, 422, "invalid_field");
        assert_eq!(body["field"], "n");
    }
    let (status, _) = s.get("/v1/terrains/nope/lonlat").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    s.stop().await;
}
