//! Flown tracks on random terrains hold the flight limits at every point, measured
//! here independently from the points (not from the constraint report): the turn
//! radius as the circumradius of consecutive triples, climb and dive per segment,
//! clearance over the fused terrain sampled between points, passable cells; and the
//! route has at most `L / (2R) + 2` entries whose straight 3D chords stay above the
//! flown track within the climb limit. A case the smoothing cannot make flyable must
//! have the broken limit named in its report.

use std::cell::Cell;

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use uav_planner::planning::mission::{Mission, turn_radius_m};
use uav_planner::planning::result::Track;
use uav_planner::planning::{PlanOptions, PlanningSpace, RunControl, build_space, plan_mission};
use uav_planner::terrain::grid::{Grid, Point2};

/// Relative allowance for rounding (the report's is 1e-6).
const TOL: f64 = 1e-6;
/// Sub-samples per segment for the clearance (not a divisor of the smoothing's 8).
const CLEARANCE_SAMPLES: usize = 5;

/// A smooth random terrain: `bumps` Gaussian hills on a tilted plane, 60 x 60 cells
/// of 30 m.
fn terrain(bumps: &[(f64, f64, f64, f64)], tilt: f64) -> Grid {
    let (n, cell) = (60usize, 30.0);
    let heights = (0..n * n)
        .map(|i| {
            let (x, y) = (((i % n) as f64 + 0.5) * cell, ((i / n) as f64 + 0.5) * cell);
            let hills: f64 =
                bumps.iter().map(|&(cx, cy, h, s)| h * (-((x - cx).powi(2) + (y - cy).powi(2)) / (s * s)).exp()).sum();
            100.0 + tilt * x + hills
        })
        .collect();
    Grid::new(n, n, cell, cell, Point2::new(0.0, 0.0), heights).unwrap()
}

/// Circumradius of three points from the circle's centre (perpendicular bisectors);
/// `None` when collinear in order, 0 at a reversal.
pub(crate) fn radius_through(a: Point2, b: Point2, c: Point2) -> Option<f64> {
    let (u, v) = (b - a, c - a);
    let det = 2.0 * (u.x * v.y - u.y * v.x);
    if det.abs() <= 1e-10 * u.norm() * v.norm() {
        return ((b - a).dot(&(c - b)) < 0.0).then_some(0.0);
    }
    let (ru, rv) = (u.norm_squared(), v.norm_squared());
    Some(Point2::new((ru * v.y - rv * u.y) / det, (rv * u.x - ru * v.x) / det).norm())
}

/// The limits broken by `t`, measured from its points, each with its worst value.
fn broken_limits(space: &PlanningSpace, m: &Mission, t: &Track, radius: f64) -> Vec<(&'static str, f64)> {
    let p: Vec<Point2> = t.points.iter().map(|q| Point2::new(q.x, q.y)).collect();
    let z: Vec<f64> = t.points.iter().map(|q| q.z).collect();
    let mut broken = Vec::new();
    let min_radius = p.windows(3).filter_map(|w| radius_through(w[0], w[1], w[2])).fold(f64::INFINITY, f64::min);
    if min_radius < radius * (1.0 - TOL) {
        broken.push(("turn_radius", min_radius));
    }
    let slope = m.constraints.max_climb_deg.to_radians().tan();
    let (mut climb, mut dive, mut clearance) = (0.0f64, 0.0f64, f64::INFINITY);
    let mut blocked = 0;
    for i in 0..p.len() - 1 {
        let run = (p[i + 1] - p[i]).norm();
        climb = climb.max((z[i + 1] - z[i]) / run);
        dive = dive.max((z[i] - z[i + 1]) / run);
        for k in 0..=CLEARANCE_SAMPLES {
            let s = k as f64 / CLEARANCE_SAMPLES as f64;
            let q = p[i] + (p[i + 1] - p[i]) * s;
            let ground = space.surface.fused.sample(q).unwrap();
            clearance = clearance.min(z[i] + (z[i + 1] - z[i]) * s - ground);
            blocked += usize::from(!space.surface.passable_at(q));
        }
    }
    if climb > slope * (1.0 + TOL) {
        broken.push(("climb", climb));
    }
    if dive > slope * (1.0 + TOL) {
        broken.push(("dive", dive));
    }
    if clearance < m.constraints.clearance_m - TOL * m.constraints.clearance_m {
        broken.push(("clearance", clearance));
    }
    if blocked > 0 {
        broken.push(("impassable", blocked as f64));
    }
    broken
}

/// Route entries within `L / (2R) + 2`, chords above the flown track and within the
/// climb limit.
fn check_route(m: &Mission, t: &Track, radius: f64) -> Result<(), TestCaseError> {
    let p: Vec<Point2> = t.points.iter().map(|q| Point2::new(q.x, q.y)).collect();
    let length: f64 = p.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    prop_assert!(t.route.len() as f64 <= length / (2.0 * radius) + 2.0, "{} route points", t.route.len());
    prop_assert_eq!(t.route.first().unwrap().at_point, 0);
    prop_assert_eq!(t.route.last().unwrap().at_point, p.len() - 1);
    let slope = m.constraints.max_climb_deg.to_radians().tan();
    for w in t.route.windows(2) {
        let (a, b) = (Point2::new(w[0].x, w[0].y), Point2::new(w[1].x, w[1].y));
        let d = b - a;
        prop_assert!((w[1].z - w[0].z).abs() <= slope * d.norm() * (1.0 + TOL) + TOL, "route chord too steep");
        for (k, q) in p.iter().enumerate().take(w[1].at_point + 1).skip(w[0].at_point) {
            let s = if d.norm() > 0.0 { ((q - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
            let chord = w[0].z + (w[1].z - w[0].z) * s;
            prop_assert!(chord >= t.points[k].z - TOL * chord.abs().max(1.0), "chord below point {k}");
        }
    }
    Ok(())
}

fn mission_json(
    start: (f64, f64),
    target: (f64, f64),
    threats: &[(f64, f64, f64, f64)],
    zones: &[(f64, f64, f64)],
    v: f64,
) -> Mission {
    let threats: Vec<_> = threats
        .iter()
        .map(|&(x, y, r, w)| serde_json::json!({"center": {"x": x, "y": y}, "radius_m": r, "weight": w}))
        .collect();
    let zones: Vec<_> =
        zones.iter().map(|&(x, y, r)| serde_json::json!({"center": {"x": x, "y": y}, "radius_m": r})).collect();
    serde_json::from_value(serde_json::json!({
        "target": {"x": target.0, "y": target.1},
        "uavs": [{"id": "u1", "start": {"x": start.0, "y": start.1}, "speed_mps": [v * 0.8, v]}],
        "threats": threats,
        "no_fly_zones": zones,
        "planner": {"algorithm": "optimal"},
        "constraints": {"clearance_m": 40.0, "max_climb_deg": 20.0},
        "coordination": {"holding": "none"}
    }))
    .unwrap()
}

fn bump() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (0.0..1800.0, 0.0..1800.0, -80.0..400.0, 100.0..400.0)
}

fn place() -> impl Strategy<Value = (f64, f64)> {
    (60.0..1740.0, 60.0..1740.0)
}

/// One random case: terrain, ends, threats (the last near the middle of the way, so
/// that most tracks turn), no-fly zones, speed.
#[derive(Debug, Clone)]
struct Case {
    bumps: Vec<(f64, f64, f64, f64)>,
    tilt: f64,
    ends: ((f64, f64), (f64, f64)),
    threats: Vec<(f64, f64, f64, f64)>,
    zones: Vec<(f64, f64, f64)>,
    speed: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(bump(), 0..5),
        -0.1f64..0.1,
        (place(), place()).prop_filter("apart", |(a, b)| (a.0 - b.0).hypot(a.1 - b.1) > 600.0),
        prop::collection::vec((0.0..1800.0, 0.0..1800.0, 150.0..500.0, 1.0..20.0), 0..4),
        prop::collection::vec((0.0..1800.0, 0.0..1800.0, 80.0..300.0), 0..3),
        (-200.0f64..200.0, -200.0f64..200.0, 200.0f64..500.0, 2.0f64..30.0),
        25.0f64..35.0,
    )
        .prop_map(|(bumps, tilt, ends, mut threats, zones, (ox, oy, r, w), speed)| {
            let ((sx, sy), (tx, ty)) = ends;
            threats.push(((sx + tx) / 2.0 + ox, (sy + ty) / 2.0 + oy, r, w));
            Case { bumps, tilt, ends, threats, zones, speed }
        })
}

/// Plans `c` and checks its flown track; `Ok(Some(true))` when the track breaks a
/// limit (named in its report), `Ok(None)` when the case has no plan.
fn check_case(c: &Case) -> Result<Option<bool>, TestCaseError> {
    let grid = terrain(&c.bumps, c.tilt);
    let m = mission_json(c.ends.0, c.ends.1, &c.threats, &c.zones, c.speed);
    let Ok(result) = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()) else {
        return Ok(None); // an end inside a zone, or no passable way: not this test's subject
    };
    let space = build_space(&grid, &m).unwrap();
    let radius = turn_radius_m(c.speed, m.constraints.max_bank_deg, m.constraints.min_turn_radius_m);
    let t = &result.tracks[0];
    let broken = broken_limits(&space, &m, t, radius);
    for (name, worst) in &broken {
        prop_assert!(
            *name != "impassable" && t.constraints.violations.iter().any(|v| v.constraint == *name),
            "{name} broken ({worst}) but the report says {:?}",
            t.constraints.violations
        );
    }
    check_route(&m, t, radius)?;
    Ok(Some(!broken.is_empty()))
}

#[test]
fn flown_tracks_hold_every_limit_at_every_point_or_name_it() {
    let config = ProptestConfig {
        cases: 48,
        rng_seed: proptest::test_runner::RngSeed::Fixed(10),
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let (planned, unflyable) = (Cell::new(0usize), Cell::new(0usize));
    TestRunner::new(config)
        .run(&case(), |c| {
            if let Some(broken) = check_case(&c)? {
                planned.set(planned.get() + 1);
                unflyable.set(unflyable.get() + usize::from(broken));
            }
            Ok(())
        })
        .unwrap();
    // Tracks that cannot be made flyable are the rare exception.
    assert!(planned.get() >= 30, "only {} cases planned", planned.get());
    assert!(unflyable.get() * 10 <= planned.get(), "{} of {} tracks unflyable", unflyable.get(), planned.get());
}

/// Plans one UAV 1,200 m east across a one-cell ridge (400 m on flat 100 m ground,
/// cell centres at x = 915 m) with `max_altitude_m` just above the ridge plus
/// clearance (the highest the surface goes): every cell is passable. The straight
/// leg is sampled every 30 m from `start_x`; from 311.25 m a chord's clearance
/// sub-sample falls on the ridge's crest, and the lift that keeps clearance there
/// raises the profile above the limit.
fn over_the_ridge(start_x: f64) -> (Mission, Track) {
    let (n, cell) = (60usize, 30.0);
    let heights = (0..n * n).map(|i| if i % n == 30 { 400.0 } else { 100.0 }).collect();
    let grid = Grid::new(n, n, cell, cell, Point2::new(0.0, 0.0), heights).unwrap();
    let mut m = mission_json((start_x, 905.0), (start_x + 1200.0, 905.0), &[], &[], 30.0);
    m.constraints.max_altitude_m = Some(400.0 + m.constraints.clearance_m + 0.01);
    let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    (m, r.tracks[0].clone())
}

/// The fillet track's chord lift rises above `max_altitude_m` over the ridge, so its
/// report fails; the lattice track flies the cell centres (the crest's at the
/// surface, at the limit) and is kept, its altitude check holding with the highest
/// point's altitude.
#[test]
fn a_profile_the_fillet_raises_above_max_altitude_fails_it_and_the_lattice_track_is_flown() {
    let (m, t) = over_the_ridge(311.25);
    let top = m.constraints.max_altitude_m.unwrap();
    let f = t.flyable.unwrap();
    assert!(!f.fillet.ok, "the case no longer rises above the limit on the fillet track: {f:?}");
    assert_eq!(f.method, uav_planner::planning::report::FlyableMethod::Lattice);
    let highest = t.points.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    assert!(highest <= top, "highest {highest} m, limit {top} m");
    let check = t.constraints.checks.iter().find(|c| c.constraint == "altitude").expect("an altitude check");
    assert_eq!((check.value, check.limit, check.holds), (Some(highest), Some(top), true));
    assert!(t.constraints.ok);
}
