//! Surfer 6 binary grid (DSBB), little-endian:
//! `"DSBB"`, `i16 nx`, `i16 ny`, `f64 xlo xhi ylo yhi zlo zhi`, then `nx * ny`
//! `f32` heights, south row first. The ranges are node (cell-centre) ranges as in
//! DSAA; a height at or above `1.7e38` is blank.

use super::bytes::{LeReader, f32_values};
use super::dsaa::{axis_from_nodes, node_ranges, z_limits};
use super::{FormatError, ReadLimits, SURFER_BLANK, TerrainFormat, surfer_blank};
use crate::terrain::grid::{Grid, Point2};

const FORMAT: TerrainFormat = TerrainFormat::SurferDsbb;

/// A non-negative count from an `i16` header field.
fn count(v: i16, field: &str) -> Result<u64, FormatError> {
    u64::try_from(v).map_err(|_| FormatError::BadHeader {
        format: FORMAT,
        field: field.to_string(),
        message: format!("{v} is negative"),
    })
}

/// `nx * ny` as the header declares it, `None` when it is unreadable (then [`read`]
/// fails before it allocates anything).
pub(super) fn declared_cells(bytes: &[u8]) -> Option<u64> {
    let mut r = LeReader::new(bytes, FORMAT);
    r.take(4, "the `DSBB` tag").ok()?;
    let nx = count(r.i16("nx").ok()?, "nx").ok()?;
    Some(nx * count(r.i16("ny").ok()?, "ny").ok()?)
}

/// Reads a DSBB grid.
///
/// # Errors
/// [`FormatError::Truncated`], [`FormatError::BadHeader`] or [`FormatError::Grid`].
pub(super) fn read(bytes: &[u8], limits: &ReadLimits) -> Result<Grid, FormatError> {
    let mut r = LeReader::new(bytes, FORMAT);
    r.take(4, "the `DSBB` tag")?;
    let nx = count(r.i16("the column count nx")?, "nx")?;
    let ny = count(r.i16("the row count ny")?, "ny")?;
    let mut ranges = [0.0; 6];
    for v in &mut ranges {
        *v = r.f64("the x, y and z ranges")?;
    }
    let [xlo, xhi, ylo, yhi, _, _] = ranges;
    Grid::check_size(nx, ny, limits.max_cells)?;
    let (dx, x0) = axis_from_nodes(FORMAT, "xlo xhi", nx, xlo, xhi)?;
    let (dy, y0) = axis_from_nodes(FORMAT, "ylo yhi", ny, ylo, yhi)?;
    let cells = nx * ny;
    let body = r.take(cells * 4, "the heights")?;
    let values = f32_values(body).map(|v| if surfer_blank(v) { f64::NAN } else { v }).collect();
    Ok(Grid::new(nx as usize, ny as usize, dx, dy, Point2::new(x0, y0), values)?)
}

/// Writes a grid as a Surfer 6 binary grid (DSBB).
///
/// # Arguments
/// * `grid` - the grid; heights are stored as `f32`, no-data as `1.70141e38`.
///
/// # Returns
/// The file's bytes.
///
/// # Errors
/// [`FormatError::Unsupported`] when the grid has more than 32767 columns or rows
/// (DSBB stores them as `i16`; use DSRB), or fewer than 2 (DSBB stores node ranges
/// and could not give the cell size back).
pub fn write_dsbb(grid: &Grid) -> Result<Vec<u8>, FormatError> {
    let (nx, ny) = match (i16::try_from(grid.cols()), i16::try_from(grid.rows())) {
        (Ok(nx), Ok(ny)) if nx >= 2 && ny >= 2 => (nx, ny),
        _ => {
            return Err(FormatError::Unsupported {
                format: FORMAT,
                message: format!(
                    "a {} x {} grid cannot be stored: DSBB needs 2 to 32767 columns and rows",
                    grid.cols(),
                    grid.rows()
                ),
            });
        }
    };
    let mut out = Vec::with_capacity(56 + grid.len() * 4);
    out.extend_from_slice(b"DSBB");
    out.extend_from_slice(&nx.to_le_bytes());
    out.extend_from_slice(&ny.to_le_bytes());
    let (xlo, xhi, ylo, yhi) = node_ranges(grid);
    let (zlo, zhi) = z_limits(grid);
    for v in [xlo, xhi, ylo, yhi, zlo, zhi] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for &h in grid.heights() {
        let v = if h.is_nan() { SURFER_BLANK as f32 } else { h as f32 };
        out.extend_from_slice(&v.to_le_bytes());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_negative_counts() {
        let g = Grid::new(3, 2, 1.5, 2.5, Point2::new(-3.0, 7.0), vec![1.0, f64::NAN, 3.25, 4.0, 5.0, -6.0]).unwrap();
        let bytes = write_dsbb(&g).unwrap();
        let back = read(&bytes, &ReadLimits::default()).unwrap();
        assert_eq!(back.heights()[2], 3.25);
        assert!(back.heights()[1].is_nan());
        assert!((back.origin() - g.origin()).norm() < 1e-12);
        let mut neg = bytes.clone();
        neg[4..6].copy_from_slice(&(-3i16).to_le_bytes());
        assert!(matches!(read(&neg, &ReadLimits::default()), Err(FormatError::BadHeader { .. })));
        let single = Grid::new(1, 2, 1.0, 1.0, Point2::new(0.0, 0.0), vec![1.0, 2.0]).unwrap();
        assert!(matches!(write_dsbb(&single), Err(FormatError::Unsupported { .. })));
    }
}
