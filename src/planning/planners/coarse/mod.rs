//! Coarse to fine, the `hybrid` planner on large terrains (beyond the
//! method, docs/large-terrains.md).
//!
//! 1. The surface is max-pooled over blocks of `k` x `k` cells ([`coarse_space`]):
//!    a coarse cell is as high as the highest fine cell of its block and passable
//!    only when the whole block is, so nothing the coarse plan flies over is lower
//!    or more open than what lies under it.
//! 2. The method runs there unchanged (ABC waypoints, A* legs on the full cost).
//! 3. At full resolution, the exact grid optimum of `J` is searched inside a
//!    corridor: at first the blocks within [`FIRST_MARGIN`] coarse cells of the
//!    coarse track ([`Corridor`]). Where the fine track comes within a cell of the
//!    corridor's edge (so the corridor, not the cost, shaped it there), the
//!    corridor gains the blocks within a wider margin of those places only, and
//!    the search is repeated: the margin grows [`GROWTH`] times a widening up to
//!    [`MAX_MARGIN`], and stays there. When a corridor holds no track at all, it
//!    gains the wider margin along the whole coarse track instead. After
//!    [`WIDENINGS`] widenings, or when a widening would add nothing, the search
//!    runs on the whole grid, which is the `optimal` planner's answer.
//!
//! Widening only where the track touched keeps the corridor narrow where the
//! coarse track was already right: on the corner-to-corner mission of
//! `benches/large_terrain.sh` at 100 M cells and `k` = 4, the last corridor is
//! 2.4 M cells, where widening the whole corridor to the same margin gave 8.7 M,
//! for the same cost within 0.001 % (docs/large-terrains.md).
//!
//! The fine track is therefore the optimum over every grid path inside the last
//! corridor, and no path it was kept from touches the corridor; it is not proven
//! to be the global optimum (a better path may leave the corridor and come back
//! far away). The gap against `optimal` is measured by `tests/coarse_to_fine.rs`
//! on seeded random terrains and by `benches/large_terrain.sh` (docs/performance.md).

use crate::planning::model::bounds::MAX_COARSENING as MAX_FACTOR;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::astar::{astar_grid_priced, lattice_distance};
use crate::planning::search::optimal::{FullJ, optimal_search};
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::{Blocks, Surface};

pub use crate::planning::model::report::CoarseToFine;

/// Grids up to this many cells are planned at full resolution when the mission
/// leaves `planner.coarsening` unset; larger ones are coarsened to at most
/// [`AUTO_COARSE_CELLS`].
pub const AUTO_MAX_CELLS: usize = 8_000_000;
/// The most cells of a coarse grid when the mission leaves `planner.coarsening`
/// unset: 2 M, a quarter of what is planned at full resolution. The method on
/// the coarse grid only has to find the corridor; the exact search in it finds the
/// track. On the 100 M-cell benchmark (docs/large-terrains.md), `k` = 8 took 2.8
/// to 3.6 s in the planners where `k` = 4 (at most 8 M coarse cells) took 5.5 to
/// 6.8 s, for a track of the same cost; `k` = 12 and 16 were slower again, their
/// corridors (whose margins are coarse cells) being wider.
pub const AUTO_COARSE_CELLS: usize = 2_000_000;
/// The first corridor's margin, coarse cells around the coarse track.
pub const FIRST_MARGIN: usize = 4;
/// The factor the margin of a widening grows by, up to [`MAX_MARGIN`].
pub const GROWTH: usize = 4;
/// The widest margin a widening adds, coarse cells around the places the track
/// touched: `FIRST_MARGIN * GROWTH^2`.
pub const MAX_MARGIN: usize = FIRST_MARGIN * GROWTH * GROWTH;
/// Widenings before the search takes the whole grid.
pub const WIDENINGS: usize = 6;

/// The margin of the corridor after `widenings` widenings: the first one grown
/// `GROWTH`-fold per widening, up to [`MAX_MARGIN`].
pub fn margin_after(widenings: usize) -> usize {
    (0..widenings).fold(FIRST_MARGIN, |m, _| (m * GROWTH).min(MAX_MARGIN))
}

/// The coarsening factor of a mission's `planner.coarsening` on a grid of `cells`:
/// the factor given; with none, 1 on grids up to [`AUTO_MAX_CELLS`] and above that
/// the smallest `k` for which `cells / k^2` is at most [`AUTO_COARSE_CELLS`].
pub fn factor_for(setting: Option<usize>, cells: usize) -> usize {
    setting.unwrap_or_else(|| {
        if cells <= AUTO_MAX_CELLS {
            return 1;
        }
        (2..=MAX_FACTOR).find(|k| cells.div_ceil(k * k) <= AUTO_COARSE_CELLS).unwrap_or(MAX_FACTOR)
    })
}

/// The planning space over the surface max-pooled by `factor` (step 1 of the
/// module doc), with the same threats and `beta`; `None` when the coarse grid is
/// not a valid grid (never for a valid fine grid and a factor of at least 1).
/// O(cells), polling `ctl` once per row.
///
/// # Errors
/// [`Canceled`].
pub fn coarse_space(space: &PlanningSpace, factor: usize, ctl: &RunControl) -> Result<Option<PlanningSpace>, Canceled> {
    let pooled = space.surface.pooled_once(factor, Blocks::All, ctl)?;
    Ok(pooled.ok().map(|s| PlanningSpace::new(s, space.threats.clone(), space.beta)))
}

/// The fine cells allowed to the search: blocks of coarse cells, at first those
/// within a margin of the coarse track ([`Corridor::around`]), then also those
/// within a wider margin of where a search touched the edge ([`Corridor::widen_around`]).
#[derive(Debug)]
pub struct Corridor {
    /// Per coarse cell, row-major.
    inside: Vec<bool>,
    /// Per fine column, its coarse column; per fine row, the index of its coarse
    /// row's first cell: [`Corridor::contains`] is two lookups, not two divisions
    /// (it runs for every edge a search prices).
    coarse_col: Vec<usize>,
    coarse_row_start: Vec<usize>,
    /// Coarse columns and rows.
    coarse_size: (usize, usize),
    factor: usize,
    /// Fine columns and rows.
    size: (usize, usize),
    cells: usize,
}

impl Corridor {
    /// The corridor around the coarse track `coarse` (cell indices of the grid
    /// `coarse_size` = (columns, rows)) over a fine grid of `size`: the blocks
    /// within `margin` coarse cells (Chebyshev) of a cell of the track.
    /// O(coarse cells): the track's cells dilated by two separable passes.
    pub fn around(
        coarse: &[usize],
        coarse_size: (usize, usize),
        factor: usize,
        margin: usize,
        size: (usize, usize),
    ) -> Corridor {
        let (cols, rows) = size;
        let mut corridor = Corridor {
            inside: vec![false; coarse_size.0 * coarse_size.1],
            coarse_col: (0..cols).map(|c| c / factor).collect(),
            coarse_row_start: (0..rows).map(|r| r / factor * coarse_size.0).collect(),
            coarse_size,
            factor,
            size,
            cells: 0,
        };
        corridor.add_within(coarse.iter().copied(), margin);
        corridor
    }

    /// Adds the blocks within `margin` coarse cells (Chebyshev) of the blocks of
    /// the fine cells `at`. O(coarse cells).
    /// Returns the fine cells added.
    pub fn widen_around(&mut self, at: &[usize], margin: usize) -> usize {
        let blocks: Vec<usize> = at.iter().map(|&i| self.block_of(i)).collect();
        self.add_within(blocks.into_iter(), margin)
    }

    /// Adds the coarse cells within `margin` of the coarse cells `marked`, and
    /// returns the fine cells added.
    fn add_within(&mut self, marked: impl Iterator<Item = usize>, margin: usize) -> usize {
        let (coarse_cols, coarse_rows) = self.coarse_size;
        let mut near = vec![false; self.inside.len()];
        for k in marked {
            near[k] = true;
        }
        dilate(&mut near, coarse_rows, 1, coarse_cols, margin);
        dilate(&mut near, coarse_cols, coarse_cols, 1, margin);
        let (factor, (cols, rows)) = (self.factor, self.size);
        let block = |i: usize, n: usize| factor.min(n - i * factor);
        let before = self.cells;
        for (k, (inside, near)) in self.inside.iter_mut().zip(near).enumerate() {
            if near && !*inside {
                *inside = true;
                self.cells += block(k % coarse_cols, cols) * block(k / coarse_cols, rows);
            }
        }
        self.cells - before
    }

    /// The coarse cell of the fine cell at (`col`, `row`).
    #[inline]
    fn block_at(&self, col: usize, row: usize) -> usize {
        self.coarse_row_start[row] + self.coarse_col[col]
    }

    /// The coarse cell of a fine cell, by its row-major index.
    fn block_of(&self, index: usize) -> usize {
        let cols = self.size.0;
        self.block_at(index % cols, index / cols)
    }

    /// Whether a fine cell is inside.
    #[inline]
    pub fn contains(&self, col: usize, row: usize) -> bool {
        self.inside[self.block_at(col, row)]
    }

    /// Whether a fine cell, by its row-major index, is inside.
    pub fn contains_index(&self, index: usize) -> bool {
        self.inside[self.block_of(index)]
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

/// The cells of a track in `corridor` within one cell of its edge: those with a
/// passable 8-neighbour outside the corridor.
pub fn cells_at_the_edge(surface: &Surface, corridor: &Corridor, path: &[usize]) -> Vec<usize> {
    let g = &surface.fused;
    let at_the_edge = |i: usize| {
        let (c, r) = g.col_row(i);
        (0..8).any(|d| {
            surface.step_from(i, c, r, d).is_some_and(|j| {
                let (nc, nr) = g.col_row(j);
                !corridor.contains(nc, nr)
            })
        })
    };
    path.iter().copied().filter(|&i| at_the_edge(i)).collect()
}

/// The exact optimum of `J` from `from` to `to` inside `corridor`: [`optimal_search`]
/// that never enters a cell outside the corridor.
///
/// # Errors
/// [`Canceled`].
pub fn corridor_search(
    space: &PlanningSpace,
    (from, to): (usize, usize),
    corridor: &Corridor,
    ctl: &RunControl,
) -> Result<Option<Vec<usize>>, Canceled> {
    let goal = space.surface.center(to);
    let k = 1.0 - space.beta;
    let heuristic = |c| k * lattice_distance(&space.surface, c, goal);
    let outside = |c, r| !corridor.contains(c, r);
    let path = astar_grid_priced(&space.surface, (from, to), &FullJ(space), heuristic, outside, ctl)?;
    Ok(path.map(|p| p.cells))
}

/// Step 3 of the module doc: the fine track from `from` to `to` around the coarse
/// track `coarse` (cells of `coarse_space(space, factor)`), and what was done.
/// `None` when no grid path joins them at all.
///
/// The searches run one after the other, each in the corridor the last one left:
/// a widening adds the blocks within the next margin of the blocks where the track
/// touched the edge, or, when the corridor held no track from `from` to `to`, of
/// the whole coarse track.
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
    refine_widening_at_most(space, (from, to), (coarse, coarse_cols), (factor, WIDENINGS), ctl)
}

/// [`refine_in_corridor`] with at most `most` widenings before the whole grid.
fn refine_widening_at_most(
    space: &PlanningSpace,
    (from, to): (usize, usize),
    (coarse, coarse_cols): (&[usize], usize),
    (factor, most): (usize, usize),
    ctl: &RunControl,
) -> Result<Option<(Vec<usize>, CoarseToFine)>, Canceled> {
    let size = (space.surface.cols(), space.surface.rows());
    let coarse_size = (coarse_cols, size.1.div_ceil(factor));
    let mut corridor = Corridor::around(coarse, coarse_size, factor, FIRST_MARGIN, size);
    let mut widenings = 0;
    loop {
        let ends_inside = corridor.contains_index(from) && corridor.contains_index(to);
        let path = if ends_inside { corridor_search(space, (from, to), &corridor, ctl)? } else { None };
        let at_the_edge = path.as_ref().map(|p| cells_at_the_edge(&space.surface, &corridor, p));
        if let (Some(path), Some(true)) = (path, at_the_edge.as_ref().map(Vec::is_empty)) {
            let margin_cells = Some(margin_after(widenings) * factor);
            return Ok(Some((
                path,
                CoarseToFine { factor, corridor_cells: corridor.cells(), margin_cells, widenings },
            )));
        }
        widenings += 1;
        if widenings > most {
            break;
        }
        let wider = margin_after(widenings);
        let added = match at_the_edge {
            Some(cells) => corridor.widen_around(&cells, wider),
            None => corridor.add_within(coarse.iter().copied(), wider),
        };
        // Only a corridor without a track can stop growing (a track at the edge
        // has a passable neighbour outside): the next search would be this one.
        if added == 0 {
            break;
        }
    }
    let whole = CoarseToFine { factor, corridor_cells: size.0 * size.1, margin_cells: None, widenings };
    Ok(optimal_search(space, from, to, ctl)?.map(|path| (path, whole)))
}

#[cfg(test)]
mod tests;
