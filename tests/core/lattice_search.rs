//! The curvature-aware lattice search (docs/spec.md §8) against an oracle and its
//! properties: its cost equals a Dijkstra over the same state graph written here on
//! seeded random surfaces with threats, no-fly zones and corridors, and equals `J` of
//! its polyline; its tracks keep their heading, turn no tighter than `R`, touch no
//! impassable cell and are the same for the same inputs; a set cancel flag stops it.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::AtomicBool;

use proptest::prelude::*;
use proptest::test_runner::{RngSeed, TestRunner};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uav_planner::planning::mission::{NoFlyZone, Xy};
use uav_planner::planning::search::astar::{CANCEL_POLL_EXPANSIONS, OrdF64};
use uav_planner::planning::search::lattice::{
    Headings, LatticePath, LatticeQuery, MotionPrimitives, lattice_search, primitive_points,
};
use uav_planner::planning::surface::{Surface, SurfaceParams};
use uav_planner::planning::threat::{Threat, ThreatField};
use uav_planner::planning::{Canceled, PlanningSpace, RunControl};
use uav_planner::terrain::grid::{Grid, Point2};

/// One seeded problem: a space of `n` x `n` cells with threats and no-fly zones,
/// primitives for a radius of a few cells, a query and a corridor (or none).
struct Case {
    space: PlanningSpace,
    primitives: MotionPrimitives,
    query: LatticeQuery,
    corridor: Option<(Point2, Point2, f64)>,
}

impl Case {
    fn new(seed: u64, n: usize) -> Case {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let cell = if seed % 3 == 2 { (30.0, 40.0) } else { (30.0, 30.0) };
        let heights = (0..n * n).map(|_| rng.random_range(0.0..120.0)).collect();
        let grid = Grid::new(n, n, cell.0, cell.1, Point2::new(500.0, -300.0), heights).unwrap();
        let (lo, hi) = (grid.origin(), grid.far_corner());
        let threat_count = rng.random_range(0..4);
        let mut anywhere = || Point2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
        let zones: Vec<NoFlyZone> = (0..3)
            .map(|_| {
                let c = anywhere();
                NoFlyZone::circle(Xy { x: c.x, y: c.y }, 60.0)
            })
            .collect();
        let threats: Vec<Threat> = (0..threat_count)
            .map(|i| Threat { id: format!("T{i}"), center: anywhere(), radius: 300.0, weight: 1.0, peak: None })
            .collect();
        let params = SurfaceParams { clearance: 25.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
        let surface = Surface::build(grid, &params, &zones);
        let beta = rng.random_range(0.0..0.9);
        let space = PlanningSpace::new(surface, ThreatField::new(&threats, cell.0), beta);
        let headings = if seed.is_multiple_of(2) { Headings::Sixteen } else { Headings::Eight };
        let radius = rng.random_range(1.0..4.0) * cell.0;
        let primitives = MotionPrimitives::new(radius, cell, headings).unwrap();
        let query = with_headings(random_query(&space, &mut rng), &space, &primitives, seed);
        let (a, b) = (space.surface.center(query.start), space.surface.center(query.goal));
        let corridor = (seed % 5 == 1).then_some((a, b, 8.0 * cell.0));
        Case { space, primitives, query, corridor }
    }

    fn allowed(&self, c: usize, r: usize) -> bool {
        let Some((a, b, width)) = self.corridor else { return true };
        let p = self.space.surface.fused.cell_center(c, r);
        let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
        (p - (a + (b - a) * t)).norm() <= width
    }

    fn search(&self, ctl: &RunControl) -> Result<Option<LatticePath>, Canceled> {
        lattice_search(&self.space, &self.primitives, &self.query, |c, r| self.allowed(c, r), ctl)
    }
}

/// Start and goal passable and at least a third of the grid apart, headings free.
fn random_query(space: &PlanningSpace, rng: &mut ChaCha8Rng) -> LatticeQuery {
    let s = &space.surface;
    let n = s.cols() * s.rows();
    loop {
        let (start, goal) = (rng.random_range(0..n), rng.random_range(0..n));
        let far = (s.center(start) - s.center(goal)).norm() >= s.cols() as f64 * s.fused.dx() / 3.0;
        if s.is_passable(start) && s.is_passable(goal) && far {
            return LatticeQuery { start, start_heading: None, goal, arrival_heading: None };
        }
    }
}

/// The query with its start heading (`seed % 4` of 1 or 3) and arrival heading (2 or
/// 3) given: the heading nearest the direction to the goal, turned by -1, 0 or +1.
fn with_headings(
    mut query: LatticeQuery,
    space: &PlanningSpace,
    primitives: &MotionPrimitives,
    seed: u64,
) -> LatticeQuery {
    let n = primitives.headings().count();
    let towards = space.surface.center(query.goal) - space.surface.center(query.start);
    let heading = (primitives.nearest_heading(towards) + n + (seed / 4 % 3) as usize - 1) % n;
    query.start_heading = (seed % 4 % 2 == 1).then_some(heading);
    query.arrival_heading = (seed % 4 >= 2).then_some(heading);
    query
}

/// The cost of every valid move of the state graph, found here from the primitives'
/// samples and touched cells: `(end cell, end heading, J)`.
fn moves_from(case: &Case, cell: usize, heading: usize) -> Vec<(usize, usize, f64)> {
    let s = &case.space.surface;
    let (c, r) = s.fused.col_row(cell);
    let inside = |dc: isize, dr: isize| {
        let (cc, rr) = (c as isize + dc, r as isize + dr);
        (cc >= 0 && rr >= 0 && cc < s.cols() as isize && rr < s.rows() as isize).then_some((cc as usize, rr as usize))
    };
    let mut out = Vec::new();
    for p in case.primitives.all().iter().filter(|p| p.from_heading() == heading) {
        let touched: Option<Vec<(usize, usize)>> = p.cells().iter().map(|&(dc, dr)| inside(dc, dr)).collect();
        let Some(touched) = touched else { continue };
        if touched.iter().any(|&(cc, rr)| !s.is_passable(s.fused.index(cc, rr)) || !case.allowed(cc, rr)) {
            continue;
        }
        let centre = s.center(cell);
        let mut points: Vec<Point2> = p.samples().iter().map(|&q| centre + q).collect();
        let end = inside(p.offset().0, p.offset().1).unwrap();
        *points.last_mut().unwrap() = s.fused.cell_center(end.0, end.1);
        let (cost, blocked) = case.space.polyline_cost(&points);
        if blocked == 0 {
            out.push((s.fused.index(end.0, end.1), p.to_heading(), cost.total));
        }
    }
    out
}

/// Plain Dijkstra over (cell, heading), written independently of `lattice_search`.
fn dijkstra(case: &Case) -> Option<f64> {
    let (n, q) = (case.primitives.headings().count(), &case.query);
    let s = &case.space.surface;
    let usable = |cell: usize| {
        let (c, r) = s.fused.col_row(cell);
        s.is_passable(cell) && case.allowed(c, r)
    };
    if !usable(q.start) || !usable(q.goal) {
        return None;
    }
    let mut dist = vec![f64::INFINITY; s.cols() * s.rows() * n];
    let mut heap = BinaryHeap::new();
    for h in (0..n).filter(|&h| q.start_heading.is_none_or(|k| k == h)) {
        dist[q.start * n + h] = 0.0;
        heap.push(Reverse((OrdF64(0.0), q.start * n + h)));
    }
    while let Some(Reverse((OrdF64(d), state))) = heap.pop() {
        if d > dist[state] {
            continue;
        }
        let (cell, h) = (state / n, state % n);
        if cell == q.goal && q.arrival_heading.is_none_or(|k| k == h) {
            return Some(d);
        }
        for (to, th, cost) in moves_from(case, cell, h) {
            let nd = d + cost;
            if nd < dist[to * n + th] {
                dist[to * n + th] = nd;
                heap.push(Reverse((OrdF64(nd), to * n + th)));
            }
        }
    }
    None
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn lattice_search_equals_dijkstra_over_the_same_primitives_and_j_of_its_polyline() {
    let ctl = RunControl::unattended();
    let (mut found, mut none, mut fixed) = (0, 0, [0, 0]);
    for seed in 0..24 {
        let case = Case::new(seed, 40);
        let path = case.search(&ctl).unwrap();
        let oracle = dijkstra(&case);
        assert_eq!(path.is_some(), oracle.is_some(), "seed {seed}: reachability");
        let (Some(p), Some(o)) = (path, oracle) else {
            none += 1;
            continue;
        };
        found += 1;
        fixed[0] += usize::from(case.query.start_heading.is_some());
        fixed[1] += usize::from(case.query.arrival_heading.is_some());
        assert!(close(p.cost, o), "seed {seed}: lattice {} vs dijkstra {o}", p.cost);
        let (j, blocked) = case.space.polyline_cost(&p.points);
        assert!(close(p.cost, j.total) && blocked == 0, "seed {seed}: J of the polyline {j:?}, {blocked} blocked");
        let (first, last) = (p.states[0], p.states[p.states.len() - 1]);
        assert_eq!((first.cell, last.cell), (case.query.start, case.query.goal), "seed {seed}");
        assert!(case.query.start_heading.is_none_or(|h| h == first.heading), "seed {seed}: start heading");
        assert!(case.query.arrival_heading.is_none_or(|h| h == last.heading), "seed {seed}: arrival heading");
        assert!(p.expanded > 0 && p.moves.len() + 1 == p.states.len());
    }
    assert!(found >= 18, "only {found} of 24 seeds reached the goal ({none} did not)");
    assert!(fixed[0] >= 1 && fixed[1] >= 1, "{fixed:?} tracks with a given start and arrival heading");
}

/// The turn between consecutive segments is at most what one arc sample turns, the
/// circle through every three consecutive points is at least `R`, the moves join the
/// states, no point or cell is impassable, and a second run gives the same track.
fn check_track(case: &Case, p: &LatticePath) -> Result<(), TestCaseError> {
    let (g, set) = (&case.space.surface.fused, &case.primitives);
    let r = set.turn_radius();
    let max_turn = (5f64.to_radians()).min(g.dx().min(g.dy()) / r) * (1.0 + 1e-9);
    for (k, &m) in p.moves.iter().enumerate() {
        let prim = &set.all()[m];
        prop_assert_eq!((prim.from_heading(), prim.to_heading()), (p.states[k].heading, p.states[k + 1].heading));
        let from = g.col_row(p.states[k].cell);
        let to = g.col_row(p.states[k + 1].cell);
        prop_assert_eq!((to.0 as isize - from.0 as isize, to.1 as isize - from.1 as isize), prim.offset());
        prop_assert_eq!(primitive_points(g, prim, from).next(), Some(g.cell_center(from.0, from.1)));
    }
    for w in p.points.windows(3) {
        let (u, v) = (w[1] - w[0], w[2] - w[1]);
        let turn = (u.x * v.y - u.y * v.x).atan2(u.dot(&v)).abs();
        prop_assert!(turn <= max_turn, "turn {} deg at {:?}", turn.to_degrees(), w[1]);
        let area2 = (u.x * (w[2] - w[0]).y - u.y * (w[2] - w[0]).x).abs();
        let radius = u.norm() * v.norm() * (w[2] - w[0]).norm() / (2.0 * area2);
        prop_assert!(radius >= r * (1.0 - 1e-9), "radius {radius} < R {r} at {:?}", w[1]);
    }
    prop_assert!(p.points.iter().all(|&q| case.space.surface.passable_at(q)));
    prop_assert_eq!(case.space.polyline_cost(&p.points).1, 0);
    let again = case.search(&RunControl::unattended()).unwrap();
    prop_assert_eq!(again.as_ref(), Some(p), "the same inputs give the same track");
    Ok(())
}

#[test]
fn lattice_tracks_keep_their_heading_turn_no_tighter_than_r_and_touch_no_impassable_cell() {
    let config =
        ProptestConfig { cases: 40, rng_seed: RngSeed::Fixed(26), failure_persistence: None, ..Default::default() };
    let checked = std::cell::Cell::new(0);
    TestRunner::new(config)
        .run(&(100u64..10_000), |seed| {
            let case = Case::new(seed, 32);
            if let Some(p) = case.search(&RunControl::unattended()).unwrap() {
                check_track(&case, &p)?;
                checked.set(checked.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    assert!(checked.get() >= 30, "only {} of 40 tracks checked", checked.get());
}

/// On the first seed whose search takes more than two polls' worth of expansions,
/// a set flag stops it.
#[test]
fn a_set_cancel_flag_returns_canceled() {
    let long = |seed: &u64| {
        let done = Case::new(*seed, 40).search(&RunControl::unattended()).unwrap();
        done.is_some_and(|p| p.expanded > 2 * CANCEL_POLL_EXPANSIONS)
    };
    let seed = (0..20).find(long).expect("a search of more than 512 expansions");
    let flag = AtomicBool::new(true);
    assert_eq!(Case::new(seed, 40).search(&RunControl::new(&flag, &|_| {})), Err(Canceled));
}
