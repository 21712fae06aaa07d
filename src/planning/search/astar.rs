//! Grid A* over the 8-neighbour lattice of a [`Surface`], generic in its edge cost
//! and heuristic: the `astar`, `optimal` and refinement searches are this function
//! with different arguments.

use std::cmp::Ordering;

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::grid_state::{FLAT_STATE_MAX_CELLS, FlatNodes, NodeStore, TiledNodes, walk_back};
use crate::planning::search::open_list::{Open, OpenList};
use crate::planning::space::surface::{MOVES, Surface};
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

/// The cost of a move, as a search prices it: [`astar_grid_priced`]'s form of the
/// `edge(from, move, to)` closures of [`astar_grid`], also handed the column and
/// row of `from` (which the search has: no division by the grid's width).
pub trait EdgeCost {
    /// The cost (non-negative) of move `d` from cell `from`, at `(col, row)`, to `to`.
    fn cost(&self, from: usize, at: (usize, usize), d: usize, to: usize) -> f64;
    /// A hint: the search expands the cell at `at` soon (fetch what it reads).
    #[inline]
    fn prefetch(&self, _at: (usize, usize)) {}
}

/// An `edge(from, move, to)` closure as an [`EdgeCost`].
struct ByIndex<F>(F);

impl<F: Fn(usize, usize, usize) -> f64> EdgeCost for ByIndex<F> {
    #[inline]
    fn cost(&self, from: usize, _: (usize, usize), d: usize, to: usize) -> f64 {
        (self.0)(from, d, to)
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
/// Complexity: O(n log n) time for the `n` cells reached. Memory: O(n) on large
/// grids, whose search state is kept in tiles allocated around the cells reached;
/// one flat array on grids of up to [`FLAT_STATE_MAX_CELLS`] cells.
pub fn astar_grid(
    surface: &Surface,
    start: usize,
    goal: usize,
    edge: impl Fn(usize, usize, usize) -> f64,
    heuristic: impl Fn(Point2) -> f64,
    ctl: &RunControl,
) -> Result<Option<GridPath>, Canceled> {
    astar_grid_priced(surface, (start, goal), &ByIndex(edge), heuristic, |_, _| false, ctl)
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
    astar_grid_priced(surface, (start, goal), &ByIndex(edge), heuristic, avoid, ctl)
}

/// [`astar_grid_avoiding`] with the edge costs an [`EdgeCost`].
///
/// # Errors
/// As [`astar_grid`].
pub fn astar_grid_priced(
    surface: &Surface,
    (start, goal): (usize, usize),
    edge: &impl EdgeCost,
    heuristic: impl Fn(Point2) -> f64,
    avoid: impl Fn(usize, usize) -> bool,
    ctl: &RunControl,
) -> Result<Option<GridPath>, Canceled> {
    let search = Search { surface, edge, heuristic: &heuristic, avoid: &avoid, ctl };
    search.run_in((start, goal), surface.cols() * surface.rows() <= FLAT_STATE_MAX_CELLS)
}

/// The width of the open list's buckets: a 16th of the shortest move. Any width
/// gives the same search; this one keeps a few dozen entries in the list's heap
/// for edge costs of about the move's length.
fn bucket_width(surface: &Surface) -> f64 {
    let w = surface.move_length(0).min(surface.move_length(2)) / 16.0;
    if w > 0.0 && w.is_finite() { w } else { 1.0 }
}

/// One search's fixed parts.
struct Search<'a, E, H, A> {
    surface: &'a Surface,
    edge: &'a E,
    heuristic: &'a H,
    avoid: &'a A,
    ctl: &'a RunControl<'a>,
}

impl<E: EdgeCost, H: Fn(Point2) -> f64, A: Fn(usize, usize) -> bool> Search<'_, E, H, A> {
    /// The search with its state in one flat array (`flat`) or in tiles.
    fn run_in(&self, (start, goal): (usize, usize), flat: bool) -> Result<Option<GridPath>, Canceled> {
        let (surface, g) = (self.surface, &self.surface.fused);
        let (gc, gr) = g.col_row(goal);
        if !surface.is_passable(start) || !surface.is_passable(goal) || (self.avoid)(gc, gr) {
            return Ok(None);
        }
        if flat {
            self.run(start, goal, FlatNodes::new(g.cols() * g.rows()))
        } else {
            self.run(start, goal, TiledNodes::new(g.cols(), g.rows()))
        }
    }

    fn run(&self, start: usize, goal: usize, mut nodes: impl NodeStore) -> Result<Option<GridPath>, Canceled> {
        let (surface, g) = (self.surface, &self.surface.fused);
        let mut open = OpenList::new(bucket_width(surface));
        let (c0, r0) = g.col_row(start);
        nodes.at(start, c0, r0).g = 0.0;
        open.push(Open::new((self.heuristic)(g.cell_center(c0, r0)), start as u32));
        let mut expanded = 0usize;
        let soon = |e: Open| self.edge.prefetch(g.col_row(e.cell as usize));
        while let Some(Open { cell, .. }) = open.pop_announcing(soon) {
            let i = cell as usize;
            let (c, r) = g.col_row(i);
            if let Some(next) = open.peek_cell() {
                // The next expansion's reads, fetched while this one runs.
                let next = next as usize;
                nodes.prefetch_around(next, g.cols());
            }
            let here = nodes.at(i, c, r);
            if here.closed {
                continue;
            }
            here.closed = true;
            let g_here = here.g;
            expanded += 1;
            if expanded.is_multiple_of(CANCEL_POLL_EXPANSIONS) {
                self.ctl.checkpoint()?;
            }
            if i == goal {
                return Ok(Some(GridPath { cells: walk_back(&nodes, goal), cost: g_here, expanded }));
            }
            let centre = g.cell_center(c, r);
            for (d, &(dc, dr)) in MOVES.iter().enumerate() {
                let Some(j) = surface.step_from(i, c, r, d) else { continue };
                let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
                if (self.avoid)(nc, nr) {
                    continue;
                }
                let there = nodes.at(j, nc, nr);
                if there.closed {
                    continue;
                }
                let candidate = g_here + self.edge.cost(i, (c, r), d, j);
                if candidate < there.g {
                    there.g = candidate;
                    there.parent = cell;
                    let p = centre + Point2::new(dc as f64 * g.dx(), dr as f64 * g.dy());
                    open.push(Open::new(candidate + (self.heuristic)(p), j as u32));
                }
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
#[path = "astar_tests.rs"]
mod tests;
