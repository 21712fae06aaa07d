//! Surfer 6 text grid (DSAA).
//!
//! ```text
//! DSAA
//! nx ny
//! xlo xhi
//! ylo yhi
//! zlo zhi
//! heights, nx per row, south row first
//! ```
//!
//! `xlo..xhi` and `ylo..yhi` are the outermost *nodes* (cell centres), so
//! `dx = (xhi - xlo) / (nx - 1)` and the lower-left corner is `xlo - dx / 2`. A height
//! at or above `1.7e38` is blank (no-data).

use std::fmt::Write as _;

use super::esri::fmt_num;
use super::text::{self, Tokens};
use super::{FormatError, ReadLimits, SURFER_BLANK, TerrainFormat, surfer_blank};
use crate::terrain::grid::{Grid, Point2};

const FORMAT: TerrainFormat = TerrainFormat::SurferDsaa;

/// The next header token, which must be a number.
fn number(tokens: &mut Tokens<'_>, field: &str) -> Result<f64, FormatError> {
    let line = tokens.line();
    let (line, tok) = tokens.next_token().ok_or_else(|| FormatError::Syntax {
        format: FORMAT,
        line,
        message: format!("the file ends before the header field `{field}`"),
    })?;
    text::parse_f64(tok).filter(|v| v.is_finite()).ok_or_else(|| FormatError::Syntax {
        format: FORMAT,
        line,
        message: format!("header field `{field}`: `{}` is not a finite number", text::show(tok)),
    })
}

/// The next header token, which must be a count.
fn count(tokens: &mut Tokens<'_>, field: &str) -> Result<u64, FormatError> {
    let line = tokens.line();
    let (line, tok) = tokens.next_token().ok_or_else(|| FormatError::Syntax {
        format: FORMAT,
        line,
        message: format!("the file ends before the header field `{field}`"),
    })?;
    text::parse_count(tok).ok_or_else(|| FormatError::BadHeader {
        format: FORMAT,
        field: field.to_string(),
        message: format!("`{}` (line {line}) is not a non-negative whole number", text::show(tok)),
    })
}

/// Cell size and lower-left corner from an axis's node range.
///
/// # Errors
/// [`FormatError::BadHeader`] when there are fewer than two nodes or `hi <= lo`.
pub(super) fn axis_from_nodes(
    format: TerrainFormat,
    field: &str,
    n: u64,
    lo: f64,
    hi: f64,
) -> Result<(f64, f64), FormatError> {
    let bad = |message: String| FormatError::BadHeader { format, field: field.to_string(), message };
    if n < 2 {
        return Err(bad(format!("{n} node(s) cannot give a cell size; at least 2 are needed")));
    }
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(bad(format!("the range {lo} .. {hi} must increase")));
    }
    let d = (hi - lo) / (n - 1) as f64;
    Ok((d, lo - d / 2.0))
}

/// `nx * ny` as the header declares it, `None` when it is unreadable (then [`read`]
/// fails before it allocates anything).
pub(super) fn declared_cells(bytes: &[u8]) -> Option<u64> {
    let mut tokens = Tokens::new(bytes);
    tokens.next_token().filter(|(_, t)| *t == b"DSAA")?;
    Some(count(&mut tokens, "nx").ok()?.saturating_mul(count(&mut tokens, "ny").ok()?))
}

/// Reads a DSAA grid.
///
/// # Errors
/// [`FormatError::Syntax`] (with the line), [`FormatError::BadHeader`],
/// [`FormatError::ValueCount`], or [`FormatError::Grid`].
pub(super) fn read(bytes: &[u8], limits: &ReadLimits) -> Result<Grid, FormatError> {
    let mut tokens = Tokens::new(bytes);
    match tokens.next_token() {
        Some((_, b"DSAA")) => {}
        _ => {
            return Err(FormatError::Syntax {
                format: FORMAT,
                line: 1,
                message: "the file must start with `DSAA`".into(),
            });
        }
    }
    let nx = count(&mut tokens, "nx")?;
    let ny = count(&mut tokens, "ny")?;
    let xlo = number(&mut tokens, "xlo")?;
    let xhi = number(&mut tokens, "xhi")?;
    let ylo = number(&mut tokens, "ylo")?;
    let yhi = number(&mut tokens, "yhi")?;
    number(&mut tokens, "zlo")?;
    number(&mut tokens, "zhi")?;
    Grid::check_size(nx, ny, limits.max_cells)?;
    let (dx, x0) = axis_from_nodes(FORMAT, "xlo xhi", nx, xlo, xhi)?;
    let (dy, y0) = axis_from_nodes(FORMAT, "ylo yhi", ny, ylo, yhi)?;
    let (cols, rows) = (nx as usize, ny as usize);
    let values = text::read_values(&mut tokens, cols.saturating_mul(rows), FORMAT, surfer_blank)?;
    Ok(Grid::new(cols, rows, dx, dy, Point2::new(x0, y0), values)?)
}

/// Node ranges `(xlo, xhi, ylo, yhi)` of a grid (outermost cell centres).
pub(super) fn node_ranges(grid: &Grid) -> (f64, f64, f64, f64) {
    let lo = grid.cell_center(0, 0);
    let hi = grid.cell_center(grid.cols().saturating_sub(1), grid.rows().saturating_sub(1));
    (lo.x, hi.x, lo.y, hi.y)
}

/// Lowest and highest valid height, `0, 0` never happening for a checked grid.
pub(super) fn z_limits(grid: &Grid) -> (f64, f64) {
    let (lo, hi) = grid.z_range();
    if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) }
}

/// Writes a grid as a Surfer 6 text grid (DSAA).
///
/// # Arguments
/// * `grid` - the grid. DSAA stores node ranges, so a grid with a single column or
///   row is written but cannot be read back (its cell size is lost).
///
/// # Returns
/// The file's text, south row first, no-data as `1.70141e38`, heights in full
/// precision (heights at or above `1.7e38` would read back as blank).
pub fn write_dsaa(grid: &Grid) -> String {
    let mut out = String::with_capacity(grid.len() * 8 + 200);
    let (xlo, xhi, ylo, yhi) = node_ranges(grid);
    let (zlo, zhi) = z_limits(grid);
    let _ = writeln!(out, "DSAA\n{} {}", grid.cols(), grid.rows());
    for (a, b) in [(xlo, xhi), (ylo, yhi), (zlo, zhi)] {
        fmt_num(&mut out, a);
        out.push(' ');
        fmt_num(&mut out, b);
        out.push('\n');
    }
    for row in grid.heights().chunks(grid.cols().max(1)) {
        for (i, &h) in row.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            fmt_num(&mut out, if h.is_nan() { SURFER_BLANK } else { h });
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_are_cell_centres() {
        let src = b"DSAA\n3 2\n10 30\n100 120\n0 5\n1 2 3\n4 5 1.70141e38\n";
        let g = read(src, &ReadLimits::default()).unwrap();
        assert_eq!((g.dx(), g.dy()), (10.0, 20.0));
        assert_eq!(g.origin(), Point2::new(5.0, 90.0));
        assert_eq!(g.get(0, 0), Some(1.0)); // first row is south
        assert_eq!(g.get(2, 1), None);
    }

    #[test]
    fn a_single_node_axis_is_refused() {
        let src = b"DSAA\n1 2\n10 10\n100 120\n0 5\n1\n2\n";
        let e = read(src, &ReadLimits::default()).unwrap_err();
        assert!(matches!(e, FormatError::BadHeader { .. }), "{e}");
        let short = b"DSAA\n2 2\n0 1\n0 1\n0 5\n1 2 3\n";
        assert!(matches!(read(short, &ReadLimits::default()), Err(FormatError::ValueCount { found: 3, .. })));
    }
}
