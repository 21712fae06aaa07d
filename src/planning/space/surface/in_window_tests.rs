//! The surface of a window against the whole grid's build cut to the window, cell by
//! cell and bit for bit: on random terrains (no-data, steep relief that the slope
//! limit raises, smoothing from 0 to 4 cells, ceilings, circle and polygon zones),
//! random windows and halos too short to start with, and tile by tile.

use std::sync::atomic::AtomicBool;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::terrain::grid::{Point2, Xy};

/// Everything a surface is, as bits: its grid, origin, heights, values and mask.
type Parts = ((usize, usize, u64, u64, u64, u64), Vec<u64>, Vec<u64>, Vec<bool>, bool);

fn parts(s: &Surface) -> Parts {
    let g = &s.fused;
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (o, d) = (g.origin(), (g.dx().to_bits(), g.dy().to_bits()));
    (
        (g.cols(), g.rows(), d.0, d.1, o.x.to_bits(), o.y.to_bits()),
        bits(s.values()),
        bits(g.heights()),
        s.passable().to_vec(),
        s.any_impassable(),
    )
}

/// A random terrain: rolling hills with steep spikes (the slope limit raises
/// around them) and, on every other one, no-data cells and a no-data block.
fn terrain(rng: &mut ChaCha8Rng, case: usize) -> Grid {
    let (cols, rows): (usize, usize) = (rng.random_range(1..45), rng.random_range(1..45));
    let (dx, dy) = (rng.random_range(5.0..60.0), rng.random_range(5.0..60.0));
    let holes = case % 2 == 1;
    let (hole_c, hole_r) = (rng.random_range(0..cols), rng.random_range(0..rows));
    let heights = (0..cols * rows)
        .map(|i| {
            let (c, r) = (i % cols, i / cols);
            let in_hole = holes && c.abs_diff(hole_c) < 3 && r.abs_diff(hole_r) < 2;
            if in_hole || holes && rng.random_bool(0.04) {
                return f64::NAN;
            }
            let hills = 300.0 + 80.0 * (c as f64 * 0.3).sin() * (r as f64 * 0.2).cos();
            if rng.random_bool(0.03) { hills + rng.random_range(200.0..1500.0) } else { hills }
        })
        .collect::<Vec<_>>();
    // One valid cell at least.
    let mut heights = heights;
    heights[0] = 250.0;
    Grid::new(cols, rows, dx, dy, Point2::new(-1234.5, 678.25), heights).unwrap()
}

fn params(rng: &mut ChaCha8Rng) -> SurfaceParams {
    SurfaceParams {
        clearance: rng.random_range(0.0..80.0),
        max_climb: rng.random_range(3.0_f64..60.0).to_radians(),
        smoothing_cells: rng.random_range(0..5),
        max_altitude: rng.random_bool(0.3).then(|| rng.random_range(400.0..900.0)),
    }
}

/// A circle and a polygon over part of the grid, with bands on some.
fn zones(rng: &mut ChaCha8Rng, g: &Grid) -> Vec<NoFlyZone> {
    let (w, h) = (g.cols() as f64 * g.dx(), g.rows() as f64 * g.dy());
    let at = |rng: &mut ChaCha8Rng| {
        let o = g.origin();
        Xy { x: o.x + rng.random_range(0.0..w), y: o.y + rng.random_range(0.0..h) }
    };
    let circle = NoFlyZone::circle(at(rng), rng.random_range(20.0..400.0));
    let ring: Vec<Xy> = (0..5).map(|_| at(rng)).collect();
    let band = rng.random_bool(0.5).then_some(500.0);
    vec![circle, NoFlyZone { floor_m: band, ..NoFlyZone::polygon(ring, Vec::new()) }]
}

fn window(rng: &mut ChaCha8Rng, g: &Grid) -> Window {
    let (col, row) = (rng.random_range(0..g.cols()), rng.random_range(0..g.rows()));
    let (cols, rows) = (rng.random_range(1..=g.cols() - col), rng.random_range(1..=g.rows() - row));
    Window { col, row, cols, rows }
}

fn in_window(g: &Grid, p: &SurfaceParams, z: &[NoFlyZone], w: Window, halo: usize) -> Result<Surface, GridError> {
    Surface::build_in_window(g, p, z, (w, halo), &RunControl::unattended()).unwrap()
}

#[test]
fn a_windows_surface_is_the_whole_grids_cut_to_it_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(47);
    let (mut checked, mut raised, mut all_no_data) = (0, 0, 0);
    for case in 0..300 {
        let g = terrain(&mut rng, case);
        let p = params(&mut rng);
        let z = if case % 3 == 0 { zones(&mut rng, &g) } else { Vec::new() };
        let whole = Surface::build(g.clone(), &p, &z);
        let w = window(&mut rng, &g);
        let halo = rng.random_range(0..4);
        match (whole.window((w.col, w.row), (w.cols, w.rows)), in_window(&g, &p, &z, w, halo)) {
            (Ok(want), Ok(got)) => {
                assert_eq!(parts(&got), parts(&want), "case {case}: {w:?} of {} x {}, {p:?}", g.cols(), g.rows());
                checked += 1;
            }
            (Err(want), Err(got)) => {
                assert_eq!(got, want, "case {case}");
                all_no_data += 1;
            }
            (want, got) => panic!("case {case}: {:?} against {:?}", got.err(), want.err()),
        }
        // Whether the slope limit raised this window's values at all.
        let base = base_in(&g, &p, w, &RunControl::unattended()).unwrap().0;
        let w_values = whole.window((w.col, w.row), (w.cols, w.rows)).map(|s| s.values().to_vec());
        raised += usize::from(w_values.is_ok_and(|v| v != base));
    }
    println!("{checked} checked, {raised} raised, {all_no_data} all no-data");
    assert!(checked > 280 && raised > 200, "{checked} windows checked, {raised} raised, {all_no_data} all no-data");
}

/// The halo the module doc's bound asks for is needed: without it (the window's own
/// slope limit, or a halo a tenth as wide), the surface differs on many windows.
#[test]
fn a_short_halo_is_grown_and_the_test_can_tell() {
    let mut rng = ChaCha8Rng::seed_from_u64(48);
    let mut short_differs = 0;
    for case in 0..100 {
        let g = terrain(&mut rng, 2 * case);
        let p = SurfaceParams { max_climb: 20.0_f64.to_radians(), ..params(&mut rng) };
        let whole = Surface::build(g.clone(), &p, &[]);
        let w = window(&mut rng, &g);
        let want = whole.window((w.col, w.row), (w.cols, w.rows)).unwrap();
        assert_eq!(parts(&in_window(&g, &p, &[], w, 0).unwrap()), parts(&want), "case {case}");
        let ctl = RunControl::unattended();
        let (mut own, _) = base_in(&g, &p, w, &ctl).unwrap();
        limit_slope(&mut own, (w.cols, w.rows), (g.dx(), g.dy()), p.max_climb.tan(), &ctl).unwrap();
        short_differs += usize::from(own != want.values());
    }
    println!("{short_differs} of 100 differ");
    assert!(short_differs > 60, "the window's own slope limit differed on {short_differs} of 100 windows");
}

#[test]
fn tiles_built_alone_make_up_the_whole_surface() {
    let mut rng = ChaCha8Rng::seed_from_u64(49);
    let mut heights: Vec<f64> = (0..61 * 53).map(|_| rng.random_range(0.0..900.0)).collect();
    heights[200] = f64::NAN;
    let g = Grid::new(61, 53, 30.0, 25.0, Point2::new(500.0, -300.0), heights).unwrap();
    let p = SurfaceParams { clearance: 30.0, max_climb: 0.5, smoothing_cells: 2, max_altitude: Some(1000.0) };
    let z = zones(&mut rng, &g);
    let whole = Surface::build(g.clone(), &p, &z);
    let (mut values, mut passable) = (vec![f64::NAN; g.len()], vec![true; g.len()]);
    for row in (0..53).step_by(16) {
        for col in (0..61).step_by(16) {
            let w = Window { col, row, cols: 16.min(61 - col), rows: 16.min(53 - row) };
            let tile = in_window(&g, &p, &z, w, 1).unwrap();
            for (i, (&v, &ok)) in tile.values().iter().zip(tile.passable()).enumerate() {
                let at = g.index(col + i % w.cols, row + i / w.cols);
                (values[at], passable[at]) = (v, ok);
            }
        }
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&values), bits(whole.values()));
    assert_eq!(passable, whole.passable());
    assert!(passable.iter().any(|p| !p), "the zones and the ceiling block cells");
}

#[test]
fn the_halo_is_enough_when_the_lowest_value_is_a_halo_of_drops_below_the_top() {
    assert_eq!(halo_needed(-5.0, 10.0), Some(0));
    assert_eq!(halo_needed(0.0, 10.0), Some(0));
    assert_eq!(halo_needed(30.0, 10.0), Some(3));
    assert_eq!(halo_needed(30.5, 10.0), Some(4));
    assert_eq!(halo_needed(f64::INFINITY, 10.0), None, "a no-data window nothing raised");
    assert_eq!(halo_needed(30.0, 0.0), None, "no climb: every cell reaches every other");
}

#[test]
fn a_set_cancel_flag_stops_the_build() {
    let mut rng = ChaCha8Rng::seed_from_u64(50);
    let g = terrain(&mut rng, 0);
    let flag = AtomicBool::new(true);
    let ctl = RunControl::new(&flag, &|_| {});
    let p = SurfaceParams { smoothing_cells: 2, ..params(&mut rng) };
    assert!(matches!(Surface::build_in_window(&g, &p, &[], (Window::whole(&g), 0), &ctl), Err(Canceled)));
}

/// A fused grid that records how far its rows and columns were read.
struct Reads {
    grid: Grid,
    row_end: std::sync::atomic::AtomicUsize,
    col_end: std::sync::atomic::AtomicUsize,
    rows_read: std::sync::atomic::AtomicUsize,
}

impl Reads {
    fn of(grid: &Grid) -> Reads {
        Reads { grid: grid.clone(), row_end: 0.into(), col_end: 0.into(), rows_read: 0.into() }
    }
}

impl FusedRows for Reads {
    fn lattice(&self) -> &Grid {
        &self.grid
    }
    fn highest(&self) -> f64 {
        self.grid.highest()
    }
    fn fuse_row(&self, (col, row): (usize, usize), out: &mut [f64]) {
        use std::sync::atomic::Ordering::Relaxed;
        self.row_end.fetch_max(row + 1, Relaxed);
        self.col_end.fetch_max(col + out.len(), Relaxed);
        self.rows_read.fetch_add(1, Relaxed);
        self.grid.fuse_row((col, row), out);
    }
}

/// On a flat terrain with one cell two and a half drops high, the bound asks for a
/// halo of 3 cells: the build reads the rectangle from the corner to the window grown by
/// that halo and the smoothing reach, and no farther (the bound is not loose).
#[test]
fn the_build_reads_no_farther_than_the_halo_the_bound_asks_for() {
    let (cols, rows, cell, slope) = (60, 50, 30.0, 0.5_f64);
    let mut heights = vec![100.0; cols * rows];
    heights[15 * cols + 14] = 100.0 + 2.5 * slope * cell;
    let grid = Grid::new(cols, rows, cell, cell, Point2::new(0.0, 0.0), heights).unwrap();
    for k in [0, 2] {
        let p = SurfaceParams { clearance: 20.0, max_climb: slope.atan(), smoothing_cells: k, max_altitude: None };
        let reads = Reads::of(&grid);
        let w = Window { col: 10, row: 12, cols: 10, rows: 8 };
        let got = Surface::build_in_window(&reads, &p, &[], (w, 0), &RunControl::unattended()).unwrap().unwrap();
        let want = Surface::build(grid.clone(), &p, &[]).window((w.col, w.row), (w.cols, w.rows)).unwrap();
        assert_eq!(parts(&got), parts(&want), "smoothing {k}");
        let reach = 3 + k.max(1);
        let read = (reads.col_end.into_inner(), reads.row_end.into_inner());
        assert_eq!(read, (w.col + w.cols + reach, w.row + w.rows + reach), "smoothing {k}");
    }
}

/// With no climb at all, every cell's surface is raised to the highest it is
/// connected to: no halo is enough but the whole grid, and the build ends there.
#[test]
fn no_climb_builds_on_the_whole_grid_and_ends() {
    let mut rng = ChaCha8Rng::seed_from_u64(51);
    for case in 0..20 {
        let g = terrain(&mut rng, case);
        let p = SurfaceParams { max_climb: 0.0, ..params(&mut rng) };
        let w = window(&mut rng, &g);
        let want = Surface::build(g.clone(), &p, &[]).window((w.col, w.row), (w.cols, w.rows));
        let got = in_window(&g, &p, &[], w, 1);
        assert_eq!(got.map(|s| parts(&s)), want.map(|s| parts(&s)), "case {case}");
    }
}

/// A window that is the whole grid is built once, whatever halo the bound would
/// ask for: nothing lies beyond it (one read of each row, without smoothing).
#[test]
fn the_whole_grid_is_built_once() {
    let mut heights = vec![100.0; 7 * 5];
    heights[17] = 2000.0;
    let grid = Grid::new(7, 5, 30.0, 30.0, Point2::new(0.0, 0.0), heights).unwrap();
    let p = SurfaceParams { clearance: 20.0, max_climb: 0.2, smoothing_cells: 0, max_altitude: None };
    let reads = Reads::of(&grid);
    let got = Surface::build_in_window(&reads, &p, &[], (Window::whole(&grid), 0), &RunControl::unattended());
    assert_eq!(parts(&got.unwrap().unwrap()), parts(&Surface::build(grid.clone(), &p, &[])));
    assert_eq!(reads.rows_read.into_inner(), 5, "each row read once");
}

/// A window taller than the summed-area table's ring (bands of `BAND` rows and the
/// smoothing reach each side): the rows streamed before it and each band's rows
/// stay in the ring, and the means are the whole build's.
#[test]
fn a_window_taller_than_the_tables_ring_is_the_whole_grids() {
    let mut rng = ChaCha8Rng::seed_from_u64(52);
    let (cols, rows) = (5, 2 * BAND + 90);
    let heights = (0..cols * rows).map(|_| rng.random_range(0.0..400.0)).collect();
    let grid = Grid::new(cols, rows, 30.0, 30.0, Point2::new(0.0, 0.0), heights).unwrap();
    for k in 1..=4 {
        let p = SurfaceParams { clearance: 10.0, max_climb: 1.2, smoothing_cells: k, max_altitude: None };
        let w = Window { col: 1, row: 40, cols: 3, rows: 2 * BAND + 30 };
        let want = Surface::build(grid.clone(), &p, &[]).window((w.col, w.row), (w.cols, w.rows)).unwrap();
        assert_eq!(parts(&in_window(&grid, &p, &[], w, 2).unwrap()), parts(&want), "smoothing {k}");
    }
}
