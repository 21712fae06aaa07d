//! The map of a hand-built plan: a UAV holding on an orbit and two UAVs' route
//! points, found in the SVG where the view puts them.

use std::collections::BTreeMap;

use resvg::usvg::roxmltree;

use super::{View, render_svg, svg_to_png, track_colour};
use crate::planning::constraints::ConstraintReport;
use crate::planning::coordination::{Arrival, Coordination, CoordinationState, Interval};
use crate::planning::mission::{Algorithm, EndAction, Mission};
use crate::planning::result::{HoldingPattern, PlanResult, RoutePoint, SurfaceSummary, Track, TrackPoint, Waypoint};
use crate::planning::space::TrackCost;
use crate::planning::{Grid, build_space};
use crate::terrain::synthetic::{Base, SyntheticSpec, generate};

fn grid() -> Grid {
    let spec = SyntheticSpec {
        cols: 40,
        rows: 30,
        cell_m: 100.0,
        origin: crate::planning::mission::Xy { x: 0.0, y: 0.0 },
        base: Base::Fractal {
            height_m: 200.0,
            relief_m: 100.0,
            wavelength_m: 1500.0,
            octaves: 2,
            persistence: 0.5,
            seed: 3,
        },
        peaks: Vec::new(),
    };
    generate(&spec, 1 << 20).unwrap()
}

fn mission() -> Mission {
    serde_json::from_value(serde_json::json!({
        "target": { "x": 3500, "y": 2500 },
        "uavs": [
            { "id": "a<1>", "start": { "x": 300, "y": 300 } },
            { "id": "b", "start": { "x": 300, "y": 2500 } }
        ]
    }))
    .unwrap()
}

fn point(x: f64, y: f64, t_s: f64) -> TrackPoint {
    TrackPoint { x, y, z: 400.0, lat: None, lon: None, agl_m: 100.0, t_s, groundspeed_mps: None }
}

fn route_point(p: &TrackPoint, at_point: usize, turn_radius_m: Option<f64>) -> RoutePoint {
    RoutePoint { x: p.x, y: p.y, z: p.z, lat: None, lon: None, turn_radius_m, at_point, t_s: p.t_s }
}

fn track(uav_id: &str, points: Vec<TrackPoint>, route: Vec<RoutePoint>, holding: Option<HoldingPattern>) -> Track {
    let cost = TrackCost { fuel: 1.0, height: 0.0, threat: 0.0, total: 1.0 };
    Track {
        uav_id: uav_id.to_string(),
        algorithm: Algorithm::Astar,
        points,
        route,
        waypoints: Vec::new(),
        length_m: 4000.0,
        cost,
        grid_cost: cost,
        grid_length_m: 4000.0,
        turn_radius_m: 300.0,
        speed_mps: 30.0,
        launch_time_s: 0.0,
        holding,
        threat_exposure_s: Vec::new(),
        end: EndAction::Rtl,
        constraints: ConstraintReport {
            min_clearance_m: 100.0,
            max_climb_deg: 0.0,
            max_dive_deg: 0.0,
            max_turn_deg: 90.0,
            min_turn_radius_m: Some(300.0),
            checks: Vec::new(),
            ok: true,
            violations: Vec::new(),
        },
        convergence: Vec::new(),
        stats: None,
        expanded_nodes: 0,
        coarse_to_fine: None,
        flyable: None,
        timings_ms: BTreeMap::new(),
    }
}

fn arrival(uav_id: &str, t: f64) -> Arrival {
    Arrival {
        uav_id: uav_id.to_string(),
        rank: 1,
        arrival_time_s: Some(t),
        speed_mps: Some(30.0),
        window_s: Interval { min: t, max: t },
        hold_s: 0.0,
    }
}

/// UAV "a<1>" flies east then north and holds 90 s on a 500 m orbit at its corner;
/// "b" flies straight east, without holding.
fn plan() -> PlanResult {
    let a = vec![point(300.0, 300.0, 0.0), point(2000.0, 300.0, 56.7), point(3500.0, 2500.0, 235.5)];
    let a_route = vec![route_point(&a[0], 0, None), route_point(&a[1], 1, Some(320.0)), route_point(&a[2], 2, None)];
    let holding = HoldingPattern {
        center: Waypoint { x: 2000.0, y: 800.0, lat: None, lon: None },
        z: 400.0,
        radius_m: 500.0,
        at_point: 1,
        start_t_s: 56.7,
        hold_s: 90.0,
        laps: 1,
        speed_mps: std::f64::consts::TAU * 500.0 / 90.0,
        lap_s: None,
    };
    let b = vec![point(300.0, 2500.0, 0.0), point(3500.0, 2500.0, 106.7)];
    let b_route = vec![route_point(&b[0], 0, None), route_point(&b[1], 1, None)];
    PlanResult {
        tracks: vec![track("a<1>", a, a_route, Some(holding)), track("b", b, b_route, None)],
        coordination: Coordination {
            state: CoordinationState::Simultaneous,
            interval_s: None,
            arrivals: vec![arrival("a<1>", 235.5), arrival("b", 235.5)],
            conflicts: Vec::new(),
            closest_approach: None,
            resolution: Vec::new(),
        },
        surface: SurfaceSummary { min_m: 0.0, max_m: 500.0, impassable_cells: 0, slope_limit: 1.0, window: None },
        seed: 1,
        timings_ms: BTreeMap::new(),
    }
}

fn num(n: &roxmltree::Node, attr: &str) -> f64 {
    n.attribute(attr).unwrap().parse().unwrap()
}

#[test]
fn the_holding_orbit_is_a_dashed_circle_labelled_with_its_hold() {
    let (g, m, r) = (grid(), mission(), plan());
    let svg = render_svg(&r, &build_space(&g, &m).unwrap().surface.fused, &m);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let view = View::new(&g);
    let orbits: Vec<_> = doc.descendants().filter(|n| n.attribute("class") == Some("holding")).collect();
    assert_eq!(orbits.len(), 1, "one UAV holds");
    let o = &orbits[0];
    assert_eq!((o.tag_name().name(), o.attribute("data-uav")), ("circle", Some("a<1>")));
    let (cx, cy) = view.px(2000.0, 800.0);
    assert!((num(o, "cx") - cx).abs() < 0.1 && (num(o, "cy") - cy).abs() < 0.1);
    assert!((num(o, "r") - 500.0 * view.scale).abs() < 0.1);
    assert!(o.attribute("stroke-dasharray").is_some() && o.attribute("fill") == Some("none"));
    assert_eq!(o.attribute("stroke"), Some(track_colour(0)));
    let label = doc.descendants().find(|n| n.attribute("class") == Some("holding-label")).unwrap();
    assert_eq!(label.text(), Some("a<1> hold 90 s"));
    let legend = doc.descendants().find(|n| n.attribute("id") == Some("legend")).unwrap();
    let texts: Vec<&str> = legend.descendants().filter_map(|n| n.text()).collect();
    assert!(texts.contains(&"holding orbit"), "{texts:?}");
    assert!(texts.iter().any(|t| t.ends_with("holds 90 s")), "{texts:?}");
    // Without a holding pattern there is no orbit and no legend entry for one.
    let mut r2 = r.clone();
    r2.tracks[0].holding = None;
    let svg2 = render_svg(&r2, &build_space(&g, &m).unwrap().surface.fused, &m);
    assert!(!svg2.contains("class=\"holding\"") && !svg2.contains("holding orbit"));
    // It still rasterises.
    assert_eq!(&svg_to_png(&svg, &[]).unwrap()[..4], b"\x89PNG");
}

#[test]
fn every_route_point_is_drawn_where_it_is_with_its_turn_radius() {
    let (g, m, r) = (grid(), mission(), plan());
    let svg = render_svg(&r, &build_space(&g, &m).unwrap().surface.fused, &m);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let view = View::new(&g);
    let drawn: Vec<_> = doc.descendants().filter(|n| n.attribute("class") == Some("route-point")).collect();
    let want: Vec<(&str, &RoutePoint)> =
        r.tracks.iter().flat_map(|t| t.route.iter().map(move |p| (t.uav_id.as_str(), p))).collect();
    assert_eq!(drawn.len(), want.len());
    for (n, (id, p)) in drawn.iter().zip(&want) {
        assert_eq!(n.attribute("data-uav"), Some(*id));
        let (x, y) = view.px(p.x, p.y);
        assert!((num(n, "cx") - x).abs() < 0.1 && (num(n, "cy") - y).abs() < 0.1, "{id} at {x}, {y}");
        let title = n.children().find(|c| c.has_tag_name("title")).and_then(|c| c.text()).unwrap();
        match p.turn_radius_m {
            Some(radius) => assert!(title.contains(&format!("turn radius {radius:.0} m")), "{title}"),
            None => assert!(title.contains("no turn"), "{title}"),
        }
    }
}

/// The box of a label drawn at `(x, baseline)` with `anchor`, `size` px high:
/// (left, top, right, bottom).
fn label_box(x: f64, baseline: f64, anchor: &str, width: f64, size: f64) -> (f64, f64, f64, f64) {
    let left = match anchor {
        "start" => x,
        "end" => x - width,
        _ => x - width / 2.0,
    };
    (left, baseline - size, left + width, baseline + 0.25 * size)
}

/// Distance from a point to a box (0 inside it).
fn distance_to_box(p: (f64, f64), b: (f64, f64, f64, f64)) -> f64 {
    let dx = (b.0 - p.0).max(p.0 - b.2).max(0.0);
    let dy = (b.1 - p.1).max(p.1 - b.3).max(0.0);
    dx.hypot(dy)
}

#[test]
fn a_holding_label_lies_outside_its_orbit_and_clear_of_the_target_wherever_the_target_is() {
    use super::flight::{HOLDING_LABEL_PX, holding_label_at};
    use super::legend::text_px;
    let (centre, r) = ((300.0, 200.0), 20.0);
    let width = text_px("uav-3 hold 55 s", HOLDING_LABEL_PX);
    // The target in 16 directions at 5 to 40 px from the centre (inside the orbit
    // too), and at the centre itself.
    let mut targets = vec![centre];
    for k in 0..16 {
        let a = f64::from(k) * std::f64::consts::TAU / 16.0;
        for d in [5.0, 15.0, 24.0, 40.0] {
            targets.push((centre.0 + d * a.cos(), centre.1 + d * a.sin()));
        }
    }
    for target in targets {
        let (x, y, anchor) = holding_label_at(centre, r, target);
        let b = label_box(x, y, anchor, width, HOLDING_LABEL_PX);
        // The target's marker is a 9 px circle with a 2 px stroke.
        assert!(distance_to_box(target, b) > 10.0, "target {target:?}: label {b:?} covers it");
        assert!(distance_to_box(centre, b) >= r, "target {target:?}: label {b:?} inside the orbit");
    }
}

#[test]
fn no_legend_line_runs_off_the_right_edge_of_the_png() {
    let font: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
    let (g, m) = (grid(), mission());
    let fused = build_space(&g, &m).unwrap().surface.fused.clone();
    let mut long = plan();
    long.tracks[1].uav_id = "a-uav-with-a-rather-long-name-from-a-fleet-list".to_string();
    long.coordination.arrivals[1].uav_id = long.tracks[1].uav_id.clone();
    for r in [plan(), long] {
        let png = svg_to_png(&render_svg(&r, &fused, &m), &[font]).unwrap();
        let img = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
        let (w, h) = (img.width(), img.height());
        let inked = |x: u32, y: u32| img.pixel(x, y).is_some_and(|p| (p.red(), p.green(), p.blue()) != (255, 255, 255));
        let edge: Vec<(u32, u32)> =
            (w - 4..w).flat_map(|x| (0..h).map(move |y| (x, y))).filter(|&(x, y)| inked(x, y)).collect();
        assert!(edge.is_empty(), "{}: ink at the right edge, e.g. {:?}", r.tracks[1].uav_id, edge.first());
        // The legend is drawn: its column holds text.
        let legend_ink =
            (w - 200..w - 4).flat_map(|x| (0..100).map(move |y| (x, y))).filter(|&(x, y)| inked(x, y)).count();
        assert!(legend_ink > 50, "{}: the legend drew {legend_ink} pixels", r.tracks[1].uav_id);
    }
}
