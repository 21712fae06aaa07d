//! Exports against PROJ, over HTTP: terrains whose CRS comes from the file (UTM 16N,
//! UTM 33S, State Plane in US feet) or from `?crs=` (the ESRI ASCII grid) are planned
//! with their starts and target on reference points of `tests/fixtures/crs/*.csv`
//! (pyproj 3.8 / PROJ 9.8.1), and every export (GeoJSON, KML, QGC plan, WPL) puts
//! those points where PROJ does, within 1 mm. No position is given at upload.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, root};

/// The agreement required with PROJ, metres.
const MM: f64 = 1e-3;

/// One reference point of a CSV: planar metres and PROJ's WGS 84 position.
#[derive(Debug, Clone, Copy)]
struct Reference {
    x_m: f64,
    y_m: f64,
    lat: f64,
    lon: f64,
}

/// The reference point of `csv` at cell `(col, row)` (row 0 south).
fn reference(csv: &str, col: u32, row: u32) -> Reference {
    let text = std::fs::read_to_string(root().join("tests/fixtures/crs").join(csv)).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        if v[at("col")].parse::<u32>().unwrap() == col && v[at("row")].parse::<u32>().unwrap() == row {
            let num = |name: &str| v[at(name)].parse::<f64>().unwrap();
            return Reference { x_m: num("x_m"), y_m: num("y_m"), lat: num("lat"), lon: num("lon") };
        }
    }
    panic!("no cell ({col}, {row}) in {csv}");
}

/// The ground distance between two nearby positions, metres (local scale; ample for
/// millimetres).
fn metres_apart(lat_a: f64, lon_a: f64, lat_b: f64, lon_b: f64) -> f64 {
    let m_per_deg = 111_320.0;
    let dy = (lat_a - lat_b) * m_per_deg;
    let dx = (lon_a - lon_b) * m_per_deg * lat_a.to_radians().cos();
    dx.hypot(dy)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

async fn text(s: &TestServer, path: &str) -> String {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::OK, "{path}");
    r.text().await.unwrap()
}

/// Uploads a fixture, plans one UAV from reference cell `from` to `to`, and checks
/// every export's first and last position against PROJ.
async fn exports_match_proj(s: &TestServer, file: &str, query: &str, csv: &str, from: (u32, u32), to: (u32, u32)) {
    let bytes = std::fs::read(root().join("tests/fixtures/dem").join(file)).unwrap();
    let r = s.client.post(s.url(&format!("/v1/terrains?name=t{query}"))).body(bytes).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED, "{file}: {}", r.text().await.unwrap());
    let terrain: Value = r.json().await.unwrap();
    assert_eq!(terrain["position"]["accuracy"], "exact", "{file}: {terrain}");
    let (start, target) = (reference(csv, from.0, from.1), reference(csv, to.0, to.1));
    let mission = json!({
        "terrain_id": terrain["id"],
        "target": {"x": target.x_m, "y": target.y_m},
        "uavs": [{"id": "u1", "start": {"x": start.x_m, "y": start.y_m}, "speed_mps": {"min": 25.0, "max": 35.0}}],
        "planner": {"algorithm": "astar"}
    });
    let job = s.wait_done(&s.submit(&mission).await).await;
    assert_eq!(job["status"], "succeeded", "{file}: {job}");
    let id = job["id"].as_str().unwrap();
    let near = |what: &str, lat: f64, lon: f64, want: Reference| {
        let d = metres_apart(lat, lon, want.lat, want.lon);
        assert!(d < MM, "{file} {what}: ({lat}, {lon}) is {d} m from PROJ's ({}, {})", want.lat, want.lon);
    };

    // The result's own track points.
    let points = job["result"]["tracks"][0]["points"].as_array().unwrap();
    let (first, last) = (&points[0], &points[points.len() - 1]);
    near("result start", f(&first["lat"]), f(&first["lon"]), start);
    near("result target", f(&last["lat"]), f(&last["lon"]), target);

    // GeoJSON: [lon, lat, h].
    let geo: Value = serde_json::from_str(&text(s, &format!("/v1/jobs/{id}/tracks.geojson")).await).unwrap();
    let coords = geo["features"][0]["geometry"]["coordinates"].as_array().unwrap();
    near("geojson start", f(&coords[0][1]), f(&coords[0][0]), start);
    near("geojson target", f(&coords[coords.len() - 1][1]), f(&coords[coords.len() - 1][0]), target);

    // KML: lon,lat,alt lines.
    let kml = text(s, &format!("/v1/jobs/{id}/tracks.kml")).await;
    let block = kml.split("<coordinates>\n").nth(1).unwrap().split("</coordinates>").next().unwrap();
    let triples: Vec<Vec<f64>> = block.lines().map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    near("kml start", triples[0][1], triples[0][0], start);
    near("kml target", triples[triples.len() - 1][1], triples[triples.len() - 1][0], target);

    // QGC plan: the planned home is the start, the last waypoint the target.
    let plan: Value =
        serde_json::from_str(&text(s, &format!("/v1/jobs/{id}/uavs/u1/mission.plan?force=true")).await).unwrap();
    let home = &plan["mission"]["plannedHomePosition"];
    near("plan home", f(&home[0]), f(&home[1]), start);
    let items = plan["mission"]["items"].as_array().unwrap();
    let waypoints: Vec<&Value> = items.iter().filter(|i| i["command"] == 16).collect();
    let end = &waypoints[waypoints.len() - 1]["params"];
    near("plan target", f(&end[4]), f(&end[5]), target);

    // WPL: the NAV_WAYPOINT rows, the first the start and the last the target.
    let wpl = text(s, &format!("/v1/jobs/{id}/uavs/u1/mission.waypoints?force=true")).await;
    let rows: Vec<Vec<f64>> = wpl
        .lines()
        .skip(1)
        .map(|l| l.split('\t').map(|v| v.parse().unwrap()).collect::<Vec<f64>>())
        .filter(|r| r[3] == 16.0)
        .collect();
    near("wpl start", rows[0][8], rows[0][9], start);
    near("wpl target", rows[rows.len() - 1][8], rows[rows.len() - 1][9], target);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn exports_of_terrains_with_a_crs_put_the_points_where_proj_does() {
    let s = TestServer::start(|_| {}).await;
    // UTM 16N, CRS from the GeoTIFF's GeoKeys; the same grid as ESRI ASCII with ?crs=.
    exports_match_proj(&s, "ridge-utm.tif", "", "ridge-utm.csv", (6, 6), (66, 42)).await;
    exports_match_proj(&s, "ridge-utm.asc", "&crs=EPSG:32616", "ridge-utm.csv", (12, 42), (60, 6)).await;
    // Southern hemisphere (false northing 10,000 km).
    exports_match_proj(&s, "ridge-utm33s.tif", "", "ridge-utm33s.csv", (6, 6), (66, 42)).await;
    // State Plane in US survey feet: planned in metres, exported where PROJ puts the feet.
    exports_match_proj(&s, "ridge-ncspcs-ftus.tif", "", "ridge-ncspcs-ftus.csv", (6, 6), (66, 42)).await;
    s.stop().await;
}

/// `GET /v1/terrains/{id}/position`, the viewer's cursor readout: every reference
/// point of each CRS fixture (all of its CSV rows) is where PROJ puts it, within 1 mm;
/// a terrain with no position, a non-number and a non-finite x are refused by name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_terrains_position_route_puts_every_point_where_proj_does() {
    let s = TestServer::start(|_| {}).await;
    for (file, csv) in [
        ("ridge-utm.tif", "ridge-utm.csv"),
        ("ridge-utm33s.tif", "ridge-utm33s.csv"),
        ("ridge-ncspcs-ftus.tif", "ridge-ncspcs-ftus.csv"),
    ] {
        let bytes = std::fs::read(root().join("tests/fixtures/dem").join(file)).unwrap();
        let r = s.client.post(s.url("/v1/terrains?name=t")).body(bytes).send().await.unwrap();
        assert_eq!(r.status(), StatusCode::CREATED, "{file}");
        let terrain: Value = r.json().await.unwrap();
        let id = terrain["id"].as_str().unwrap();
        let text = std::fs::read_to_string(root().join("tests/fixtures/crs").join(csv)).unwrap();
        let mut checked = 0;
        for line in text.lines().skip(1) {
            let v: Vec<&str> = line.split(',').collect();
            let (col, row) = (v[0].parse::<u32>().unwrap(), v[1].parse::<u32>().unwrap());
            let want = reference(csv, col, row);
            let (status, p) = s.get(&format!("/v1/terrains/{id}/position?x={}&y={}", want.x_m, want.y_m)).await;
            assert_eq!(status, StatusCode::OK, "{file}: {p}");
            let d = metres_apart(f(&p["lat_deg"]), f(&p["lon_deg"]), want.lat, want.lon);
            assert!(d < MM, "{file} ({col}, {row}): {p} is {d} m from PROJ's ({}, {})", want.lat, want.lon);
            assert_eq!(p["accuracy"], "exact");
            assert_eq!(p["crs"], terrain["crs"]);
            checked += 1;
        }
        assert!(checked > 10, "{csv}: {checked} points");
    }
    // The demo terrain is placed by lat/lon: approximate, and its anchor is exact.
    let (_, demo) = s.get("/v1/terrains/demo").await;
    let anchor = &demo["geodetic_anchor"];
    let (status, p) = s.get(&format!("/v1/terrains/demo/position?x={}&y={}", anchor["x_m"], anchor["y_m"])).await;
    assert_eq!(status, StatusCode::OK, "{p}");
    assert_eq!(p["accuracy"], "approximate");
    assert!(metres_apart(f(&p["lat_deg"]), f(&p["lon_deg"]), f(&anchor["lat_deg"]), f(&anchor["lon_deg"])) < MM);
    // Refusals, each named.
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=unplaced")).body(bytes).send().await.unwrap();
    let unplaced: Value = r.json().await.unwrap();
    let (status, p) = s.get(&format!("/v1/terrains/{}/position?x=1&y=2", unplaced["id"].as_str().unwrap())).await;
    assert_eq!((status, p["code"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("no_geodetic_origin")), "{p}");
    let (status, p) = s.get("/v1/terrains/demo/position?x=inf&y=2").await;
    assert_eq!((status, p["field"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("x")), "{p}");
    let (status, _) = s.get("/v1/terrains/demo/position?x=east&y=2").await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let (status, _) = s.get("/v1/terrains/nope/position?x=1&y=2").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    s.stop().await;
}
