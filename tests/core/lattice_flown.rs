//! The flown track as the better of the lattice and the fillet candidates
//! (docs/spec.md §8), over random missions and planners, measured from the points
//! the result gives: the kept candidate is never costlier than the fillet when the
//! fillet holds, a lattice track's headings are continuous and its turn radius is
//! `>= R` at every interior point; the same inputs give the same bytes; given start
//! and approach headings are flown.

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde_json::json;
use uav_planner::planning::mission::{Mission, turn_radius_m};
use uav_planner::planning::report::{FlyableMethod, LatticeOutcome};
use uav_planner::planning::result::Track;
use uav_planner::planning::{PlanOptions, RunControl, plan_mission};
use uav_planner::terrain::grid::{Grid, Point2};

use crate::flyable_properties::radius_through;

/// Relative allowance for rounding (the report's is 1e-6).
const TOL: f64 = 1e-6;

/// 50 x 50 cells of 30 m: a tilted plane with one hill.
fn terrain(hill: (f64, f64, f64)) -> Grid {
    let (n, cell) = (50usize, 30.0);
    let heights = (0..n * n)
        .map(|i| {
            let (x, y) = (((i % n) as f64 + 0.5) * cell, ((i / n) as f64 + 0.5) * cell);
            100.0 + 0.02 * x + hill.2 * (-((x - hill.0).powi(2) + (y - hill.1).powi(2)) / 200.0f64.powi(2)).exp()
        })
        .collect();
    Grid::new(n, n, cell, cell, Point2::new(0.0, 0.0), heights).unwrap()
}

fn mission(ends: ((f64, f64), (f64, f64)), threat: (f64, f64, f64), algorithm: &str, speed: f64) -> Mission {
    serde_json::from_value(json!({
        "target": {"x": ends.1.0, "y": ends.1.1},
        "uavs": [{"id": "u1", "start": {"x": ends.0.0, "y": ends.0.1}, "speed_mps": [speed * 0.8, speed]}],
        "threats": [{"center": {"x": threat.0, "y": threat.1}, "radius_m": threat.2, "weight": 10.0}],
        "planner": {"algorithm": algorithm, "population": 12, "iterations": 8, "runs": 2, "seed": 3},
        "constraints": {"clearance_m": 40.0, "max_climb_deg": 25.0},
        "coordination": {"holding": "none"}
    }))
    .unwrap()
}

fn planar(t: &Track) -> Vec<Point2> {
    t.points.iter().map(|p| Point2::new(p.x, p.y)).collect()
}

/// The largest heading change between consecutive segments beyond what a turn of
/// radius `r` makes over them (`(|u| + |v|) / 2r`) or 5 degrees (an arc's samples),
/// whichever is more, degrees: 0 for a track whose heading only turns as an
/// aircraft's can.
fn heading_step_excess(p: &[Point2], r: f64) -> f64 {
    p.windows(3)
        .map(|w| {
            let (u, v) = (w[1] - w[0], w[2] - w[1]);
            let step = u.perp(&v).atan2(u.dot(&v)).abs().to_degrees();
            step - ((u.norm() + v.norm()) / (2.0 * r)).to_degrees().max(5.0)
        })
        .fold(0.0, f64::max)
}

/// The heading of the segment `a -> b`, degrees clockwise from grid north.
fn heading(a: Point2, b: Point2) -> f64 {
    (b.x - a.x).atan2(b.y - a.y).to_degrees().rem_euclid(360.0)
}

fn place() -> impl Strategy<Value = (f64, f64)> {
    (60.0..1440.0, 60.0..1440.0)
}

/// One case: the ends, the threat `(x, y, radius)`, the hill `(x, y, height)`, the
/// planner's index and the speed.
type Case = (((f64, f64), (f64, f64)), (f64, f64, f64), (f64, f64, f64), usize, f64);

/// Random ends (at least 700 m apart), a threat between them, a hill, a planner and
/// a speed (small UAVs, R 40-110 m on 30 m cells).
fn case() -> impl Strategy<Value = Case> {
    (
        (place(), place()).prop_filter("apart", |(a, b)| (a.0 - b.0).hypot(a.1 - b.1) > 700.0),
        (-150.0f64..150.0, -150.0f64..150.0, 100.0f64..300.0),
        (0.0f64..1500.0, 0.0f64..1500.0, 0.0f64..250.0),
        0usize..3,
        15.0f64..25.0,
    )
        .prop_map(|(ends, (ox, oy, r), hill, planner, speed)| {
            let mid = ((ends.0.0 + ends.1.0) / 2.0 + ox, (ends.0.1 + ends.1.1) / 2.0 + oy);
            (ends, (mid.0, mid.1, r), hill, planner, speed)
        })
}

/// Over random missions and the three planners: the flown track is the candidate
/// the report names, with its `J`; never costlier than a fillet whose report holds;
/// a lattice track kept has a report that holds, headings that change between
/// segments no more than a turn at `R` does over them (or 5 degrees) and a circumradius `>= R` at every
/// interior point, measured here, and its turns' route points name their arcs'
/// middle samples; and the same mission plans to the same bytes.
#[test]
fn the_flown_track_is_the_better_candidate_and_a_lattice_track_turns_at_radius_r() {
    let config = ProptestConfig {
        cases: 24,
        rng_seed: proptest::test_runner::RngSeed::Fixed(26),
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let kept = std::cell::Cell::new(0usize);
    TestRunner::new(config)
        .run(&case(), |(ends, threat, hill, planner, speed)| {
            let grid = terrain(hill);
            let m = mission(ends, threat, ["astar", "hybrid", "optimal"][planner], speed);
            let Ok(r) = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()) else {
                return Ok(());
            };
            let t = &r.tracks[0];
            let f = t.flyable.expect("every new track reports how it was flown");
            let flown = match f.method {
                FlyableMethod::Lattice => f.lattice.expect("a kept lattice track is reported"),
                FlyableMethod::Fillet => f.fillet,
            };
            prop_assert_eq!(flown.cost, t.cost.total);
            prop_assert_eq!(flown.ok, t.constraints.ok);
            if f.fillet.ok {
                prop_assert!(t.cost.total <= f.fillet.cost, "flown {} > fillet {}", t.cost.total, f.fillet.cost);
            }
            if f.method == FlyableMethod::Lattice {
                kept.set(kept.get() + 1);
                prop_assert!(t.constraints.ok);
                prop_assert_eq!(f.lattice_search.outcome, LatticeOutcome::Found);
                let radius = turn_radius_m(speed, m.constraints.max_bank_deg, m.constraints.min_turn_radius_m);
                let p = planar(t);
                let tightest =
                    p.windows(3).filter_map(|w| radius_through(w[0], w[1], w[2])).fold(f64::INFINITY, f64::min);
                prop_assert!(tightest >= radius * (1.0 - TOL), "radius {tightest} < R {radius}");
                let excess = heading_step_excess(&p, radius);
                prop_assert!(excess <= 1e-6, "a heading step {excess} degrees beyond a turn at R {radius}");
                // A turn's route point names the sample in the middle of its arc: the
                // one nearest the corner, within a cell (30 m).
                for c in t.route.iter().filter(|c| c.turn_radius_m.is_some()) {
                    let corner = Point2::new(c.x, c.y);
                    let nearest = p.iter().map(|q| (q - corner).norm()).fold(f64::INFINITY, f64::min);
                    let named = (p[c.at_point] - corner).norm();
                    prop_assert!(
                        named <= nearest + 30.0,
                        "route point at sample {}: {named} m, nearest {nearest} m",
                        c.at_point
                    );
                }
                prop_assert_eq!(p[0], Point2::new(ends.0.0, ends.0.1));
                prop_assert_eq!(*p.last().unwrap(), Point2::new(ends.1.0, ends.1.1));
            }
            let again = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
            prop_assert_eq!(serde_json::to_vec(&again).unwrap(), serde_json::to_vec(&r).unwrap());
            Ok(())
        })
        .unwrap();
    // The lattice is the better candidate often enough to be exercised.
    assert!(kept.get() >= 6, "the lattice track was kept {} times of 24", kept.get());
}

/// A UAV told to leave south (180) for a target to its north-east, and to arrive
/// heading west (270): the fillet cannot, the lattice flies both within 15 degrees,
/// and the report's `start_heading` and `approach_heading` checks hold with the
/// measured differences.
#[test]
fn given_start_and_approach_headings_are_flown_by_the_lattice_track() {
    let grid = terrain((0.0, 0.0, 0.0));
    let mut m = mission(((500.0, 700.0), (1100.0, 1000.0)), (1400.0, 100.0, 100.0), "hybrid", 20.0);
    m.uavs[0].start_heading_deg = Some(180.0);
    m.approach_heading_deg = Some(270.0);
    let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    let t = &r.tracks[0];
    let f = t.flyable.unwrap();
    assert_eq!(f.method, FlyableMethod::Lattice, "{f:?}");
    assert!(!f.fillet.ok, "the fillet track leaves towards the target, not south");
    let p = planar(t);
    let (leave, arrive) = (heading(p[0], p[1]), heading(p[p.len() - 2], p[p.len() - 1]));
    assert!((leave - 180.0).abs() <= 15.0, "leaves on {leave}");
    assert!((arrive - 270.0).abs() <= 15.0, "arrives on {arrive}");
    for (name, measured) in [("start_heading", (leave - 180.0).abs()), ("approach_heading", (arrive - 270.0).abs())] {
        let c = t.constraints.checks.iter().find(|c| c.constraint == name).expect(name);
        assert!(c.holds && (c.value.unwrap() - measured).abs() < 1e-6, "{c:?} against {measured}");
    }
    assert!(t.constraints.ok);
}

/// A 300 m track east with both ends 7 m off their cell centres at `R` = 636 m
/// (60 m/s): each join needs `sqrt(6 |o| R)` = 164 m, together more than the track,
/// so the lattice's straight track is found but not joined, the report says so and
/// the fillet's track is flown.
#[test]
fn a_lattice_track_too_short_for_its_joins_is_reported_and_the_fillet_flown() {
    let grid = terrain((0.0, 0.0, 0.0));
    let mut m = mission(((100.0, 110.0), (400.0, 110.0)), (1400.0, 1400.0, 50.0), "astar", 60.0);
    m.uavs[0].speed_mps.min = 50.0;
    let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
    let f = r.tracks[0].flyable.unwrap();
    assert_eq!(f.lattice_search.outcome, LatticeOutcome::EndsNotJoined, "{f:?}");
    assert!(f.lattice.is_none() && f.method == FlyableMethod::Fillet, "{f:?}");
    assert!(f.lattice_search.expanded > 0, "the search found its track");
}

/// Where the lattice searches follows the planner: `optimal`'s flyable reference
/// on the whole grid (this one fits the budget), `hybrid` and `astar` in a
/// corridor around their grid track. With timings asked for, the flyable stage's
/// milliseconds are within the wall time of the whole plan.
#[test]
fn the_reference_of_optimal_searches_the_whole_grid_and_the_others_a_corridor() {
    use uav_planner::planning::report::LatticeScope;
    let grid = terrain((700.0, 800.0, 120.0));
    for (algorithm, scope) in
        [("optimal", LatticeScope::WholeGrid), ("hybrid", LatticeScope::Corridor), ("astar", LatticeScope::Corridor)]
    {
        let m = mission(((150.0, 150.0), (1350.0, 1300.0)), (700.0, 700.0, 200.0), algorithm, 20.0);
        let started = std::time::Instant::now();
        let options = PlanOptions { record_timings: true };
        let r = plan_mission(&grid, &m, &options, &RunControl::unattended()).unwrap();
        let wall_ms = started.elapsed().as_secs_f64() * 1e3;
        let t = &r.tracks[0];
        assert_eq!(t.flyable.unwrap().lattice_search.scope, Some(scope), "{algorithm}");
        let flyable_ms = t.timings_ms["flyable"];
        assert!((0.0..=wall_ms).contains(&flyable_ms), "{algorithm}: flyable {flyable_ms} ms of {wall_ms}");
    }
}
