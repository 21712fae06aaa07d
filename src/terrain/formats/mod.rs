//! Terrain file formats: detection, readers and writers.
//!
//! Readers take the file's bytes (the core does no I/O) and return a checked
//! [`Grid`] in the crate's convention (row 0 south, origin the lower-left corner of
//! the lower-left cell, `NaN` no-data). Supported:
//!
//! | format | reader | writer |
//! |---|---|---|
//! | ESRI ASCII grid (`.asc`) | [`read_terrain`] | [`write_esri_ascii`] |
//! | Surfer 6 text (DSAA) | [`read_terrain`] | [`write_dsaa`] |
//! | Surfer 6 binary (DSBB) | [`read_terrain`] | [`write_dsbb`] |
//! | Surfer 7 binary (DSRB) | [`read_terrain`] | [`write_dsrb`] |
//! | single-band GeoTIFF | [`read_terrain`] | [`write_geotiff_f32`] |
//!
//! Every reader refuses a declared size above [`ReadLimits::max_cells`] before it
//! allocates, never panics, and reports what is wrong and where in a
//! [`FormatError`] whose message can be shown to an end user as is.
//! A grid with a CRS (a GeoTIFF's GeoKeys, or one given for a format that carries
//! none) is placed in metres in its planning frame (see [`crate::terrain::crs`]).

mod bytes;
mod dsaa;
mod dsbb;
mod dsrb;
mod esri;
mod geotiff;
mod geotiff_write;
mod text;

use std::fmt;

use serde::{Deserialize, Serialize};

use super::crs::{CrsError, TerrainCrs};
use super::grid::{Grid, GridError};
use super::place::place;

pub use dsaa::write_dsaa;
pub use dsbb::write_dsbb;
pub use dsrb::write_dsrb;
pub use esri::write_esri_ascii;
pub use geotiff_write::write_geotiff_f32;

/// A terrain file format.
///
/// Serialises (and deserialises) as `"esri_ascii"`, `"surfer_dsaa"`, `"surfer_dsbb"`, `"surfer_dsrb"`,
/// `"geotiff"` (see [`TerrainFormat::name`]); displays as a human-readable name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainFormat {
    /// ESRI ASCII grid (`.asc`, GDAL "AAIGrid").
    EsriAscii,
    /// Surfer 6 text grid, `DSAA` (GDAL "GSAG").
    SurferDsaa,
    /// Surfer 6 binary grid, `DSBB` (GDAL "GSBG").
    SurferDsbb,
    /// Surfer 7 binary grid, `DSRB` (GDAL "GS7BG").
    SurferDsrb,
    /// Single-band GeoTIFF.
    #[serde(rename = "geotiff")]
    GeoTiff,
}

impl TerrainFormat {
    /// Every format, in a fixed order.
    pub const ALL: [TerrainFormat; 5] = [
        TerrainFormat::EsriAscii,
        TerrainFormat::SurferDsaa,
        TerrainFormat::SurferDsbb,
        TerrainFormat::SurferDsrb,
        TerrainFormat::GeoTiff,
    ];

    /// The format's stable identifier, as serialised: e.g. `"surfer_dsaa"`.
    pub fn name(&self) -> &'static str {
        match self {
            TerrainFormat::EsriAscii => "esri_ascii",
            TerrainFormat::SurferDsaa => "surfer_dsaa",
            TerrainFormat::SurferDsbb => "surfer_dsbb",
            TerrainFormat::SurferDsrb => "surfer_dsrb",
            TerrainFormat::GeoTiff => "geotiff",
        }
    }

    /// A name for people, used in error messages: e.g. `"Surfer 6 text grid (DSAA)"`.
    pub fn label(&self) -> &'static str {
        match self {
            TerrainFormat::EsriAscii => "ESRI ASCII grid",
            TerrainFormat::SurferDsaa => "Surfer 6 text grid (DSAA)",
            TerrainFormat::SurferDsbb => "Surfer 6 binary grid (DSBB)",
            TerrainFormat::SurferDsrb => "Surfer 7 binary grid (DSRB)",
            TerrainFormat::GeoTiff => "GeoTIFF",
        }
    }
}

impl fmt::Display for TerrainFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Limits a reader enforces on untrusted input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// The largest number of cells (`cols * rows`) accepted; a file declaring more
    /// is refused before anything is allocated. Default [`DEFAULT_MAX_CELLS`].
    pub max_cells: u64,
}

/// The default largest terrain, cells: 120 M, room for a 10 km square at 1 m (100 M
/// cells) or a 10,080-cell square (docs/large-terrains.md: planned in under 10 s
/// and 4 GiB on 2 cores).
pub const DEFAULT_MAX_CELLS: u64 = 120_000_000;

impl Default for ReadLimits {
    fn default() -> ReadLimits {
        ReadLimits { max_cells: DEFAULT_MAX_CELLS }
    }
}

/// Why a terrain file could not be read (or written). Messages say what and where
/// and are meant to be shown to an end user verbatim.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormatError {
    /// The bytes are none of the supported formats.
    #[error(
        "unrecognised terrain file: expected an ESRI ASCII grid, a Surfer grid (DSAA, DSBB or DSRB) \
         or a GeoTIFF"
    )]
    UnknownFormat,
    /// A text format has a malformed token or line.
    #[error("{format}, line {line}: {message}")]
    Syntax {
        /// The format being read.
        format: TerrainFormat,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A header field is missing, duplicated or has an impossible value.
    #[error("{format}: header field `{field}`: {message}")]
    BadHeader {
        /// The format being read.
        format: TerrainFormat,
        /// The field's name as the format spells it.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A binary file ends before a structure it declares.
    #[error(
        "{format}: the file is truncated: {what} at byte {offset} needs {needed} bytes, \
         but only {available} remain"
    )]
    Truncated {
        /// The format being read.
        format: TerrainFormat,
        /// Byte offset where the structure starts.
        offset: u64,
        /// Bytes the structure needs.
        needed: u64,
        /// Bytes left in the file from `offset`.
        available: u64,
        /// What was being read, e.g. `"the heights"`.
        what: &'static str,
    },
    /// A text format holds fewer or more heights than its header declares.
    #[error("{format}: the header declares {expected} heights but the file holds {found}")]
    ValueCount {
        /// The format being read.
        format: TerrainFormat,
        /// `cols * rows`.
        expected: u64,
        /// Heights present (when more, counting stops at the first extra one).
        found: u64,
    },
    /// The file is valid but uses a feature this reader does not support.
    #[error("{format}: unsupported: {message}")]
    Unsupported {
        /// The format being read.
        format: TerrainFormat,
        /// What is not supported.
        message: String,
    },
    /// The file's structure is damaged (reported by a decoder).
    #[error("{format}: the file is damaged or invalid: {message}")]
    Malformed {
        /// The format being read.
        format: TerrainFormat,
        /// The decoder's explanation.
        message: String,
    },
    /// The data do not make a valid grid (too many cells, no cells, all no-data...).
    #[error("invalid terrain grid: {0}")]
    Grid(#[from] GridError),
    /// The CRS (named by the file or given) is unknown, unsupported or
    /// contradictory, or the grid cannot be placed in it.
    #[error("{0}")]
    Crs(#[from] CrsError),
}

/// Identifies a terrain format from the file's leading bytes (never its name).
///
/// # Arguments
/// * `bytes` - the file's contents (only the first few hundred bytes are looked at).
///
/// # Returns
/// The format, or `None` when the bytes match none.
pub fn detect_format(bytes: &[u8]) -> Option<TerrainFormat> {
    match bytes.get(..4) {
        Some(b"II*\0" | b"MM\0*" | b"II+\0" | b"MM\0+") => return Some(TerrainFormat::GeoTiff),
        Some(b"DSBB") => return Some(TerrainFormat::SurferDsbb),
        Some(b"DSRB") => return Some(TerrainFormat::SurferDsrb),
        _ => {}
    }
    let text = text::strip_bom(bytes);
    let head = &text[..text.len().min(256)];
    let first = head.split(|b| b.is_ascii_whitespace()).find(|t| !t.is_empty()).unwrap_or_default();
    if first == b"DSAA" {
        return Some(TerrainFormat::SurferDsaa);
    }
    let lower = first.to_ascii_lowercase();
    esri::HEADER_KEYS.iter().any(|k| k.as_bytes() == lower.as_slice()).then_some(TerrainFormat::EsriAscii)
}

/// Reads a terrain file in any supported format.
///
/// # Arguments
/// * `bytes` - the file's contents.
/// * `limits` - the limits to enforce (see [`ReadLimits`]).
///
/// # Returns
/// The checked grid (in metres; a geographic GeoTIFF is projected, see
/// [`crate::terrain::geo`]) and the detected format.
///
/// # Errors
/// [`FormatError::UnknownFormat`] when [`detect_format`] finds nothing; otherwise the
/// format's reader's error: syntax, header, truncation, unsupported feature, or
/// [`FormatError::Grid`] (e.g. [`GridError::TooManyCells`], [`GridError::AllNoData`],
/// [`GridError::InfiniteHeight`], or [`GridError::Geometry`] when the grid, after any
/// projection, breaks a bound of [`crate::terrain::grid::check_cell_geometry`]).
///
/// # Example
/// ```
/// use uav_planner::terrain::formats::{ReadLimits, TerrainFormat, read_terrain};
/// let asc = b"ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\nNODATA_value -9999\n\
///             3 4\n1 -9999\n";
/// let (grid, format) = read_terrain(asc, &ReadLimits::default()).unwrap();
/// assert_eq!(format, TerrainFormat::EsriAscii);
/// assert_eq!(grid.get(0, 0), Some(1.0)); // row 0 is south: the last line of the file
/// assert_eq!(grid.get(1, 0), None);
/// ```
pub fn read_terrain(bytes: &[u8], limits: &ReadLimits) -> Result<(Grid, TerrainFormat), FormatError> {
    read_terrain_in(bytes, limits, None)
}

/// [`read_terrain`] with a CRS given for the file (at upload): the grid's
/// coordinates and heights are in it (for a format that names no CRS) or it must be
/// the file's own (a GeoTIFF).
///
/// # Errors
/// As [`read_terrain`]; [`FormatError::Crs`] ([`CrsError::Contradiction`]) when the
/// file names a different CRS.
pub fn read_terrain_in(
    bytes: &[u8],
    limits: &ReadLimits,
    given: Option<&TerrainCrs>,
) -> Result<(Grid, TerrainFormat), FormatError> {
    let format = detect_format(bytes).ok_or(FormatError::UnknownFormat)?;
    Ok((read_as(bytes, format, limits, given)?, format))
}

/// Reads a terrain file with one given format's reader, without detection (the
/// fuzz targets drive each reader this way; [`read_terrain`] dispatches here), and
/// checks the grid's cell geometry.
///
/// # Errors
/// The reader's [`FormatError`], as for [`read_terrain`] (never
/// [`FormatError::UnknownFormat`]).
pub fn read_terrain_as(bytes: &[u8], format: TerrainFormat, limits: &ReadLimits) -> Result<Grid, FormatError> {
    read_as(bytes, format, limits, None)
}

fn read_as(
    bytes: &[u8],
    format: TerrainFormat,
    limits: &ReadLimits,
    given: Option<&TerrainCrs>,
) -> Result<Grid, FormatError> {
    let (grid, file_crs) = match format {
        TerrainFormat::EsriAscii => (esri::read(bytes, limits)?, None),
        TerrainFormat::SurferDsaa => (dsaa::read(bytes, limits)?, None),
        TerrainFormat::SurferDsbb => (dsbb::read(bytes, limits)?, None),
        TerrainFormat::SurferDsrb => (dsrb::read(bytes, limits)?, None),
        TerrainFormat::GeoTiff => geotiff::read(bytes, limits)?,
    };
    let grid = match resolve_crs(file_crs, given)? {
        Some(crs) => place(&grid, &crs)?,
        None => grid,
    };
    grid.check_geometry().map_err(|e| FormatError::Grid(e.into()))?;
    Ok(grid)
}

/// The CRS to place a grid in: the file's, which a given one must match (a given
/// vertical CRS completes a file that names none), or the given one.
fn resolve_crs(file: Option<TerrainCrs>, given: Option<&TerrainCrs>) -> Result<Option<TerrainCrs>, CrsError> {
    match (file, given) {
        (Some(f), Some(g)) => {
            let vertical_differs = f.vertical.is_some() && g.vertical.is_some() && f.vertical != g.vertical;
            if f.horizontal != g.horizontal || vertical_differs {
                return Err(CrsError::Contradiction { given: g.name(), file: f.name() });
            }
            let mut f = f;
            if f.vertical.is_none() && g.vertical.is_some() {
                (f.vertical, f.height_unit) = (g.vertical, g.height_unit);
            }
            Ok(Some(f))
        }
        (f, g) => Ok(f.or_else(|| g.cloned())),
    }
}

/// Bytes of decoded buffers alive at once per cell while [`read_terrain`] reads a
/// format: the `f64` heights, plus a second copy for the formats stored north
/// first (flipped). A GeoTIFF is decoded chunk by chunk straight into its heights
/// (8 bytes a cell and a strip or tile per thread); it keeps the 16 it was
/// budgeted before, as the decode budget and ratio documented (docs/operations.md).
fn decoded_bytes_per_cell(format: TerrainFormat) -> u64 {
    match format {
        TerrainFormat::GeoTiff | TerrainFormat::EsriAscii => 16,
        TerrainFormat::SurferDsaa | TerrainFormat::SurferDsbb | TerrainFormat::SurferDsrb => 8,
    }
}

/// An upper bound of the memory [`read_terrain`] allocates for `bytes` beyond the
/// bytes themselves: the cells the header declares (a GeoTIFF's width x height
/// before anything is decompressed; for the other formats no more than the body
/// can hold) times the decoded bytes per cell. Zero when the header declares more
/// than `limits.max_cells` or cannot be read: the reader then refuses the file
/// before allocating. Lets a caller budget concurrent decodes before it starts one.
///
/// Complexity: reads the header only.
pub fn decode_footprint(bytes: &[u8], limits: &ReadLimits) -> u64 {
    let Some(format) = detect_format(bytes) else { return 0 };
    let len = bytes.len() as u64;
    let (declared, body_bound) = match format {
        TerrainFormat::EsriAscii => (esri::declared_cells(bytes), len / 2 + 1),
        TerrainFormat::SurferDsaa => (dsaa::declared_cells(bytes), len / 2 + 1),
        TerrainFormat::SurferDsbb => (dsbb::declared_cells(bytes), len / 4),
        TerrainFormat::SurferDsrb => (dsrb::declared_cells(bytes), len / 8),
        TerrainFormat::GeoTiff => (geotiff::declared_cells(bytes), u64::MAX),
    };
    match declared {
        Some(cells) if cells <= limits.max_cells => {
            cells.min(body_bound).saturating_mul(decoded_bytes_per_cell(format))
        }
        _ => 0,
    }
}

/// The value at or above which Surfer treats a height as blank (no-data).
pub const SURFER_BLANK_MIN: f64 = 1.7e38;
/// The blank value the Surfer writers use.
pub const SURFER_BLANK: f64 = 1.701_41e38;

/// Whether a Surfer height is blank: `NaN`, or finite and at least
/// [`SURFER_BLANK_MIN`]. Infinities are not blank (the grid refuses them).
fn surfer_blank(v: f64) -> bool {
    v.is_nan() || (v.is_finite() && v >= SURFER_BLANK_MIN)
}

/// Rows in a file stored north first, flipped to the crate's south-first order,
/// in place (no second full-size buffer).
fn flip_rows(mut values: Vec<f64>, cols: usize) -> Vec<f64> {
    if cols == 0 {
        return values;
    }
    let rows = values.len() / cols;
    let (south, north) = values.split_at_mut(rows / 2 * cols);
    let north = &mut north[(rows % 2) * cols..];
    for (a, b) in south.chunks_exact_mut(cols).zip(north.chunks_exact_mut(cols).rev()) {
        a.swap_with_slice(b);
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_serialise_as_snake_case_names() {
        for f in TerrainFormat::ALL {
            let json = serde_json::to_string(&f).unwrap();
            assert_eq!(json, format!("\"{}\"", f.name()));
            assert_eq!(serde_json::from_str::<TerrainFormat>(&json).unwrap(), f);
        }
        assert_eq!(TerrainFormat::GeoTiff.name(), "geotiff");
        assert_eq!(TerrainFormat::SurferDsrb.to_string(), "Surfer 7 binary grid (DSRB)");
    }

    #[test]
    fn the_decode_footprint_counts_declared_cells_of_every_variant() {
        let fixtures: [(&[u8], u64); 6] = [
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm.tif"), 16), // float32, deflate tiles
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm-int16.tif"), 16), // int16, LZW strips
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm.asc"), 16),
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm-dsaa.grd"), 8),
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm-dsbb.grd"), 8),
            (include_bytes!("../../../tests/fixtures/dem/ridge-utm-dsrb.grd"), 8),
        ];
        for (i, (bytes, per_cell)) in fixtures.into_iter().enumerate() {
            assert_eq!(decode_footprint(bytes, &ReadLimits::default()), 73 * 51 * per_cell, "fixture {i}");
            // over the cell limit the reader refuses before allocating
            assert_eq!(decode_footprint(bytes, &ReadLimits { max_cells: 1000 }), 0, "fixture {i}");
        }
        // a short text body cannot make a large declared size count
        let asc = b"ncols 1000\nnrows 1000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n";
        assert!(decode_footprint(asc, &ReadLimits::default()) <= (asc.len() as u64 / 2 + 1) * 16);
        assert_eq!(decode_footprint(b"hello", &ReadLimits::default()), 0);
    }

    #[test]
    fn detection_looks_at_bytes_only() {
        assert_eq!(detect_format(b"\xEF\xBB\xBF\r\n  NCOLS 3"), Some(TerrainFormat::EsriAscii));
        assert_eq!(detect_format(b"DSAA\r\n2 2"), Some(TerrainFormat::SurferDsaa));
        assert_eq!(detect_format(b"MM\0*\0\0\0\x08"), Some(TerrainFormat::GeoTiff));
        assert_eq!(detect_format(b"DSA"), None);
        assert_eq!(detect_format(b"ncolsx 3"), None);
    }
}
