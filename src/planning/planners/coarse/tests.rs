//! Tests of coarse to fine: the factor, the max-pooling, the corridor and the
//! refinement's widening, each against its definition or a brute force.

use std::sync::atomic::AtomicBool;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::planning::model::mission::{NoFlyZone, Xy};
use crate::planning::space::surface::SurfaceParams;
use crate::planning::space::threat::ThreatField;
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
fn the_factor_is_the_given_one_or_one_up_to_8_m_cells_or_the_least_that_brings_the_grid_to_2_m() {
    assert_eq!((AUTO_MAX_CELLS, AUTO_COARSE_CELLS), (8_000_000, 2_000_000));
    assert_eq!(factor_for(Some(3), 10), 3);
    assert_eq!(factor_for(Some(1), 100 * AUTO_MAX_CELLS), 1);
    assert_eq!(factor_for(None, 10), 1);
    assert_eq!(factor_for(None, AUTO_MAX_CELLS), 1);
    // 8 M + 1 cells: 2 leaves 2,000,001, over 2 M.
    assert_eq!(factor_for(None, AUTO_MAX_CELLS + 1), 3);
    assert_eq!(factor_for(None, 9 * AUTO_COARSE_CELLS), 3);
    assert_eq!(factor_for(None, 9 * AUTO_COARSE_CELLS + 1), 4);
    assert_eq!(factor_for(None, 5040 * 5040), 4);
    assert_eq!(factor_for(None, 10_080 * 10_080), 8);
    assert_eq!(factor_for(None, usize::MAX / 2), MAX_FACTOR);
}

/// Against the brute force over each block: the highest height and surface
/// value, passable only when every cell is, the lattice `factor` times coarser;
/// with the partial blocks at the far edges (`max_pooled`) or without them
/// (`max_pooled_whole`, refused when no block is whole).
#[test]
fn a_coarse_cell_is_its_blocks_highest_and_passable_only_when_all_of_it_is() {
    let zone = NoFlyZone::circle(Xy { x: 400.0, y: 400.0 }, 90.0);
    let fine = random_surface(23, 17, 5, &[zone]);
    let ctl = RunControl::unattended();
    for factor in [1, 2, 3, 5, 23, 40] {
        let partial = fine.max_pooled(factor, &ctl).unwrap().unwrap();
        assert_eq!((partial.fused.cols(), partial.fused.rows()), (23usize.div_ceil(factor), 17usize.div_ceil(factor)));
        check_pooled(&fine, &partial, factor);
        let whole = fine.max_pooled_whole(factor, &ctl).unwrap();
        if factor > 17 {
            assert!(whole.is_err(), "factor {factor}: no whole block");
            continue;
        }
        let whole = whole.unwrap();
        assert_eq!((whole.fused.cols(), whole.fused.rows()), (23 / factor, 17 / factor));
        check_pooled(&fine, &whole, factor);
    }
    assert!(fine.max_pooled(0, &ctl).unwrap().is_err());
    assert!(fine.max_pooled_whole(0, &ctl).unwrap().is_err());
}

/// Every cell of `coarse` against the brute force over its block of `fine`.
fn check_pooled(fine: &Surface, coarse: &Surface, factor: usize) {
    let g = &fine.fused;
    let cg = &coarse.fused;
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
        widened_by_brute_force(corridor, &track, (margin, margin + 2), &mut rng);
    }
}

/// `corridor` (the blocks within `margins.0` of `track`) widened by `margins.1`
/// around a few random fine cells, against the brute force.
fn widened_by_brute_force(mut corridor: Corridor, track: &[usize], margins: (usize, usize), rng: &mut ChaCha8Rng) {
    let (cols, rows, factor) = (corridor.size.0, corridor.size.1, corridor.factor);
    let coarse_cols = corridor.coarse_size.0;
    let at: Vec<usize> = (0..3).map(|_| rng.random_range(0..cols * rows)).collect();
    let before = corridor.cells();
    let added = corridor.widen_around(&at, margins.1);
    let mut count = 0;
    for r in 0..rows {
        for c in 0..cols {
            let within = |k: usize, m: usize| {
                let (tc, tr) = (k % coarse_cols, k / coarse_cols);
                (c / factor).abs_diff(tc) <= m && (r / factor).abs_diff(tr) <= m
            };
            let near_track = track.iter().any(|&k| within(k, margins.0));
            let near_at = at.iter().any(|&i| within((i / cols / factor) * coarse_cols + i % cols / factor, margins.1));
            assert_eq!(corridor.contains(c, r), near_track || near_at, "margins {margins:?}, ({c}, {r}) around {at:?}");
            count += usize::from(near_track || near_at);
        }
    }
    assert_eq!(corridor.cells(), count, "each block is counted once");
    assert_eq!(added, count - before, "the cells added");
}

#[test]
fn a_track_is_at_the_edge_where_a_passable_neighbour_is_outside() {
    let s = random_surface(12, 12, 2, &[]);
    let inside: Vec<usize> = (0..3).flat_map(|r| (0..3).map(move |c| r * 4 + c)).collect();
    // Coarse 4 x 4 blocks of 3 cells: the corridor is the south-west 9 x 9 cells.
    let corridor = Corridor::around(&inside, (4, 4), 3, 0, (12, 12));
    let passable_ring = |i: usize| {
        let (c, r) = (i % 12, i / 12);
        (0..8).any(|d| s.step_from(i, c, r, d).is_some_and(|j| j % 12 >= 9 || j / 12 >= 9))
    };
    let inside: Vec<usize> = (0..144).filter(|&i| i % 12 < 9 && i / 12 < 9).collect();
    for &i in &inside {
        assert_eq!(cells_at_the_edge(&s, &corridor, &[i]), if passable_ring(i) { vec![i] } else { vec![] }, "cell {i}");
    }
    let ring: Vec<usize> = inside.iter().copied().filter(|&i| passable_ring(i)).collect();
    assert!(!ring.is_empty() && ring.len() < inside.len());
    assert_eq!(cells_at_the_edge(&s, &corridor, &inside), ring, "in the track's order, each once");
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

/// A search that avoids the cells outside a corridor finds what the one pricing
/// every move out of it at infinity found (path, cost and expansions: the same
/// search), with search state only for the cells inside; an avoided goal is not
/// searched for. With threats, so the edge costs are the cached ones.
#[test]
fn avoiding_the_cells_outside_is_pricing_the_moves_out_at_infinity() {
    use crate::planning::search::astar::{astar_grid, astar_grid_avoiding};
    use crate::planning::space::threat::Threat;
    let radar = Threat { id: "r".into(), center: Point2::new(700.0, 500.0), radius: 400.0, weight: 1.0, peak: None };
    let space = PlanningSpace::new(random_surface(60, 50, 8, &[]), ThreatField::new(&[radar], 20.0), 0.5);
    let g = &space.surface.fused;
    let (from, to) = (g.index(2, 3), g.index(57, 46));
    let (goal, k, ctl) = (space.surface.center(to), 1.0 - space.beta, RunControl::unattended());
    let heuristic = |c| k * lattice_distance(&space.surface, c, goal);
    let edge = |a, d, b| space.edge_cost(a, d, b);
    // The coarse blocks from the start's, (0, 0), to the goal's, (14, 11).
    let diagonal: Vec<usize> = (0..15).map(|i| i * 11 / 14 * 15 + i).collect();
    let mut found = Vec::new();
    for margin in [0, 1, 2, 15] {
        let corridor = Corridor::around(&diagonal, (15, 13), 4, margin, (60, 50));
        let priced = |a, d, b: usize| if corridor.contains_index(b) { edge(a, d, b) } else { f64::INFINITY };
        let outside = |c, r| !corridor.contains(c, r);
        let avoiding = astar_grid_avoiding(&space.surface, from, to, edge, heuristic, outside, &ctl).unwrap();
        assert_eq!(avoiding, astar_grid(&space.surface, from, to, priced, heuristic, &ctl).unwrap(), "margin {margin}");
        if let Some(p) = &avoiding {
            assert!(p.cells.iter().all(|&i| corridor.contains_index(i)));
        }
        found.push(avoiding.map(|p| p.cost));
    }
    // The corridor of margin 15 is the whole grid: the optimum, no cheaper inside.
    let whole = optimal_search(&space, from, to, &ctl).unwrap();
    assert!(whole.is_some() && found[3].is_some(), "{found:?}");
    assert!(found.windows(2).all(|w| w[0].is_none() || w[0] >= w[1]), "wider is never worse: {found:?}");
    let west = Corridor::around(&[0], (15, 13), 4, 3, (60, 50));
    let outside = |c, r| !west.contains(c, r);
    assert_eq!(astar_grid_avoiding(&space.surface, from, to, edge, heuristic, outside, &ctl), Ok(None));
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

/// The refinement by its definition, by brute force: the corridor as a set of
/// coarse cells grown by Chebyshev distance, the edge found by looking at every
/// neighbour; each corridor searched with `corridor_search`. Returns the track, the
/// widenings and the last corridor's cells (`None` for the whole grid).
fn refined_by_definition(
    space: &PlanningSpace,
    (from, to): (usize, usize),
    track: &[usize],
    (factor, most): (usize, usize),
) -> (Vec<usize>, usize, Option<usize>) {
    let (cols, rows) = (space.surface.cols(), space.surface.rows());
    let (coarse_cols, coarse_rows) = (cols.div_ceil(factor), rows.div_ceil(factor));
    let block = |i: usize| (i % cols / factor, i / cols / factor);
    let mut inside = vec![false; coarse_cols * coarse_rows];
    let grow = |inside: &mut Vec<bool>, around: &[(usize, usize)], margin: usize| {
        for (k, cell) in inside.iter_mut().enumerate() {
            let (c, r) = (k % coarse_cols, k / coarse_cols);
            *cell |= around.iter().any(|&(ac, ar)| c.abs_diff(ac) <= margin && r.abs_diff(ar) <= margin);
        }
    };
    let coarse: Vec<(usize, usize)> = track.iter().map(|&k| (k % coarse_cols, k / coarse_cols)).collect();
    grow(&mut inside, &coarse, 4);
    let ctl = RunControl::unattended();
    let mut widenings = 0;
    loop {
        let kept: Vec<usize> = (0..inside.len()).filter(|&k| inside[k]).collect();
        let corridor = Corridor::around(&kept, (coarse_cols, coarse_rows), factor, 0, (cols, rows));
        let is_in = |i: usize| inside[block(i).1 * coarse_cols + block(i).0];
        let path =
            if is_in(from) && is_in(to) { corridor_search(space, (from, to), &corridor, &ctl).unwrap() } else { None };
        let touched: Vec<(usize, usize)> = path
            .iter()
            .flatten()
            .filter(|&&i| (0..8).any(|d| space.surface.step(i, d).is_some_and(|j| !is_in(j))))
            .map(|&i| block(i))
            .collect();
        if let (Some(path), true) = (&path, touched.is_empty()) {
            let cells = (0..cols * rows).filter(|&i| is_in(i)).count();
            return (path.clone(), widenings, Some(cells));
        }
        widenings += 1;
        if widenings > most {
            break;
        }
        let before = inside.clone();
        grow(&mut inside, if path.is_none() { &coarse } else { &touched }, [4, 16, 64, 64, 64, 64, 64][widenings]);
        if inside == before {
            break;
        }
    }
    (optimal_search(space, from, to, &ctl).unwrap().unwrap(), widenings, None)
}

/// `random_surface` with a wall of impassable cells across every row below `end`
/// at column `col`.
fn walled_surface(cols: usize, rows: usize, (col, end): (usize, usize)) -> Surface {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let heights = (0..cols * rows)
        .map(|i| if i % cols == col && i / cols < end { f64::NAN } else { rng.random_range(0.0..300.0) })
        .collect();
    let grid = Grid::new(cols, rows, 30.0, 20.0, Point2::new(-100.0, 50.0), heights).unwrap();
    Surface::build(
        grid,
        &SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None },
        &[],
    )
}

/// Against the definition: on coarse tracks ever farther from the optimum (one
/// with fewer widenings allowed than it needs), one that misses the start, and
/// around walls that end within the widest margin, at its edge, and past it.
#[test]
fn the_refinement_widens_where_the_track_touched_until_it_is_clear_of_the_edge() {
    assert_eq!((0..=WIDENINGS).map(margin_after).collect::<Vec<_>>(), [4, 16, 64, 64, 64, 64, 64]);
    let factor = 2;
    let ctl = RunControl::unattended();
    let mut seen = Vec::new();
    let mut check = |space: &PlanningSpace, (from, to): (usize, usize), track: &[usize], most: usize, case: &str| {
        let coarse_cols = space.surface.cols().div_ceil(factor);
        let refined = if most == WIDENINGS {
            refine_in_corridor(space, (from, to), (track, coarse_cols), factor, &ctl)
        } else {
            refine_widening_at_most(space, (from, to), (track, coarse_cols), (factor, most), &ctl)
        };
        let (path, report) = refined.unwrap().unwrap();
        let (expected, widenings, cells) = refined_by_definition(space, (from, to), track, (factor, most));
        assert_eq!(path, expected, "{case}");
        assert_eq!(report.factor, factor);
        assert_eq!(report.widenings, widenings, "{case}");
        assert_eq!(report.corridor_cells, cells.unwrap_or(space.surface.cols() * space.surface.rows()), "{case}");
        assert_eq!(report.margin_cells, cells.map(|_| margin_after(widenings) * factor), "{case}");
        if cells.is_none() {
            assert_eq!(Some(path), optimal_search(space, from, to, &ctl).unwrap());
        }
        seen.push((case.to_string(), report.widenings, cells.is_none()));
    };
    let space = PlanningSpace::new(random_surface(200, 200, 9, &[]), ThreatField::new(&[], 30.0), 0.5);
    let (from, to) = (space.surface.fused.index(11, 101), space.surface.fused.index(191, 101));
    for offset in [0, 3, 5, 7, 10, 30, 45] {
        check(&space, (from, to), &offset_track(offset), WIDENINGS, &format!("offset {offset}"));
    }
    check(&space, (from, to), &offset_track(10), 1, "offset 10, at most one widening");
    check(&space, (from, to), &offset_track(10), 2, "offset 10, at most two widenings");
    check(&space, (from, to), &(20..=95).map(|c| 90 * 100 + c).collect::<Vec<_>>(), WIDENINGS, "misses the start");
    // The corridor stops one block short of the start, at fine column 12: a search
    // from outside could step in, but is not run while an end is outside.
    let short = (10..=95).map(|c| 50 * 100 + c).collect::<Vec<_>>();
    check(&space, (from, to), &short, WIDENINGS, "one block short of the start");
    // 100 x 400 cells; from (5, 10) to (95, 10) along coarse row 5, past a wall at
    // column 50 that ends at row `end`. The widest margin reaches row 139: the
    // track goes round the wall's end clear of the edge, at the edge (once more,
    // around that place), or finds no way (the corridor stops growing).
    for end in [100, 130, 139, 140, 150, 380] {
        let space = PlanningSpace::new(walled_surface(100, 400, (50, end)), ThreatField::new(&[], 30.0), 0.5);
        let (from, to) = (space.surface.fused.index(5, 10), space.surface.fused.index(95, 10));
        let track: Vec<usize> = (2..=47).map(|c| 5 * 50 + c).collect();
        check(&space, (from, to), &track, WIDENINGS, &format!("wall to row {end}"));
    }
    println!("widenings: {seen:?}");
    let clear: Vec<usize> = seen.iter().filter(|(_, _, whole)| !whole).map(|(_, w, _)| *w).collect();
    assert!((0..=3).all(|w| clear.contains(&w)), "clear after 0 to 3 widenings: {seen:?}");
    let whole: Vec<&str> = seen.iter().filter(|(_, _, whole)| *whole).map(|(case, _, _)| case.as_str()).collect();
    assert!(whole.contains(&"offset 10, at most one widening") && whole.contains(&"wall to row 140"), "{seen:?}");
}

/// A canceled plan is canceled.
#[test]
fn the_refinement_stops_when_canceled() {
    let (factor, size) = (2, (200, 200));
    let space = PlanningSpace::new(random_surface(size.0, size.1, 9, &[]), ThreatField::new(&[], 30.0), 0.5);
    let (from, to) = (space.surface.fused.index(11, 101), space.surface.fused.index(191, 101));
    let flag = AtomicBool::new(true);
    let canceled = RunControl::new(&flag, &|_| {});
    assert_eq!(refine_in_corridor(&space, (from, to), (&offset_track(30), 100), factor, &canceled), Err(Canceled));
}

/// The mission's coarse pooling is done before its UAVs plan: with `hybrid` and a
/// factor above 1 only, and kept with the surface for each of them.
#[test]
fn the_coarse_pooling_is_prepared_once_for_hybrid_above_factor_1() {
    use crate::planning::model::mission::{Algorithm, PlannerParams};
    use crate::planning::planners::prepare_shared;
    let ctl = RunControl::unattended();
    let prepared = |algorithm, coarsening| {
        let space = PlanningSpace::new(random_surface(23, 17, 5, &[]), ThreatField::new(&[], 30.0), 0.5);
        let params = PlannerParams { algorithm, coarsening, ..PlannerParams::default() };
        prepare_shared(&space, &params, &ctl).unwrap();
        (space.surface.pooled_bytes(), space)
    };
    let (bytes, space) = prepared(Algorithm::Hybrid, Some(3));
    assert_eq!(bytes, 8 * 6 * 17, "23 x 17 cells by 3: 8 x 6 blocks");
    let kept = space.surface.pooled_once(3, Blocks::All, &ctl).unwrap().unwrap();
    assert_eq!(space.surface.pooled_bytes(), bytes, "the plans take the one prepared");
    check_pooled(&space.surface, &kept, 3);
    for (algorithm, coarsening) in
        [(Algorithm::Hybrid, Some(1)), (Algorithm::Hybrid, None), (Algorithm::Optimal, Some(3))]
    {
        assert_eq!(prepared(algorithm, coarsening).0, 0, "{algorithm:?}, {coarsening:?}");
    }
}
