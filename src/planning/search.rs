//! Grid A* over the 8-neighbour lattice of a [`Surface`], generic in its edge cost
//! and heuristic: the `astar`, `optimal` and refinement searches are this function
//! with different arguments.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::control::{Canceled, RunControl};
use super::grid::Point2;
use super::surface::{MOVES, Surface};

/// How often (in expansions) a search polls the cancel flag.
pub const CANCEL_POLL_EXPANSIONS: usize = 4096;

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

#[derive(Debug, PartialEq, Eq)]
struct Open {
    f: OrdF64,
    cell: u32,
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: smallest f first, then lowest cell index.
        other.f.cmp(&self.f).then_with(|| other.cell.cmp(&self.cell))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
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
/// Complexity: O(cells log cells) time, O(cells) memory.
pub fn astar_grid(
    surface: &Surface,
    start: usize,
    goal: usize,
    edge: impl Fn(usize, usize, usize) -> f64,
    heuristic: impl Fn(Point2) -> f64,
    ctl: &RunControl,
) -> Result<Option<GridPath>, Canceled> {
    let n = surface.cols() * surface.rows();
    if !surface.is_passable(start) || !surface.is_passable(goal) {
        return Ok(None);
    }
    let mut g = vec![f64::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    g[start] = 0.0;
    open.push(Open { f: OrdF64(heuristic(surface.center(start))), cell: start as u32 });
    let mut expanded = 0usize;
    while let Some(Open { cell, .. }) = open.pop() {
        let i = cell as usize;
        if closed[i] {
            continue;
        }
        closed[i] = true;
        expanded += 1;
        if expanded.is_multiple_of(CANCEL_POLL_EXPANSIONS) {
            ctl.checkpoint()?;
        }
        if i == goal {
            return Ok(Some(GridPath { cells: walk_back(&parent, goal), cost: g[goal], expanded }));
        }
        let (c, r) = surface.fused.col_row(i);
        let here = surface.fused.cell_center(c, r);
        let (dx, dy) = (surface.fused.dx(), surface.fused.dy());
        for (d, &(dc, dr)) in MOVES.iter().enumerate() {
            let Some(j) = surface.step_from(i, c, r, d) else { continue };
            if closed[j] {
                continue;
            }
            let candidate = g[i] + edge(i, d, j);
            if candidate < g[j] {
                g[j] = candidate;
                parent[j] = cell;
                let there = here + Point2::new(dc as f64 * dx, dr as f64 * dy);
                open.push(Open { f: OrdF64(candidate + heuristic(there)), cell: j as u32 });
            }
        }
    }
    Ok(None)
}

fn walk_back(parent: &[u32], goal: usize) -> Vec<usize> {
    let mut cells = vec![goal];
    let mut at = goal;
    while parent[at] != u32::MAX {
        at = parent[at] as usize;
        cells.push(at);
    }
    cells.reverse();
    cells
}
