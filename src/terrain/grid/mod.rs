//! The checked terrain grid: a regular lattice of heights with a no-data mask.
//!
//! # Axis convention
//! `heights[row * cols + col]`, **row 0 is the southernmost row** and column 0 the
//! westernmost. `origin` is the lower-left (south-west) *corner* of the lower-left
//! cell, so the centre of cell `(col, row)` is
//! `origin + ((col + 0.5) * dx, (row + 0.5) * dy)`. Heights are samples at cell
//! centres; between centres they are read by bilinear interpolation. No-data cells
//! hold `NaN` and are impassable.

use nalgebra::Vector2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::crs::{LengthUnit, PlanningFrame};

mod geometry;
pub mod window;

pub use geometry::{CellGeometryError, MAX_CELL_ASPECT, MAX_CELL_M, MAX_EXTENT_M, MIN_CELL_M, check_cell_geometry};

/// A planar point or vector in the terrain's frame (metres: x east, y north).
pub type Point2 = Vector2<f64>;

/// A planar position in the terrain's frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Xy {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
}

impl Xy {
    /// As a vector.
    pub fn point(self) -> Point2 {
        Point2::new(self.x, self.y)
    }
}

impl From<Point2> for Xy {
    fn from(p: Point2) -> Xy {
        Xy { x: p.x, y: p.y }
    }
}

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// `cols` or `rows` is zero.
    #[error("the grid has no cells ({cols} x {rows})")]
    Empty { cols: usize, rows: usize },
    /// The grid declares more cells than the configured limit.
    #[error("the grid has {cells} cells, more than the limit of {limit}")]
    TooManyCells { cells: u64, limit: u64 },
    /// A cell size is zero, negative or not finite.
    #[error("cell size ({dx}, {dy}) must be finite and positive")]
    BadCellSize { dx: f64, dy: f64 },
    /// The origin is not finite.
    #[error("origin ({x}, {y}) is not finite")]
    BadOrigin { x: f64, y: f64 },
    /// The number of heights differs from `cols * rows`.
    #[error("expected {expected} heights, got {got}")]
    WrongLength { expected: usize, got: usize },
    /// A height is infinite (no-data is `NaN`, never infinite).
    #[error("height at cell ({col}, {row}) is infinite")]
    InfiniteHeight { col: usize, row: usize },
    /// Every cell is no-data.
    #[error("every cell is no-data")]
    AllNoData,
    /// The cells are too small, too large, too elongated, or span too far.
    #[error("{0}")]
    Geometry(#[from] CellGeometryError),
}

/// How a grid given in geographic coordinates was brought into metres (see
/// [`crate::terrain::place`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    /// Always `"transverse_mercator"` (scale 1 about the centre of the extent).
    pub kind: String,
    /// The latitude of the frame's origin, degrees.
    pub lat0_deg: f64,
    /// The central meridian, degrees.
    pub lon0_deg: f64,
    /// The largest difference between the planar and the ellipsoidal distance from
    /// the centre over the extent, metres (positions themselves are exact).
    pub max_error_m: f64,
    /// The frame's largest scale error over the extent, parts per million.
    pub scale_error_ppm: f64,
}

/// A planar point of the grid's frame tied to its geodetic position (WGS 84): for a
/// terrain with a CRS, the centre of its extent (for display); for one placed at
/// upload, the point given, about which its frame is a transverse Mercator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeodeticAnchor {
    /// Planar x of the anchor, metres (in the grid's own frame).
    pub x_m: f64,
    /// Planar y of the anchor, metres.
    pub y_m: f64,
    /// Its latitude, degrees north.
    pub lat_deg: f64,
    /// Its longitude, degrees east.
    pub lon_deg: f64,
}

impl GeodeticAnchor {
    /// The planar point of the anchor.
    pub fn planar(&self) -> Point2 {
        Point2::new(self.x_m, self.y_m)
    }
}

/// What is known about where the grid lies on Earth.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Georef {
    /// The horizontal CRS, from the file or given at upload, e.g. `"EPSG:32616"`.
    pub crs: Option<String>,
    /// A planar point with its WGS 84 position: the centre of a terrain with a CRS,
    /// or the point and position given at upload.
    pub geodetic_anchor: Option<GeodeticAnchor>,
    /// Set when the file was geographic and was resampled to metres on load.
    pub projection: Option<Projection>,
    /// The planning frame (metres) `planar_of` / `lat_lon_of` convert through; for
    /// a terrain placed at upload, a transverse Mercator about the anchor.
    #[serde(default)]
    pub frame: Option<PlanningFrame>,
    /// The vertical CRS of the heights, e.g. `"EPSG:6360"`, when known.
    #[serde(default)]
    pub vertical_crs: Option<String>,
    /// The unit the file gave heights in (they are metres in the grid).
    #[serde(default)]
    pub height_unit: Option<LengthUnit>,
}

/// A checked, row-major height grid (see the module doc for the axis convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    cols: usize,
    rows: usize,
    dx: f64,
    dy: f64,
    origin: Point2,
    heights: Vec<f64>,
    /// Georeference metadata carried along for exports.
    pub georef: Georef,
}

impl Grid {
    /// Builds a grid, checking every invariant.
    ///
    /// `heights` is row-major with row 0 south; `NaN` marks no-data.
    ///
    /// # Errors
    /// [`GridError`] when a dimension is zero, the cell size or origin is not finite
    /// and positive, the length is wrong, a height is infinite, or all are no-data.
    ///
    /// # Example
    /// ```
    /// use uav_planner::planning::{Grid, Point2};
    /// let g = Grid::new(2, 2, 10.0, 10.0, Point2::new(0.0, 0.0), vec![0.0, 10.0, 0.0, 10.0]).unwrap();
    /// assert_eq!(g.sample(Point2::new(10.0, 5.0)), Some(5.0));
    /// ```
    pub fn new(
        cols: usize,
        rows: usize,
        dx: f64,
        dy: f64,
        origin: Point2,
        heights: Vec<f64>,
    ) -> Result<Grid, GridError> {
        if cols == 0 || rows == 0 {
            return Err(GridError::Empty { cols, rows });
        }
        if !(dx.is_finite() && dy.is_finite() && dx > 0.0 && dy > 0.0) {
            return Err(GridError::BadCellSize { dx, dy });
        }
        if !(origin.x.is_finite() && origin.y.is_finite()) {
            return Err(GridError::BadOrigin { x: origin.x, y: origin.y });
        }
        let expected =
            cols.checked_mul(rows).ok_or(GridError::TooManyCells { cells: u64::MAX, limit: usize::MAX as u64 })?;
        if heights.len() != expected {
            return Err(GridError::WrongLength { expected, got: heights.len() });
        }
        // Row by row on rayon's threads (a 100 M-cell grid is 800 MB to scan; per
        // cell, rayon's `position_first` costs 30 times the test). The first
        // infinite cell is the one reported, as a sequential scan would.
        let infinite = |h: &f64| h.is_infinite();
        if let Some(row) = heights.par_chunks(cols).position_first(|line| line.iter().any(infinite)) {
            let col = heights[row * cols..].iter().position(infinite).unwrap_or(0);
            return Err(GridError::InfiniteHeight { col, row });
        }
        if heights.par_chunks(cols).all(|line| line.iter().all(|h| h.is_nan())) {
            return Err(GridError::AllNoData);
        }
        Ok(Grid { cols, rows, dx, dy, origin, heights, georef: Georef::default() })
    }

    /// Checks a declared size against a cell limit before anything is allocated.
    ///
    /// # Errors
    /// [`GridError::Empty`] or [`GridError::TooManyCells`].
    pub fn check_size(cols: u64, rows: u64, max_cells: u64) -> Result<(), GridError> {
        if cols == 0 || rows == 0 {
            return Err(GridError::Empty { cols: cols as usize, rows: rows as usize });
        }
        let cells = cols.saturating_mul(rows);
        if cells > max_cells {
            return Err(GridError::TooManyCells { cells, limit: max_cells });
        }
        Ok(())
    }

    /// [`check_cell_geometry`] of this grid.
    ///
    /// # Errors
    /// As [`check_cell_geometry`].
    pub fn check_geometry(&self) -> Result<(), CellGeometryError> {
        check_cell_geometry(self.cols, self.rows, self.dx, self.dy)
    }

    /// Number of columns (west to east).
    pub fn cols(&self) -> usize {
        self.cols
    }
    /// Number of rows (south to north).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.heights.len()
    }
    /// Always false: a grid has at least one cell.
    pub fn is_empty(&self) -> bool {
        self.heights.is_empty()
    }
    /// Cell width (x), metres.
    pub fn dx(&self) -> f64 {
        self.dx
    }
    /// Cell height (y), metres.
    pub fn dy(&self) -> f64 {
        self.dy
    }
    /// The lower-left corner of the lower-left cell.
    pub fn origin(&self) -> Point2 {
        self.origin
    }
    /// The upper-right corner of the upper-right cell.
    pub fn far_corner(&self) -> Point2 {
        self.origin + Point2::new(self.cols as f64 * self.dx, self.rows as f64 * self.dy)
    }
    /// All heights, row-major, row 0 south, `NaN` for no-data.
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }
    /// Linear index of a cell.
    #[inline]
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.cols + col
    }
    /// Column and row of a linear index.
    #[inline]
    pub fn col_row(&self, index: usize) -> (usize, usize) {
        (index % self.cols, index / self.cols)
    }
    /// Height of a cell, `None` for no-data or out of range.
    pub fn get(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        let h = self.heights[self.index(col, row)];
        (!h.is_nan()).then_some(h)
    }
    /// Whether a cell is no-data.
    #[inline]
    pub fn is_nodata(&self, index: usize) -> bool {
        self.heights[index].is_nan()
    }
    /// Number of no-data cells.
    pub fn nodata_count(&self) -> usize {
        self.heights.iter().filter(|h| h.is_nan()).count()
    }
    /// Lowest and highest valid height. Stretches of rows on rayon's threads, their
    /// ranges joined in order with the same `min` and `max`: the bits of one pass
    /// down the cells (a 100 M-cell grid is 800 MB to read).
    pub fn z_range(&self) -> (f64, f64) {
        let range = |hs: &[f64]| {
            hs.iter()
                .filter(|h| !h.is_nan())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)))
        };
        let join = |(lo, hi): (f64, f64), (l, h): (f64, f64)| (lo.min(l), hi.max(h));
        self.heights.par_chunks(1 << 16).map(range).reduce(|| (f64::INFINITY, f64::NEG_INFINITY), join)
    }
    /// Centre of a cell.
    #[inline]
    pub fn cell_center(&self, col: usize, row: usize) -> Point2 {
        Point2::new(self.origin.x + (col as f64 + 0.5) * self.dx, self.origin.y + (row as f64 + 0.5) * self.dy)
    }
    /// Whether a point lies on the grid (inside the outer corners).
    pub fn contains(&self, p: Point2) -> bool {
        let far = self.far_corner();
        p.x >= self.origin.x && p.y >= self.origin.y && p.x <= far.x && p.y <= far.y
    }
    /// The cell a point lies in (clamped to the grid), as `(col, row)`.
    pub fn cell_of(&self, p: Point2) -> (usize, usize) {
        let c = ((p.x - self.origin.x) / self.dx).floor();
        let r = ((p.y - self.origin.y) / self.dy).floor();
        let clamp = |v: f64, n: usize| if v.is_nan() || v < 0.0 { 0 } else { (v as usize).min(n - 1) };
        (clamp(c, self.cols), clamp(r, self.rows))
    }

    /// A grid of the same geometry with other values (same length required).
    ///
    /// # Errors
    /// As [`Grid::new`].
    pub fn with_values(&self, values: Vec<f64>) -> Result<Grid, GridError> {
        let mut g = Grid::new(self.cols, self.rows, self.dx, self.dy, self.origin, values)?;
        g.georef = self.georef.clone();
        Ok(g)
    }

    /// Bilinear height at a point; outside the outermost cell centres the edge values
    /// are held. No-data corners are left out and the weights renormalised; `None`
    /// when every corner is no-data.
    ///
    /// Complexity: O(1).
    pub fn sample(&self, p: Point2) -> Option<f64> {
        bilinear(&self.heights, self.cols, self.rows, self.dx, self.dy, self.origin, p)
    }
}

/// Bilinear interpolation over a row-major lattice of cell-centre values (see
/// [`Grid::sample`]); shared by the grid and by the surface, which has no no-data.
#[inline]
pub fn bilinear(values: &[f64], cols: usize, rows: usize, dx: f64, dy: f64, origin: Point2, p: Point2) -> Option<f64> {
    let u = ((p.x - origin.x) / dx - 0.5).clamp(0.0, (cols - 1) as f64);
    let v = ((p.y - origin.y) / dy - 0.5).clamp(0.0, (rows - 1) as f64);
    if u.is_nan() || v.is_nan() {
        return None;
    }
    let i0 = (u as usize).min(cols.saturating_sub(2));
    let j0 = (v as usize).min(rows.saturating_sub(2));
    let i1 = (i0 + 1).min(cols - 1);
    let j1 = (j0 + 1).min(rows - 1);
    let fu = u - i0 as f64;
    let fv = v - j0 as f64;
    let corners = [
        (values[j0 * cols + i0], (1.0 - fu) * (1.0 - fv)),
        (values[j0 * cols + i1], fu * (1.0 - fv)),
        (values[j1 * cols + i0], (1.0 - fu) * fv),
        (values[j1 * cols + i1], fu * fv),
    ];
    let (mut sum, mut weight) = (0.0, 0.0);
    for (h, w) in corners {
        if !h.is_nan() {
            sum += h * w;
            weight += w;
        }
    }
    if weight > 1e-12 {
        Some(sum / weight)
    } else if corners.iter().all(|(h, _)| h.is_nan()) {
        None
    } else {
        // The point sits exactly on valid corners whose weights are all zero except
        // no-data ones: take the nearest valid corner.
        corners.iter().find(|(h, _)| !h.is_nan()).map(|(h, _)| *h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Grid {
        // 3 x 2, heights = 10 * col + 100 * row
        let h = (0..2).flat_map(|r| (0..3).map(move |c| 10.0 * c as f64 + 100.0 * r as f64)).collect();
        Grid::new(3, 2, 10.0, 20.0, Point2::new(100.0, 200.0), h).unwrap()
    }

    #[test]
    fn bilinear_reproduces_a_plane_between_centres() {
        let g = ramp();
        // centre of (0,0) is (105, 210); of (2,1) is (125, 230)
        assert_eq!(g.sample(Point2::new(105.0, 210.0)), Some(0.0));
        assert_eq!(g.sample(Point2::new(125.0, 230.0)), Some(120.0));
        let z = g.sample(Point2::new(110.0, 220.0)).unwrap();
        assert!((z - (5.0 + 50.0)).abs() < 1e-9, "{z}");
        // held at the edges
        assert_eq!(g.sample(Point2::new(100.0, 200.0)), Some(0.0));
    }

    #[test]
    fn nodata_corners_are_left_out() {
        let mut h = vec![1.0, 1.0, 1.0, 1.0];
        h[3] = f64::NAN;
        let g = Grid::new(2, 2, 1.0, 1.0, Point2::new(0.0, 0.0), h).unwrap();
        assert_eq!(g.sample(Point2::new(1.0, 1.0)), Some(1.0));
        assert_eq!(g.nodata_count(), 1);
    }

    #[test]
    fn constructor_rejects_bad_input() {
        let o = Point2::new(0.0, 0.0);
        assert!(matches!(Grid::new(0, 2, 1.0, 1.0, o, vec![]), Err(GridError::Empty { .. })));
        assert!(matches!(Grid::new(1, 1, 0.0, 1.0, o, vec![1.0]), Err(GridError::BadCellSize { .. })));
        assert!(matches!(Grid::new(1, 2, 1.0, 1.0, o, vec![1.0]), Err(GridError::WrongLength { .. })));
        assert!(matches!(Grid::new(1, 1, 1.0, 1.0, o, vec![f64::NAN]), Err(GridError::AllNoData)));
        assert!(matches!(Grid::new(1, 1, 1.0, 1.0, o, vec![f64::INFINITY]), Err(GridError::InfiniteHeight { .. })));
        assert!(matches!(Grid::check_size(100_000, 100_000, 1_000_000), Err(GridError::TooManyCells { .. })));
    }

    #[test]
    fn the_first_infinite_cell_is_named_and_a_grid_with_one_height_is_accepted() {
        let o = Point2::new(0.0, 0.0);
        let (cols, rows) = (700, 300);
        let mut heights = vec![f64::NAN; cols * rows];
        heights[cols * rows - 1] = 5.0;
        assert!(Grid::new(cols, rows, 1.0, 1.0, o, heights.clone()).is_ok());
        for first in [0, 1, 123 * cols + 456, cols * rows - 2] {
            let mut h = heights.clone();
            h[first] = f64::NEG_INFINITY;
            h[first + 1 + (cols * rows - 2 - first) / 2] = f64::INFINITY;
            let got = Grid::new(cols, rows, 1.0, 1.0, o, h);
            assert_eq!(got.err(), Some(GridError::InfiniteHeight { col: first % cols, row: first / cols }), "{first}");
        }
    }
}
