//! The cells of a zone against brute force over every cell, and the band.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::planning::model::mission::Xy;
use crate::planning::space::surface::{Surface, SurfaceParams};

/// 70 x 50 cells of 30 x 20 m from (-100, 50), heights 0..300 m.
fn surface(zones: &[NoFlyZone]) -> Surface {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let heights = (0..70 * 50).map(|_| rng.random_range(0.0..300.0)).collect();
    let grid = Grid::new(70, 50, 30.0, 20.0, Point2::new(-100.0, 50.0), heights).unwrap();
    let params = SurfaceParams { clearance: 40.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
    Surface::build(grid, &params, zones)
}

fn xy(p: Point2) -> Xy {
    Xy { x: p.x, y: p.y }
}

/// A random star-shaped ring around `c` of `n` vertices, one per equal sector.
fn star(rng: &mut ChaCha8Rng, c: Point2, n: usize, r: (f64, f64)) -> Vec<Xy> {
    let sector = std::f64::consts::TAU / n as f64;
    (0..n)
        .map(|k| {
            let t = (k as f64 + rng.random_range(0.0..1.0)) * sector;
            xy(c + Point2::new(t.cos(), t.sin()) * rng.random_range(r.0..r.1))
        })
        .collect()
}

/// The cells a polygon zone blocks are exactly those whose closed squares meet the
/// polygon ([`crate::terrain::polygon::Polygon::meets_rectangle`] over every cell),
/// also where it leaves the grid.
#[test]
fn a_polygon_blocks_every_cell_it_touches_and_no_other() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let flat = surface(&[]);
    let g = &flat.fused;
    for case in 0..40 {
        let c = Point2::new(rng.random_range(-300.0..2200.0), rng.random_range(0.0..1100.0));
        let n = rng.random_range(3..20);
        let holes = if case % 2 == 0 { vec![star(&mut rng, c, 4, (20.0, 60.0))] } else { Vec::new() };
        let zone = NoFlyZone::polygon(star(&mut rng, c, n.max(8), (150.0, 400.0)), holes);
        let blocked = flat.with_no_fly(std::slice::from_ref(&zone), &RunControl::unattended()).unwrap();
        let area = zone.area_polygon().unwrap();
        for i in 0..g.len() {
            let (col, row) = g.col_row(i);
            let centre = g.cell_center(col, row);
            let half = Point2::new(g.dx() / 2.0, g.dy() / 2.0);
            let touched = area.meets_rectangle(centre - half, centre + half);
            assert_eq!(!blocked.is_passable(i), touched, "case {case}, cell ({col}, {row})");
        }
    }
}

/// A polygon equal to a circle's circumscribed 64-gon blocks every cell the circle
/// blocks (their centres lie in the 64-gon), and besides those only cells that the
/// circle's boundary passes within a cell diagonal of.
#[test]
fn a_64_gon_around_a_circle_blocks_what_the_circle_blocks() {
    let (c, r) = (Point2::new(900.0, 600.0), 260.0);
    let out = r / (std::f64::consts::PI / 64.0).cos();
    let gon: Vec<Xy> = (0..64)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 64.0;
            xy(c + Point2::new(t.cos(), t.sin()) * out)
        })
        .collect();
    let by_circle = surface(&[NoFlyZone::circle(xy(c), r)]);
    let by_gon = surface(&[NoFlyZone::polygon(gon, Vec::new())]);
    let g = &by_circle.fused;
    let diagonal = g.dx().hypot(g.dy());
    let mut extra = 0;
    for i in 0..g.len() {
        if !by_circle.is_passable(i) {
            assert!(!by_gon.is_passable(i), "cell {i}");
        } else if !by_gon.is_passable(i) {
            assert!((by_circle.center(i) - c).norm() <= r + diagonal, "cell {i}");
            extra += 1;
        }
    }
    assert!(extra > 0, "the 64-gon also blocks the cells its edge touches");
}

/// A zone holds where the surface lies in its band widened by the clearance (40 m):
/// cells whose surface is below the floor minus 40 or above the ceiling plus 40
/// stay passable.
#[test]
fn a_zone_blocks_only_where_the_surface_is_in_its_band() {
    let whole = xy(Point2::new(-100.0, 50.0));
    let ring =
        vec![whole, xy(Point2::new(2000.0, 50.0)), xy(Point2::new(2000.0, 1050.0)), xy(Point2::new(-100.0, 1050.0))];
    let (floor, ceiling) = (150.0, 250.0);
    let zone = NoFlyZone { floor_m: Some(floor), ceiling_m: Some(ceiling), ..NoFlyZone::polygon(ring, Vec::new()) };
    let circle = NoFlyZone {
        floor_m: Some(floor),
        ceiling_m: Some(ceiling),
        ..NoFlyZone::circle(xy(Point2::new(900.0, 550.0)), 5000.0)
    };
    let plain = surface(&[]);
    for banded in [surface(std::slice::from_ref(&zone)), surface(&[circle])] {
        let (mut blocked, mut passable) = (0, 0);
        for (i, &v) in plain.values().iter().enumerate() {
            let in_band = v >= floor - 40.0 && v <= ceiling + 40.0;
            assert_eq!(banded.is_passable(i), !in_band, "cell {i} at {v} m");
            if in_band { blocked += 1 } else { passable += 1 }
        }
        assert!(blocked > 100 && passable > 100, "{blocked} blocked, {passable} passable");
    }
}
