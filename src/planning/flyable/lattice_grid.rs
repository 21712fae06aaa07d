//! Where the lattice searches (docs/spec.md §8): on which grid, in which first
//! corridor, within which budget; and the track found, flown on the terrain's grid.
//!
//! A search over (cell, heading) prices about `cells x R / cell` samples: with `R`
//! many cells long both the corridor (its margin is `R`) and each arc's samples
//! grow. Its **budget** is at most [`LATTICE_MAX_CELLS`] cells and at most
//! [`LATTICE_MAX_WORK`] for its cells times `R` in cells, and its searches stop
//! after [`LATTICE_MAX_EXPANSIONS`] states (then the fillet is flown). The lattice runs on the
//! terrain's own cells when its first corridor (or, for the reference, its grid)
//! fits; else on the first of the coarser grids `k` = 2, 3, ... on which it fits,
//! as long as `R` stays at least [`LATTICE_RADIUS_CELLS`] lattice cells. A coarser
//! grid is the minimum threat surface max-pooled over `k x k` blocks, as coarse to
//! fine pools it (a lattice cell is as high as the highest cell of its block and
//! passable only when all of it is), over whole blocks only: the last columns and
//! rows that do not fill a block (fewer than `k`) are left out, so every lattice
//! cell lies on the terrain.
//!
//! The paper's missions (4 km turns on 30 m cells: `R` = 146 cells, a corridor of
//! about 180 k cells) fit on their own cells. Coarser cells lose track quality where
//! the best track threads a gap: on `examples/paper-mission.json` the search's `J`
//! rose from 64,703 (`k` = 1) to 66,234 (2), 67,936 (3) and 69,168 (4)
//! (docs/journal), so a coarser grid is taken only where the budget needs it.
//!
//! The track found is sampled again at the terrain's cell size on the primitives'
//! own legs and arcs ([`flown_points`]), then joined, profiled, measured and checked
//! on the terrain's grid, as a track searched on it is.

use crate::planning::flyable::corridor::Corridor;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::lattice::{LatticePath, MotionPrimitives, placed_samples};
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::Blocks;
use crate::terrain::grid::{Grid, Point2};

/// Most cells a lattice search may take (its corridor, or the whole grid): the
/// search keeps 256 bytes a cell it reaches, so at most 256 MiB a UAV.
pub const LATTICE_MAX_CELLS: usize = 1 << 20;
/// Most cells times searched radius in cells a lattice search may take (32 Mi):
/// the paper's whole 420 x 420-cell grid at `R` = 146 cells (26 M) fits.
pub const LATTICE_MAX_WORK: f64 = (1u64 << 25) as f64;
/// Most states the lattice searches of one track may take off their open lists,
/// over all its widenings: about 2 s on the 2-core machine of docs/performance.md.
/// The paper's missions take 5-111 thousand; the 100 M-cell benchmark's corner to
/// corner track took 12.2 million (23.7 s) before this bound.
pub const LATTICE_MAX_EXPANSIONS: usize = 1 << 20;
/// The fewest lattice cells the searched radius may span on a coarser grid: at 32
/// an arc between neighbouring headings still ends on one of about 6 x 6 cells
/// around its ideal end, so its radius is rounded up by a few per cent at most.
pub const LATTICE_RADIUS_CELLS: f64 = 32.0;

/// What a lattice search may take (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeBudget {
    /// Most cells of its corridor (or grid).
    pub cells: usize,
    /// Most cells times the searched radius in cells.
    pub work: f64,
    /// Most states expanded over all its searches.
    pub expansions: usize,
}

impl LatticeBudget {
    /// [`LATTICE_MAX_CELLS`], [`LATTICE_MAX_WORK`] and [`LATTICE_MAX_EXPANSIONS`]:
    /// what the planner uses.
    pub const DEFAULT: LatticeBudget =
        LatticeBudget { cells: LATTICE_MAX_CELLS, work: LATTICE_MAX_WORK, expansions: LATTICE_MAX_EXPANSIONS };
}

/// Where to search: around the planner's grid track, or the flyable reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatticeReach {
    /// A corridor around the grid track, widened where the track touches its side.
    AroundTrack,
    /// The whole grid, or the widest corridor within the budget.
    Reference,
}

/// The grid the lattice searches: the terrain's own, or its surface max-pooled over
/// whole blocks of `factor` x `factor` cells (see the module doc).
#[derive(Debug)]
pub struct LatticeGrid<'s> {
    own: &'s PlanningSpace,
    pooled: Option<PlanningSpace>,
    factor: usize,
    budget: usize,
    expansions: usize,
}

/// What [`LatticeGrid::choose`] found: the grid, the grid track on it and the first corridor.
#[derive(Debug)]
pub struct LatticeArea<'s> {
    /// The grid to search.
    pub grid: LatticeGrid<'s>,
    /// The planner's grid track in lattice cells (linear), repeats in a row dropped.
    pub track: Vec<usize>,
    /// The first corridor.
    pub corridor: Corridor,
}

impl<'s> LatticeGrid<'s> {
    /// Where the lattice searches for the grid track `cells` (linear cells of
    /// `space`, start first) at the searched radius `searched` (metres) within
    /// `limit`, as the module doc says; `None` when no grid fits it. O(cells) to pool,
    /// O(track x margin) per factor tried.
    ///
    /// # Errors
    /// [`Canceled`].
    pub fn choose(
        space: &'s PlanningSpace,
        cells: &[usize],
        searched: f64,
        reach: LatticeReach,
        limit: LatticeBudget,
        ctl: &RunControl,
    ) -> Result<Option<LatticeArea<'s>>, Canceled> {
        let g = &space.surface.fused;
        let fine_radius = searched / g.dx().min(g.dy());
        let coarsest = ((fine_radius / LATTICE_RADIUS_CELLS).floor() as usize).max(1);
        for factor in 1..=coarsest {
            let size = (g.cols() / factor, g.rows() / factor);
            if size.0 == 0 || size.1 == 0 {
                break;
            }
            let radius = fine_radius / factor as f64;
            let budget = limit.cells.min((limit.work / radius) as usize);
            let track = cells_at(g, cells, factor, size);
            let Some(corridor) = first_corridor(size, &track, radius, reach, budget) else { continue };
            let grid = if factor == 1 {
                LatticeGrid { own: space, pooled: None, factor, budget, expansions: limit.expansions }
            } else {
                let Ok(pooled) = space.surface.pooled_once(factor, Blocks::Whole, ctl)? else { return Ok(None) };
                let pooled = Some(PlanningSpace::new(pooled, space.threats.clone(), space.beta));
                LatticeGrid { own: space, pooled, factor, budget, expansions: limit.expansions }
            };
            let track = track.iter().map(|&(c, r)| c + r * size.0).collect();
            return Ok(Some(LatticeArea { grid, track, corridor }));
        }
        Ok(None)
    }

    /// The space to search.
    pub fn space(&self) -> &PlanningSpace {
        self.pooled.as_ref().unwrap_or(self.own)
    }

    /// Terrain cells a side of a lattice cell (1: the terrain's own grid).
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// The most cells a corridor on this grid may have.
    pub fn cell_budget(&self) -> usize {
        self.budget
    }

    /// The most states its searches may expand, all together.
    pub fn expansion_budget(&self) -> usize {
        self.expansions
    }
}

/// The cells `(col, row)` of a `size` grid of `factor`-cell blocks that hold the
/// cells `cells` of `g` (a cell past the last whole block goes to the block beside
/// it), repeats in a row dropped. O(cells).
fn cells_at(g: &Grid, cells: &[usize], factor: usize, size: (usize, usize)) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::with_capacity(cells.len());
    for &cell in cells {
        let (c, r) = g.col_row(cell);
        let at = ((c / factor).min(size.0 - 1), (r / factor).min(size.1 - 1));
        if out.last() != Some(&at) {
            out.push(at);
        }
    }
    out
}

/// The margin the corridor around the grid track starts with: the searched
/// radius in lattice cells, plus 4.
pub fn initial_margin(radius_cells: f64) -> usize {
    radius_cells.ceil() as usize + 4
}

/// The corridor the search starts in on a `size` grid, `None` when even it is over
/// `budget` cells: around the track with [`initial_margin`]; for the reference the
/// whole grid when it fits, else the widest corridor that does (by bisection).
fn first_corridor(
    size: (usize, usize),
    track: &[(usize, usize)],
    radius_cells: f64,
    reach: LatticeReach,
    budget: usize,
) -> Option<Corridor> {
    let around = |margin| Corridor::around_cells(size, track.iter().copied(), margin);
    let first = around(initial_margin(radius_cells));
    if first.cells() > budget {
        return None;
    }
    if reach == LatticeReach::AroundTrack {
        return Some(first);
    }
    if size.0 * size.1 <= budget {
        return Some(Corridor::whole_of(size));
    }
    // The widest margin within the budget, by bisection (cells grow with the margin).
    let (mut fits, mut over) = (first.margin(), size.0.max(size.1));
    while over - fits > 1 {
        let mid = fits + (over - fits) / 2;
        if around(mid).cells() <= budget { fits = mid } else { over = mid }
    }
    Some(around(fits))
}

/// The points of the lattice track `path` (searched with `primitives` on `grid`)
/// sampled at most `step` metres apart on the primitives' own legs and arcs
/// ([`Primitive::samples_every`](crate::planning::search::lattice::Primitive::samples_every)),
/// each primitive's last point its end cell's centre exactly; with the index of each
/// move's last point. With `step` the lattice's smaller cell side the points are
/// `path.points`. O(length / step).
pub fn flown_points(
    grid: &Grid,
    primitives: &MotionPrimitives,
    path: &LatticePath,
    step: f64,
) -> (Vec<Point2>, Vec<usize>) {
    let (c0, r0) = grid.col_row(path.states[0].cell);
    let mut points = vec![grid.cell_center(c0, r0)];
    let mut move_ends = Vec::with_capacity(path.moves.len());
    for (state, &m) in path.states.iter().zip(&path.moves) {
        let primitive = &primitives.all()[m];
        let samples = primitive.samples_every(step);
        points.extend(placed_samples(grid, primitive, &samples, grid.col_row(state.cell)).skip(1));
        move_ends.push(points.len() - 1);
    }
    (points, move_ends)
}

#[cfg(test)]
#[path = "lattice_grid_tests.rs"]
mod tests;
