//! A rectangle of a grid's cells, and the grid of those cells alone.

use super::{Grid, GridError, Point2};

/// A rectangle of cells: `cols` x `rows` from cell (`col`, `row`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First column.
    pub col: usize,
    /// First row.
    pub row: usize,
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
}

impl Window {
    /// Every cell of `g`.
    pub fn whole(g: &Grid) -> Window {
        Window { col: 0, row: 0, cols: g.cols(), rows: g.rows() }
    }

    /// Whether this window is every cell of `g`.
    pub fn is_whole(&self, g: &Grid) -> bool {
        *self == Window::whole(g)
    }

    /// The cells whose centres lie in the box `lo`..`hi` of `g`, with the cells
    /// holding `lo` and `hi` (so never empty).
    pub fn covering(g: &Grid, lo: Point2, hi: Point2) -> Window {
        let (c0, r0) = g.cell_of(lo);
        let (c1, r1) = g.cell_of(hi);
        Window { col: c0, row: r0, cols: c1 + 1 - c0, rows: r1 + 1 - r0 }
    }

    /// This window and `other`'s cells, in the smallest window holding both.
    pub fn union(&self, other: &Window) -> Window {
        let (c0, r0) = (self.col.min(other.col), self.row.min(other.row));
        let c1 = (self.col + self.cols).max(other.col + other.cols);
        let r1 = (self.row + self.rows).max(other.row + other.rows);
        Window { col: c0, row: r0, cols: c1 - c0, rows: r1 - r0 }
    }

    /// This window grown by `cells` on every side, clipped to `g`.
    pub fn grown(&self, cells: usize, g: &Grid) -> Window {
        let (c0, r0) = (self.col.saturating_sub(cells), self.row.saturating_sub(cells));
        let c1 = (self.col + self.cols).saturating_add(cells).min(g.cols());
        let r1 = (self.row + self.rows).saturating_add(cells).min(g.rows());
        Window { col: c0, row: r0, cols: c1 - c0, rows: r1 - r0 }
    }

    /// Cells.
    pub fn cells(&self) -> usize {
        self.cols * self.rows
    }

    /// The index in this window (row-major) of the grid's cell (`col`, `row`), if it
    /// lies in the window.
    #[inline]
    pub fn index_of(&self, (col, row): (usize, usize)) -> Option<usize> {
        let (c, r) = (col.checked_sub(self.col)?, row.checked_sub(self.row)?);
        (c < self.cols && r < self.rows).then_some(r * self.cols + c)
    }

    /// This window's position in `outer` (a window of the same grid holding it).
    pub fn within(&self, outer: &Window) -> Window {
        Window { col: self.col - outer.col, row: self.row - outer.row, ..*self }
    }

    /// The grid point at the window's outer corner (its first cell's south-west
    /// corner) on `g`'s lattice.
    pub fn corner(&self, g: &Grid) -> Point2 {
        g.origin() + Point2::new(self.col as f64 * g.dx(), self.row as f64 * g.dy())
    }
}

/// The cells of `terrain` in `w` as a grid of their own (same cell size and
/// georeference, its origin at the window's corner). O(window cells).
///
/// # Errors
/// [`GridError::AllNoData`] when every cell of the window is no-data.
pub fn cells_of(terrain: &Grid, w: Window) -> Result<Grid, GridError> {
    let z = terrain.heights();
    let heights: Vec<f64> =
        (w.row..w.row + w.rows).flat_map(|r| z[r * terrain.cols() + w.col..][..w.cols].iter().copied()).collect();
    let mut g = Grid::new(w.cols, w.rows, terrain.dx(), terrain.dy(), w.corner(terrain), heights)?;
    g.georef = terrain.georef.clone();
    Ok(g)
}
