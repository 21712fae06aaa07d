//! The planners against oracles: grid A* equals Dijkstra (both cost variants),
//! `optimal` equals brute force over every simple path on tiny grids, and
//! `optimal` is never costlier than `astar` or `hybrid` under the same cost.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uav_planner::planning::mission::{Algorithm, Mission};
use uav_planner::planning::search::astar::{OrdF64, astar_grid, lattice_distance};
use uav_planner::planning::search::optimal::optimal_search;
use uav_planner::planning::surface::{Surface, SurfaceParams};
use uav_planner::planning::threat::{Threat, ThreatField};
use uav_planner::planning::{PlanOptions, PlanningSpace, RunControl, plan_mission};
use uav_planner::terrain::grid::{Grid, Point2};

fn random_grid(rng: &mut ChaCha8Rng, cols: usize, rows: usize, nodata: f64) -> Grid {
    let heights = (0..cols * rows)
        .map(|_| if rng.random_range(0.0..1.0) < nodata { f64::NAN } else { rng.random_range(0.0..300.0) })
        .collect();
    Grid::new(cols, rows, 30.0, 40.0, Point2::new(1000.0, -500.0), heights).unwrap()
}

fn random_threats(rng: &mut ChaCha8Rng, g: &Grid, n: usize) -> Vec<Threat> {
    let (lo, hi) = (g.origin(), g.far_corner());
    (0..n)
        .map(|i| Threat {
            id: format!("T{i}"),
            center: Point2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y)),
            radius: rng.random_range(30.0..(hi.x - lo.x)),
            weight: rng.random_range(0.2..3.0),
            peak: None,
        })
        .collect()
}

fn random_space(seed: u64, cols: usize, rows: usize, nodata: f64) -> PlanningSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let grid = random_grid(&mut rng, cols, rows, nodata);
    let count = rng.random_range(0..4);
    let threats = random_threats(&mut rng, &grid, count);
    let params = SurfaceParams {
        clearance: 25.0,
        max_climb: rng.random_range(20.0f64..70.0).to_radians(),
        smoothing_cells: rng.random_range(0..2),
        max_altitude: None,
    };
    let field = ThreatField::new(&threats, 30.0);
    let beta = rng.random_range(0.0..1.0);
    PlanningSpace::new(Surface::build(grid, &params, &[]), field, beta)
}

/// Plain Dijkstra over the same lattice, written independently of `astar_grid`.
fn dijkstra(
    space: &PlanningSpace,
    start: usize,
    goal: usize,
    edge: impl Fn(usize, usize, usize) -> f64,
) -> Option<f64> {
    let n = space.surface.cols() * space.surface.rows();
    let mut dist = vec![f64::INFINITY; n];
    let mut heap = BinaryHeap::new();
    dist[start] = 0.0;
    heap.push(Reverse((OrdF64(0.0), start)));
    while let Some(Reverse((OrdF64(d), i))) = heap.pop() {
        if d > dist[i] {
            continue;
        }
        if i == goal {
            return Some(d);
        }
        for m in 0..8 {
            if let Some(j) = space.surface.step(i, m) {
                let nd = d + edge(i, m, j);
                if nd < dist[j] {
                    dist[j] = nd;
                    heap.push(Reverse((OrdF64(nd), j)));
                }
            }
        }
    }
    None
}

fn passable_pair(space: &PlanningSpace, rng: &mut ChaCha8Rng) -> Option<(usize, usize)> {
    let cells: Vec<usize> = (0..space.surface.passable().len()).filter(|&i| space.surface.is_passable(i)).collect();
    if cells.len() < 2 {
        return None;
    }
    Some((cells[rng.random_range(0..cells.len())], cells[rng.random_range(0..cells.len())]))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn astar_equals_dijkstra_for_both_cost_variants() {
    let ctl = RunControl::unattended();
    let mut checked = 0;
    for seed in 0..60 {
        let space = random_space(seed, 12 + (seed as usize % 7), 9 + (seed as usize % 5), 0.15);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
        let Some((s, g)) = passable_pair(&space, &mut rng) else { continue };
        let goal = space.surface.center(g);
        let k = 1.0 - space.beta;
        // astar: fuel + height, h = the lattice distance (as the planners use)
        let base = |a, d, b| space.edge_distance_cost(a, d, b);
        let found =
            astar_grid(&space.surface, s, g, base, |c| lattice_distance(&space.surface, c, goal), &ctl).unwrap();
        let oracle = dijkstra(&space, s, g, base);
        assert_eq!(found.is_some(), oracle.is_some(), "seed {seed}: reachability");
        if let (Some(p), Some(o)) = (&found, oracle) {
            assert!(close(p.cost, o), "seed {seed}: astar {} vs dijkstra {o}", p.cost);
            let sum: f64 = p.cells.windows(2).map(|w| edge_between(&space, w[0], w[1], base)).sum();
            assert!(close(sum, p.cost), "seed {seed}: path cost {sum} vs reported {}", p.cost);
            checked += 1;
        }
        // optimal: full J, h = (1 - beta) lattice distance
        let full = |a, d, b| space.edge_cost(a, d, b);
        let found =
            astar_grid(&space.surface, s, g, full, |c| k * lattice_distance(&space.surface, c, goal), &ctl).unwrap();
        let oracle = dijkstra(&space, s, g, full);
        assert_eq!(found.is_some(), oracle.is_some());
        if let (Some(p), Some(o)) = (found, oracle) {
            assert!(close(p.cost, o), "seed {seed}: optimal {} vs dijkstra {o}", p.cost);
            let cells = optimal_search(&space, s, g, &ctl).unwrap().unwrap();
            let sum: f64 = cells.windows(2).map(|w| edge_between(&space, w[0], w[1], full)).sum();
            assert!(close(sum, o), "seed {seed}: optimal_search path {sum} vs {o}");
        }
    }
    assert!(checked > 40, "only {checked} reachable cases");
}

fn edge_between(space: &PlanningSpace, a: usize, b: usize, edge: impl Fn(usize, usize, usize) -> f64) -> f64 {
    let m = (0..8).find(|&m| space.surface.step(a, m) == Some(b)).expect("consecutive cells are neighbours");
    edge(a, m, b)
}

/// Every simple path from `at` to `goal`, scored by the polyline cost function.
fn brute_force(space: &PlanningSpace, at: usize, goal: usize, path: &mut Vec<usize>, best: &mut f64) {
    if at == goal {
        let pts: Vec<Point2> = path.iter().map(|&c| space.surface.center(c)).collect();
        *best = best.min(space.track_cost(&pts).total);
        return;
    }
    for m in 0..8 {
        if let Some(j) = space.surface.step(at, m)
            && !path.contains(&j)
        {
            path.push(j);
            brute_force(space, j, goal, path, best);
            path.pop();
        }
    }
}

#[test]
fn optimal_equals_brute_force_on_tiny_grids() {
    let ctl = RunControl::unattended();
    for seed in 0..40 {
        let (cols, rows) = if seed % 2 == 0 { (3, 3) } else { (4, 3) };
        let space = random_space(seed + 500, cols, rows, 0.1);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let Some((s, g)) = passable_pair(&space, &mut rng) else { continue };
        let mut best = f64::INFINITY;
        brute_force(&space, s, g, &mut vec![s], &mut best);
        let found = optimal_search(&space, s, g, &ctl).unwrap();
        match found {
            None => assert!(best.is_infinite(), "seed {seed}: brute force found a path, optimal did not"),
            Some(cells) => {
                let pts: Vec<Point2> = cells.iter().map(|&c| space.surface.center(c)).collect();
                let cost = space.track_cost(&pts).total;
                assert!(close(cost, best), "seed {seed}: optimal {cost} vs brute force {best}");
            }
        }
    }
}

#[test]
fn optimal_is_never_costlier_than_astar_or_hybrid() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for case in 0..6 {
        let grid = random_grid(&mut rng, 40, 32, 0.0);
        let c = |col: usize, row: usize| grid.cell_center(col, row);
        let (start, target) = (c(2, 3), c(37, 28));
        let mut m: Mission = serde_json::from_value(serde_json::json!({
            "target": {"x": target.x, "y": target.y},
            "uavs": [{"id": "a", "start": {"x": start.x, "y": start.y}}],
            "threats": [
                {"center": {"x": c(20, 16).x, "y": c(20, 16).y}, "radius_m": 400.0, "weight": 2.0},
                {"center": {"x": c(10, 25).x, "y": c(10, 25).y}, "radius_m": 300.0}
            ],
            "planner": {"population": 20, "iterations": 20, "runs": 3, "seed": case},
            "cost": {"threat_weight": 0.3 + 0.1 * case as f64}
        }))
        .unwrap();
        let mut total = |a: Algorithm| {
            m.planner.algorithm = a;
            let r = plan_mission(&grid, &m, &PlanOptions::default(), &RunControl::unattended()).unwrap();
            r.tracks[0].cost.total
        };
        let (opt, astar, hybrid) = (total(Algorithm::Optimal), total(Algorithm::Astar), total(Algorithm::Hybrid));
        assert!(opt <= astar * (1.0 + 1e-9), "case {case}: optimal {opt} > astar {astar}");
        assert!(opt <= hybrid * (1.0 + 1e-9), "case {case}: optimal {opt} > hybrid {hybrid}");
    }
}
