//! Coarse to fine, the `hybrid` planner on large terrains (issue 12; beyond the
//! method, README "Large terrains").
//!
//! 1. The surface is max-pooled over blocks of `k` x `k` cells ([`coarse_space`]):
//!    a coarse cell is as high as the highest fine cell of its block and passable
//!    only when the whole block is, so nothing the coarse plan flies over is lower
//!    or more open than what lies under it.
//! 2. The method runs there unchanged (ABC waypoints, A* legs on the full cost).
//! 3. At full resolution, the exact grid optimum of `J` is searched inside a
//!    corridor: the blocks within `margin` coarse cells of the coarse track
//!    ([`Corridor`]). When the fine track comes within a cell of the corridor's
//!    edge (so the corridor, not the cost, shaped it there), the margin grows
//!    [`GROWTH`] times and the search is repeated, at most [`WIDENINGS`] times;
//!    after that the search runs on the whole grid, which is the `optimal`
//!    planner's answer. Growing 4-fold rather than doubling reaches the same
//!    largest corridor (64 coarse cells) in 3 searches instead of 5: on the
//!    corner-to-corner missions of `benches/large_terrain.sh`, which end there,
//!    that is a third less searching (README "Large terrains"), and the track is
//!    never costlier, since each corridor it is searched in holds the one the
//!    doubling would have stopped at.
//!
//! The fine track is therefore the optimum over every grid path inside the last
//! corridor, and no path it was kept from touches the corridor; it is not proven
//! to be the global optimum (a better path may leave the corridor and come back
//! far away). The gap against `optimal` is measured by `tests/coarse_to_fine.rs`
//! on seeded random terrains and by `benches/large_terrain.sh` (README).

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::control::{Canceled, RunControl};
use super::hybrid::optimal_search;
use super::search::{astar_grid, lattice_distance};
use super::space::PlanningSpace;
use super::surface::Surface;

/// Grids up to this many cells are planned at full resolution when the mission
/// leaves `planner.coarsening` unset; larger ones are coarsened to at most this.
pub const AUTO_MAX_CELLS: usize = 8_000_000;
/// Largest coarsening factor a mission may ask for.
pub const MAX_FACTOR: usize = 32;
/// The first corridor's margin, coarse cells around the coarse track.
pub const FIRST_MARGIN: usize = 4;
/// The factor the corridor's margin grows by at each widening.
pub const GROWTH: usize = 4;
/// Times the corridor's margin grows before the search takes the whole grid: the
/// last corridor's margin is `FIRST_MARGIN * GROWTH^WIDENINGS` = 64 coarse cells.
pub const WIDENINGS: usize = 2;

/// The coarsening factor of a mission's `planner.coarsening` on a grid of `cells`:
/// the factor given, or with none the smallest `k` for which `cells / k^2` is at
/// most [`AUTO_MAX_CELLS`] (1 on grids up to that size).
pub fn factor_for(setting: Option<usize>, cells: usize) -> usize {
    setting.unwrap_or_else(|| (1..=MAX_FACTOR).find(|k| cells.div_ceil(k * k) <= AUTO_MAX_CELLS).unwrap_or(MAX_FACTOR))
}

/// What the coarse-to-fine search did, reported with the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CoarseToFine {
    /// Coarse cells are `factor` x `factor` fine cells.
    pub factor: usize,
    /// Fine cells of the last corridor searched (every cell when the whole grid was).
    pub corridor_cells: usize,
    /// The last corridor's margin in fine cells (its margin in coarse cells times
    /// `factor`) around the coarse track's blocks;
    /// `None` when the search took the whole grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_cells: Option<usize>,
    /// Times the corridor was widened.
    pub widenings: usize,
}

/// The planning space over the surface max-pooled by `factor` (step 1 of the
/// module doc), with the same threats and `beta`; `None` when the coarse grid is
/// not a valid grid (never for a valid fine grid and a factor of at least 1).
/// O(cells), polling `ctl` once per row.
///
/// # Errors
/// [`Canceled`].
pub fn coarse_space(space: &PlanningSpace, factor: usize, ctl: &RunControl) -> Result<Option<PlanningSpace>, Canceled> {
    let pooled = space.surface.max_pooled(factor, ctl)?;
    Ok(pooled.ok().map(|s| PlanningSpace::new(s, space.threats.clone(), space.beta)))
}

/// The fine cells allowed to the search: the blocks of the coarse cells within
/// `margin` coarse cells (Chebyshev) of the coarse track.
#[derive(Debug)]
pub struct Corridor {
    /// Per coarse cell, row-major.
    inside: Vec<bool>,
    /// Per fine column, its coarse column; per fine row, the index of its coarse
    /// row's first cell: [`Corridor::contains`] is two lookups, not two divisions
    /// (it runs for every edge a search prices).
    coarse_col: Vec<usize>,
    coarse_row_start: Vec<usize>,
    /// Fine columns.
    cols: usize,
    cells: usize,
}

impl Corridor {
    /// The corridor around the coarse track `coarse` (cell indices of the grid
    /// `coarse_size` = (columns, rows)) over a fine grid of `fine_size`. O(coarse
    /// cells): the track's cells dilated by two separable passes.
    pub fn around(
        coarse: &[usize],
        (coarse_cols, coarse_rows): (usize, usize),
        factor: usize,
        margin: usize,
        (cols, rows): (usize, usize),
    ) -> Corridor {
        let mut inside = vec![false; coarse_cols * coarse_rows];
        for &k in coarse {
            inside[k] = true;
        }
        dilate(&mut inside, coarse_rows, 1, coarse_cols, margin);
        dilate(&mut inside, coarse_cols, coarse_cols, 1, margin);
        let block = |i: usize, n: usize| factor.min(n - i * factor);
        let cells = (0..inside.len())
            .filter(|&k| inside[k])
            .map(|k| block(k % coarse_cols, cols) * block(k / coarse_cols, rows))
            .sum();
        let coarse_col = (0..cols).map(|c| c / factor).collect();
        let coarse_row_start = (0..rows).map(|r| r / factor * coarse_cols).collect();
        Corridor { inside, coarse_col, coarse_row_start, cols, cells }
    }

    /// Whether a fine cell is inside.
    #[inline]
    pub fn contains(&self, col: usize, row: usize) -> bool {
        self.inside[self.coarse_row_start[row] + self.coarse_col[col]]
    }

    /// Whether a fine cell, by its row-major index, is inside.
    pub fn contains_index(&self, index: usize) -> bool {
        self.contains(index % self.cols, index / self.cols)
    }

    /// Fine cells inside.
    pub fn cells(&self) -> usize {
        self.cells
    }
}

/// Marks every cell within `margin` steps of a marked one along lines: `lines`
/// lines of cells `step` apart, consecutive lines `stride` apart. Two sweeps a line,
/// each carrying the distance to the last marked cell.
fn dilate(mask: &mut [bool], lines: usize, step: usize, stride: usize, margin: usize) {
    let len = mask.len() / lines;
    let mut near = vec![usize::MAX; len];
    for line in 0..lines {
        let at = |k: usize| line * stride + k * step;
        let mut since = usize::MAX;
        for (k, d) in near.iter_mut().enumerate() {
            since = if mask[at(k)] { 0 } else { since.saturating_add(1) };
            *d = since;
        }
        since = usize::MAX;
        for k in (0..len).rev() {
            since = if mask[at(k)] { 0 } else { since.saturating_add(1) };
            mask[at(k)] = near[k].min(since) <= margin;
        }
    }
}

/// Whether a track in `corridor` comes within one cell of its edge: a cell of it
/// has a passable 8-neighbour outside the corridor.
pub fn touches_edge(surface: &Surface, corridor: &Corridor, path: &[usize]) -> bool {
    let g = &surface.fused;
    path.iter().any(|&i| {
        let (c, r) = g.col_row(i);
        (0..8).any(|d| {
            surface.step_from(i, c, r, d).is_some_and(|j| {
                let (nc, nr) = g.col_row(j);
                !corridor.contains(nc, nr)
            })
        })
    })
}

/// The exact optimum of `J` from `from` to `to` inside `corridor`: [`optimal_search`]
/// with every edge out of the corridor priced at infinity.
///
/// # Errors
/// [`Canceled`].
pub fn corridor_search(
    space: &PlanningSpace,
    (from, to): (usize, usize),
    corridor: &Corridor,
    ctl: &RunControl,
) -> Result<Option<Vec<usize>>, Canceled> {
    let g = &space.surface.fused;
    let goal = space.surface.center(to);
    let k = 1.0 - space.beta;
    let edge = |a: usize, d: usize, b: usize| {
        let (c, r) = g.col_row(b);
        if corridor.contains(c, r) { space.edge_cost(a, d, b) } else { f64::INFINITY }
    };
    let path = astar_grid(&space.surface, from, to, edge, |c| k * lattice_distance(&space.surface, c, goal), ctl)?;
    Ok(path.map(|p| p.cells))
}

/// Step 3 of the module doc: the fine track from `from` to `to` around the coarse
/// track `coarse` (cells of `coarse_space(space, factor)`), and what was done.
/// `None` when no grid path joins them at all.
///
/// The corridors' searches are speculative: each wider one is offered to another
/// rayon thread ([`rayon::join`]) while the narrower ones run, and is stopped as
/// soon as a narrower one is found clear of its edge. The answer is the narrowest
/// clear corridor's, whatever the threads did: what the searches in order would
/// give. With no idle thread, each runs after the narrower ones, and not at all
/// once one of them is clear.
///
/// # Errors
/// [`Canceled`].
pub fn refine_in_corridor(
    space: &PlanningSpace,
    (from, to): (usize, usize),
    (coarse, coarse_cols): (&[usize], usize),
    factor: usize,
    ctl: &RunControl,
) -> Result<Option<(Vec<usize>, CoarseToFine)>, Canceled> {
    let size = (space.surface.cols(), space.surface.rows());
    let refinement = Refinement {
        space,
        ends: (from, to),
        coarse,
        coarse_size: (coarse_cols, size.1.div_ceil(factor)),
        factor,
        stops: std::array::from_fn(|_| AtomicBool::new(false)),
        ctl,
    };
    let clear = refinement.first_clear(0);
    ctl.checkpoint()?;
    if let Some(found) = clear {
        return Ok(Some(found));
    }
    let whole = CoarseToFine { factor, corridor_cells: size.0 * size.1, margin_cells: None, widenings: WIDENINGS + 1 };
    Ok(optimal_search(space, from, to, ctl)?.map(|path| (path, whole)))
}

/// The corridor searches of one refinement: search `w` has the margin
/// `FIRST_MARGIN * GROWTH^w` and stops when `stops[w]` is set.
struct Refinement<'a> {
    space: &'a PlanningSpace,
    ends: (usize, usize),
    coarse: &'a [usize],
    coarse_size: (usize, usize),
    factor: usize,
    stops: [AtomicBool; WIDENINGS + 1],
    ctl: &'a RunControl<'a>,
}

impl Refinement<'_> {
    /// The narrowest clear corridor's track among searches `w..=WIDENINGS`, `None`
    /// when none is (or when stopped: then a narrower one was clear, or the plan
    /// was canceled, and the caller looks at that).
    fn first_clear(&self, w: usize) -> Option<(Vec<usize>, CoarseToFine)> {
        if w > WIDENINGS || self.stops[w].load(Ordering::Relaxed) {
            return None;
        }
        let (here, wider) = rayon::join(|| self.search(w), || self.first_clear(w + 1));
        here.or(wider)
    }

    /// Search `w`: its track when it is clear of the corridor's edge (the wider
    /// searches are then stopped).
    fn search(&self, w: usize) -> Option<(Vec<usize>, CoarseToFine)> {
        let (space, (from, to), factor) = (self.space, self.ends, self.factor);
        let size = (space.surface.cols(), space.surface.rows());
        let margin = FIRST_MARGIN * GROWTH.pow(w as u32);
        let corridor = Corridor::around(self.coarse, self.coarse_size, factor, margin, size);
        if ![from, to].into_iter().all(|end| corridor.contains_index(end)) {
            return None;
        }
        let ctl = self.ctl.stopped_also_by(&self.stops[w]);
        let path = corridor_search(space, (from, to), &corridor, &ctl).ok()??;
        if touches_edge(&space.surface, &corridor, &path) {
            return None;
        }
        // This search's own flag too: it is done, and that stops nothing.
        for stop in &self.stops[w..] {
            stop.store(true, Ordering::Relaxed);
        }
        let report = CoarseToFine {
            factor,
            corridor_cells: corridor.cells(),
            margin_cells: Some(margin * factor),
            widenings: w,
        };
        Some((path, report))
    }
}

#[cfg(test)]
mod tests;
