//! The cells a no-fly zone makes impassable (docs/model.md, "No-fly zones"): a
//! circle the cells whose centres it covers; a polygon every cell whose closed
//! square it touches, found exactly as the cells whose centres lie inside (a scan
//! line per row) and the cells its edges pass through (a strip per column); either
//! only where the surface lies in the zone's band widened by the clearance.

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::NoFlyZone;
use crate::terrain::grid::window::Window;
use crate::terrain::grid::{Grid, Point2};

/// Calls `block` with the index of every cell of `zone` (see the module doc) whose
/// surface height in `values` lies in the zone's band widened by `margin` on both
/// sides (a cell may come twice). Polls `ctl` once per row.
pub(super) fn mark_zone(
    g: &Grid,
    (values, margin): (&[f64], f64),
    zone: &NoFlyZone,
    ctl: &RunControl,
    block: impl FnMut(usize),
) -> Result<(), Canceled> {
    mark_zone_in(g, Window::whole(g), (values, margin), zone, ctl, block)
}

/// [`mark_zone`] over the cells of `window` of `g` alone: `values` and the indices
/// given to `block` are the window's (row-major in it). The zone's cells are found
/// on `g`'s lattice, so a window's are the whole grid's there, bit for bit.
pub(super) fn mark_zone_in(
    g: &Grid,
    window: Window,
    (values, margin): (&[f64], f64),
    zone: &NoFlyZone,
    ctl: &RunControl,
    mut block: impl FnMut(usize),
) -> Result<(), Canceled> {
    let (floor, ceiling) = zone.band();
    let whole = window.is_whole(g);
    let mut in_band = |i: usize| {
        let at = if whole { Some(i) } else { window.index_of(g.col_row(i)) };
        if let Some(j) = at
            && values[j] >= floor - margin
            && values[j] <= ceiling + margin
        {
            block(j);
        }
    };
    match (&zone.center, zone.radius_m) {
        (Some(c), Some(r)) => circle_cells(g, (c.point(), r), ctl, &mut in_band),
        _ => match &zone.area_polygon() {
            Some(polygon) => polygon_cells(g, polygon.rings(), ctl, &mut in_band),
            None => Ok(()),
        },
    }
}

/// The cells whose centres lie in the closed disc.
fn circle_cells(
    g: &Grid,
    (c, r): (Point2, f64),
    ctl: &RunControl,
    block: &mut impl FnMut(usize),
) -> Result<(), Canceled> {
    let (c0, r0) = g.cell_of(c - Point2::new(r, r));
    let (c1, r1) = g.cell_of(c + Point2::new(r, r));
    for row in r0..=r1 {
        ctl.checkpoint()?;
        for col in c0..=c1 {
            if (g.cell_center(col, row) - c).norm_squared() <= r * r {
                block(g.index(col, row));
            }
        }
    }
    Ok(())
}

/// The cells of the grid whose closed squares meet the polygon of `rings`.
fn polygon_cells(
    g: &Grid,
    rings: &[Vec<Point2>],
    ctl: &RunControl,
    block: &mut impl FnMut(usize),
) -> Result<(), Canceled> {
    let o = g.origin();
    // Lattice coordinates: cell (c, r) is the square [c, c + 1] x [r, r + 1].
    let lattice: Vec<Vec<(f64, f64)>> =
        rings.iter().map(|ring| ring.iter().map(|p| ((p.x - o.x) / g.dx(), (p.y - o.y) / g.dy())).collect()).collect();
    let edges = || lattice.iter().flat_map(|ring| (0..ring.len()).map(move |i| (ring[i], ring[(i + 1) % ring.len()])));
    let (cols, rows) = (g.cols() as i64, g.rows() as i64);
    let v_range = edges().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, _)| (lo.min(a.1), hi.max(a.1)));
    let mut crossings = Vec::new();
    // A centre (c + 1/2, r + 1/2) lies between two crossings x0 <= x1 of its row
    // when c is in [x0 - 1/2, x1 - 1/2].
    for row in ((v_range.0 - 0.5).ceil() as i64).max(0)..=((v_range.1 - 0.5).floor() as i64).min(rows - 1) {
        ctl.checkpoint()?;
        // The centres of the row inside (even-odd, half-open in v as the point test).
        let v = row as f64 + 0.5;
        crossings.clear();
        let crossing = |(a, b): ((f64, f64), (f64, f64))| a.0 + (v - a.1) / (b.1 - a.1) * (b.0 - a.0);
        crossings.extend(edges().filter(|(a, b)| (a.1 > v) != (b.1 > v)).map(crossing));
        crossings.sort_by(f64::total_cmp);
        for pair in crossings.chunks_exact(2) {
            for col in ((pair[0] - 0.5).ceil() as i64).max(0)..=((pair[1] - 0.5).floor() as i64).min(cols - 1) {
                block(g.index(col as usize, row as usize));
            }
        }
    }
    for (a, b) in edges() {
        edge_cells(g, (a, b), block);
    }
    Ok(())
}

/// The cells whose closed squares the segment `a -> b` (lattice coordinates)
/// passes through: per column strip it crosses, the rows of its part there.
fn edge_cells(g: &Grid, (a, b): ((f64, f64), (f64, f64)), block: &mut impl FnMut(usize)) {
    let (cols, rows) = (g.cols() as i64, g.rows() as i64);
    let (u0, u1) = (a.0.min(b.0), a.0.max(b.0));
    let v_at = |u: f64| if b.0 == a.0 { None } else { Some(a.1 + (u - a.0) / (b.0 - a.0) * (b.1 - a.1)) };
    for col in ((u0.ceil() as i64 - 1).max(0))..=(u1.floor() as i64).min(cols - 1) {
        let (s0, s1) = ((col as f64).max(u0), (col as f64 + 1.0).min(u1));
        if s0 > s1 {
            continue;
        }
        let (va, vb) = match (v_at(s0), v_at(s1)) {
            (Some(va), Some(vb)) => (va, vb),
            _ => (a.1, b.1),
        };
        let (v0, v1) = (va.min(vb), va.max(vb));
        for row in ((v0.ceil() as i64 - 1).max(0))..=(v1.floor() as i64).min(rows - 1) {
            block(g.index(col as usize, row as usize));
        }
    }
}

#[cfg(test)]
#[path = "zones_tests.rs"]
mod tests;
