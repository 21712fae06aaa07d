//! The corridor the lattice search runs in: every cell within `margin` cells
//! (Chebyshev) of the planner's grid track, widened to one column interval a row, so
//! that it is stored in O(rows) and tested in O(1).

use crate::terrain::grid::Grid;

/// Cells a track point may come to a side of the corridor (one that is not the
/// grid's edge) before the corridor counts as touched.
pub const TOUCH_CELLS: usize = 1;

/// Per row, the columns `lo..=hi` of the corridor (`None`: the row is outside it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Corridor {
    rows: Vec<Option<(usize, usize)>>,
    cols: usize,
    margin: usize,
}

impl Corridor {
    /// The corridor of `margin` cells around the cells `track` (linear indices of
    /// `grid`): per row, from the leftmost to the rightmost column of the track's
    /// cells within `margin` rows, each grown by `margin` and clipped to the grid.
    /// O(track * margin + rows).
    pub fn around(grid: &Grid, track: &[usize], margin: usize) -> Corridor {
        Corridor::around_cells((grid.cols(), grid.rows()), track.iter().map(|&cell| grid.col_row(cell)), margin)
    }

    /// [`Corridor::around`] on a grid of `cols` x `rows` cells, the track given as
    /// `(col, row)` (each on that grid).
    pub fn around_cells(
        (cols, rows): (usize, usize),
        track: impl IntoIterator<Item = (usize, usize)>,
        margin: usize,
    ) -> Corridor {
        let mut spans: Vec<Option<(usize, usize)>> = vec![None; rows];
        for (c, r) in track {
            let (lo, hi) = (c.saturating_sub(margin), (c + margin).min(cols - 1));
            for span in &mut spans[r.saturating_sub(margin)..=(r + margin).min(rows - 1)] {
                *span = Some(span.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
            }
        }
        Corridor { rows: spans, cols, margin }
    }

    /// The whole grid as a corridor.
    pub fn whole(grid: &Grid) -> Corridor {
        Corridor::whole_of((grid.cols(), grid.rows()))
    }

    /// The whole of a `cols` x `rows` grid (neither 0) as a corridor.
    pub fn whole_of((cols, rows): (usize, usize)) -> Corridor {
        Corridor { rows: vec![Some((0, cols - 1)); rows], cols, margin: usize::MAX }
    }

    /// Its margin, cells (`usize::MAX` for [`Corridor::whole`]).
    pub fn margin(&self) -> usize {
        self.margin
    }

    /// Whether cell (`col`, `row`) is in it.
    #[inline]
    pub fn contains(&self, col: usize, row: usize) -> bool {
        matches!(self.rows.get(row), Some(Some((lo, hi))) if (*lo..=*hi).contains(&col))
    }

    /// Its number of cells. O(rows).
    pub fn cells(&self) -> usize {
        self.rows.iter().flatten().map(|(lo, hi)| hi - lo + 1).sum()
    }

    /// Whether it is every cell of the grid. O(rows).
    pub fn is_whole(&self) -> bool {
        self.rows.iter().all(|s| *s == Some((0, self.cols - 1)))
    }

    /// Whether a cell of the grid within [`TOUCH_CELLS`] (Chebyshev) of (`col`,
    /// `row`) is outside the corridor: a track through (`col`, `row`) may be bent by
    /// the corridor rather than by the costs. The grid's own edge is no side.
    /// O(`TOUCH_CELLS`^2).
    pub fn near_side(&self, col: usize, row: usize) -> bool {
        let t = TOUCH_CELLS;
        let rows = self.rows.len();
        (row.saturating_sub(t)..=(row + t).min(rows - 1))
            .any(|r| (col.saturating_sub(t)..=(col + t).min(self.cols - 1)).any(|c| !self.contains(c, r)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::grid::Point2;

    fn grid(cols: usize, rows: usize) -> Grid {
        Grid::new(cols, rows, 10.0, 10.0, Point2::new(0.0, 0.0), vec![0.0; cols * rows]).unwrap()
    }

    /// Brute force: the cells within `margin` (Chebyshev) of a track cell are in
    /// the corridor, and a cell of the corridor lies between two such cells of its row.
    #[test]
    fn the_corridor_holds_every_cell_within_its_margin_and_spans_them_per_row() {
        let g = grid(30, 20);
        let track: Vec<usize> =
            [(2, 3), (3, 4), (4, 5), (5, 5), (6, 6), (20, 15)].iter().map(|&(c, r)| g.index(c, r)).collect();
        for margin in [0, 1, 3] {
            let k = Corridor::around(&g, &track, margin);
            let near = |c: usize, r: usize| {
                track.iter().any(|&t| {
                    let (tc, tr) = g.col_row(t);
                    tc.abs_diff(c) <= margin && tr.abs_diff(r) <= margin
                })
            };
            let mut count = 0;
            for r in 0..20 {
                let row: Vec<usize> = (0..30).filter(|&c| near(c, r)).collect();
                for c in 0..30 {
                    let inside = row.first().is_some_and(|&lo| c >= lo) && row.last().is_some_and(|&hi| c <= hi);
                    assert_eq!(k.contains(c, r), inside, "margin {margin}, cell ({c}, {r})");
                    count += usize::from(inside);
                }
            }
            assert_eq!(k.cells(), count);
            assert!(!k.is_whole());
            assert_eq!(k.margin(), margin);
        }
        assert!(Corridor::around(&g, &track, 30).is_whole());
        assert!(Corridor::whole(&g).is_whole() && Corridor::whole(&g).cells() == 600);
        assert!(!Corridor::around(&g, &track, 0).contains(31, 3) && !Corridor::around(&g, &track, 0).contains(2, 99));
    }

    /// The sides: next to the corridor's left, right, top and bottom edges a cell is
    /// near a side, in its middle it is not, and where the corridor runs to the
    /// grid's edge that edge is no side.
    #[test]
    fn a_cell_is_near_a_side_next_to_the_corridors_edges_but_not_at_the_grids() {
        let g = grid(30, 20);
        let track: Vec<usize> = (5..=15).map(|r| g.index(10, r)).collect();
        let k = Corridor::around(&g, &track, 4);
        // Columns 6..=14, rows 1..=19.
        assert!(k.near_side(6, 10) && !k.near_side(7, 10));
        assert!(k.near_side(14, 10) && !k.near_side(13, 10));
        assert!(k.near_side(10, 1) && !k.near_side(10, 2));
        assert!(k.near_side(7, 1) && k.near_side(6, 19), "the corners");
        assert!(!k.near_side(10, 19) && !k.near_side(10, 18), "row 19 is the grid's top");
        assert!(k.near_side(10, 0), "outside the corridor");
        let whole = Corridor::whole(&g);
        assert!((0..20).all(|r| (0..30).all(|c| !whole.near_side(c, r))));
    }

    /// A corridor with a side on each of its four edges (a straight track of column
    /// 10, rows 5..=10, margin 2: columns 8..=12, rows 3..=12): every cell of its
    /// outermost ring and every cell outside it is near a side, the inner cells
    /// (columns 9..=11, rows 4..=11) are not, on a brute force over the grid.
    #[test]
    fn every_cell_of_a_corridors_outer_ring_is_near_a_side_and_no_inner_one() {
        let g = grid(30, 20);
        let track: Vec<usize> = (5..=10).map(|r| g.index(10, r)).collect();
        let k = Corridor::around(&g, &track, 2);
        for r in 0..20 {
            for c in 0..30 {
                let inner = (9..=11).contains(&c) && (4..=11).contains(&r);
                assert_eq!(k.near_side(c, r), !inner, "cell ({c}, {r})");
            }
        }
    }
}
