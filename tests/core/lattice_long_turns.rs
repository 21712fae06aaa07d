//! The lattice on long turns (docs/spec.md §8): `R` = 2.7 km on 30 m cells, so its
//! primitives are priced on chords 5 degrees apart, and with a budget that sends the
//! search to a grid of 2-cell blocks. Over random ends, threats and no-fly zones the
//! flown track starts and ends exactly, has a circumradius `>= R` at every interior
//! point, crosses no impassable cell and keeps its clearance over the fused terrain
//! (exact, chord by chord); the same inputs give the same track.

use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use serde_json::json;
use uav_planner::planning::constraints::ground_above_chord;
use uav_planner::planning::flyable::headings::EndHeadings;
use uav_planner::planning::flyable::lattice::fly_lattice;
use uav_planner::planning::flyable::lattice_grid::{LatticeBudget, LatticeReach};
use uav_planner::planning::mission::{Mission, turn_radius_m};
use uav_planner::planning::report::LatticeOutcome;
use uav_planner::planning::search::optimal::optimal_search;
use uav_planner::planning::track::limits_at;
use uav_planner::planning::{PlanningSpace, RunControl, build_space};
use uav_planner::terrain::grid::{Grid, Point2};

use crate::flyable_properties::radius_through;

/// 200 x 200 cells of 30 m over rolling hills.
fn terrain() -> Grid {
    let n = 200usize;
    let heights = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 * 30.0, (i / n) as f64 * 30.0);
            120.0 + 60.0 * (x / 900.0).sin() * (y / 1300.0).cos() + 0.01 * x
        })
        .collect();
    Grid::new(n, n, 30.0, 30.0, Point2::new(0.0, 0.0), heights).unwrap()
}

fn mission(ends: ((f64, f64), (f64, f64)), threats: &[(f64, f64, f64)], zone: (f64, f64)) -> Mission {
    let threats: Vec<_> =
        threats.iter().map(|&(x, y, r)| json!({"center": {"x": x, "y": y}, "radius_m": r, "weight": 5.0})).collect();
    serde_json::from_value(json!({
        "target": {"x": ends.1.0, "y": ends.1.1},
        "uavs": [{"id": "u1", "start": {"x": ends.0.0, "y": ends.0.1}, "speed_mps": [100.0, 150.0]}],
        "threats": threats,
        "no_fly_zones": [{"center": {"x": zone.0, "y": zone.1}, "radius_m": 250.0}],
        "planner": {"algorithm": "optimal"},
        "constraints": {"clearance_m": 40.0, "max_climb_deg": 30.0, "max_bank_deg": 40.0},
        "coordination": {"holding": "none"}
    }))
    .unwrap()
}

/// One case: the ends (at least 4 km apart), two threats between them, a no-fly
/// zone, and whether the budget sends the search to coarser cells.
type Case = (((f64, f64), (f64, f64)), [(f64, f64, f64); 2], (f64, f64), bool);

fn case() -> impl Strategy<Value = Case> {
    let place = || (300.0..5700.0f64, 300.0..5700.0f64);
    let threat = || (-900.0..900.0f64, -900.0..900.0f64, 200.0..600.0f64);
    (
        (place(), place()).prop_filter("apart", |(a, b)| (a.0 - b.0).hypot(a.1 - b.1) > 4000.0),
        threat(),
        threat(),
        place(),
        any::<bool>(),
    )
        .prop_map(|(ends, a, b, zone, coarse)| {
            let mid = ((ends.0.0 + ends.1.0) / 2.0, (ends.0.1 + ends.1.1) / 2.0);
            let at = |t: (f64, f64, f64)| (mid.0 + t.0, mid.1 + t.1, t.2);
            (ends, [at(a), at(b)], zone, coarse)
        })
}

fn cell_of(space: &PlanningSpace, p: Point2) -> usize {
    let g = &space.surface.fused;
    let (c, r) = g.cell_of(p);
    g.index(c, r)
}

#[test]
fn a_lattice_track_on_long_turns_holds_radius_clearance_and_passable_cells() {
    let config = ProptestConfig {
        cases: 12,
        rng_seed: proptest::test_runner::RngSeed::Fixed(27),
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let grid = terrain();
    let (flown, coarsened) = (std::cell::Cell::new(0usize), std::cell::Cell::new(0usize));
    TestRunner::new(config)
        .run(&case(), |(ends, threats, zone, coarse)| {
            let m = mission(ends, &threats, zone);
            let space = build_space(&grid, &m).unwrap();
            let (start, goal) = (Point2::new(ends.0.0, ends.0.1), Point2::new(ends.1.0, ends.1.1));
            let (from, to) = (cell_of(&space, start), cell_of(&space, goal));
            if !space.surface.is_passable(from) || !space.surface.is_passable(to) {
                return Ok(());
            }
            let ctl = RunControl::unattended();
            let Some(cells) = optimal_search(&space, from, to, &ctl).unwrap() else { return Ok(()) };
            let limits = limits_at(&m, 150.0);
            // 150 m/s at 40 degrees: 2.73 km, searched at 1.1 R = 100 cells.
            let radius = turn_radius_m(150.0, 40.0, None);
            prop_assert_eq!(limits.min_turn_radius_m, Some(radius));
            // 12 k cells at 100 radius cells: under any first corridor at 30 m, over
            // the whole grid of 2-cell blocks (10 k).
            let budget = if coarse {
                LatticeBudget { work: 12_000.0 * 1.1 * radius / 30.0, ..LatticeBudget::DEFAULT }
            } else {
                LatticeBudget::DEFAULT
            };
            let fly = || {
                let reach = (LatticeReach::AroundTrack, budget);
                fly_lattice(&space, &cells, (start, goal), radius, &EndHeadings::default(), reach, &limits, &ctl)
                    .unwrap()
            };
            let f = fly();
            prop_assert_eq!(&f, &fly(), "the same inputs, the same track");
            prop_assert_eq!(f.run.coarsening, if coarse { 2 } else { 1 });
            let Some(t) = f.track else {
                prop_assert!(f.run.outcome != LatticeOutcome::Found, "a track found is flown");
                return Ok(());
            };
            flown.set(flown.get() + 1);
            coarsened.set(coarsened.get() + usize::from(coarse));
            let p = &t.points;
            prop_assert_eq!((p[0], *p.last().unwrap()), (start, goal));
            let tightest = p.windows(3).filter_map(|w| radius_through(w[0], w[1], w[2])).fold(f64::INFINITY, f64::min);
            prop_assert!(tightest >= radius * (1.0 - 1e-6), "radius {} < R {}", tightest, radius);
            prop_assert_eq!(space.polyline_cost(p).1, 0, "an impassable sample");
            for i in 0..p.len() - 1 {
                let above = ground_above_chord(&space.surface.fused, (p[i], t.z[i]), (p[i + 1], t.z[i + 1]));
                prop_assert!(above.is_none_or(|h| h + 40.0 <= 1e-6), "clearance short by {:?} at {}", above, i);
            }
            Ok(())
        })
        .unwrap();
    let (flown, coarsened) = (flown.get(), coarsened.get());
    assert!(flown >= 6 && coarsened >= 2, "{flown} of 12 flown, {coarsened} on coarser cells");
}

/// Searches that would expand more states than the budget stop there: with no track
/// found before, `over_budget` and no lattice track, the budget's states counted;
/// with the default budget the same mission finds its track in fewer.
#[test]
fn searches_over_the_expansion_budget_stop_and_say_so() {
    let grid = terrain();
    let m = mission(
        ((500.0, 600.0), (5400.0, 5200.0)),
        &[(3000.0, 2800.0, 500.0), (2500.0, 3600.0, 300.0)],
        (900.0, 4500.0),
    );
    let space = build_space(&grid, &m).unwrap();
    let (start, goal) = (Point2::new(500.0, 600.0), Point2::new(5400.0, 5200.0));
    let ctl = RunControl::unattended();
    let cells = optimal_search(&space, cell_of(&space, start), cell_of(&space, goal), &ctl).unwrap().unwrap();
    let radius = turn_radius_m(150.0, 40.0, None);
    let limits = limits_at(&m, 150.0);
    let fly = |budget| {
        let reach = (LatticeReach::AroundTrack, budget);
        fly_lattice(&space, &cells, (start, goal), radius, &EndHeadings::default(), reach, &limits, &ctl).unwrap()
    };
    let full = fly(LatticeBudget::DEFAULT);
    assert_eq!(full.run.outcome, LatticeOutcome::Found, "{:?}", full.run);
    assert!(full.track.is_some() && full.run.expanded > 1000);
    let cut = fly(LatticeBudget { expansions: 1000, ..LatticeBudget::DEFAULT });
    assert_eq!((cut.run.outcome, cut.run.expanded, cut.track), (LatticeOutcome::OverBudget, 1000, None));
    let exact = fly(LatticeBudget { expansions: full.run.expanded, ..LatticeBudget::DEFAULT });
    assert_eq!(exact, full, "a budget of exactly its states is enough");
}
