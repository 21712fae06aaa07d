//! The grid A* against the one it replaced (a binary heap of every entry, state in
//! tiles: kept here as the oracle): the same cells, cost bits and expansions on
//! random grids, with both state stores, edge costs by index and the cached `J`.

use std::collections::BinaryHeap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::planning::search::grid_state::Node;
use crate::planning::search::optimal::FullJ;
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::SurfaceParams;
use crate::planning::space::threat::{Threat, ThreatField};
use crate::planning::space::tiles::TiledCells;
use crate::terrain::grid::Grid;

/// The A* before the bucket queue and the flat state, as it was.
fn reference(
    surface: &Surface,
    (start, goal): (usize, usize),
    edge: impl Fn(usize, usize, usize) -> f64,
    heuristic: impl Fn(Point2) -> f64,
    avoid: impl Fn(usize, usize) -> bool,
) -> Option<GridPath> {
    let g = &surface.fused;
    let (gc, gr) = g.col_row(goal);
    if !surface.is_passable(start) || !surface.is_passable(goal) || avoid(gc, gr) {
        return None;
    }
    let mut nodes = TiledCells::new(g.cols(), g.rows(), Node::UNREACHED);
    let mut open = BinaryHeap::new();
    let (c0, r0) = g.col_row(start);
    nodes.get_mut(c0, r0).g = 0.0;
    open.push(Open::new(heuristic(g.cell_center(c0, r0)), start as u32));
    let mut expanded = 0usize;
    while let Some(Open { cell, .. }) = open.pop() {
        let i = cell as usize;
        let (c, r) = g.col_row(i);
        let here = nodes.get_mut(c, r);
        if here.closed {
            continue;
        }
        here.closed = true;
        let g_here = here.g;
        expanded += 1;
        if i == goal {
            let (mut cells, mut at) = (vec![goal], goal);
            while nodes.get(at % g.cols(), at / g.cols()).parent != u32::MAX {
                at = nodes.get(at % g.cols(), at / g.cols()).parent as usize;
                cells.push(at);
            }
            cells.reverse();
            return Some(GridPath { cells, cost: g_here, expanded });
        }
        let centre = g.cell_center(c, r);
        for (d, &(dc, dr)) in MOVES.iter().enumerate() {
            let Some(j) = surface.step_from(i, c, r, d) else { continue };
            let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
            if avoid(nc, nr) || nodes.get(nc, nr).closed {
                continue;
            }
            let there = nodes.get_mut(nc, nr);
            let candidate = g_here + edge(i, d, j);
            if candidate < there.g {
                there.g = candidate;
                there.parent = cell;
                let p = centre + Point2::new(dc as f64 * g.dx(), dr as f64 * g.dy());
                open.push(Open::new(candidate + heuristic(p), j as u32));
            }
        }
    }
    None
}

/// A random space: heights in steps (ties in `J`), no-data cells, 0-2 threats.
fn random_space(rng: &mut ChaCha8Rng) -> PlanningSpace {
    let (cols, rows) = (rng.random_range(2..90), rng.random_range(2..70));
    let (nodata, step) = (rng.random_range(0.0..0.2), [1.0f64, 25.0, 0.0][rng.random_range(0..3)]);
    let heights = (0..cols * rows)
        .map(|_| {
            if rng.random_bool(nodata) {
                f64::NAN
            } else {
                (rng.random_range(0.0..300.0f64) / step.max(1.0)).floor() * step
            }
        })
        .collect();
    let grid = Grid::new(cols, rows, 30.0, rng.random_range(15.0..40.0), Point2::new(-100.0, 50.0), heights).unwrap();
    let params =
        SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: rng.random_range(0..2), max_altitude: None };
    let threats: Vec<Threat> = (0..rng.random_range(0..3))
        .map(|i| Threat {
            id: format!("t{i}"),
            center: Point2::new(rng.random_range(-100.0..2500.0), rng.random_range(50.0..2000.0)),
            radius: rng.random_range(50.0..900.0),
            weight: rng.random_range(0.2..3.0),
            peak: None,
        })
        .collect();
    let beta = [0.0, 0.5, 1.0, rng.random_range(0.0..1.0)][rng.random_range(0..4)];
    PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&threats, 25.0), beta)
}

#[test]
fn the_same_paths_cost_bits_and_expansions_as_the_binary_heap_search() {
    let mut rng = ChaCha8Rng::seed_from_u64(303);
    let ctl = RunControl::unattended();
    let mut found = 0;
    for case in 0..250 {
        let space = random_space(&mut rng);
        let s = &space.surface;
        let cells = s.cols() * s.rows();
        let (from, to) = (rng.random_range(0..cells), rng.random_range(0..cells));
        let goal = s.center(to);
        let k = [1.0 - space.beta, 0.0][rng.random_range(0..2)];
        let heuristic = |c| k * lattice_distance(s, c, goal);
        // Half the cases avoid a random box.
        let (bc, br, bw) =
            (rng.random_range(0..s.cols()), rng.random_range(0..s.rows()), rng.random_range(0..20) * (case % 2));
        let avoid = |c: usize, r: usize| c >= bc && c < bc + bw && r >= br && r < br + bw;
        let edge = |a, d, b| space.edge_cost(a, d, b);
        let expect = reference(s, (from, to), edge, heuristic, avoid);
        for flat in [true, false] {
            let search = Search { surface: s, edge: &ByIndex(edge), heuristic: &heuristic, avoid: &avoid, ctl: &ctl };
            assert_eq!(search.run_in((from, to), flat).unwrap(), expect, "case {case}, flat {flat}");
            let cached = Search { surface: s, edge: &FullJ(&space), heuristic: &heuristic, avoid: &avoid, ctl: &ctl };
            let got = cached.run_in((from, to), flat).unwrap();
            assert_eq!(
                got.as_ref().map(|p| (&p.cells, p.cost.to_bits(), p.expanded)),
                expect.as_ref().map(|p| (&p.cells, p.cost.to_bits(), p.expanded)),
                "case {case}"
            );
        }
        assert_eq!(astar_grid_avoiding(s, from, to, edge, heuristic, avoid, &ctl).unwrap(), expect);
        found += usize::from(expect.is_some_and(|p| p.cells.len() > 20));
    }
    assert!(found > 80, "{found} long paths");
}

#[test]
fn a_canceled_search_says_so_with_either_store() {
    let flag = std::sync::atomic::AtomicBool::new(true);
    let ctl = RunControl::new(&flag, &|_| {});
    let grid = Grid::new(200, 200, 30.0, 30.0, Point2::new(0.0, 0.0), vec![10.0; 40_000]).unwrap();
    let params = SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: 0, max_altitude: None };
    let open = Surface::build(grid, &params, &[]);
    let unit = ByIndex(|_, _, _| 1.0);
    for flat in [true, false] {
        let search = Search { surface: &open, edge: &unit, heuristic: &|_| 0.0, avoid: &|_, _| false, ctl: &ctl };
        assert_eq!(search.run_in((0, 39_999), flat), Err(Canceled), "flat {flat}");
    }
}
