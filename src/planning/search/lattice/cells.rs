//! Which cells a primitive's polyline touches, and the rings of cells its arc's
//! end is looked for in.

use crate::terrain::grid::Point2;

/// Slack (in cells) of the test of which cells a segment touches: a segment through a
/// cell corner touches the cells on both sides, as a diagonal grid move does.
const TOUCH_SLACK: f64 = 1e-9;

/// The cells at Chebyshev distance `ring` from `centre`.
pub(super) fn ring_cells((ci, cj): (isize, isize), ring: isize) -> impl Iterator<Item = (isize, isize)> {
    (-ring..=ring).flat_map(move |dj| {
        (-ring..=ring).filter(move |di| di.abs() == ring || dj.abs() == ring).map(move |di| (ci + di, cj + dj))
    })
}

/// Every cell (relative to the one whose centre is the origin) whose closed square
/// meets a segment of the polyline, sorted. Each segment is at most a cell long, so
/// only the cells of its bounding box are tested.
pub(crate) fn touched_cells(samples: &[Point2], (dx, dy): (f64, f64)) -> Vec<(isize, isize)> {
    let mut cells = Vec::new();
    for w in samples.windows(2) {
        let (a, b) = (Point2::new(w[0].x / dx, w[0].y / dy), Point2::new(w[1].x / dx, w[1].y / dy));
        let span =
            |lo: f64, hi: f64| (lo + 0.5 - TOUCH_SLACK).floor() as isize..=(hi + 0.5 + TOUCH_SLACK).floor() as isize;
        for j in span(a.y.min(b.y), a.y.max(b.y)) {
            for i in span(a.x.min(b.x), a.x.max(b.x)) {
                if segment_meets_cell(a, b, (i, j)) {
                    cells.push((i, j));
                }
            }
        }
    }
    cells.sort_unstable_by_key(|&(i, j)| (j, i));
    cells.dedup();
    cells
}

/// Whether the segment `a -> b` (in cell units) meets the closed square of cell
/// `(i, j)` grown by [`TOUCH_SLACK`] (clipping the segment's parameter per axis).
fn segment_meets_cell(a: Point2, b: Point2, (i, j): (isize, isize)) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, d, c) in [(a.x, b.x - a.x, i as f64), (a.y, b.y - a.y, j as f64)] {
        let (lo, hi) = (c - 0.5 - TOUCH_SLACK, c + 0.5 + TOUCH_SLACK);
        if d == 0.0 {
            if p < lo || p > hi {
                return false;
            }
            continue;
        }
        let (ta, tb) = ((lo - p) / d, (hi - p) / d);
        t0 = t0.max(ta.min(tb));
        t1 = t1.min(ta.max(tb));
    }
    t0 <= t1
}
