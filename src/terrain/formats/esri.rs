//! ESRI ASCII grid (`.asc`): a `key value` header, then rows of heights, north first.
//!
//! Header keys are case-insensitive and may come in any order: `ncols`, `nrows`,
//! `xllcorner` or `xllcenter`, `yllcorner` or `yllcenter`, `cellsize` or `dx` and
//! `dy`, and optionally `NODATA_value`. Heights are separated by any whitespace and
//! may span lines.

use std::fmt::Write as _;

use super::text::{self, Tokens};
use super::{FormatError, ReadLimits, TerrainFormat, flip_rows};
use crate::terrain::grid::{Grid, Point2};

const FORMAT: TerrainFormat = TerrainFormat::EsriAscii;

/// The header keys, lower case.
pub(super) const HEADER_KEYS: [&str; 10] =
    ["ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "dx", "dy", "nodata_value"];

/// The header's values, indexed like [`HEADER_KEYS`].
struct Header {
    values: [Option<(usize, f64, u64)>; HEADER_KEYS.len()],
}

impl Header {
    fn get(&self, key: &str) -> Option<f64> {
        let i = HEADER_KEYS.iter().position(|k| *k == key)?;
        self.values.get(i).copied().flatten().map(|(_, v, _)| v)
    }

    fn count(&self, key: &str) -> Result<u64, FormatError> {
        let i = HEADER_KEYS.iter().position(|k| *k == key).unwrap_or(0);
        match self.values.get(i).copied().flatten() {
            Some((_, _, n)) => Ok(n),
            None => Err(bad(key, "is missing".into())),
        }
    }
}

fn bad(field: &str, message: String) -> FormatError {
    FormatError::BadHeader { format: FORMAT, field: field.to_string(), message }
}

/// Reads the header lines, stopping at the first numeric token.
fn read_header(tokens: &mut Tokens<'_>) -> Result<Header, FormatError> {
    let mut header = Header { values: [None; HEADER_KEYS.len()] };
    while let Some((line, tok)) = tokens.peek() {
        if text::parse_f64(tok).is_some() {
            break;
        }
        let key = tok.to_ascii_lowercase();
        let Some(i) = HEADER_KEYS.iter().position(|k| k.as_bytes() == key.as_slice()) else {
            return Err(FormatError::Syntax {
                format: FORMAT,
                line,
                message: format!("`{}` is not a header key or a height", text::show(tok)),
            });
        };
        tokens.next_token();
        let name = HEADER_KEYS.get(i).copied().unwrap_or_default();
        let value = match tokens.next_token() {
            Some((_, v)) => v,
            None => {
                return Err(FormatError::Syntax { format: FORMAT, line, message: format!("`{name}` has no value") });
            }
        };
        let Some(num) = text::parse_f64(value) else {
            return Err(FormatError::Syntax {
                format: FORMAT,
                line,
                message: format!("the value `{}` of `{name}` is not a number", text::show(value)),
            });
        };
        let slot = header.values.get_mut(i).ok_or_else(|| bad(name, "internal".into()))?;
        if let Some((first, _, _)) = slot {
            return Err(bad(name, format!("appears twice (lines {first} and {line})")));
        }
        *slot = Some((line, num, text::parse_count(value).unwrap_or(u64::MAX)));
    }
    Ok(header)
}

/// One coordinate of the lower-left corner from `*corner` or `*center`.
fn corner(h: &Header, axis: &str, cell: f64) -> Result<f64, FormatError> {
    let (c, m) = (format!("{axis}llcorner"), format!("{axis}llcenter"));
    match (h.get(&c), h.get(&m)) {
        (Some(_), Some(_)) => Err(bad(&c, format!("cannot be given together with `{m}`"))),
        (Some(v), None) => Ok(v),
        (None, Some(v)) => Ok(v - cell / 2.0),
        (None, None) => Err(bad(&c, format!("is missing (give `{c}` or `{m}`)"))),
    }
}

/// `ncols * nrows` as the header declares it, `None` when the header is unreadable
/// (then [`read`] fails before it allocates anything).
pub(super) fn declared_cells(bytes: &[u8]) -> Option<u64> {
    let h = read_header(&mut Tokens::new(bytes)).ok()?;
    Some(h.count("ncols").ok()?.saturating_mul(h.count("nrows").ok()?))
}

/// Reads an ESRI ASCII grid.
///
/// # Errors
/// [`FormatError::Syntax`] (with the line), [`FormatError::BadHeader`],
/// [`FormatError::ValueCount`], or [`FormatError::Grid`].
pub(super) fn read(bytes: &[u8], limits: &ReadLimits) -> Result<Grid, FormatError> {
    let mut tokens = Tokens::new(bytes);
    let h = read_header(&mut tokens)?;
    let cols = h.count("ncols")?;
    let rows = h.count("nrows")?;
    for (key, n) in [("ncols", cols), ("nrows", rows)] {
        if n == u64::MAX {
            return Err(bad(key, "must be a whole number".into()));
        }
    }
    let (dx, dy) = match (h.get("cellsize"), h.get("dx"), h.get("dy")) {
        (Some(c), None, None) => (c, c),
        (None, Some(dx), Some(dy)) => (dx, dy),
        (Some(_), _, _) => {
            return Err(bad("cellsize", "cannot be given together with `dx`/`dy`".into()));
        }
        (None, None, None) => {
            return Err(bad("cellsize", "is missing (give `cellsize` or `dx` and `dy`)".into()));
        }
        (None, _, _) => return Err(bad("dx", "`dx` and `dy` must both be given".into())),
    };
    let x0 = corner(&h, "x", dx)?;
    let y0 = corner(&h, "y", dy)?;
    Grid::check_size(cols, rows, limits.max_cells)?;
    let (cols, rows) = (cols as usize, rows as usize);
    let nodata = h.get("nodata_value");
    if tokens.peek().is_none() {
        let line = tokens.line();
        return Err(FormatError::Syntax {
            format: FORMAT,
            line,
            message: "the file has a header but no heights".into(),
        });
    }
    let values = text::read_values(&mut tokens, cols.saturating_mul(rows), FORMAT, |v| Some(v) == nodata)?;
    let grid = Grid::new(cols, rows, dx, dy, Point2::new(x0, y0), flip_rows(values, cols))?;
    Ok(grid)
}

/// Formats a height so that it parses back to the same `f64`, compactly.
pub(super) fn fmt_num(out: &mut String, v: f64) {
    let a = v.abs();
    let _ = if a != 0.0 && !(1e-5..1e15).contains(&a) { write!(out, "{v:e}") } else { write!(out, "{v}") };
}

/// A no-data marker no valid height uses: `-9999` unless taken.
fn pick_nodata(grid: &Grid) -> f64 {
    let used = |c: f64| grid.heights().contains(&c);
    let mut c = -9999.0;
    while used(c) && c > -1e300 {
        c = c * 10.0 - 9.0;
    }
    c
}

/// Writes a grid as an ESRI ASCII grid.
///
/// # Arguments
/// * `grid` - the grid.
///
/// # Returns
/// The file's text: `ncols`, `nrows`, `xllcorner`, `yllcorner`, `cellsize` (or `dx`
/// and `dy` when the cells are not square), `NODATA_value` (`-9999`, or another
/// unused value if a height is `-9999`), then one line per row, north first. Heights
/// are written in full precision, so reading the text back gives the same `f64`s.
pub fn write_esri_ascii(grid: &Grid) -> String {
    let mut out = String::with_capacity(grid.len() * 8 + 200);
    let o = grid.origin();
    let _ = writeln!(out, "ncols        {}", grid.cols());
    let _ = writeln!(out, "nrows        {}", grid.rows());
    for (key, v) in [("xllcorner", o.x), ("yllcorner", o.y)] {
        out.push_str(key);
        out.push_str("    ");
        fmt_num(&mut out, v);
        out.push('\n');
    }
    let cells: &[(&str, f64)] = if grid.dx() == grid.dy() {
        &[("cellsize     ", grid.dx())]
    } else {
        &[("dx           ", grid.dx()), ("dy           ", grid.dy())]
    };
    for (key, v) in cells {
        out.push_str(key);
        fmt_num(&mut out, *v);
        out.push('\n');
    }
    let nodata = pick_nodata(grid);
    out.push_str("NODATA_value ");
    fmt_num(&mut out, nodata);
    out.push('\n');
    for row in grid.heights().chunks(grid.cols().max(1)).rev() {
        for (i, &h) in row.iter().enumerate() {
            if i > 0 {
                out.push(' ');
            }
            fmt_num(&mut out, if h.is_nan() { nodata } else { h });
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_in_any_order_and_case_with_centres() {
        let src = b"NROWS 2\nxllcenter 5\nNCols 3\nyllCenter 10\nCellSize 10\nnodata_value -1\n\
                    1 2 3\n4 -1\n6\n";
        let g = read(src, &ReadLimits::default()).unwrap();
        assert_eq!((g.cols(), g.rows()), (3, 2));
        assert_eq!(g.origin(), Point2::new(0.0, 5.0));
        // first data row is north: row 1
        assert_eq!(g.get(0, 1), Some(1.0));
        assert_eq!(g.get(1, 0), None);
        assert_eq!(g.get(2, 0), Some(6.0));
    }

    #[test]
    fn errors_carry_line_numbers() {
        let src = b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 x\n";
        match read(src, &ReadLimits::default()) {
            Err(FormatError::Syntax { line: 7, message, .. }) => assert!(message.contains("`x`"), "{message}"),
            other => panic!("{other:?}"),
        }
        let dup = b"ncols 2\nncols 2\n";
        assert!(matches!(read(dup, &ReadLimits::default()), Err(FormatError::BadHeader { .. })));
        let missing = b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3 4";
        let e = read(missing, &ReadLimits::default()).unwrap_err();
        assert!(e.to_string().contains("cellsize"), "{e}");
    }

    #[test]
    fn dx_dy_and_nodata_choice() {
        let h = vec![-9999.0, 1.0, f64::NAN, 2.0];
        let g = Grid::new(2, 2, 2.0, 3.0, Point2::new(-1.5, 1e7), h).unwrap();
        let s = write_esri_ascii(&g);
        assert!(s.contains("dx") && s.contains("NODATA_value -99999"), "{s}");
        let back = read(s.as_bytes(), &ReadLimits::default()).unwrap();
        assert_eq!(back.get(0, 0), Some(-9999.0));
        assert_eq!(back.nodata_count(), 1);
        assert_eq!((back.dx(), back.dy(), back.origin()), (2.0, 3.0, g.origin()));
    }
}
