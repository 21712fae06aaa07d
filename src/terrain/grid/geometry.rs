//! The bounds a grid from outside must keep (see [`check_cell_geometry`]).

/// The smallest cell side accepted from outside, metres.
pub const MIN_CELL_M: f64 = 0.01;
/// The largest cell side accepted from outside, metres (100 km).
pub const MAX_CELL_M: f64 = 100_000.0;
/// The largest cell aspect ratio `max(dx, dy) / min(dx, dy)` accepted from outside.
pub const MAX_CELL_ASPECT: f64 = 100.0;
/// Each extent (`cols * dx`, `rows * dy`) must stay under this, metres (10 000 km).
pub const MAX_EXTENT_M: f64 = 1.0e7;

/// Which bound of [`check_cell_geometry`] a grid breaks; the message names it.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CellGeometryError {
    /// A cell size or extent is NaN or infinite.
    #[error("the cell size ({}, {}) m must be finite", show(*.dx), show(*.dy))]
    NotFinite { dx: f64, dy: f64 },
    /// A cell side is under [`MIN_CELL_M`].
    #[error("cell size {axis} = {} m is below the minimum of {MIN_CELL_M} m (min_cell_m)", show(*.value))]
    CellTooSmall { axis: &'static str, value: f64 },
    /// A cell side is over [`MAX_CELL_M`].
    #[error("cell size {axis} = {} m is above the maximum of {MAX_CELL_M} m (max_cell_m)", show(*.value))]
    CellTooLarge { axis: &'static str, value: f64 },
    /// The cells are more elongated than [`MAX_CELL_ASPECT`].
    #[error(
        "cell aspect ratio max(dx, dy) / min(dx, dy) = {} is above the maximum of {MAX_CELL_ASPECT} \
         (max_cell_aspect)",
        show(*.ratio)
    )]
    AspectTooLarge { ratio: f64 },
    /// An extent reaches [`MAX_EXTENT_M`].
    #[error("the extent {axis} = {} m must be under {} m (max_extent_m)", show(*.value), show(MAX_EXTENT_M))]
    ExtentTooLarge { axis: &'static str, value: f64 },
}

impl CellGeometryError {
    /// The snake_case name of the bound broken, e.g. `"min_cell_m"` (`"finite"` for
    /// a non-finite size).
    pub fn bound(&self) -> &'static str {
        match self {
            CellGeometryError::NotFinite { .. } => "finite",
            CellGeometryError::CellTooSmall { .. } => "min_cell_m",
            CellGeometryError::CellTooLarge { .. } => "max_cell_m",
            CellGeometryError::AspectTooLarge { .. } => "max_cell_aspect",
            CellGeometryError::ExtentTooLarge { .. } => "max_extent_m",
        }
    }
}

/// Checks the geometry of a grid from outside (an upload, a file, a synthetic spec):
/// each cell side in [`MIN_CELL_M`, `MAX_CELL_M`], the aspect ratio at most
/// [`MAX_CELL_ASPECT`], each extent under [`MAX_EXTENT_M`], everything finite.
/// Planning on grids past these bounds is either meaningless or numerically unsafe
/// (a 5e-10 m cell, a 1e300 m cell).
///
/// # Errors
/// The first bound broken, checked in that order (dx before dy, x before y).
pub fn check_cell_geometry(cols: usize, rows: usize, dx: f64, dy: f64) -> Result<(), CellGeometryError> {
    if !(dx.is_finite() && dy.is_finite()) {
        return Err(CellGeometryError::NotFinite { dx, dy });
    }
    for (axis, value) in [("dx", dx), ("dy", dy)] {
        if value < MIN_CELL_M {
            return Err(CellGeometryError::CellTooSmall { axis, value });
        }
        if value > MAX_CELL_M {
            return Err(CellGeometryError::CellTooLarge { axis, value });
        }
    }
    let ratio = dx.max(dy) / dx.min(dy);
    if ratio > MAX_CELL_ASPECT {
        return Err(CellGeometryError::AspectTooLarge { ratio });
    }
    for (axis, n, d) in [("cols * dx", cols, dx), ("rows * dy", rows, dy)] {
        let value = n as f64 * d;
        if value >= MAX_EXTENT_M {
            return Err(CellGeometryError::ExtentTooLarge { axis, value });
        }
    }
    Ok(())
}

/// A length for a message: plain for ordinary magnitudes, exponent form otherwise.
fn show(v: f64) -> String {
    if v == 0.0 || (1e-3..1e9).contains(&v.abs()) { format!("{v}") } else { format!("{v:e}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_geometry_bounds_are_inclusive_and_named() {
        let bound = |c, r, dx, dy| check_cell_geometry(c, r, dx, dy).err().map(|e| e.bound());
        assert_eq!(bound(3, 3, 30.0, 30.0), None);
        assert_eq!(bound(3, 3, MIN_CELL_M, MIN_CELL_M), None);
        assert_eq!(bound(3, 3, MAX_CELL_M, MAX_CELL_M), None);
        assert_eq!(bound(3, 3, 1.0, MAX_CELL_ASPECT), None);
        assert_eq!(bound(3, 3, 500.0, 5e-10), Some("min_cell_m"));
        assert_eq!(bound(3, 3, 1e300, 1e300), Some("max_cell_m"));
        assert_eq!(bound(3, 3, f64::NAN, 1.0), Some("finite"));
        assert_eq!(bound(3, 3, 1.0, 100.5), Some("max_cell_aspect"));
        assert_eq!(bound(100, 1, MAX_CELL_M, MAX_CELL_M), Some("max_extent_m"));
        assert_eq!(bound(99, 1, MAX_CELL_M, MAX_CELL_M), None);
        let e = check_cell_geometry(3, 3, 500.0, 5e-10).unwrap_err();
        assert_eq!(e.to_string(), "cell size dy = 5e-10 m is below the minimum of 0.01 m (min_cell_m)");
    }
}
