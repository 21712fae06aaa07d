//! The exact grid optimum of the mission's cost between two cells.

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::astar::{EdgeCost, astar_grid_priced, lattice_distance};
use crate::planning::space::PlanningSpace;

/// A* with the full `J` per edge and `h = (1 - beta) * distance`: the exact grid
/// optimum of `J` between two cells (docs/spec.md §5, `optimal`).
///
/// # Errors
/// [`Canceled`].
pub fn optimal_search(
    space: &PlanningSpace,
    from: usize,
    to: usize,
    ctl: &RunControl,
) -> Result<Option<Vec<usize>>, Canceled> {
    let goal = space.surface.center(to);
    let k = 1.0 - space.beta;
    let heuristic = |c| k * lattice_distance(&space.surface, c, goal);
    let path = astar_grid_priced(&space.surface, (from, to), &FullJ(space), heuristic, |_, _| false, ctl)?;
    Ok(path.map(|p| p.cells))
}

/// The full `J` of a grid edge ([`PlanningSpace::edge_cost`], from the space's
/// cache of `J` where it has one) as an [`EdgeCost`].
#[derive(Debug, Clone, Copy)]
pub struct FullJ<'a>(pub &'a PlanningSpace);

impl EdgeCost for FullJ<'_> {
    #[inline]
    fn cost(&self, from: usize, at: (usize, usize), d: usize, to: usize) -> f64 {
        self.0.edge_cost_cached(from, at, d, to)
    }
    #[inline]
    fn prefetch(&self, at: (usize, usize)) {
        self.0.prefetch_edge_costs(at);
    }
}
