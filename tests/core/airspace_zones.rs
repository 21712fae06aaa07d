//! Polygon no-fly zones with altitude bands on the paper's three-UAV mission: a
//! zone through the whole column across a track is flown around, no segment of any
//! track entering it; a zone whose ceiling the surface clears, or whose floor is
//! above it, changes no track; a polygon that is not simple is refused naming the
//! vertex.

use uav_planner::planning::flyable::airspace::{CHECK, segment_enters};
use uav_planner::planning::mission::{Mission, NoFlyZone, Xy};
use uav_planner::planning::result::Track;
use uav_planner::planning::{Grid, PlanError, PlanOptions, PlanResult, Point2, RunControl, build_space, plan_mission};
use uav_planner::terrain::synthetic::{generate, paper_preset};

fn mission() -> Mission {
    let path = format!("{}/examples/paper-3uav-simultaneous.json", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn plan(grid: &Grid, m: &Mission) -> PlanResult {
    plan_mission(grid, m, &PlanOptions::default(), &RunControl::unattended()).unwrap()
}

/// The square of side `2 h` around `c`, as a polygon zone.
fn square(c: Point2, h: f64) -> NoFlyZone {
    let v = |dx: f64, dy: f64| Xy { x: c.x + dx, y: c.y + dy };
    NoFlyZone::polygon(vec![v(-h, -h), v(h, -h), v(h, h), v(-h, h)], Vec::new())
}

fn middle(t: &Track) -> Point2 {
    let p = &t.points[t.points.len() / 2];
    Point2::new(p.x, p.y)
}

/// Whether any segment of `t` enters `zone` in its band.
fn enters(t: &Track, zone: &NoFlyZone) -> bool {
    let area = zone.area_polygon().unwrap();
    t.points.windows(2).any(|w| {
        let (a, b) = ((Point2::new(w[0].x, w[0].y), w[0].z), (Point2::new(w[1].x, w[1].y), w[1].z));
        segment_enters(&area, zone.band(), a, b)
    })
}

fn zone_check(t: &Track) -> bool {
    t.constraints.checks.iter().find(|c| c.constraint == CHECK).expect("the zone check").holds
}

#[test]
fn a_polygon_through_the_whole_column_is_flown_around() {
    let grid = generate(&paper_preset(), 1 << 30).unwrap();
    let calm = plan(&grid, &mission());
    let mut m = mission();
    let zone = NoFlyZone { id: Some("wall".into()), ..square(middle(&calm.tracks[0]), 700.0) };
    assert!(enters(&calm.tracks[0], &zone), "the zone lies across uav-1's track");
    m.no_fly_zones.push(zone.clone());
    let zoned = plan(&grid, &m);
    for t in &zoned.tracks {
        assert!(!enters(t, &zone), "{} enters the zone", t.uav_id);
        assert!(zone_check(t), "{}", t.uav_id);
    }
    assert_ne!(zoned.tracks[0].points, calm.tracks[0].points);
}

#[test]
fn a_zone_under_or_over_the_flight_changes_no_track() {
    let grid = generate(&paper_preset(), 1 << 30).unwrap();
    let m0 = mission();
    let calm = plan(&grid, &m0);
    let space = build_space(&grid, &m0).unwrap();
    let clearance = m0.constraints.clearance_m;
    let c = middle(&calm.tracks[1]);
    let base = square(c, 500.0);
    // The surface over the square (sampled densely), and so the flight's lowest altitude.
    let heights: Vec<f64> = (0..=40)
        .flat_map(|i| (0..=40).map(move |j| (i, j)))
        .map(|(i, j)| space.surface.height_at(c + Point2::new(-500.0 + 25.0 * i as f64, -500.0 + 25.0 * j as f64)))
        .collect();
    let low = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let high = t_max(&calm.tracks[1]).max(heights.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    let under = NoFlyZone { ceiling_m: Some(low - clearance - 20.0), ..base.clone() };
    let over = NoFlyZone { floor_m: Some(high + clearance + 20.0), ..base };
    for zone in [under, over] {
        let mut m = m0.clone();
        m.no_fly_zones.push(zone.clone());
        let r = plan(&grid, &m);
        for (t, t0) in r.tracks.iter().zip(&calm.tracks) {
            assert_eq!(t.points, t0.points, "{}: {zone:?}", t.uav_id);
            assert!(!enters(t, &zone) && zone_check(t));
        }
        let crossing = r.tracks[1].points.iter().any(|p| zone.covers(Point2::new(p.x, p.y)));
        assert!(crossing, "uav-2 flies across the zone's area");
    }
}

fn t_max(t: &Track) -> f64 {
    t.points.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn a_polygon_that_is_not_simple_is_refused_naming_the_vertex() {
    let grid = generate(&paper_preset(), 1 << 30).unwrap();
    let v = |x: f64, y: f64| Xy { x, y };
    let cases = [
        (
            NoFlyZone::polygon(vec![v(0.0, 0.0), v(900.0, 900.0), v(900.0, 0.0), v(0.0, 600.0)], vec![]),
            "no_fly_zones[0].polygon[0]",
        ),
        (
            NoFlyZone::polygon(vec![v(0.0, 0.0), v(900.0, 0.0), v(900.0, 0.0), v(0.0, 600.0)], vec![]),
            "no_fly_zones[0].polygon[2]",
        ),
        (NoFlyZone::polygon(vec![v(0.0, 0.0), v(900.0, 0.0)], vec![]), "no_fly_zones[0].polygon"),
        (
            NoFlyZone::polygon(
                vec![v(0.0, 0.0), v(900.0, 0.0), v(900.0, 900.0)],
                vec![vec![v(800.0, 100.0), v(1000.0, 100.0), v(800.0, 300.0)]],
            ),
            "no_fly_zones[0].holes[0]",
        ),
        (
            NoFlyZone { ceiling_m: Some(100.0), floor_m: Some(200.0), ..square(Point2::new(5000.0, 5000.0), 100.0) },
            "no_fly_zones[0].ceiling_m",
        ),
        (NoFlyZone { radius_m: Some(50.0), ..square(Point2::new(5000.0, 5000.0), 100.0) }, "no_fly_zones[0]"),
    ];
    for (zone, field) in cases {
        let mut m = mission();
        m.no_fly_zones = vec![zone];
        match plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()) {
            Err(PlanError::Invalid(e)) => assert_eq!(e.field, field, "{e}"),
            other => panic!("expected {field} refused, got {:?}", other.map(|_| ())),
        }
    }
}
