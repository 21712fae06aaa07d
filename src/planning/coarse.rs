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
        Corridor { inside, coarse_col, coarse_row_start, cells }
    }

    /// Whether a fine cell is inside.
    #[inline]
    pub fn contains(&self, col: usize, row: usize) -> bool {
        self.inside[self.coarse_row_start[row] + self.coarse_col[col]]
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
        if !corridor.contains(from % size.0, from / size.0) || !corridor.contains(to % size.0, to / size.0) {
            return None;
        }
        let ctl = self.ctl.stopped_also_by(&self.stops[w]);
        let path = corridor_search(space, (from, to), &corridor, &ctl).ok()??;
        if touches_edge(&space.surface, &corridor, &path) {
            return None;
        }
        for stop in &self.stops[w + 1..] {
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
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::planning::mission::{NoFlyZone, Xy};
    use crate::planning::surface::SurfaceParams;
    use crate::planning::threat::ThreatField;
    use crate::terrain::grid::{Grid, Point2};

    fn random_surface(cols: usize, rows: usize, seed: u64, zones: &[NoFlyZone]) -> Surface {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let heights = (0..cols * rows)
            .map(|_| if rng.random_bool(0.02) { f64::NAN } else { rng.random_range(0.0..300.0) })
            .collect();
        let grid = Grid::new(cols, rows, 30.0, 20.0, Point2::new(-100.0, 50.0), heights).unwrap();
        let params = SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
        Surface::build(grid, &params, zones)
    }

    #[test]
    fn the_factor_is_the_given_one_or_the_least_that_brings_the_grid_to_8_m_cells() {
        assert_eq!(factor_for(Some(3), 10), 3);
        assert_eq!(factor_for(None, AUTO_MAX_CELLS), 1);
        assert_eq!(factor_for(None, AUTO_MAX_CELLS + 1), 2);
        assert_eq!(factor_for(None, 5040 * 5040), 2);
        assert_eq!(factor_for(None, 10_080 * 10_080), 4);
        assert_eq!(factor_for(None, 4 * AUTO_MAX_CELLS), 2);
        assert_eq!(factor_for(None, 4 * AUTO_MAX_CELLS + 1), 3);
        assert_eq!(factor_for(None, usize::MAX / 2), MAX_FACTOR);
    }

    /// Against the brute force over each block: the highest height and surface
    /// value, passable only when every cell is, the lattice `factor` times coarser.
    #[test]
    fn a_coarse_cell_is_its_blocks_highest_and_passable_only_when_all_of_it_is() {
        let zone = NoFlyZone { id: None, center: Xy { x: 400.0, y: 400.0 }, radius_m: 90.0 };
        let fine = random_surface(23, 17, 5, &[zone]);
        let g = &fine.fused;
        for factor in [1, 2, 3, 5, 23, 40] {
            let coarse = fine.max_pooled(factor, &RunControl::unattended()).unwrap().unwrap();
            let cg = &coarse.fused;
            assert_eq!((cg.cols(), cg.rows()), (23usize.div_ceil(factor), 17usize.div_ceil(factor)));
            assert_eq!((cg.dx(), cg.dy(), cg.origin()), (30.0 * factor as f64, 20.0 * factor as f64, g.origin()));
            for r in 0..cg.rows() {
                for c in 0..cg.cols() {
                    let block: Vec<usize> = (r * factor..((r + 1) * factor).min(17))
                        .flat_map(|fr| (c * factor..((c + 1) * factor).min(23)).map(move |fc| fr * 23 + fc))
                        .collect();
                    let top = block.iter().map(|&i| fine.values()[i]).fold(f64::NEG_INFINITY, f64::max);
                    let z = block.iter().map(|&i| g.heights()[i]).fold(f64::NAN, f64::max);
                    let k = cg.index(c, r);
                    assert_eq!(coarse.values()[k], top, "factor {factor}, ({c}, {r})");
                    assert!(cg.heights()[k] == z || z.is_nan() && cg.heights()[k].is_nan());
                    assert_eq!(coarse.is_passable(k), block.iter().all(|&i| fine.is_passable(i)));
                }
            }
            assert_eq!(coarse.any_impassable(), coarse.passable().iter().any(|p| !p));
        }
        assert!(fine.max_pooled(0, &RunControl::unattended()).unwrap().is_err());
    }

    /// Against the brute force: a fine cell is inside when its block is within
    /// `margin` coarse cells (Chebyshev) of a cell of the track; the count is the
    /// number of such fine cells.
    #[test]
    fn the_corridor_is_every_block_within_the_margin_of_the_track() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (cols, rows, factor) = (61usize, 47usize, 4usize);
        let coarse_size = (cols.div_ceil(factor), rows.div_ceil(factor));
        for margin in [0, 1, 3, 20] {
            let track: Vec<usize> = (0..6).map(|_| rng.random_range(0..coarse_size.0 * coarse_size.1)).collect();
            let corridor = Corridor::around(&track, coarse_size, factor, margin, (cols, rows));
            let mut count = 0;
            for r in 0..rows {
                for c in 0..cols {
                    let near = track.iter().any(|&k| {
                        let (tc, tr) = (k % coarse_size.0, k / coarse_size.0);
                        (c / factor).abs_diff(tc) <= margin && (r / factor).abs_diff(tr) <= margin
                    });
                    assert_eq!(corridor.contains(c, r), near, "margin {margin}, ({c}, {r})");
                    count += usize::from(near);
                }
            }
            assert_eq!(corridor.cells(), count);
        }
    }

    #[test]
    fn a_track_touches_the_edge_when_a_passable_neighbour_is_outside() {
        let s = random_surface(12, 12, 2, &[]);
        let inside: Vec<usize> = (0..3).flat_map(|r| (0..3).map(move |c| r * 4 + c)).collect();
        // Coarse 4 x 4 blocks of 3 cells: the corridor is the south-west 9 x 9 cells.
        let corridor = Corridor::around(&inside, (4, 4), 3, 0, (12, 12));
        let passable_ring = |i: usize| {
            let (c, r) = (i % 12, i / 12);
            (0..8).any(|d| s.step_from(i, c, r, d).is_some_and(|j| j % 12 >= 9 || j / 12 >= 9))
        };
        for i in (0..144).filter(|&i| i % 12 < 9 && i / 12 < 9) {
            assert_eq!(touches_edge(&s, &corridor, &[i]), passable_ring(i), "cell {i}");
        }
    }

    /// The corridor search is the exact optimum when the corridor is the whole grid,
    /// and never better than it in a smaller one.
    #[test]
    fn the_corridor_search_is_optimal_in_the_whole_grid_and_no_better_in_part() {
        let s = random_surface(40, 30, 4, &[]);
        let space = PlanningSpace::new(s, ThreatField::new(&[], 30.0), 0.5);
        let (from, to) = (space.surface.fused.index(1, 1), space.surface.fused.index(38, 27));
        let cost = |p: &[usize]| -> f64 {
            p.windows(2)
                .map(|w| {
                    (0..8)
                        .find_map(|d| {
                            (space.surface.step(w[0], d) == Some(w[1])).then(|| space.edge_cost(w[0], d, w[1]))
                        })
                        .unwrap()
                })
                .sum()
        };
        let ctl = RunControl::unattended();
        let exact = optimal_search(&space, from, to, &ctl).unwrap().unwrap();
        let all: Vec<usize> = (0..10 * 8).collect();
        let whole = Corridor::around(&all, (10, 8), 4, 0, (40, 30));
        assert_eq!(whole.cells(), 1200);
        let found = corridor_search(&space, (from, to), &whole, &ctl).unwrap().unwrap();
        assert!((cost(&found) - cost(&exact)).abs() < 1e-9 * cost(&exact));
        // The coarse diagonal (0, 0) to (7, 7); the goal's block (9, 6) is 2 from it.
        let diagonal: Vec<usize> = (0..8).map(|k| k * 10 + k).collect();
        let part = Corridor::around(&diagonal, (10, 8), 4, 2, (40, 30));
        assert!(part.cells() < 1200);
        let p = corridor_search(&space, (from, to), &part, &ctl).unwrap().expect("a path inside");
        assert!(cost(&p) >= cost(&exact) - 1e-9);
        assert!(p.iter().all(|&i| part.contains(i % 40, i / 40)));
        assert_eq!((p[0], p[p.len() - 1]), (from, to));
        let narrow = Corridor::around(&diagonal, (10, 8), 4, 1, (40, 30));
        assert_eq!(corridor_search(&space, (from, to), &narrow, &ctl).unwrap(), None, "the goal is outside");
    }

    /// A coarse track `offset` coarse rows beside the straight line from the
    /// coarse cell (5, 50) to (95, 50), joined to both ends by vertical legs.
    fn offset_track(offset: usize) -> Vec<usize> {
        let (row, cols) = (50 + offset, 100);
        let down = (50..row).map(|r| r * cols + 5);
        let along = (5..=95).map(|c| row * cols + c);
        let up = (50..row).rev().map(|r| r * cols + 95);
        down.chain(along).chain(up).collect()
    }

    /// Against the loop's definition, on coarse tracks ever farther from the
    /// optimum: the margin is `FIRST_MARGIN` grown `GROWTH`-fold per widening, the
    /// track is the corridor search's in the last corridor and clear of its edge,
    /// the corridor one widening narrower had no such track, and past `WIDENINGS`
    /// the whole grid is searched.
    #[test]
    fn the_refinement_widens_until_the_track_is_clear_of_the_corridors_edge() {
        let (factor, size) = (2, (200, 200));
        let s = random_surface(size.0, size.1, 9, &[]);
        let space = PlanningSpace::new(s, ThreatField::new(&[], 30.0), 0.5);
        let (from, to) = (space.surface.fused.index(11, 101), space.surface.fused.index(191, 101));
        let ctl = RunControl::unattended();
        let clear_in = |margin: usize, track: &[usize]| {
            let corridor = Corridor::around(track, (100, 100), factor, margin, size);
            corridor_search(&space, (from, to), &corridor, &ctl)
                .unwrap()
                .filter(|p| !touches_edge(&space.surface, &corridor, p))
        };
        let mut seen = Vec::new();
        for offset in [0, 3, 10, 30, 45] {
            let track = offset_track(offset);
            let (path, report) = refine_in_corridor(&space, (from, to), (&track, 100), factor, &ctl).unwrap().unwrap();
            assert_eq!(report.factor, factor);
            seen.push(report.widenings);
            if let Some(margin_cells) = report.margin_cells {
                let margin = FIRST_MARGIN * GROWTH.pow(report.widenings as u32);
                assert_eq!(margin_cells, margin * factor, "offset {offset}: {report:?}");
                assert_eq!(clear_in(margin, &track).as_ref(), Some(&path), "offset {offset}");
                if report.widenings > 0 {
                    assert_eq!(clear_in(margin / GROWTH, &track), None, "offset {offset}: widened for nothing");
                }
            } else {
                assert_eq!(report.widenings, WIDENINGS + 1);
                assert_eq!(report.corridor_cells, size.0 * size.1);
                assert_eq!(clear_in(FIRST_MARGIN * GROWTH.pow(WIDENINGS as u32), &track), None, "offset {offset}");
                assert_eq!(Some(path), optimal_search(&space, from, to, &ctl).unwrap());
            }
        }
        assert!((0..=WIDENINGS).all(|w| seen.contains(&w)), "widenings seen {seen:?}");
        println!("widenings at offsets 0, 3, 10, 30, 45: {seen:?}");
    }

    /// The speculative searches give what the searches in order give, on one
    /// thread or several, and a canceled plan is canceled.
    #[test]
    fn the_refinement_is_the_same_on_one_thread_or_three_and_stops_when_canceled() {
        let (factor, size) = (2, (200, 200));
        let space = PlanningSpace::new(random_surface(size.0, size.1, 9, &[]), ThreatField::new(&[], 30.0), 0.5);
        let (from, to) = (space.surface.fused.index(11, 101), space.surface.fused.index(191, 101));
        let refine = |threads: usize, track: &[usize], ctl: &RunControl| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| refine_in_corridor(&space, (from, to), (track, 100), factor, ctl))
        };
        let ctl = RunControl::unattended();
        for offset in [0, 10, 30, 45] {
            let track = offset_track(offset);
            let one = refine(1, &track, &ctl).unwrap();
            assert!(one.is_some());
            assert_eq!(refine(3, &track, &ctl).unwrap(), one, "offset {offset}");
        }
        let flag = AtomicBool::new(true);
        let canceled = RunControl::new(&flag, &|_| {});
        assert_eq!(refine(3, &offset_track(30), &canceled), Err(Canceled));
    }
}
