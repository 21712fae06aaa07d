//! QGroundControl exports, item by item, on results whose flight-stage fields (route,
//! turn radii, holding, end action, speed, times, constraint report) are set by
//! hand on a planned result: home on the ground, take-off, airspeed, pass radii,
//! holding loiter, end actions, geofence, metadata; the WPL list; GeoJSON and KML
//! times and holding rings.

use resvg::usvg::roxmltree;
use serde_json::{Value, json};
use uav_planner::export::{geojson, kml, qgc};
use uav_planner::planning::constraints::Violation;
use uav_planner::planning::mission::{EndAction, Mission, NoFlyZone, Xy};
use uav_planner::planning::result::{HoldingPattern, RoutePoint, Waypoint};
use uav_planner::planning::{GeodeticAnchor, Georef, Grid, PlanOptions, PlanResult, Point2, RunControl, plan_mission};
use uav_planner::terrain::synthetic::{Base, SyntheticSpec, generate};

/// The mission exports' frame in these tests unless one says otherwise.
const AMSL: qgc::AltitudeFrame = qgc::AltitudeFrame::Amsl;

fn terrain() -> Grid {
    let spec = SyntheticSpec {
        cols: 60,
        rows: 50,
        cell_m: 100.0,
        origin: uav_planner::planning::mission::Xy { x: 0.0, y: 0.0 },
        base: Base::Flat { height_m: 300.0 },
        peaks: Vec::new(),
    };
    generate(&spec, 1 << 20).unwrap()
}

fn mission() -> Mission {
    serde_json::from_value(serde_json::json!({
        "target": { "x": 5500, "y": 4500 },
        "uavs": [ { "id": "a", "start": { "x": 300, "y": 400 }, "speed_mps": { "min": 25, "max": 35 } } ],
        "no_fly_zones": [
            { "id": "Z1", "center": { "x": 1500, "y": 3500 }, "radius_m": 400 },
            { "id": "Z2", "center": { "x": 4500, "y": 1000 }, "radius_m": 250 }
        ],
        "planner": { "algorithm": "astar" }
    }))
    .unwrap()
}

fn geo() -> Georef {
    let anchor = GeodeticAnchor { x_m: 3000.0, y_m: 2500.0, lat_deg: 46.5, lon_deg: 7.25 };
    Georef { geodetic_anchor: Some(anchor), ..Georef::default() }
}

fn position(x: f64, y: f64) -> (f64, f64) {
    geo().lat_lon_of(Point2::new(x, y)).unwrap()
}

fn rp(x: f64, y: f64, z: f64, turn_radius_m: Option<f64>, at_point: usize) -> RoutePoint {
    RoutePoint { x, y, z, lat: None, lon: None, turn_radius_m, at_point, t_s: 0.0 }
}

/// A planned one-UAV result with a hand-made route: start, a left turn (R 500), a
/// right turn (R 600), a left turn (R 700), the target; speed 27.5 m/s; the first
/// point 37 m above the ground, the last 12 m.
fn result() -> PlanResult {
    let mut r = plan_mission(&terrain(), &mission(), &PlanOptions::default(), &RunControl::unattended()).unwrap();
    let t = &mut r.tracks[0];
    let n = t.points.len();
    assert!(n > 8, "{n} points");
    t.points[0].agl_m = 37.0;
    t.points[n - 1].agl_m = 12.0;
    let (s, e) = (t.points[0], t.points[n - 1]);
    t.route = vec![
        rp(s.x, s.y, s.z, Some(450.0), 0),
        rp(2000.0, 400.0, 410.0, Some(500.0), n / 4),
        rp(2000.0, 2500.0, 420.0, Some(600.0), n / 2),
        rp(4000.0, 2500.0, 430.0, Some(700.0), 3 * n / 4),
        rp(e.x, e.y, e.z, None, n - 1),
    ];
    t.speed_mps = 27.5;
    t.turn_radius_m = 450.0;
    r
}

fn plan_json(r: &PlanResult) -> Value {
    let fence = qgc::Fence { zones: &mission().no_fly_zones, extent: None };
    serde_json::from_str(&qgc::mission_plan(r, "a", &geo(), &fence, AMSL).unwrap()).unwrap()
}

fn items(v: &Value) -> Vec<Value> {
    v["mission"]["items"].as_array().unwrap().clone()
}

fn commands(v: &Value) -> Vec<u64> {
    items(v).iter().map(|i| i["command"].as_u64().unwrap()).collect()
}

fn p(item: &Value, k: usize) -> f64 {
    item["params"][k].as_f64().unwrap()
}

fn assert_at(item: &Value, x: f64, y: f64, alt: f64) {
    let (lat, lon) = position(x, y);
    assert_eq!(item["frame"], 0, "MAV_FRAME_GLOBAL");
    assert!((p(item, 4) - lat).abs() < 1e-12 && (p(item, 5) - lon).abs() < 1e-12, "{item}");
    assert_eq!(p(item, 6), alt, "{item}");
}

#[test]
fn the_plan_takes_off_from_the_ground_sets_its_airspeed_and_flies_the_route_with_pass_radii() {
    let r = result();
    let t = &r.tracks[0];
    let v = plan_json(&r);
    assert_eq!(commands(&v), [22, 178, 16, 16, 16, 16, 20], "take-off, speed, 4 waypoints, RTL");
    // Home on the ground at the start: the DEM height, not the flight altitude.
    let home = v["mission"]["plannedHomePosition"].as_array().unwrap();
    let (lat, lon) = position(t.points[0].x, t.points[0].y);
    assert_eq!((home[0].as_f64().unwrap(), home[1].as_f64().unwrap()), (lat, lon));
    assert_eq!(home[2].as_f64().unwrap(), t.points[0].z - 37.0);
    let it = items(&v);
    assert_at(&it[0], t.route[0].x, t.route[0].y, t.route[0].z);
    assert_eq!(p(&it[0], 0), 15.0, "take-off pitch");
    assert_eq!(it[1]["frame"], 2);
    assert_eq!([p(&it[1], 0), p(&it[1], 1), p(&it[1], 2)], [0.0, 27.5, -1.0], "airspeed, throttle unchanged");
    assert_eq!(v["mission"]["cruiseSpeed"], 27.5);
    // Pass radius: the turn radius, positive for a right (clockwise) turn; 0 at the target.
    let want = [-500.0, 600.0, -700.0, 0.0];
    for (k, (item, w)) in it[2..6].iter().zip(want).enumerate() {
        let q = &t.route[k + 1];
        assert_at(item, q.x, q.y, q.z);
        assert_eq!((p(item, 1), p(item, 2)), (0.0, w), "waypoint {k}: acceptance 0, pass radius");
    }
    assert_eq!(it[6]["frame"], 2, "RTL has no position");
}

#[test]
fn holding_is_a_timed_loiter_at_its_centre_turning_as_the_track_in_route_order() {
    let mut r = result();
    let n = r.tracks[0].points.len();
    let (cx, cy) = (3000.0, 2600.0);
    let (clat, clon) = position(cx, cy);
    let center = Waypoint { x: cx, y: cy, lat: Some(clat), lon: Some(clon) };
    let hold = HoldingPattern {
        center,
        z: 425.0,
        radius_m: 800.0,
        at_point: n / 2 + 1,
        start_t_s: 90.0,
        hold_s: 240.0,
        laps: 1,
        speed_mps: 27.5,
        lap_s: None,
    };
    r.tracks[0].holding = Some(hold);
    let v = plan_json(&r);
    assert_eq!(commands(&v), [22, 178, 16, 16, 19, 16, 16, 20], "after the route point at n/2, before 3n/4");
    let loiter = &items(&v)[4];
    assert_at(loiter, cx, cy, 425.0);
    // The centre is on the left of the track there: a counter-clockwise orbit, so a
    // negative radius (positive is clockwise).
    assert_eq!([p(loiter, 0), p(loiter, 2)], [240.0, -800.0], "hold_s, radius (negative: counter-clockwise)");
    assert_eq!(v["uav_planner"]["hold_s"], 240.0);
    // Holding at the route point itself comes after it; past the last one, before the end action.
    r.tracks[0].holding = Some(HoldingPattern { at_point: n / 4, ..hold });
    assert_eq!(commands(&plan_json(&r)), [22, 178, 16, 19, 16, 16, 16, 20]);
    r.tracks[0].holding = Some(HoldingPattern { at_point: n - 1, ..hold });
    assert_eq!(commands(&plan_json(&r)), [22, 178, 16, 16, 16, 16, 19, 20]);
}

#[test]
fn end_actions_return_land_on_the_ground_or_loiter_at_the_target() {
    let mut r = result();
    let t = r.tracks[0].clone();
    let (e, last) = (t.route[t.route.len() - 1], t.points[t.points.len() - 1]);
    r.tracks[0].end = EndAction::Land;
    let v = plan_json(&r);
    let land = items(&v).last().unwrap().clone();
    assert_eq!(land["command"], 21);
    assert_at(&land, e.x, e.y, last.z - 12.0);
    assert_eq!(v["uav_planner"]["end"], "land");
    r.tracks[0].end = EndAction::Loiter;
    let loiter = items(&plan_json(&r)).last().unwrap().clone();
    assert_eq!(loiter["command"], 17);
    assert_at(&loiter, e.x, e.y, e.z);
    assert_eq!(p(&loiter, 2), 450.0, "the track's turn radius");
    r.tracks[0].end = EndAction::Rtl;
    assert_eq!(items(&plan_json(&r)).last().unwrap()["command"], 20);
}

#[test]
fn no_fly_zones_are_geofence_exclusion_circles() {
    let v = plan_json(&result());
    let circles = v["geoFence"]["circles"].as_array().unwrap();
    let zones = mission().no_fly_zones;
    assert_eq!(circles.len(), zones.len());
    for (c, z) in circles.iter().zip(&zones) {
        let centre = z.center.unwrap();
        let (lat, lon) = position(centre.x, centre.y);
        assert_eq!(c["inclusion"], false);
        assert_eq!(c["circle"]["radius"].as_f64(), z.radius_m);
        let at = &c["circle"]["center"];
        assert!((at[0].as_f64().unwrap() - lat).abs() < 1e-12 && (at[1].as_f64().unwrap() - lon).abs() < 1e-12);
    }
    let nothing = qgc::Fence { zones: &[], extent: None };
    let none = qgc::mission_plan(&result(), "a", &geo(), &nothing, AMSL).unwrap();
    let none: Value = serde_json::from_str(&none).unwrap();
    assert_eq!((&none["geoFence"]["circles"], &none["geoFence"]["polygons"]), (&json!([]), &json!([])));
    assert_eq!(none["uav_planner"]["zone_bands"], json!([]));
}

/// The terrain's extent is the first polygon, an inclusion; a polygon zone is an
/// exclusion polygon of its outer ring (QGC fences have no holes), and its band is
/// in `uav_planner.zone_bands`.
#[test]
fn polygon_zones_and_the_terrain_extent_are_geofence_polygons() {
    let xy = |x: f64, y: f64| Xy { x, y };
    let outer = vec![xy(100.0, 100.0), xy(400.0, 100.0), xy(400.0, 300.0), xy(100.0, 300.0)];
    let hole = vec![xy(200.0, 150.0), xy(300.0, 150.0), xy(250.0, 250.0)];
    let polygon =
        NoFlyZone { id: Some("field".into()), ceiling_m: Some(320.0), ..NoFlyZone::polygon(outer.clone(), vec![hole]) };
    let mut zones = mission().no_fly_zones;
    zones.push(polygon);
    let extent = Some((Point2::new(0.0, 0.0), Point2::new(1000.0, 800.0)));
    let text = qgc::mission_plan(&result(), "a", &geo(), &qgc::Fence { zones: &zones, extent }, AMSL).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let polygons = v["geoFence"]["polygons"].as_array().unwrap();
    assert_eq!(polygons.len(), 2);
    let lat_lon = |p: &Value| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
    assert_eq!(polygons[0]["inclusion"], true);
    let corners = [(0.0, 0.0), (1000.0, 0.0), (1000.0, 800.0), (0.0, 800.0)];
    for (p, (x, y)) in polygons[0]["polygon"].as_array().unwrap().iter().zip(corners) {
        assert!(close(lat_lon(p), position(x, y)), "{p} at ({x}, {y})");
    }
    assert_eq!(polygons[1]["inclusion"], false);
    let ring = polygons[1]["polygon"].as_array().unwrap();
    assert_eq!(ring.len(), outer.len(), "the outer ring only");
    for (p, q) in ring.iter().zip(&outer) {
        assert!(close(lat_lon(p), position(q.x, q.y)));
    }
    assert_eq!(v["geoFence"]["circles"].as_array().unwrap().len(), zones.len() - 1);
    assert_eq!(v["uav_planner"]["zone_bands"], json!([{"id": "field", "floor_m": null, "ceiling_m": 320.0}]));
}

#[test]
fn the_metadata_names_speed_times_and_violations() {
    let mut r = result();
    r.tracks[0].launch_time_s = 45.0;
    r.tracks[0].constraints.ok = true;
    r.tracks[0].constraints.violations.clear();
    let v = plan_json(&r);
    let meta = &v["uav_planner"];
    assert_eq!((meta["speed_mps"].as_f64(), meta["launch_time_s"].as_f64()), (Some(27.5), Some(45.0)));
    let last_t = r.tracks[0].points.last().unwrap().t_s;
    assert_eq!(meta["arrival_time_s"].as_f64().unwrap(), last_t);
    assert_eq!((meta["constraints_ok"].as_bool(), meta["violations"].as_array().map(Vec::len)), (Some(true), Some(0)));
    let broken = Violation { constraint: "max_climb_deg".into(), limit: 1.0, worst: 7.5, at_point: 3, count: 4 };
    r.tracks[0].constraints.ok = false;
    r.tracks[0].constraints.violations = vec![broken];
    let meta = plan_json(&r)["uav_planner"].clone();
    assert_eq!(meta["constraints_ok"], false);
    let listed = &meta["violations"][0];
    assert_eq!((listed["constraint"].as_str(), listed["worst"].as_f64()), (Some("max_climb_deg"), Some(7.5)));
    assert_eq!((listed["limit"].as_f64(), listed["count"].as_u64()), (Some(1.0), Some(4)));
}

#[test]
fn the_waypoint_list_writes_the_same_items_in_the_same_order() {
    let mut r = result();
    let n = r.tracks[0].points.len();
    let center = Waypoint { x: 3000.0, y: 2600.0, lat: None, lon: None };
    r.tracks[0].holding = Some(HoldingPattern {
        center,
        z: 425.0,
        radius_m: 800.0,
        at_point: n / 2,
        start_t_s: 9.0,
        hold_s: 60.0,
        laps: 1,
        speed_mps: 27.5,
        lap_s: None,
    });
    r.tracks[0].end = EndAction::Land;
    let v = plan_json(&r);
    let text = qgc::mission_waypoints(&r, "a", &geo(), AMSL).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split('\t').collect()).collect();
    assert_eq!(text.lines().next(), Some("QGC WPL 110"));
    let home = v["mission"]["plannedHomePosition"].as_array().unwrap();
    assert_eq!(&rows[0][..4], ["0", "1", "0", "16"]);
    let home_alt: f64 = rows[0][10].parse().unwrap();
    assert_eq!(home_alt, home[2].as_f64().unwrap(), "home on the ground in both");
    let it = items(&v);
    assert_eq!(rows.len(), it.len() + 1);
    for (k, (row, item)) in rows[1..].iter().zip(&it).enumerate() {
        assert_eq!(row.len(), 12);
        assert_eq!(row[0], (k + 1).to_string());
        assert_eq!((row[2], row[3]), (item["frame"].to_string().as_str(), item["command"].to_string().as_str()));
        for j in 0..7 {
            let want = item["params"][j].as_f64().unwrap_or(0.0); // null (unset yaw) is 0 in WPL
            assert_eq!(row[4 + j].parse::<f64>().unwrap(), want, "item {k} param {j}");
        }
    }
}

#[test]
fn geojson_and_kml_carry_the_tracks_own_times_and_holding_rings() {
    let mut r = result();
    let t = &mut r.tracks[0];
    let n = t.points.len();
    // Times that no recomputation from distance and speed gives: a hold mid-track.
    for (i, q) in t.points.iter_mut().enumerate() {
        q.t_s = 10.0 + i as f64 * 3.0 + if i > n / 2 { 500.0 } else { 0.0 };
    }
    let center = Waypoint { x: 3000.0, y: 2600.0, lat: None, lon: None };
    let hold = HoldingPattern {
        center,
        z: 425.0,
        radius_m: 800.0,
        at_point: n / 2,
        start_t_s: 1.0,
        hold_s: 500.0,
        laps: 1,
        speed_mps: 27.5,
        lap_s: None,
    };
    t.holding = Some(hold);
    let want_times: Vec<f64> = t.points.iter().map(|q| q.t_s).collect();
    let no_areas = Mission { no_fly_zones: Vec::new(), ..mission() };
    let gj: Value =
        serde_json::from_str(&geojson::tracks_geojson(&r, &no_areas, &geo(), &RunControl::unattended()).unwrap())
            .unwrap();
    let features = gj["features"].as_array().unwrap();
    assert_eq!(features.len(), 2, "the track and its holding ring");
    let times: Vec<f64> =
        features[0]["properties"]["times_s"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(times, want_times);
    assert_eq!(features[0]["properties"]["speed_mps"], 27.5);
    assert_eq!(features[1]["properties"]["kind"], "holding");
    assert_eq!(features[1]["geometry"]["type"], "LineString");
    let ring = features[1]["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(ring.first(), ring.last(), "closed");
    let planar: Value = serde_json::from_str(&geojson::tracks_planar_json(&r, &no_areas, &geo())).unwrap();
    for c in planar["features"][1]["geometry"]["coordinates"].as_array().unwrap() {
        let (x, y) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        assert!(((x - 3000.0).hypot(y - 2600.0) - 800.0).abs() < 1e-6, "on the orbit");
        assert_eq!(c[2].as_f64().unwrap(), 425.0);
    }
    let text = kml::tracks_kml(&r, &no_areas, &geo()).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let marks: Vec<_> = doc.descendants().filter(|x| x.has_tag_name("Placemark")).collect();
    assert_eq!(marks.len(), 2);
    assert_eq!(marks[1].attribute("id"), Some("a-holding"));
    let data = |m: &roxmltree::Node, k: &str| {
        m.descendants()
            .find(|d| d.has_tag_name("Data") && d.attribute("name") == Some(k))
            .and_then(|d| d.descendants().find(|x| x.has_tag_name("value")))
            .and_then(|x| x.text().map(String::from))
            .unwrap()
    };
    let kml_times: Vec<f64> = data(&marks[0], "times_s").split(' ').map(|x| x.parse().unwrap()).collect();
    assert_eq!(kml_times, want_times);
    assert_eq!(data(&marks[1], "hold_s"), "500");
}

/// A planned hold (two UAVs at 25-35 m/s, the near one waiting about 140 s): the
/// QGC loiter flies the orbit the timed track (and so the separation check and the
/// viewer) flies: its centre, radius, turn direction and time, at the lap speed
/// (a speed change to it before and back after), and that time is whole turns.
#[test]
fn the_qgc_loiter_flies_the_timed_tracks_orbit() {
    let m: Mission = serde_json::from_value(serde_json::json!({
        "target": { "x": 5500, "y": 4500 },
        "uavs": [ { "id": "a", "start": { "x": 4500, "y": 4000 }, "speed_mps": { "min": 25, "max": 35 } },
                  { "id": "b", "start": { "x": 300, "y": 400 }, "speed_mps": { "min": 25, "max": 35 } } ],
        "planner": { "algorithm": "astar" }
    }))
    .unwrap();
    let r = plan_mission(&terrain(), &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    let t = &r.tracks[0];
    let h = t.holding.expect("the near UAV holds");
    let nothing = qgc::Fence { zones: &[], extent: None };
    let v: Value = serde_json::from_str(&qgc::mission_plan(&r, "a", &geo(), &nothing, AMSL).unwrap()).unwrap();
    let it = items(&v);
    let k = it.iter().position(|i| i["command"] == 19).expect("a timed loiter");
    let loiter = &it[k];
    assert_at(loiter, h.center.x, h.center.y, h.z);
    assert_eq!((p(loiter, 0), p(loiter, 2).abs()), (h.hold_s, h.radius_m), "time and radius");
    // The speed flown round it is the hold's lap speed, and back to the cruise after.
    let speed_before = it[..k].iter().rev().find(|i| i["command"] == 178).map(|i| p(i, 1)).unwrap();
    assert_eq!(speed_before, h.speed_mps);
    if h.speed_mps != t.speed_mps {
        assert_eq!((it[k + 1]["command"].as_u64(), p(&it[k + 1], 1)), (Some(178), t.speed_mps));
    }
    let turns = h.hold_s * speed_before / (std::f64::consts::TAU * h.radius_m);
    assert!((turns - f64::from(h.laps)).abs() < 1e-9 && h.laps >= 1, "{turns} turns for {} laps", h.laps);
    // The timed track is on that circle, at that speed, the same way round.
    let f = uav_planner::planning::fleet::timing::Flight::of(t);
    let (a0, dt) = (f.position(h.start_t_s).unwrap(), 2.0);
    let a1 = f.position(h.start_t_s + dt).unwrap();
    let angle = |q: [f64; 3]| (q[1] - h.center.y).atan2(q[0] - h.center.x);
    let swept = (angle(a1) - angle(a0) + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    assert!((swept.abs() - speed_before * dt / h.radius_m).abs() < 1e-9, "{swept} rad in {dt} s");
    let r1 = ((a1[0] - h.center.x).powi(2) + (a1[1] - h.center.y).powi(2)).sqrt();
    assert!((r1 - h.radius_m).abs() < 1e-6);
    assert_eq!(p(loiter, 2) < 0.0, swept > 0.0, "negative radius: counter-clockwise, as the track turns");
    let end = f.position(h.start_t_s + h.hold_s).unwrap();
    let at = &t.points[h.at_point];
    assert!((end[0] - at.x).abs() < 1e-6 && (end[1] - at.y).abs() < 1e-6, "whole laps end at the holding point");
}
