//! Positions and heights of the exports over HTTP, on the UTM fixture placed at its
//! centre: every exported position (GeoJSON, KML, QGC plan and WPL) is the result's
//! own track point position, which is `Georef::lat_lon_of` of its planar point;
//! GeoJSON is RFC 7946 with ellipsoidal heights (AMSL + EGM96 N); `agl_m` is the
//! height above the raw DEM.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, root};
use uav_planner::planning::{Georef, Grid, PlanResult, Point2};
use uav_planner::terrain::formats::{ReadLimits, read_terrain};

/// Positions are compared to this, degrees (the files carry shortest round-trip decimals).
const SAME_DEG: f64 = 1e-9;

async fn fetch(s: &TestServer, path: &str) -> (StatusCode, String, String) {
    let r = s.client.get(s.url(path)).send().await.unwrap();
    let status = r.status();
    let ct = r.headers().get("content-type").map(|v| v.to_str().unwrap().to_string()).unwrap_or_default();
    (status, ct, r.text().await.unwrap())
}

/// Uploads `ridge-utm.asc` centred at 36.70140 N, 88.08274 W, plans a two-UAV
/// hybrid mission on it; returns the terrain view and the succeeded job.
async fn plan_on_placed_fixture(s: &TestServer) -> (Value, Value) {
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let query = "/v1/terrains?name=ridge&lat=36.70140&lon=-88.08274&anchor=center";
    let r = s.client.post(s.url(query)).body(bytes).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mission = json!({
        "terrain_id": terrain["id"], "target": {"x": 405_800.0, "y": 4_063_900.0},
        "uavs": [{"id": "u1", "start": {"x": 400_500.0, "y": 4_060_400.0}},
                 {"id": "u2", "start": {"x": 406_000.0, "y": 4_060_300.0}}],
        // A broad threat mountain across the routes (no threat cost): fused != DEM there.
        "threats": [{"center": {"x": 403_200.0, "y": 4_062_200.0}, "weight": 0.0,
                     "peak": {"height_m": 750.0, "spread_m": {"x": 2500.0, "y": 2500.0}}}],
        "planner": {"algorithm": "hybrid", "population": 10, "iterations": 5, "waypoints": 3, "runs": 1}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    (terrain, job)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The georeference the terrain view describes (a position given at upload).
fn georef_of(terrain: &Value) -> Georef {
    let a = &terrain["geodetic_anchor"];
    Georef::anchored(Point2::new(f(&a["x_m"]), f(&a["y_m"])), f(&a["lat_deg"]), f(&a["lon_deg"]))
}

/// The DEM's height at `p`, bilinear between the four cell centres around it
/// (written here, apart from the planner's sampling); `None` near no-data.
fn dem_bilinear(dem: &Grid, p: Point2) -> Option<f64> {
    let u = ((p.x - dem.origin().x) / dem.dx() - 0.5).clamp(0.0, (dem.cols() - 1) as f64);
    let v = ((p.y - dem.origin().y) / dem.dy() - 0.5).clamp(0.0, (dem.rows() - 1) as f64);
    let (c0, r0) = ((u.floor() as usize).min(dem.cols() - 2), (v.floor() as usize).min(dem.rows() - 2));
    let (fu, fv) = (u - c0 as f64, v - r0 as f64);
    let h = |c: usize, r: usize| dem.get(c, r);
    let (a, b, c, d) = (h(c0, r0)?, h(c0 + 1, r0)?, h(c0, r0 + 1)?, h(c0 + 1, r0 + 1)?);
    Some(a * (1.0 - fu) * (1.0 - fv) + b * fu * (1.0 - fv) + c * (1.0 - fu) * fv + d * fu * fv)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_export_writes_the_results_own_positions_and_heights_with_their_datum() {
    let s = TestServer::start(|_| {}).await;
    let (terrain, job) = plan_on_placed_fixture(&s).await;
    let id = job["id"].as_str().unwrap();
    let georef = georef_of(&terrain);
    let result: PlanResult = serde_json::from_value(job["result"].clone()).unwrap();

    // The result: every point and waypoint has lat/lon = lat_lon_of(x, y), and
    // agl_m = z - DEM under it.
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let (dem, _) = read_terrain(&dem, &ReadLimits { max_cells: 1 << 20 }).unwrap();
    let fused = fetch(&s, &format!("/v1/jobs/{id}/layers/fused.asc")).await.2;
    let (fused, _) = read_terrain(fused.as_bytes(), &ReadLimits { max_cells: 1 << 20 }).unwrap();
    let (mut checked, mut total, mut under_mountain) = (0, 0, 0);
    for t in &result.tracks {
        assert!(!t.waypoints.is_empty());
        let planar = t.points.iter().map(|p| (p.x, p.y, p.lat, p.lon));
        for (x, y, lat, lon) in planar.chain(t.waypoints.iter().map(|w| (w.x, w.y, w.lat, w.lon))) {
            let (want_lat, want_lon) = georef.lat_lon_of(Point2::new(x, y)).unwrap();
            let (lat, lon) = (lat.expect("lat on a placed terrain"), lon.expect("lon"));
            assert!((lat - want_lat).abs() < SAME_DEG && (lon - want_lon).abs() < SAME_DEG, "({x}, {y})");
        }
        for p in &t.points {
            total += 1;
            if let Some(ground) = dem_bilinear(&dem, Point2::new(p.x, p.y)) {
                assert!((p.agl_m - (p.z - ground)).abs() < 1e-6, "agl_m {} at ({}, {})", p.agl_m, p.x, p.y);
                checked += 1;
                // Where the threat mountain lifts the fused terrain, the DEM is what counts.
                if dem_bilinear(&fused, Point2::new(p.x, p.y)).is_some_and(|h| h > ground + 10.0) {
                    under_mountain += 1;
                }
            }
        }
    }
    assert!(checked * 10 >= total * 9, "agl_m checked at {checked} of {total} points");
    assert!(under_mountain > 0, "no point over the threat mountain: the check would not tell DEM from fused");
    let same = |lat: f64, lon: f64, p: &uav_planner::planning::result::TrackPoint| {
        (lat - p.lat.unwrap()).abs() < SAME_DEG && (lon - p.lon.unwrap()).abs() < SAME_DEG
    };

    // GeoJSON: RFC 7946, [lon, lat, h], h = AMSL + N (N about -29.7 m here).
    let (st, ct, text) = fetch(&s, &format!("/v1/jobs/{id}/tracks.geojson")).await;
    assert_eq!((st, ct.as_str()), (StatusCode::OK, "application/geo+json"));
    assert_eq!(fetch(&s, &format!("/v1/jobs/{id}/tracks.geojson")).await.2, text, "same bytes out");
    let geo: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(geo["type"], "FeatureCollection");
    assert_eq!(geo.as_object().unwrap().keys().collect::<Vec<_>>(), ["features", "type"], "no foreign members");
    for (feature, t) in geo["features"].as_array().unwrap().iter().zip(&result.tracks) {
        assert_eq!(feature.as_object().unwrap().keys().collect::<Vec<_>>(), ["geometry", "id", "properties", "type"]);
        let coords = feature["geometry"]["coordinates"].as_array().unwrap();
        assert_eq!(coords.len(), t.points.len());
        for (k, (c, p)) in coords.iter().zip(&t.points).enumerate() {
            assert_eq!(c.as_array().unwrap().len(), 3);
            assert!(same(f(&c[1]), f(&c[0]), p), "GeoJSON [lon, lat] of point {k}");
            let n = f(&c[2]) - p.z;
            assert!((n + 29.7).abs() < 0.5, "N = {n} m at point {k}");
            if k % 20 == 0 {
                let model = egm96::egm96_compute_altitude_offset(p.lat.unwrap(), p.lon.unwrap());
                assert!((n - model).abs() < 1e-3, "N = {n} m, EGM96 {model} m");
            }
        }
    }

    // KML: lon,lat,alt with alt the AMSL altitude.
    let (st, _, kml) = fetch(&s, &format!("/v1/jobs/{id}/tracks.kml")).await;
    assert_eq!(st, StatusCode::OK);
    // The tracks' placemarks come first, the zones' and threats' after their styles.
    let tracks_kml = kml.split("<Style id=\"no_fly_zone\">").next().unwrap();
    let blocks: Vec<&str> =
        tracks_kml.split("<coordinates>\n").skip(1).map(|b| b.split("</coordinates>").next().unwrap()).collect();
    assert_eq!(blocks.len(), result.tracks.len());
    for (block, t) in blocks.iter().zip(&result.tracks) {
        let triples: Vec<Vec<f64>> =
            block.lines().map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(triples.len(), t.points.len());
        for (c, p) in triples.iter().zip(&t.points) {
            assert!(same(c[1], c[0], p) && c[2] == p.z, "KML {c:?} vs {p:?}");
        }
    }

    // QGC plan and WPL: home on the ground at the start (the DEM height), then the
    // route points' positions (the result's own lat/lon) and AMSL altitudes.
    let on = |lat: f64, lon: f64, q: &uav_planner::planning::result::RoutePoint| {
        (lat - q.lat.unwrap()).abs() < SAME_DEG && (lon - q.lon.unwrap()).abs() < SAME_DEG
    };
    for t in &result.tracks {
        let start = &t.points[0];
        let (st, _, plan) = fetch(&s, &format!("/v1/jobs/{id}/uavs/{}/mission.plan?force=true", t.uav_id)).await;
        assert_eq!(st, StatusCode::OK);
        let plan: Value = serde_json::from_str(&plan).unwrap();
        let home = &plan["mission"]["plannedHomePosition"];
        let ground = dem_bilinear(&dem, Point2::new(start.x, start.y)).unwrap();
        assert!(same(f(&home[0]), f(&home[1]), start) && (f(&home[2]) - ground).abs() < 1e-6, "home {home}");
        let items = plan["mission"]["items"].as_array().unwrap();
        let nav: Vec<&Value> = items.iter().filter(|i| i["command"] == 16).collect();
        assert_eq!(nav.len(), t.route.len() - 1);
        for (item, q) in nav.iter().zip(&t.route[1..]) {
            let p = &item["params"];
            assert!(on(f(&p[4]), f(&p[5]), q) && f(&p[6]) == q.z, "plan item {item}");
        }
        let (st, _, wpl) = fetch(&s, &format!("/v1/jobs/{id}/uavs/{}/mission.waypoints?force=true", t.uav_id)).await;
        assert_eq!(st, StatusCode::OK);
        let rows: Vec<Vec<&str>> = wpl.lines().skip(1).map(|l| l.split('\t').collect()).collect();
        let nav: Vec<&Vec<&str>> = rows[1..].iter().filter(|r| r[3] == "16").collect();
        assert_eq!(nav.len(), t.route.len() - 1);
        for (row, q) in nav.iter().zip(&t.route[1..]) {
            let v = |i: usize| row[i].parse::<f64>().unwrap();
            assert!(on(v(8), v(9), q) && v(10) == q.z, "WPL row {row:?}");
        }
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_position_the_wgs84_exports_are_422_and_the_points_have_no_lat_lon() {
    let s = TestServer::start(|_| {}).await;
    let bytes = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.asc")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=plain")).body(bytes).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mission = json!({
        "terrain_id": terrain["id"], "target": {"x": 405_800.0, "y": 4_063_900.0},
        "uavs": [{"id": "u1", "start": {"x": 400_500.0, "y": 4_060_400.0}}], "planner": {"algorithm": "astar"}
    });
    let id = s.submit(&mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    for p in job["result"]["tracks"][0]["points"].as_array().unwrap() {
        assert!(p.get("lat").is_none() && p.get("lon").is_none(), "absent, not null: {p}");
        assert!(p["agl_m"].is_f64());
    }
    for path in ["tracks.geojson", "tracks.kml", "uavs/u1/mission.plan", "uavs/u1/mission.waypoints"] {
        let (st, ct, body) = fetch(&s, &format!("/v1/jobs/{id}/{path}")).await;
        assert_eq!(st, StatusCode::UNPROCESSABLE_ENTITY, "{path}");
        assert!(ct.starts_with("application/problem+json"), "{path}: {ct}");
        assert_eq!(serde_json::from_str::<Value>(&body).unwrap()["code"], "no_geodetic_origin", "{path}");
    }
    let (st, ct, planar) = fetch(&s, &format!("/v1/jobs/{id}/tracks.planar.json")).await;
    assert_eq!((st, ct.as_str()), (StatusCode::OK, "application/json"));
    let planar: Value = serde_json::from_str(&planar).unwrap();
    assert_eq!(planar["coordinates"], "planar");
    let first = &planar["features"][0]["geometry"]["coordinates"][0];
    assert_eq!((first[0].as_f64(), first[1].as_f64()), (Some(400_500.0), Some(4_060_400.0)));
    s.stop().await;
}

/// Every field of a real result (with positions, waypoints and run statistics) is
/// in the documented `PlanResult` schema down to the parts it describes as plain
/// objects, and the schema has nothing else but the optional timings.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn result_schemas_match_the_core() {
    use std::collections::BTreeSet;
    use uav_planner::service::api::schemas::documented_fields;
    use utoipa::OpenApi;
    fn paths(v: &Value, prefix: &str, out: &mut BTreeSet<String>) {
        match v {
            Value::Object(map) => {
                for (k, x) in map {
                    let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    out.insert(p.clone());
                    paths(x, &p, out);
                }
            }
            Value::Array(items) => items.iter().take(1).for_each(|x| paths(x, &format!("{prefix}[0]"), out)),
            _ => {}
        }
    }
    fn parent(path: &str) -> &str {
        let mut p = path;
        while let Some(q) = p.strip_suffix("[0]") {
            p = q;
        }
        p.rfind('.').map_or("", |i| &p[..i])
    }
    let s = TestServer::start(|_| {}).await;
    let (_, job) = plan_on_placed_fixture(&s).await;
    s.stop().await;
    let spec = serde_json::to_value(uav_planner::service::api::ApiDoc::openapi()).unwrap();
    let defs = &spec["components"]["schemas"];
    let mut documented = Vec::new();
    documented_fields(&defs["PlanResult"], defs, "", &mut documented);
    let documented: BTreeSet<String> = documented.into_iter().collect();
    let real_documented = documented.clone();
    let described = |p: &str| p.is_empty() || documented.iter().any(|d| parent(d) == p);
    let mut real = BTreeSet::new();
    paths(&job["result"], "", &mut real);
    let real: BTreeSet<String> = real.into_iter().filter(|r| described(parent(r))).collect();
    assert!(real.contains("tracks[0].points[0].lat") && real.contains("tracks[0].waypoints[0].lon"));
    let undocumented: Vec<&String> = real.difference(&documented).collect();
    assert!(undocumented.is_empty(), "result fields not in the schema: {undocumented:?}");
    // Fields this job cannot have: timings (not asked for), a holding pattern (one
    // UAV never holds), the turn radius of route[0] (the start is not a turn), the
    // points' ground speeds (only in wind: tests/http/http_wind.rs has them).
    // ... nor coarse to fine or a crop (a terrain of 3,723 cells), checked below on
    // a mission that has both.
    let optional = |d: &str| {
        d.ends_with("timings_ms")
            || d.starts_with("surface.window")
            || d.starts_with("tracks[0].holding")
            || d == "tracks[0].route[0].turn_radius_m"
            || d == "tracks[0].points[0].groundspeed_mps"
            || d.starts_with("tracks[0].coarse_to_fine")
    };
    let extra: Vec<&String> = documented.difference(&real).filter(|d| !optional(d)).collect();
    assert!(extra.is_empty(), "documented fields the result does not have: {extra:?}");
    let grid =
        uav_planner::terrain::synthetic::generate(&uav_planner::terrain::synthetic::paper_preset(), 1 << 30).unwrap();
    let mut m: uav_planner::planning::Mission = serde_json::from_slice(
        &std::fs::read(format!("{}/examples/paper-mission.json", env!("CARGO_MANIFEST_DIR"))).unwrap(),
    )
    .unwrap();
    m.planner.coarsening = Some(3);
    m.planner.crop_to_mission = Some(true);
    let ctl = uav_planner::planning::RunControl::unattended();
    let r = uav_planner::planning::plan_mission(&grid, &m, &Default::default(), &ctl).unwrap();
    let mut coarse = BTreeSet::new();
    paths(&serde_json::json!({ "tracks": [serde_json::to_value(&r.tracks[0]).unwrap()] }), "", &mut coarse);
    let coarse: BTreeSet<&String> = coarse.iter().filter(|p| p.starts_with("tracks[0].coarse_to_fine")).collect();
    let documented: BTreeSet<&String> =
        documented.iter().filter(|p| p.starts_with("tracks[0].coarse_to_fine")).collect();
    assert!(coarse.len() >= 4, "{coarse:?}");
    assert!(coarse.is_subset(&documented), "coarse_to_fine fields not in the schema: {coarse:?} vs {documented:?}");
    let always: BTreeSet<&String> = documented.into_iter().filter(|d| !d.ends_with("margin_cells")).collect();
    assert!(always.is_subset(&coarse), "documented coarse_to_fine fields missing: {always:?} vs {coarse:?}");
    let mut cropped = BTreeSet::new();
    paths(&serde_json::json!({ "surface": serde_json::to_value(&r.surface).unwrap() }), "", &mut cropped);
    let cropped: BTreeSet<&String> = cropped.iter().filter(|p| p.starts_with("surface.window")).collect();
    let documented: BTreeSet<&String> = real_documented.iter().filter(|p| p.starts_with("surface.window")).collect();
    assert_eq!(cropped.len(), 6, "{cropped:?}");
    assert_eq!(cropped, documented, "surface.window fields and the schema's differ");
}
