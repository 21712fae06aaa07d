//! Surfer 7 binary grid (DSRB), little-endian tagged sections (`i32` tag id, `i32`
//! size, then `size` bytes):
//! - `DSRB`: `i32` version;
//! - `GRID`: `i32 nRow, i32 nCol, f64 xLL, yLL, xSize, ySize, zMin, zMax, rotation,
//!   blankValue` (`xLL, yLL` is the lower-left *node*, the centre of that cell);
//! - `DATA`: `nRow * nCol` `f64` heights, south row first.
//!
//! Other sections (e.g. `FLTI` fault lines) are skipped by their size. A height equal
//! to `blankValue`, or at or above `1.7e38`, is blank.

use super::bytes::{LeReader, f64_values};
use super::dsaa::z_limits;
use super::{FormatError, ReadLimits, SURFER_BLANK, TerrainFormat, surfer_blank};
use crate::terrain::grid::{Grid, Point2};

const FORMAT: TerrainFormat = TerrainFormat::SurferDsrb;
const TAG_DSRB: i32 = i32::from_le_bytes(*b"DSRB");
const TAG_GRID: i32 = i32::from_le_bytes(*b"GRID");
const TAG_DATA: i32 = i32::from_le_bytes(*b"DATA");

/// The `GRID` section.
struct GridInfo {
    rows: u64,
    cols: u64,
    x_ll: f64,
    y_ll: f64,
    dx: f64,
    dy: f64,
    blank: f64,
}

fn bad(field: &str, message: String) -> FormatError {
    FormatError::BadHeader { format: FORMAT, field: field.to_string(), message }
}

/// Parses the body of a `GRID` section.
fn grid_info(body: &[u8]) -> Result<GridInfo, FormatError> {
    let mut r = LeReader::new(body, FORMAT);
    let count = |v: i32, field: &str| u64::try_from(v).map_err(|_| bad(field, format!("{v} is negative")));
    let rows = count(r.i32("the GRID section's nRow")?, "nRow")?;
    let cols = count(r.i32("the GRID section's nCol")?, "nCol")?;
    let mut f = [0.0; 8];
    for v in &mut f {
        *v = r.f64("the GRID section's geometry")?;
    }
    let [x_ll, y_ll, dx, dy, _, _, rotation, blank] = f;
    if rotation != 0.0 {
        return Err(FormatError::Unsupported {
            format: FORMAT,
            message: format!("the grid is rotated by {rotation} degrees; only unrotated grids are supported"),
        });
    }
    if !(dx.is_finite() && dy.is_finite() && dx > 0.0 && dy > 0.0) {
        return Err(bad("xSize ySize", format!("the cell size ({dx}, {dy}) must be finite and positive")));
    }
    Ok(GridInfo { rows, cols, x_ll, y_ll, dx, dy, blank })
}

/// Reads one section header and body.
fn section<'a>(r: &mut LeReader<'a>) -> Result<(i32, &'a [u8]), FormatError> {
    let tag = r.i32("a section tag")?;
    let size = r.i32("a section size")?;
    let size = u64::try_from(size).map_err(|_| bad("section size", format!("{size} is negative")))?;
    let what = match tag {
        TAG_GRID => "the GRID section",
        TAG_DATA => "the DATA section (the heights)",
        _ => "a section",
    };
    Ok((tag, r.take(size, what)?))
}

/// `nRow * nCol` of the first `GRID` section, `None` when there is none before the
/// data or the file is unreadable (then [`read`] fails before it allocates anything).
pub(super) fn declared_cells(bytes: &[u8]) -> Option<u64> {
    let mut r = LeReader::new(bytes, FORMAT);
    section(&mut r).ok().filter(|(tag, _)| *tag == TAG_DSRB)?;
    while r.remaining() > 0 {
        let (tag, body) = section(&mut r).ok()?;
        if tag == TAG_GRID {
            let g = grid_info(body).ok()?;
            return Some(g.cols.saturating_mul(g.rows));
        }
    }
    None
}

/// Reads a DSRB grid.
///
/// # Errors
/// [`FormatError::Truncated`], [`FormatError::BadHeader`] (missing or misplaced
/// sections, negative sizes), [`FormatError::Unsupported`] (rotation) or
/// [`FormatError::Grid`].
pub(super) fn read(bytes: &[u8], limits: &ReadLimits) -> Result<Grid, FormatError> {
    let mut r = LeReader::new(bytes, FORMAT);
    let (tag, _version) = section(&mut r)?;
    if tag != TAG_DSRB {
        return Err(bad("DSRB", "the file must start with a `DSRB` header section".into()));
    }
    let mut info: Option<GridInfo> = None;
    while r.remaining() > 0 {
        let (tag, body) = section(&mut r)?;
        if tag == TAG_GRID {
            let g = grid_info(body)?;
            Grid::check_size(g.cols, g.rows, limits.max_cells)?;
            info = Some(g);
        } else if tag == TAG_DATA {
            let g = info.ok_or_else(|| bad("DATA", "the DATA section comes before the GRID section".into()))?;
            let needed = g.cols.saturating_mul(g.rows).saturating_mul(8);
            let heights = usize::try_from(needed).ok().and_then(|n| body.get(..n)).ok_or_else(|| {
                bad(
                    "DATA",
                    format!(
                        "the section holds {} bytes, but {} x {} heights need {needed}",
                        body.len(),
                        g.cols,
                        g.rows
                    ),
                )
            })?;
            let values =
                f64_values(heights).map(|v| if v == g.blank || surfer_blank(v) { f64::NAN } else { v }).collect();
            let origin = Point2::new(g.x_ll - g.dx / 2.0, g.y_ll - g.dy / 2.0);
            return Ok(Grid::new(g.cols as usize, g.rows as usize, g.dx, g.dy, origin, values)?);
        }
    }
    Err(bad(if info.is_some() { "DATA" } else { "GRID" }, "the section is missing".into()))
}

/// Writes a grid as a Surfer 7 binary grid (DSRB, version 1).
///
/// # Arguments
/// * `grid` - the grid; heights are stored as `f64`, no-data as `1.70141e38`.
///
/// # Returns
/// The file's bytes: `DSRB`, `GRID` and `DATA` sections. Reading them back gives the
/// same heights exactly (heights at or above `1.7e38` would read as blank).
pub fn write_dsrb(grid: &Grid) -> Vec<u8> {
    let mut out = Vec::with_capacity(120 + grid.len() * 8);
    fn push_i32(out: &mut Vec<u8>, v: i32) {
        out.extend_from_slice(&v.to_le_bytes());
    }
    push_i32(&mut out, TAG_DSRB);
    push_i32(&mut out, 4);
    push_i32(&mut out, 1);
    push_i32(&mut out, TAG_GRID);
    push_i32(&mut out, 72);
    push_i32(&mut out, i32::try_from(grid.rows()).unwrap_or(i32::MAX));
    push_i32(&mut out, i32::try_from(grid.cols()).unwrap_or(i32::MAX));
    let ll = grid.cell_center(0, 0);
    let (zlo, zhi) = z_limits(grid);
    for v in [ll.x, ll.y, grid.dx(), grid.dy(), zlo, zhi, 0.0, SURFER_BLANK] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    push_i32(&mut out, TAG_DATA);
    push_i32(&mut out, i32::try_from(grid.len() * 8).unwrap_or(i32::MAX));
    for &h in grid.heights() {
        out.extend_from_slice(&(if h.is_nan() { SURFER_BLANK } else { h }).to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_sections_are_skipped_and_rotation_refused() {
        let g = Grid::new(2, 2, 3.0, 4.0, Point2::new(1.0, 2.0), vec![1.0, 2.0, f64::NAN, 4.5]).unwrap();
        let bytes = write_dsrb(&g);
        // insert an unknown 8-byte section after the header
        let mut with_extra = bytes[..12].to_vec();
        with_extra.extend_from_slice(b"FLTI");
        with_extra.extend_from_slice(&8i32.to_le_bytes());
        with_extra.extend_from_slice(&[0u8; 8]);
        with_extra.extend_from_slice(&bytes[12..]);
        let back = read(&with_extra, &ReadLimits::default()).unwrap();
        assert_eq!(back.heights()[3], 4.5);
        assert!(back.heights()[2].is_nan());
        assert!((back.origin() - g.origin()).norm() < 1e-12);
        let mut rotated = bytes.clone();
        let at = 12 + 8 + 8 + 6 * 8; // rotation field
        rotated[at..at + 8].copy_from_slice(&30.0f64.to_le_bytes());
        assert!(matches!(read(&rotated, &ReadLimits::default()), Err(FormatError::Unsupported { .. })));
    }
}
