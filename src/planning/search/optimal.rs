//! The exact grid optimum of the mission's cost between two cells.

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::astar::{astar_grid, lattice_distance};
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
    let path = astar_grid(
        &space.surface,
        from,
        to,
        |a, d, b| space.edge_cost(a, d, b),
        |c| k * lattice_distance(&space.surface, c, goal),
        ctl,
    )?;
    Ok(path.map(|p| p.cells))
}
