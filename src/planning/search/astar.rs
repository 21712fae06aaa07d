//! Grid A* over the 8-neighbour lattice of a [`Surface`], generic in its edge cost
//! and heuristic: the `astar`, `optimal` and refinement searches are this function
//! with different arguments.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::space::surface::{MOVES, Surface};
use crate::planning::space::tiles::TiledCells;
use crate::terrain::grid::Point2;

/// How often (in expansions) a search polls the cancel flag. An expansion costs up
/// to eight edge costs, each O(threats) the first time, so the interval is kept
/// short: a few hundred expansions with thousands of threats still end in well
/// under a second.
pub const CANCEL_POLL_EXPANSIONS: usize = 256;

/// A found path: cell indices from start to goal, its cost, and the work done.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// Linear cell indices, start first, goal last.
    pub cells: Vec<usize>,
    /// Sum of the edge costs along `cells`.
    pub cost: f64,
    /// Nodes taken off the open list.
    pub expanded: usize,
}

/// A float with a total order, for the open list (`f64::total_cmp`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrdF64(pub f64);

impl Eq for OrdF64 {}
impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// An open-list entry: `f = g + h` and the cell. `f` is finite and non-negative
/// (edge costs and heuristics are), and for those floats the bit patterns order like
/// the values, so entries compare as integers: `(f bits, cell)`, the cell breaking
/// ties so the search is deterministic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Open {
    f_bits: u64,
    cell: u32,
}

impl Open {
    fn new(f: f64, cell: u32) -> Open {
        debug_assert!(f >= 0.0 && f.is_finite(), "f = {f}");
        // `+ 0.0` turns a -0.0 into 0.0.
        Open { f_bits: (f + 0.0).to_bits(), cell }
    }
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: smallest f first, then lowest cell index.
        other.f_bits.cmp(&self.f_bits).then_with(|| other.cell.cmp(&self.cell))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// The length of the shortest 8-neighbour lattice path between two cell centres
/// on an open grid: `min(a, b)` diagonal moves and the rest straight, with `a`, `b`
/// the column and row differences. Every grid track is at least this long, and it
/// obeys the triangle inequality, so it is an admissible and consistent A*
/// heuristic for any edge cost of at least the move's length (it is never below the
/// straight-line distance, so it prunes more).
///
/// Complexity: O(1).
pub fn lattice_distance(surface: &Surface, p: Point2, q: Point2) -> f64 {
    let (dx, dy) = (surface.fused.dx(), surface.fused.dy());
    let (a, b) = ((p.x - q.x).abs() / dx, (p.y - q.y).abs() / dy);
    let diagonal = a.min(b);
    diagonal * surface.move_length(1) + (a - diagonal) * dx + (b - diagonal) * dy
}

/// A* from `start` to `goal` over passable cells.
///
/// - `edge(from, move, to)` is the cost of a move (non-negative).
/// - `heuristic(cell)` must be admissible and consistent for the result to be optimal
///   (0 gives Dijkstra).
///
/// Returns `Ok(None)` when the goal cannot be reached, `Err(Canceled)` when the cancel
/// flag was set (polled every [`CANCEL_POLL_EXPANSIONS`] expansions).
///
/// Complexity: O(n log n) time for the `n` cells reached, and O(n) memory: the
/// search state is kept in [`TiledCells`], allocated around the cells it reaches.
pub fn astar_grid(
    surface: &Surface,
    start: usize,
    goal: usize,
    edge: impl Fn(usize, usize, usize) -> f64,
    heuristic: impl Fn(Point2) -> f64,
    ctl: &RunControl,
) -> Result<Option<GridPath>, Canceled> {
    astar_grid_avoiding(surface, start, goal, edge, heuristic, |_, _| false, ctl)
}

/// [`astar_grid`] over the passable cells that `avoid(col, row)` does not name:
/// the search never enters them (nor prices an edge into them, nor keeps state for
/// them), as if they were impassable for the moves into them. The same path as
/// pricing every move into them at infinity, without the work. `Ok(None)` at once
/// when the goal is avoided.
///
/// # Errors
/// As [`astar_grid`].
pub fn astar_grid_avoiding(
    surface: &Surface,
    start: usize,
    goal: usize,
    edge: impl Fn(usize, usize, usize) -> f64,
    heuristic: impl Fn(Point2) -> f64,
    avoid: impl Fn(usize, usize) -> bool,
    ctl: &RunControl,
) -> Result<Option<GridPath>, Canceled> {
    let g = &surface.fused;
    let (gc, gr) = g.col_row(goal);
    if !surface.is_passable(start) || !surface.is_passable(goal) || avoid(gc, gr) {
        return Ok(None);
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
        if expanded.is_multiple_of(CANCEL_POLL_EXPANSIONS) {
            ctl.checkpoint()?;
        }
        if i == goal {
            return Ok(Some(GridPath { cells: walk_back(&nodes, g.cols(), goal), cost: g_here, expanded }));
        }
        let centre = g.cell_center(c, r);
        for (d, &(dc, dr)) in MOVES.iter().enumerate() {
            let Some(j) = surface.step_from(i, c, r, d) else { continue };
            let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
            if avoid(nc, nr) {
                continue;
            }
            let there = nodes.get_mut(nc, nr);
            if there.closed {
                continue;
            }
            let candidate = g_here + edge(i, d, j);
            if candidate < there.g {
                there.g = candidate;
                there.parent = cell;
                let p = centre + Point2::new(dc as f64 * g.dx(), dr as f64 * g.dy());
                open.push(Open::new(candidate + heuristic(p), j as u32));
            }
        }
    }
    Ok(None)
}

/// A cell's search state: best cost so far, the cell it came from, whether it was
/// expanded.
#[derive(Debug, Clone, Copy)]
struct Node {
    g: f64,
    parent: u32,
    closed: bool,
}

impl Node {
    const UNREACHED: Node = Node { g: f64::INFINITY, parent: u32::MAX, closed: false };
}

fn walk_back(nodes: &TiledCells<Node>, cols: usize, goal: usize) -> Vec<usize> {
    let mut cells = vec![goal];
    let mut at = goal;
    loop {
        let parent = nodes.get(at % cols, at / cols).parent;
        if parent == u32::MAX {
            break;
        }
        at = parent as usize;
        cells.push(at);
    }
    cells.reverse();
    cells
}
