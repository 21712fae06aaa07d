//! Tests of coarse to fine: the factor, the max-pooling, the corridor and the
//! refinement's widening, each against its definition or a brute force.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::planning::mission::{NoFlyZone, Xy};
use crate::planning::surface::SurfaceParams;
use crate::planning::threat::ThreatField;
use crate::terrain::grid::{Grid, Point2};

fn random_surface(cols: usize, rows: usize, seed: u64, zones: &[NoFlyZone]) -> Surface {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let heights =
        (0..cols * rows).map(|_| if rng.random_bool(0.02) { f64::NAN } else { rng.random_range(0.0..300.0) }).collect();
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
                assert_eq!(corridor.contains_index(r * cols + c), near);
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
                    .find_map(|d| (space.surface.step(w[0], d) == Some(w[1])).then(|| space.edge_cost(w[0], d, w[1])))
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
