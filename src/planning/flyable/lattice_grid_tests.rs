//! Where the lattice searches, against its definition: the terrain's cells while
//! the budget allows, else the first coarser grid that fits, its cells and track
//! by brute force; the reference's whole grid or widest corridor; and the track
//! flown from the primitives resampled.

use super::*;
use crate::planning::search::lattice::tests::distance_to;
use crate::planning::search::lattice::{Headings, LatticeQuery, lattice_search};
use crate::planning::space::surface::{Surface, SurfaceParams};
use crate::planning::space::threat::ThreatField;

/// A space of `cols` x `rows` cells of 30 m over gentle hills, no threats.
fn space(cols: usize, rows: usize) -> PlanningSpace {
    space_of(cols, rows, 30.0)
}

/// [`space`] with cells of `cell` metres, from an origin off the round numbers.
fn space_of(cols: usize, rows: usize, cell: f64) -> PlanningSpace {
    let heights = (0..cols * rows).map(|k| 50.0 + 20.0 * ((k % cols) as f64 * 0.05).sin() + (k / cols) as f64 * 0.1);
    let grid = Grid::new(cols, rows, cell, cell, Point2::new(1000.3, 2000.7), heights.collect()).unwrap();
    let params = SurfaceParams { clearance: 30.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
    PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&[], cell), 0.3)
}

/// The budget the planner uses is the one the docs give, and a grid chosen carries
/// the expansions of its budget.
#[test]
fn the_default_budget_is_the_documented_one_and_the_grid_carries_its_expansions() {
    let documented = LatticeBudget { cells: 1_048_576, work: 33_554_432.0, expansions: 1_048_576 };
    assert_eq!(LatticeBudget::DEFAULT, documented);
    let s = space(40, 30);
    let cells = track(&s.surface.fused, (2, 2), (35, 25));
    let limit = LatticeBudget { expansions: 1234, ..LatticeBudget::DEFAULT };
    let area = choose(&s, &cells, 300.0, LatticeReach::AroundTrack, limit).unwrap();
    assert_eq!(area.grid.expansion_budget(), 1234);
}

/// A grid track of diagonal then straight moves from (`c0`, `r0`) to (`c1`, `r1`).
fn track(g: &Grid, (mut c, mut r): (usize, usize), (c1, r1): (usize, usize)) -> Vec<usize> {
    let mut cells = vec![g.index(c, r)];
    while (c, r) != (c1, r1) {
        c = if c < c1 {
            c + 1
        } else if c > c1 {
            c - 1
        } else {
            c
        };
        r = if r < r1 {
            r + 1
        } else if r > r1 {
            r - 1
        } else {
            r
        };
        cells.push(g.index(c, r));
    }
    cells
}

fn choose<'s>(
    space: &'s PlanningSpace,
    cells: &[usize],
    r: f64,
    reach: LatticeReach,
    limit: LatticeBudget,
) -> Option<LatticeArea<'s>> {
    LatticeGrid::choose(space, cells, r, reach, limit, &RunControl::unattended()).unwrap()
}

/// `R` = 2,700 m (90 cells): within the default budget the terrain's own cells and
/// the grid track as it is; with a budget the first corridor misses by one, the
/// grid of 2-cell blocks (the odd last column and row left out), the track's blocks
/// by brute force, the corridor around them within the budget; with a budget not
/// even that fits, none (3 would leave `R` under 32 cells).
#[test]
fn the_lattice_takes_a_coarser_grid_only_where_the_budget_needs_it() {
    let s = space(201, 151);
    let g = &s.surface.fused;
    let cells = track(g, (5, 5), (200, 150));
    let r = 2700.0;
    let own = choose(&s, &cells, r, LatticeReach::AroundTrack, LatticeBudget::DEFAULT).unwrap();
    assert_eq!((own.grid.factor(), own.track.as_slice()), (1, cells.as_slice()));
    assert!(own.grid.pooled.is_none());
    assert_eq!(own.corridor, Corridor::around(g, &cells, 94));
    let work = own.corridor.cells() as f64 * 90.0;
    let exact = choose(&s, &cells, r, LatticeReach::AroundTrack, LatticeBudget { work, ..LatticeBudget::DEFAULT });
    assert_eq!(exact.unwrap().grid.factor(), 1, "a corridor of exactly the budget fits");
    let limit = LatticeBudget { work: work - 90.0, ..LatticeBudget::DEFAULT };
    let coarse = choose(&s, &cells, r, LatticeReach::AroundTrack, limit).unwrap();
    assert_eq!(coarse.grid.factor(), 2);
    let cg = &coarse.grid.space().surface.fused;
    assert_eq!((cg.cols(), cg.rows(), cg.dx(), cg.origin()), (100, 75, 60.0, g.origin()));
    let mut blocks: Vec<usize> = Vec::new();
    for &k in &cells {
        let (c, r) = g.col_row(k);
        let b = cg.index((c / 2).min(99), (r / 2).min(74));
        if blocks.last() != Some(&b) {
            blocks.push(b);
        }
    }
    assert_eq!(coarse.track, blocks);
    assert_eq!(coarse.grid.cell_budget(), (limit.work / 45.0) as usize);
    assert!(coarse.corridor.cells() <= coarse.grid.cell_budget());
    assert_eq!(coarse.corridor, Corridor::around(cg, &blocks, 49));
    let tiny = LatticeBudget { work: 1000.0, ..LatticeBudget::DEFAULT };
    assert!(choose(&s, &cells, r, LatticeReach::AroundTrack, tiny).is_none());
    let few = LatticeBudget { cells: 100, ..LatticeBudget::DEFAULT };
    assert!(choose(&s, &cells, r, LatticeReach::AroundTrack, few).is_none(), "the cell budget binds too");
}

/// The reference: the whole grid when it fits; else the widest corridor that does
/// (one more margin cell would not); a short turn never coarsens.
#[test]
fn the_reference_is_the_whole_grid_or_the_widest_corridor_within_the_budget() {
    let s = space(120, 90);
    let g = &s.surface.fused;
    let cells = track(g, (3, 3), (110, 60));
    let whole = choose(&s, &cells, 600.0, LatticeReach::Reference, LatticeBudget::DEFAULT).unwrap();
    assert!(whole.corridor.is_whole() && whole.grid.factor() == 1);
    let just = LatticeBudget { cells: 120 * 90, ..LatticeBudget::DEFAULT };
    assert!(choose(&s, &cells, 600.0, LatticeReach::Reference, just).unwrap().corridor.is_whole());
    let limit = LatticeBudget { cells: 120 * 90 - 1, ..LatticeBudget::DEFAULT };
    let widest = choose(&s, &cells, 600.0, LatticeReach::Reference, limit).unwrap();
    let m = widest.corridor.margin();
    assert!(widest.corridor.cells() <= limit.cells && m >= initial_margin(20.0));
    assert!(Corridor::around(g, &cells, m + 1).cells() > limit.cells, "margin {m} is not the widest");
    // A first margin (164 cells) over half the grid's side (300): the bisection
    // still finds the widest.
    let big = space(300, 300);
    let corner = track(&big.surface.fused, (5, 5), (20, 20));
    let half = LatticeBudget { cells: 50_000, ..LatticeBudget::DEFAULT };
    let wide = choose(&big, &corner, 4800.0, LatticeReach::Reference, half).unwrap();
    let m = wide.corridor.margin();
    assert!(m > 164 && wide.corridor.cells() <= half.cells && wide.grid.factor() == 1, "margin {m}");
    assert!(Corridor::around(&big.surface.fused, &corner, m + 1).cells() > half.cells, "margin {m} is not the widest");
    let short = LatticeBudget { cells: 10, ..LatticeBudget::DEFAULT };
    assert!(choose(&s, &cells, 600.0, LatticeReach::Reference, short).is_none(), "20 cells: no coarser grid");
}

/// The track flown a lattice cell apart is the search's points bit for bit; a
/// third of a cell apart, every move still ends on its state's centre, the samples
/// are at most that apart and on the search's polyline to within its sagitta.
#[test]
fn the_flown_points_are_the_primitives_resampled() {
    let s = space_of(60, 60, 30.1);
    let g = &s.surface.fused;
    let primitives = MotionPrimitives::new(400.0, (30.1, 30.1), Headings::Sixteen).unwrap();
    let q = LatticeQuery { start: g.index(5, 5), start_heading: Some(0), goal: g.index(50, 40), arrival_heading: None };
    let path = lattice_search(&s, &primitives, &q, |_, _| true, &RunControl::unattended()).unwrap().unwrap();
    let (same, ends) = flown_points(g, &primitives, &path, 30.1);
    assert_eq!(same, path.points);
    assert_eq!(ends.len(), path.moves.len());
    let (fine, ends) = flown_points(g, &primitives, &path, 10.0);
    for (k, &e) in ends.iter().enumerate() {
        assert_eq!(fine[e], s.surface.center(path.states[k + 1].cell), "move {k}");
    }
    assert_eq!(fine[0], path.points[0]);
    for w in fine.windows(2) {
        assert!((w[1] - w[0]).norm() <= 10.0 + 1e-9);
    }
    let sagitta = 30.1 * 30.1 / (8.0 * 400.0) + 1e-9;
    assert!(fine.iter().all(|&q| distance_to(&path.points, q) <= sagitta));
}

/// A grid 3 cells tall: the blocks of 4 (and more) have no whole row, so the search
/// stops trying coarser grids there instead of running off the grid; with a budget
/// only 2-cell blocks could meet, they are taken (one row of them).
#[test]
fn a_grid_too_narrow_for_a_block_is_not_tried() {
    let s = space(400, 3);
    let g = &s.surface.fused;
    let cells = track(g, (2, 1), (390, 1));
    let r = 4000.0; // 133 cells: blocks up to 4 keep R over 32 of them
    let own = choose(&s, &cells, r, LatticeReach::AroundTrack, LatticeBudget::DEFAULT).unwrap();
    assert_eq!(own.grid.factor(), 1);
    let halves = LatticeBudget { work: 1000.0 * r / 60.0, ..LatticeBudget::DEFAULT };
    let two = choose(&s, &cells, r, LatticeReach::AroundTrack, halves).unwrap();
    let cg = &two.grid.space().surface.fused;
    assert_eq!((two.grid.factor(), cg.cols(), cg.rows()), (2, 200, 1));
    let none = LatticeBudget { work: 10.0, ..LatticeBudget::DEFAULT };
    assert!(choose(&s, &cells, r, LatticeReach::AroundTrack, none).is_none());
}
