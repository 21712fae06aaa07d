//! Airspace polygons over HTTP on the real ridge DEM: two polygon zones given in
//! lat/lon (one through the whole column, one whose ceiling lies below the UAVs),
//! planned in a 12 m/s wind and checked from the result's own points (no segment
//! in a zone within its band; and, as the wind tests check them, every leg's
//! airspeed, every turn's bank and the common arrival); both zones in every plan's
//! geofence; GeoJSON imports; a polygon that is not simple refused with a 422
//! naming the vertex.

use crate::support;

use reqwest::StatusCode;
use serde_json::{Value, json};
use support::{TestServer, example, root};
use uav_planner::planning::Point2;
use uav_planner::planning::flyable::airspace::segment_enters;
use uav_planner::terrain::polygon::Polygon;

async fn ridge(s: &TestServer) -> Value {
    let dem = std::fs::read(root().join("tests/fixtures/dem/ridge-utm.tif")).unwrap();
    let r = s.client.post(s.url("/v1/terrains?name=ridge")).body(dem).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::CREATED);
    let terrain: Value = r.json().await.unwrap();
    let mut mission = example("ridge-3uav.json").unwrap();
    mission["terrain_id"] = terrain["id"].clone();
    mission
}

async fn plan(s: &TestServer, mission: &Value) -> (String, Value) {
    let id = s.submit(mission).await;
    let job = s.wait_done(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    (id, job["result"].clone())
}

/// A track point as `((lon, lat), altitude)`: the zones are checked in the plane of
/// their vertices (a few hundred metres across, where a straight line in degrees
/// and in metres part by far less than a cell).
fn points(track: &Value) -> Vec<(Point2, f64)> {
    let p = |q: &Value| (Point2::new(q["lon"].as_f64().unwrap(), q["lat"].as_f64().unwrap()), q["z"].as_f64().unwrap());
    track["points"].as_array().unwrap().iter().map(p).collect()
}

/// The square of half-side `h` degrees of latitude around a track's middle point,
/// as `(JSON ring, polygon in (lon, lat))`.
fn square_at(track: &Value, h: f64) -> (Value, Polygon) {
    let pts = points(track);
    let (c, _) = pts[pts.len() / 2];
    let w = h / c.y.to_radians().cos();
    let corners = [(-w, -h), (w, -h), (w, h), (-w, h)].map(|(dx, dy)| Point2::new(c.x + dx, c.y + dy));
    let ring = json!(corners.iter().map(|p| json!({"lat": p.y, "lon": p.x})).collect::<Vec<_>>());
    (ring, Polygon::new(corners.to_vec(), Vec::new()))
}

fn entering(track: &Value, area: &Polygon, band: (f64, f64)) -> usize {
    points(track).windows(2).filter(|w| segment_enters(area, band, w[0], w[1])).count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn polygon_zones_in_lat_lon_in_a_wind_are_kept_by_every_track_and_fenced_in_every_plan() {
    let s = TestServer::start(|_| {}).await;
    let mission = ridge(&s).await;
    let (_, free) = plan(&s, &mission).await;
    let tracks = free["tracks"].as_array().unwrap();
    // Across uav-1's track, through the whole column: 0.003 degrees is about 330 m.
    let (wall_ring, wall) = square_at(&tracks[0], 0.003);
    assert!(entering(&tracks[0], &wall, (f64::NEG_INFINITY, f64::INFINITY)) > 0);
    // Across uav-3's track, its ceiling 300 m below the lowest ground under the track
    // there: the UAV flies over it, however the surface lies within the square.
    let (low_ring, low) = square_at(&tracks[2], 0.002);
    let ground = |q: &Value| q["z"].as_f64().unwrap() - q["agl_m"].as_f64().unwrap();
    let inside = |q: &&Value| low.contains(Point2::new(q["lon"].as_f64().unwrap(), q["lat"].as_f64().unwrap()));
    let track_points = tracks[2]["points"].as_array().unwrap();
    let lowest = track_points.iter().filter(inside).map(ground).fold(f64::INFINITY, f64::min);
    let ceiling = lowest - 300.0;
    let mut zoned = mission.clone();
    zoned["no_fly_zones"].as_array_mut().unwrap().extend([
        json!({"id": "wall", "polygon": wall_ring}),
        json!({"id": "low", "polygon": low_ring, "ceiling_m": ceiling}),
    ]);
    zoned["wind"] = json!({"speed_mps": 12.0, "from_deg": 60.0});
    let (id, result) = plan(&s, &zoned).await;
    assert_eq!(result["coordination"]["state"], "simultaneous", "{}", result["coordination"]);
    crate::http_wind::check_legs_and_turns(&result, (25.0, 35.0), 12.0, 60.0);
    for t in result["tracks"].as_array().unwrap() {
        let uav = t["uav_id"].as_str().unwrap();
        assert_eq!(entering(t, &wall, (f64::NEG_INFINITY, f64::INFINITY)), 0, "{uav} enters the wall");
        assert_eq!(entering(t, &low, (f64::NEG_INFINITY, ceiling)), 0, "{uav} enters the low zone");
        let check = t["constraints"]["checks"].as_array().unwrap().iter().find(|c| c["constraint"] == "no_fly_zones");
        assert_eq!(check.map(|c| &c["holds"]), Some(&json!(true)), "{uav}");
        // Both zones are in the plan's geofence: the extent, then the two polygons.
        let (st, plan) = s.get(&format!("/v1/jobs/{id}/uavs/{uav}/mission.plan?force=true")).await;
        assert_eq!(st, StatusCode::OK, "{plan}");
        let polygons = plan["geoFence"]["polygons"].as_array().unwrap();
        let inclusions: Vec<bool> = polygons.iter().map(|p| p["inclusion"].as_bool().unwrap()).collect();
        assert_eq!(inclusions, [true, false, false], "{uav}");
        assert_eq!(polygons[1]["polygon"].as_array().unwrap().len(), 4);
        assert_eq!(plan["geoFence"]["circles"].as_array().unwrap().len(), 1, "the town");
        assert_eq!(plan["uav_planner"]["zone_bands"], json!([{"id": "low", "floor_m": null, "ceiling_m": ceiling}]));
    }
    // uav-3 still flies over the low zone: its ceiling is cleared.
    let over = points(&result["tracks"][2]).iter().any(|(p, _)| low.contains(*p));
    assert!(over, "uav-3 passes over the zone whose ceiling it clears");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_polygon_that_is_not_simple_is_a_422_naming_the_vertex() {
    let s = TestServer::start(|_| {}).await;
    let mut mission = ridge(&s).await;
    let p = |lat: f64, lon: f64| json!({"lat": lat, "lon": lon});
    let cases = [
        (
            json!([p(36.70, -118.10), p(36.71, -118.09), p(36.70, -118.09), p(36.712, -118.10)]),
            "no_fly_zones[0].polygon[0]",
        ),
        (json!([p(36.70, -118.10), p(36.71, -118.09)]), "no_fly_zones[0].polygon"),
        (json!([p(36.70, -118.10), {"x": 400000.0, "y": 4060000.0}, p(36.71, -118.10)]), "no_fly_zones[0].polygon[1]"),
    ];
    for (ring, field) in cases {
        mission["no_fly_zones"] = json!([{"id": "bad", "polygon": ring}]);
        let (status, body) = s.post_json("/v1/missions", &mission).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
        assert_eq!(body["field"], field, "{body}");
    }
    mission["no_fly_zones"] =
        json!([{"id": "both", "center": {"x": 402600, "y": 4063900}, "radius_m": 50, "polygon": []}]);
    let (status, body) = s.post_json("/v1/missions", &mission).await;
    assert_eq!((status, body["field"].as_str()), (StatusCode::UNPROCESSABLE_ENTITY, Some("no_fly_zones[0]")), "{body}");
}

/// `no_fly_zones` as a GeoJSON FeatureCollection: a MultiPolygon with a hole in
/// feet AMSL (ED-269 style limits) and a Polygon, each polygon a zone of the plan
/// (its geofence: the extent and the three outer rings); a Point feature is a 422.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn geojson_zones_are_imported_and_fenced() {
    let s = TestServer::start(|_| {}).await;
    let mut mission = ridge(&s).await;
    let (_, free) = plan(&s, &mission).await;
    let far = points(&free["tracks"][0])[0].0 + Point2::new(-0.02, 0.02);
    let sq = |c: Point2, d: f64| json!([[c.x, c.y], [c.x + d, c.y], [c.x + d, c.y + d], [c.x, c.y + d], [c.x, c.y]]);
    let collection = json!({"type": "FeatureCollection", "features": [
        {"type": "Feature", "id": "ctr", "geometry": {"type": "MultiPolygon", "coordinates": [
            [sq(far, 0.004), sq(far + Point2::new(0.001, 0.001), 0.001)],
            [sq(far + Point2::new(0.01, 0.0), 0.002)]
        ]}, "properties": {"lowerLimit": 0, "upperLimit": 9000, "uomDimensions": "FT",
            "lowerVerticalReference": "AMSL", "upperVerticalReference": "AMSL", "name": "ignored"}},
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [sq(far + Point2::new(0.0, 0.01), 0.002)]},
         "properties": {"ceiling_m": 3000}}
    ]});
    mission["no_fly_zones"] = collection.clone();
    let (id, result) = plan(&s, &mission).await;
    let (st, plan) = s.get(&format!("/v1/jobs/{id}/uavs/uav-1/mission.plan?force=true")).await;
    assert_eq!(st, StatusCode::OK, "{plan}");
    assert_eq!(plan["geoFence"]["polygons"].as_array().unwrap().len(), 4, "the extent and three zones");
    let bands = json!([
        {"id": "ctr-1", "floor_m": 0.0, "ceiling_m": 9000.0 * 0.3048},
        {"id": "ctr-2", "floor_m": 0.0, "ceiling_m": 9000.0 * 0.3048},
        {"id": "Z3", "floor_m": null, "ceiling_m": 3000.0}
    ]);
    assert_eq!(plan["uav_planner"]["zone_bands"], bands);
    assert_eq!(result["tracks"].as_array().unwrap().len(), 3);
    let mut point = collection;
    point["features"][1]["geometry"] = json!({"type": "Point", "coordinates": [far.x, far.y]});
    mission["no_fly_zones"] = point;
    let (status, body) = s.post_json("/v1/missions", &mission).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    assert_eq!(body["field"], "no_fly_zones.features[1].geometry.type", "{body}");
}

/// `?altitude=` of the mission exports: the demo terrain's plans default to
/// `relative` (its heights are not the ground of the place it is put at) and say
/// so; `amsl` and `terrain` are asked for by name; another value is a 400.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_mission_exports_write_the_altitude_frame_asked_for() {
    let s = TestServer::start(|_| {}).await;
    let id = s.submit(&support::quick_mission("demo", 3)).await;
    assert_eq!(s.wait_done(&id).await["status"], "succeeded");
    let frames = |plan: &Value| -> Vec<u64> {
        let items = plan["mission"]["items"].as_array().unwrap();
        items.iter().filter(|i| i["command"] == 16).map(|i| i["frame"].as_u64().unwrap()).collect()
    };
    let (st, default) = s.get(&format!("/v1/jobs/{id}/uavs/a/mission.plan?force=true")).await;
    assert_eq!(st, StatusCode::OK, "{default}");
    assert_eq!(default["uav_planner"]["altitude_frame"], "relative");
    assert!(frames(&default).iter().all(|f| *f == 3) && !frames(&default).is_empty());
    for (name, frame) in [("amsl", 0), ("relative", 3), ("terrain", 10)] {
        let (st, plan) = s.get(&format!("/v1/jobs/{id}/uavs/a/mission.plan?force=true&altitude={name}")).await;
        assert_eq!(st, StatusCode::OK, "{plan}");
        assert_eq!((plan["uav_planner"]["altitude_frame"].as_str(), frames(&plan)[0]), (Some(name), frame));
    }
    let r = s.client.get(s.url(&format!("/v1/jobs/{id}/uavs/a/mission.waypoints?altitude=agl"))).send().await.unwrap();
    assert_eq!(r.status(), StatusCode::BAD_REQUEST);
}
