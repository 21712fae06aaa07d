//! Exports of a plan: GeoJSON, KML, QGC plan and WPL, ESRI ASCII layers, SVG and PNG.
//! Each test checks a property of the file against the plan it came from.

use resvg::usvg::roxmltree;
use serde_json::{Value, json};
use uav_planner::export::{ExportError, geoid, geojson, kml, layers, qgc, render};
use uav_planner::planning::coordination::CoordinationState;
use uav_planner::planning::mission::Mission;
use uav_planner::planning::{
    GeodeticAnchor, Georef, Grid, PlanOptions, PlanResult, PlanningSpace, Point2, RunControl, build_space, plan_mission,
};
use uav_planner::terrain::formats::{ReadLimits, read_terrain};
use uav_planner::terrain::synthetic::{Base, SyntheticSpec, generate};

/// The mission exports' frame in these tests unless one says otherwise.
const AMSL: qgc::AltitudeFrame = qgc::AltitudeFrame::Amsl;

fn terrain() -> Grid {
    let spec = SyntheticSpec {
        cols: 60,
        rows: 50,
        cell_m: 100.0,
        origin: uav_planner::planning::mission::Xy { x: 0.0, y: 0.0 },
        base: Base::Fractal {
            height_m: 200.0,
            relief_m: 150.0,
            wavelength_m: 2000.0,
            octaves: 3,
            persistence: 0.5,
            seed: 7,
        },
        peaks: Vec::new(),
    };
    generate(&spec, 1 << 20).unwrap()
}

fn mission(extra: Value) -> Mission {
    let mut m = serde_json::json!({
        "target": { "x": 5500, "y": 4500 },
        "uavs": [
            { "id": "a", "start": { "x": 300, "y": 400 } },
            { "id": "b", "start": { "x": 400, "y": 4200 } },
            { "id": "c", "start": { "x": 5200, "y": 300 } }
        ],
        "threats": [
            { "id": "M1", "center": { "x": 2500, "y": 2300 }, "peak": { "height_m": 500, "spread_m": { "x": 900, "y": 700 } } },
            { "id": "R1", "center": { "x": 4200, "y": 3300 }, "radius_m": 800 }
        ],
        "no_fly_zones": [ { "center": { "x": 1500, "y": 3500 }, "radius_m": 400 } ],
        "planner": { "algorithm": "hybrid", "population": 20, "iterations": 10, "runs": 2, "seed": 3 }
    });
    if let (Some(obj), Value::Object(extra)) = (m.as_object_mut(), extra) {
        obj.extend(extra);
    }
    serde_json::from_value(m).unwrap()
}

fn plan(grid: &Grid, m: &Mission) -> (PlanResult, PlanningSpace) {
    let r = plan_mission(grid, m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    (r, build_space(grid, m).unwrap())
}

/// Equal up to the last bits serde_json's float parser may lose.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

/// Anchored at the paper terrain's centre, off the planar origin.
fn geo() -> Georef {
    let anchor = GeodeticAnchor { x_m: 6300.0, y_m: 6300.0, lat_deg: 46.5, lon_deg: 7.25 };
    Georef { geodetic_anchor: Some(anchor), ..Georef::default() }
}

fn times_are_consistent(feature: &Value, result: &PlanResult) {
    let id = feature["properties"]["uav_id"].as_str().unwrap();
    let times: Vec<f64> =
        feature["properties"]["times_s"].as_array().unwrap().iter().map(|t| t.as_f64().unwrap()).collect();
    let n = feature["geometry"]["coordinates"].as_array().unwrap().len();
    assert_eq!(times.len(), n);
    // From its launch (later than 0 when it waits on the ground for the common arrival).
    let launch = result.tracks.iter().find(|t| t.uav_id == id).unwrap().launch_time_s;
    assert_eq!(times[0], launch);
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{id}: times must strictly increase");
    let arrival = feature["properties"]["arrival_time_s"].as_f64().unwrap();
    assert!((times[n - 1] - arrival).abs() < 1e-6);
    let a = result.coordination.arrivals.iter().find(|a| a.uav_id == id).unwrap();
    if result.coordination.state != CoordinationState::Infeasible {
        assert!((arrival - a.arrival_time_s.unwrap()).abs() < 1e-6);
        assert_eq!(feature["properties"]["speed_source"], "coordination");
    }
}

/// The position every export must write for a planar point.
fn position(georef: &Georef, x: f64, y: f64) -> (f64, f64) {
    georef.lat_lon_of(Point2::new(x, y)).unwrap()
}

/// The GeoJSON of a result with no areas beside its tracks (the areas: see
/// `zones_and_threats_are_polygon_features_beside_the_tracks`).
fn geojson(r: &PlanResult, georef: &Georef) -> Result<String, ExportError> {
    geojson::tracks_geojson(r, &no_areas(), georef, &RunControl::unattended())
}

fn no_areas() -> Mission {
    Mission { threats: Vec::new(), no_fly_zones: Vec::new(), ..mission(Value::Null) }
}

#[test]
fn geojson_is_rfc_7946_with_ellipsoidal_heights_and_times_end_at_arrival() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    let georef = geo();
    let text = geojson(&r, &georef).unwrap();
    assert_eq!(geojson(&r, &georef).unwrap(), text, "same bytes out");
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    let members: Vec<&String> = v.as_object().unwrap().keys().collect();
    assert_eq!(members, ["features", "type"], "no foreign members");
    let features = v["features"].as_array().unwrap();
    assert_eq!(features.len(), 3);
    for (f, t) in features.iter().zip(&r.tracks) {
        let keys: Vec<&String> = f.as_object().unwrap().keys().collect();
        assert_eq!(keys, ["geometry", "id", "properties", "type"]);
        assert_eq!(f["geometry"]["type"], "LineString");
        assert_eq!(f["properties"]["uav_id"], t.uav_id.as_str());
        assert!(close(f["properties"]["length_m"].as_f64().unwrap(), t.length_m));
        assert!(close(f["properties"]["cost"]["total"].as_f64().unwrap(), t.cost.total));
        let coords = f["geometry"]["coordinates"].as_array().unwrap();
        assert_eq!(coords.len(), t.points.len());
        for (k, (c, p)) in coords.iter().zip(&t.points).enumerate() {
            let (lon, lat, h) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap(), c[2].as_f64().unwrap());
            let (want_lat, want_lon) = position(&georef, p.x, p.y);
            assert!((lat - want_lat).abs() < 1e-12 && (lon - want_lon).abs() < 1e-12, "[lon, lat] order");
            // Sparse direct checks of the geoid (each costs about 0.6 ms).
            if k % 25 == 0 {
                let n = geoid::undulation_m(lat, lon);
                assert!((h - p.z - n).abs() < 1e-3, "h = AMSL + N: {h} {} {n}", p.z);
            }
            assert!(close(f["properties"]["amsl_m"][k].as_f64().unwrap(), p.z));
        }
        times_are_consistent(f, &r);
    }
}

#[test]
fn geojson_needs_a_position_and_the_planar_tracks_say_what_they_are() {
    let mut grid = terrain();
    grid.georef.crs = Some("EPSG:32632".into());
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    assert!(r.tracks.iter().flat_map(|t| &t.points).all(|p| p.lat.is_none() && p.lon.is_none()));
    assert_eq!(geojson(&r, &grid.georef), Err(ExportError::NoGeodeticOrigin));
    let v: Value = serde_json::from_str(&geojson::tracks_planar_json(&r, &no_areas(), &grid.georef)).unwrap();
    assert_eq!(v["coordinates"], "planar");
    assert!(v["crs"].as_str().unwrap().contains("EPSG:32632"));
    for (f, t) in v["features"].as_array().unwrap().iter().zip(&r.tracks) {
        let c = &f["geometry"]["coordinates"][0];
        assert_eq!((c[0].as_f64().unwrap(), c[1].as_f64().unwrap()), (t.points[0].x, t.points[0].y));
        times_are_consistent(f, &r);
    }
}

#[test]
fn infeasible_coordination_falls_back_to_the_maximum_speed_and_says_so() {
    let grid = terrain();
    let m = mission(serde_json::json!({
        "uavs": [
            { "id": "a", "start": { "x": 300, "y": 400 }, "speed_mps": { "min": 100, "max": 100.001 } },
            { "id": "c", "start": { "x": 5200, "y": 3800 }, "speed_mps": { "min": 100, "max": 100.001 } }
        ],
        // Without holding: a later launch would make the arrival simultaneous.
        "coordination": { "interval_s": { "min": 0, "max": 0 }, "holding": "none" }
    }));
    let (r, _) = plan(&grid, &m);
    assert_eq!(r.coordination.state, CoordinationState::Infeasible);
    let v: Value = serde_json::from_str(&geojson(&r, &geo()).unwrap()).unwrap();
    for (f, t) in v["features"].as_array().unwrap().iter().zip(&r.tracks) {
        assert_eq!(f["properties"]["speed_source"], "max_speed_coordination_infeasible");
        assert!((f["properties"]["speed_mps"].as_f64().unwrap() - 100.001).abs() < 1e-9);
        let arrival = f["properties"]["arrival_time_s"].as_f64().unwrap();
        assert!((arrival - t.length_m / 100.001).abs() < 1e-6);
        times_are_consistent(f, &r);
    }
}

#[test]
fn kml_has_one_placemark_per_uav_at_absolute_track_altitudes() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    assert_eq!(kml::tracks_kml(&r, &no_areas(), &Georef::default()), Err(ExportError::NoGeodeticOrigin));
    let text = kml::tracks_kml(&r, &no_areas(), &geo()).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let placemarks: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("Placemark")).collect();
    assert_eq!(placemarks.len(), r.tracks.len());
    let georef = geo();
    for (pm, t) in placemarks.iter().zip(&r.tracks) {
        let name = pm.descendants().find(|n| n.has_tag_name("name")).unwrap().text().unwrap();
        assert_eq!(name, t.uav_id);
        let mode = pm.descendants().find(|n| n.has_tag_name("altitudeMode")).unwrap().text().unwrap();
        assert_eq!(mode, "absolute");
        let coords = pm.descendants().find(|n| n.has_tag_name("coordinates")).unwrap().text().unwrap();
        let triples: Vec<Vec<f64>> =
            coords.split_whitespace().map(|c| c.split(',').map(|v| v.parse().unwrap()).collect()).collect();
        assert_eq!(triples.len(), t.points.len());
        for (c, p) in triples.iter().zip(&t.points) {
            assert_eq!(c[2], p.z, "KML altitude must be the track's z");
            let (lat, lon) = position(&georef, p.x, p.y);
            assert!((c[0] - lon).abs() < 1e-12 && (c[1] - lat).abs() < 1e-12, "lon,lat");
        }
    }
}

#[test]
fn qgc_exports_fly_the_route_of_a_planned_result() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    let georef = geo();
    assert!(matches!(qgc::mission_waypoints(&r, "nope", &georef, AMSL), Err(ExportError::UnknownUav { .. })));
    assert_eq!(qgc::mission_waypoints(&r, "a", &Georef::default(), AMSL), Err(ExportError::NoGeodeticOrigin));
    let nothing = qgc::Fence { zones: &[], extent: None };
    assert!(matches!(qgc::mission_plan(&r, "zz", &georef, &nothing, AMSL), Err(ExportError::UnknownUav { .. })));
    for t in &r.tracks {
        assert!(t.route.len() >= 2);
        let v: Value = serde_json::from_str(
            &qgc::mission_plan(&r, &t.uav_id, &georef, &qgc::Fence { zones: &m.no_fly_zones, extent: None }, AMSL)
                .unwrap(),
        )
        .unwrap();
        assert_eq!((v["fileType"].as_str(), v["version"].as_u64()), (Some("Plan"), Some(1)));
        let items = v["mission"]["items"].as_array().unwrap();
        assert_eq!(items.len(), 2 + (t.route.len() - 1) + 1, "take-off, speed, route after the start, RTL");
        assert_eq!(items[1]["command"], 178);
        assert!((items[1]["params"][1].as_f64().unwrap() - t.speed_mps).abs() <= 1e-9 * t.speed_mps);
        let nav: Vec<&Value> = items.iter().filter(|i| i["command"] == 16).collect();
        for (it, q) in nav.iter().zip(&t.route[1..]) {
            let (lat, lon) = position(&georef, q.x, q.y);
            let at = &it["params"];
            assert!((at[4].as_f64().unwrap() - lat).abs() < 1e-12 && (at[5].as_f64().unwrap() - lon).abs() < 1e-12);
            assert_eq!(at[6].as_f64().unwrap(), q.z);
            assert_eq!(at[2].as_f64().unwrap().abs(), q.turn_radius_m.unwrap_or(0.0), "pass radius");
        }
        assert_eq!(v["geoFence"]["circles"].as_array().unwrap().len(), m.no_fly_zones.len());
        let wpl = qgc::mission_waypoints(&r, &t.uav_id, &georef, AMSL).unwrap();
        assert_eq!(wpl.lines().count(), 1 + 1 + items.len(), "header, home, the same items");
    }
}

#[test]
fn layers_read_back_as_the_space_they_came_from() {
    let grid = terrain();
    let m = mission(Value::Null);
    let space = build_space(&grid, &m).unwrap();
    let limits = ReadLimits { max_cells: 1 << 20 };
    let (fused, _) = read_terrain(layers::fused_asc(&space.surface.fused).as_bytes(), &limits).unwrap();
    assert_eq!(fused.heights(), space.surface.fused.heights());
    let (surface, _) = read_terrain(layers::surface_asc(&space).unwrap().as_bytes(), &limits).unwrap();
    assert_eq!(surface.heights(), space.surface.values());
    let (threat, _) =
        read_terrain(layers::threat_asc(&space.surface.fused, &space.threats).unwrap().as_bytes(), &limits).unwrap();
    assert_eq!((threat.cols(), threat.rows(), threat.origin()), (grid.cols(), grid.rows(), grid.origin()));
    for (i, f) in threat.heights().iter().enumerate() {
        let (c, r) = grid.col_row(i);
        assert_eq!(*f, space.threats.point_cost(grid.cell_center(c, r)));
    }
    assert!(threat.heights().iter().any(|f| *f > 1.0) && threat.heights().contains(&0.0));
    assert_eq!(layers::Layer::from_name("threat"), Some(layers::Layer::Threat));
    assert_eq!(layers::Layer::from_name("other"), None);
}

#[test]
fn svg_parses_with_one_track_path_per_uav_and_png_has_its_size() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, space) = plan(&grid, &m);
    let svg = render::render_svg(&r, &space.surface.fused, &m);
    assert!(svg.len() < 400_000, "{} bytes", svg.len());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let root = doc.root_element();
    let (w, h): (u32, u32) =
        (root.attribute("width").unwrap().parse().unwrap(), root.attribute("height").unwrap().parse().unwrap());
    let tracks: Vec<_> =
        doc.descendants().filter(|n| n.has_tag_name("path") && n.attribute("class") == Some("track")).collect();
    assert_eq!(tracks.len(), r.tracks.len());
    for (p, t) in tracks.iter().zip(&r.tracks) {
        assert_eq!(p.attribute("data-uav"), Some(t.uav_id.as_str()));
    }
    let circles = |class: &str| doc.descendants().filter(|n| n.attribute("class") == Some(class)).count();
    assert_eq!(circles("threat"), 2);
    assert_eq!(circles("mountain"), 1);
    assert_eq!(circles("start"), 3);
    assert_eq!(circles("no-fly"), 1);
    assert!(doc.descendants().any(|n| n.attribute("id") == Some("scale-bar")));
    assert!(doc.descendants().any(|n| n.attribute("id") == Some("legend")));

    // Text is drawn when a font is given; the test uses one when the machine has it.
    let font = std::fs::read("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf").ok();
    let fonts: Vec<&[u8]> = font.as_deref().into_iter().collect();
    let png = render::render_png(&r, &space.surface.fused, &m, &fonts).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&png[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    assert_eq!((be(&png[16..20]), be(&png[20..24])), (w, h));
    assert!(matches!(render::svg_to_png("<svg", &[]), Err(ExportError::Render(_))));
}

/// After the tracks, one Polygon feature per zone and threat in document order: the
/// circle zone as its 64-gon, a polygon zone with its hole, each vertex the
/// georeference's position of the planar vertex; the same rings in the planar JSON
/// and as KML polygons with inner boundaries.
#[test]
fn zones_and_threats_are_polygon_features_beside_the_tracks() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    let mut with_polygon = m.clone();
    let v = |x: f64, y: f64| uav_planner::planning::mission::Xy { x, y };
    let outer = vec![v(3000.0, 500.0), v(3600.0, 500.0), v(3600.0, 1100.0), v(3000.0, 1100.0)];
    let hole = vec![v(3200.0, 700.0), v(3300.0, 900.0), v(3400.0, 700.0)];
    with_polygon.no_fly_zones.push(uav_planner::planning::mission::NoFlyZone {
        id: Some("field".into()),
        ceiling_m: Some(400.0),
        ..uav_planner::planning::mission::NoFlyZone::polygon(outer.clone(), vec![hole])
    });
    let georef = geo();
    let gj: Value =
        serde_json::from_str(&geojson::tracks_geojson(&r, &with_polygon, &georef, &RunControl::unattended()).unwrap())
            .unwrap();
    let features = gj["features"].as_array().unwrap();
    let areas = &features[r.tracks.len()..];
    let ids: Vec<&str> = areas.iter().map(|f| f["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["Z1", "field", "M1", "R1"]);
    let kinds: Vec<&str> = areas.iter().map(|f| f["properties"]["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["no_fly_zone", "no_fly_zone", "threat", "threat"]);
    let ring = |f: &Value, k: usize| f["geometry"]["coordinates"][k].as_array().unwrap().clone();
    let circle = ring(&areas[0], 0);
    assert_eq!((circle.len(), circle.first() == circle.last()), (65, true));
    let (lat, lon) = position(&georef, 1500.0 + 400.0, 3500.0);
    assert!(
        (circle[0][0].as_f64().unwrap() - lon).abs() < 1e-12 && (circle[0][1].as_f64().unwrap() - lat).abs() < 1e-12
    );
    let field = &areas[1];
    assert_eq!(
        (field["geometry"]["coordinates"].as_array().unwrap().len(), &field["properties"]["ceiling_m"]),
        (2, &json!(400.0))
    );
    // The outer ring is counter-clockwise already: written as given, closed.
    for (p, q) in ring(field, 0).iter().zip(outer.iter().chain(std::iter::once(&outer[0]))) {
        let (lat, lon) = position(&georef, q.x, q.y);
        assert!((p[0].as_f64().unwrap() - lon).abs() < 1e-12 && (p[1].as_f64().unwrap() - lat).abs() < 1e-12);
    }
    assert_eq!(ring(field, 1).len(), 4, "the hole, closed");
    let planar: Value = serde_json::from_str(&geojson::tracks_planar_json(&r, &with_polygon, &georef)).unwrap();
    let planar_field = &planar["features"][r.tracks.len() + 1];
    assert_eq!(planar_field["geometry"]["coordinates"][0][1], json!([3600.0, 500.0]));
    let text = kml::tracks_kml(&r, &with_polygon, &georef).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let marks: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("Placemark")).collect();
    assert_eq!(marks.len(), r.tracks.len() + 4);
    let field_mark = marks.iter().find(|n| n.attribute("id") == Some("no_fly_zone-field")).unwrap();
    assert_eq!(field_mark.descendants().filter(|n| n.has_tag_name("innerBoundaryIs")).count(), 1);
}

/// The three altitude frames write the same items at the same places: relative
/// altitudes are the AMSL ones less home's ground, terrain altitudes the AMSL ones
/// less the DEM under each point (`MAV_FRAME` 3 and 10, QGC modes 1 and 4); home
/// stays AMSL, and the plan names its frame.
#[test]
fn relative_and_terrain_frames_are_the_amsl_altitudes_less_home_or_the_ground() {
    let grid = terrain();
    let m = mission(Value::Null);
    let (r, _) = plan(&grid, &m);
    let georef = geo();
    let nothing = qgc::Fence { zones: &[], extent: None };
    for t in &r.tracks {
        let plan = |frame| -> Value {
            serde_json::from_str(&qgc::mission_plan(&r, &t.uav_id, &georef, &nothing, frame).unwrap()).unwrap()
        };
        let (amsl, relative) = (plan(AMSL), plan(qgc::AltitudeFrame::Relative));
        let terrain_frame = plan(qgc::AltitudeFrame::Terrain(&grid));
        let home = amsl["mission"]["plannedHomePosition"][2].as_f64().unwrap();
        assert_eq!(relative["mission"]["plannedHomePosition"], amsl["mission"]["plannedHomePosition"]);
        let items = |v: &Value| v["mission"]["items"].as_array().unwrap().clone();
        let (a, rel, ter) = (items(&amsl), items(&relative), items(&terrain_frame));
        assert_eq!((a.len(), rel.len(), ter.len()), (a.len(), a.len(), a.len()));
        // Waypoints fly the route after the start, in order.
        let mut route = t.route.iter().skip(1);
        for ((x, y), z) in a.iter().zip(&rel).zip(&ter) {
            assert_eq!(
                (&x["command"], &x["params"][4], &x["params"][5]),
                (&y["command"], &y["params"][4], &y["params"][5])
            );
            if x["frame"] != 0 {
                assert_eq!((&y["frame"], &z["frame"]), (&x["frame"], &x["frame"]), "not a position: unchanged");
                continue;
            }
            assert_eq!(
                (y["frame"].as_u64(), z["frame"].as_u64(), y["AltitudeMode"].as_u64(), z["AltitudeMode"].as_u64()),
                (Some(3), Some(10), Some(1), Some(4))
            );
            let alt = |v: &Value| v["params"][6].as_f64().unwrap();
            assert!((alt(y) - (alt(x) - home)).abs() < 1e-9, "relative {} vs {} - {home}", alt(y), alt(x));
            if x["command"] == 16 {
                let p = route.next().unwrap();
                let ground = grid.sample(Point2::new(p.x, p.y)).unwrap();
                assert!((alt(z) - (alt(x) - ground)).abs() < 1e-9, "terrain {} vs {} - {ground}", alt(z), alt(x));
                assert!(alt(z) > 0.0, "above the ground");
            }
        }
        let frames = [&amsl, &relative, &terrain_frame].map(|v| v["uav_planner"]["altitude_frame"].clone());
        assert_eq!(frames, [json!("amsl"), json!("relative"), json!("terrain")]);
        assert_eq!(
            (
                relative["mission"]["globalPlanAltitudeMode"].as_u64(),
                amsl["mission"]["globalPlanAltitudeMode"].as_u64()
            ),
            (Some(1), Some(2))
        );
        // The WPL writes the same frames; its home line stays AMSL (frame 0).
        let wpl = qgc::mission_waypoints(&r, &t.uav_id, &georef, qgc::AltitudeFrame::Terrain(&grid)).unwrap();
        let frames: Vec<&str> = wpl.lines().skip(1).map(|l| l.split('\t').nth(2).unwrap()).collect();
        assert_eq!(frames[0], "0");
        assert!(frames[1..].iter().all(|f| ["10", "2"].contains(f)), "{frames:?}");
    }
}
