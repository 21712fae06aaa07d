//! What the curvature-aware lattice search (docs/spec.md §8) promises besides its
//! optimum: a start or goal cell it cannot use is answered at once, a query outside
//! the lattice or the grid is refused, and a primitive flown from a cell ends on its
//! end cell's centre bit for bit and costs `J` of its points, nothing when one of
//! them is impassable.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::AtomicBool;

use uav_planner::planning::mission::{NoFlyZone, Xy};
use uav_planner::planning::search::lattice::{
    Headings, LatticeQuery, LatticeSearch, MotionPrimitives, lattice_search, lattice_search_within, primitive_cost,
    primitive_points,
};
use uav_planner::planning::surface::{Surface, SurfaceParams};
use uav_planner::planning::threat::ThreatField;
use uav_planner::planning::{Canceled, PlanningSpace, RunControl};
use uav_planner::terrain::grid::{Grid, Point2};

/// A space of `n` x `n` cells of `cell` metres from `origin`, over rolling hills, with
/// a no-fly disc of 14 m around the centre of cell `zone` (that cell only, on cells
/// of 30 m), no threats, `beta` 0.3.
fn space(n: usize, cell: (f64, f64), origin: Point2, zone: (usize, usize)) -> PlanningSpace {
    let heights = (0..n * n).map(|k| 40.0 + 30.0 * ((k % n) as f64 * 0.7).sin() * ((k / n) as f64 * 0.4).cos());
    let grid = Grid::new(n, n, cell.0, cell.1, origin, heights.collect()).unwrap();
    let c = grid.cell_center(zone.0, zone.1);
    let zones = [NoFlyZone::circle(Xy { x: c.x, y: c.y }, 14.0)];
    let params = SurfaceParams { clearance: 25.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
    PlanningSpace::new(Surface::build(grid, &params, &zones), ThreatField::new(&[], cell.0), 0.3)
}

fn query(space: &PlanningSpace, start: (usize, usize), goal: (usize, usize)) -> LatticeQuery {
    let g = &space.surface.fused;
    LatticeQuery {
        start: g.index(start.0, start.1),
        start_heading: None,
        goal: g.index(goal.0, goal.1),
        arrival_heading: None,
    }
}

/// An end cell that is not allowed or impassable has no track, and the answer comes
/// before any search: with the cancel flag set, which stops a search of the same
/// grid, it is still `None`, not [`Canceled`].
#[test]
fn an_end_cell_not_allowed_or_impassable_has_no_track_and_is_not_searched() {
    let zone = (30, 20);
    let space = space(40, (30.0, 30.0), Point2::new(500.0, -300.0), zone);
    assert!(!space.surface.is_passable(space.surface.fused.index(zone.0, zone.1)), "the zone's cell is blocked");
    let set = MotionPrimitives::new(70.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    let free = RunControl::unattended();
    let flag = AtomicBool::new(true);
    let stopped = RunControl::new(&flag, &|_| {});
    let search = |q: &LatticeQuery, allowed: &dyn Fn(usize, usize) -> bool, ctl: &RunControl| {
        lattice_search(&space, &set, q, allowed, ctl)
    };
    let anywhere = |_: usize, _: usize| true;
    // Start and goal the same cell: a track of no move, unless the cell is unusable.
    let here = query(&space, (5, 5), (5, 5));
    assert_eq!(search(&here, &anywhere, &free).unwrap().map(|p| p.moves.len()), Some(0));
    assert_eq!(search(&here, &|_, _| false, &free), Ok(None), "a cell not allowed");
    assert_eq!(search(&query(&space, zone, zone), &anywhere, &free), Ok(None), "an impassable cell");
    // Across the grid the search takes more than one poll's worth of expansions...
    let across = query(&space, (5, 5), (35, 35));
    assert_eq!(search(&across, &anywhere, &stopped), Err(Canceled));
    // ...but to an impassable goal or from an impassable start there is none to stop.
    assert_eq!(search(&query(&space, (5, 5), zone), &anywhere, &stopped), Ok(None), "impassable goal");
    assert_eq!(search(&query(&space, zone, (5, 5)), &anywhere, &stopped), Ok(None), "impassable start");
    let outside_goal = |c: usize, r: usize| c < 30 || r < 30;
    assert_eq!(search(&across, &outside_goal, &stopped), Ok(None), "goal not allowed");
}

/// The message of the panic of `f`, if it panics.
fn panic_of(f: impl FnOnce()) -> Option<String> {
    let payload = catch_unwind(AssertUnwindSafe(f)).err()?;
    payload.downcast_ref::<String>().cloned().or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
}

/// Primitives built for other cells, a heading the lattice does not have (given for
/// the start or the arrival) and a cell off the grid are refused with a panic that
/// says which, before any search.
#[test]
fn a_query_outside_the_lattice_or_its_grid_is_refused() {
    let space = space(20, (30.0, 30.0), Point2::new(0.0, 0.0), (15, 15));
    let set = MotionPrimitives::new(70.0, (30.0, 30.0), Headings::Eight).unwrap();
    let ok = query(&space, (2, 2), (12, 12));
    let run = |set: &MotionPrimitives, q: LatticeQuery| {
        panic_of(|| drop(lattice_search(&space, set, &q, |_, _| true, &RunControl::unattended())))
    };
    assert_eq!(run(&set, ok), None);
    let other_cells = MotionPrimitives::new(70.0, (30.0, 40.0), Headings::Eight).unwrap();
    let message = run(&other_cells, ok).expect("other cells");
    assert!(message.contains("another cell size"), "{message}");
    let message = run(&set, LatticeQuery { start_heading: Some(8), ..ok }).expect("start heading 8 of 8");
    assert!(message.contains("heading 8 of a lattice of 8"), "{message}");
    let message = run(&set, LatticeQuery { arrival_heading: Some(9), ..ok }).expect("arrival heading 9 of 8");
    assert!(message.contains("heading 9 of a lattice of 8"), "{message}");
    let message = run(&set, LatticeQuery { goal: 400, ..ok }).expect("goal off the grid");
    assert!(message.contains("off the grid"), "{message}");
}

/// From a cell, a primitive's points are its samples placed at the cell's centre, the
/// last one the end cell's centre exactly (which the placed sample is not always, on
/// cells of 30.3 x 29.7 m), and its cost is `J` of those points as
/// [`PlanningSpace::polyline_cost`] sums them, bit for bit; `None` when a sample of
/// the profile is impassable (here, the moves east of a cell next to a no-fly cell).
#[test]
fn a_primitive_ends_on_its_end_cells_centre_and_costs_j_of_its_points() {
    let cell = (30.3, 29.7);
    let space = space(24, cell, Point2::new(1234.567, -89.01), (13, 12));
    let g = &space.surface.fused;
    let set = MotionPrimitives::new(70.0, cell, Headings::Sixteen).unwrap();
    let from = (12, 12);
    let centre = g.cell_center(from.0, from.1);
    let (mut rounded, mut priced, mut blocked) = (0, 0, 0);
    for p in set.all() {
        let points: Vec<Point2> = primitive_points(g, p, from).collect();
        let (dc, dr) = p.offset();
        let end = g.cell_center(from.0.wrapping_add_signed(dc), from.1.wrapping_add_signed(dr));
        let s = p.samples();
        assert_eq!(points.len(), s.len());
        assert_eq!(points[points.len() - 1], end, "{p:?}");
        assert!(points[..s.len() - 1].iter().zip(s).all(|(&q, &k)| q == centre + k), "{p:?}");
        rounded += usize::from(centre + s[s.len() - 1] != end);
        let (j, impassable) = space.polyline_cost(&points);
        let expected = (impassable == 0).then_some(j.total);
        assert_eq!(primitive_cost(&space, p, from).map(f64::to_bits), expected.map(f64::to_bits), "{p:?}");
        (priced, blocked) = (priced + usize::from(impassable == 0), blocked + usize::from(impassable > 0));
    }
    assert!(rounded > 0, "no end where the placed sample differs from the centre");
    assert!(priced > 0 && blocked > 0, "{priced} priced, {blocked} blocked");
}

/// On flat open ground with `beta` 0, `J` is the length and the heuristic is exact
/// along a straight track: from the start cell to the cell 20 due east, only the 16
/// start states (all at `f` = 600 m) and the 20 states of the straight legs east are
/// at `f` = 600 m, and every other state is above; so at most 36 are expanded.
#[test]
fn the_heuristic_leads_the_search_straight_to_a_goal_along_a_heading() {
    let n = 30;
    let grid = Grid::new(n, n, 30.0, 30.0, Point2::new(0.0, 0.0), vec![100.0; n * n]).unwrap();
    let params = SurfaceParams { clearance: 25.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
    let space = PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&[], 30.0), 0.0);
    let set = MotionPrimitives::new(70.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    let q = query(&space, (5, 12), (25, 12));
    let path = lattice_search(&space, &set, &q, |_, _| true, &RunControl::unattended()).unwrap().unwrap();
    assert_eq!(path.cost, 600.0);
    assert_eq!(path.moves.len(), 20, "{:?}", path.moves);
    assert!(path.expanded <= 36, "{} states expanded", path.expanded);
}

/// The limit of expanded states: a search allowed exactly the states its track took
/// finds that track; one fewer gives up (`OverLimit`); a search with no track says
/// how many states it took to know, and an unusable end none.
#[test]
fn a_search_within_a_limit_finds_the_same_track_or_gives_up_at_it() {
    let space = space(40, (30.0, 30.0), Point2::new(0.0, 0.0), (30, 20));
    let set = MotionPrimitives::new(70.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    let ctl = RunControl::unattended();
    let q = query(&space, (3, 4), (35, 33));
    let path = lattice_search(&space, &set, &q, |_, _| true, &ctl).unwrap().unwrap();
    assert!(path.expanded > 100, "{} states", path.expanded);
    let within = |limit, allowed: &dyn Fn(usize, usize) -> bool| {
        lattice_search_within(&space, &set, &q, allowed, limit, &ctl).unwrap()
    };
    assert_eq!(within(path.expanded, &|_, _| true), LatticeSearch::Found(path.clone()));
    assert_eq!(within(usize::MAX, &|_, _| true), LatticeSearch::Found(path.clone()));
    assert_eq!(within(path.expanded - 1, &|_, _| true), LatticeSearch::OverLimit);
    assert_eq!(within(0, &|_, _| true), LatticeSearch::OverLimit);
    // Rows 20 to 30 closed: every state reachable from the start is expanded.
    let below = |_: usize, r: usize| !(20..=30).contains(&r);
    let LatticeSearch::NoTrack { expanded } = within(usize::MAX, &|c, r| below(c, r) || (c, r) == (35, 33)) else {
        panic!("a track through the wall")
    };
    assert!(expanded > 16 * 20, "{expanded} states");
    assert_eq!(within(expanded, &|c, r| below(c, r) || (c, r) == (35, 33)), LatticeSearch::NoTrack { expanded });
    assert_eq!(within(5, &|c, r| (c, r) != (3, 4)), LatticeSearch::NoTrack { expanded: 0 });
}
