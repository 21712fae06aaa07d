//! Single-band GeoTIFF, decoded with the `tiff` crate.
//!
//! Samples may be `f32`, `f64`, `i8`..`i64` or `u8`..`u64` (`f16` too), stripped or
//! tiled, in any compression the crate decodes. The georeference comes from
//! `ModelPixelScale` (33550) + `ModelTiepoint` (33922), or from an unrotated
//! `ModelTransformation` (34264). Pixel-is-area: the tiepoint is the upper-left corner
//! of the upper-left pixel (pixel-is-point, `GTRasterTypeGeoKey = 2`, is shifted by
//! half a cell, as GDAL does). TIFF row 0 is north and is flipped. `GDAL_NODATA`
//! (42113) marks no-data. The CRS comes from the GeoKeys (see [`file_crs`]); the
//! grid is returned in the file's units and placed in metres by
//! [`crate::terrain::place`].

use std::io::Cursor;
use std::panic::{AssertUnwindSafe, catch_unwind};

use tiff::decoder::{Decoder, Limits};
use tiff::tags::Tag;
use tiff::{ColorType, TiffError};

mod chunks;
#[cfg(test)]
mod tests;

use chunks::ChunkError;

use super::{FormatError, ReadLimits, TerrainFormat};
use crate::terrain::crs::{CrsError, LengthUnit, TerrainCrs};
use crate::terrain::grid::{Grid, Point2};

const FORMAT: TerrainFormat = TerrainFormat::GeoTiff;

/// The decoded raster and the tags that georeference it.
struct Raw {
    width: usize,
    height: usize,
    /// The heights, south row first, `NaN` at no-data.
    heights: Vec<f64>,
    pixel_scale: Option<Vec<f64>>,
    tiepoint: Option<Vec<f64>>,
    transform: Option<Vec<f64>>,
    geokeys: Vec<u16>,
    /// A `GDAL_NODATA` that is not a number (reported after the georeference).
    bad_nodata: Option<FormatError>,
}

fn unsupported(message: String) -> FormatError {
    FormatError::Unsupported { format: FORMAT, message }
}

fn bad(field: &str, message: String) -> FormatError {
    FormatError::BadHeader { format: FORMAT, field: field.to_string(), message }
}

/// Maps a decoder error to a [`FormatError`].
fn tiff_error(e: TiffError) -> FormatError {
    match e {
        TiffError::UnsupportedError(u) => unsupported(u.to_string()),
        TiffError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => FormatError::Malformed {
            format: FORMAT,
            message: "the file ends before the data its directory points to (truncated?)".into(),
        },
        TiffError::LimitsExceeded => FormatError::Malformed {
            format: FORMAT,
            message: "a structure in the file exceeds the decoder's limits".into(),
        },
        other => FormatError::Malformed { format: FORMAT, message: other.to_string() },
    }
}

/// `ImageWidth` and `ImageLength` of the first directory, read without the decoder
/// so the size is checked before anything is decoded. `None` when they cannot be
/// found this way (the decoder will then report the problem).
fn prescan_dimensions(b: &[u8]) -> Option<(u64, u64)> {
    let le = match b.get(..2)? {
        b"II" => true,
        b"MM" => false,
        _ => return None,
    };
    let uint = |at: usize, n: usize| -> Option<u64> {
        let s = b.get(at..at.checked_add(n)?)?;
        let it = s.iter().map(|&x| u64::from(x));
        Some(if le { it.rev().fold(0, |a, x| (a << 8) | x) } else { it.fold(0, |a, x| (a << 8) | x) })
    };
    let big = uint(2, 2)? == 43;
    let (ifd, count_len, entry_len, value_at) = if big { (uint(8, 8)?, 8, 20, 12) } else { (uint(4, 4)?, 2, 12, 8) };
    let ifd = usize::try_from(ifd).ok()?;
    let count = uint(ifd, count_len)?.min(4096) as usize;
    let (mut w, mut h) = (None, None);
    for i in 0..count {
        let e = ifd.checked_add(count_len)?.checked_add(i.checked_mul(entry_len)?)?;
        let (tag, ty) = (uint(e, 2)?, uint(e + 2, 2)?);
        let v = match ty {
            3 => uint(e + value_at, 2)?,
            4 => uint(e + value_at, 4)?,
            16 => uint(e + value_at, 8)?,
            _ => continue,
        };
        match tag {
            256 => w = Some(v),
            257 => h = Some(v),
            _ => {}
        }
    }
    Some((w?, h?))
}

/// `width * height` of the first image as both the pre-scan and the decoder see it
/// (the larger), `None` when the decoder cannot read the directory (then [`read`]
/// fails before it decodes anything).
pub(super) fn declared_cells(bytes: &[u8]) -> Option<u64> {
    let by_decoder = catch_unwind(|| {
        let mut d = Decoder::new(Cursor::new(bytes)).ok()?;
        d.dimensions().ok().map(|(w, h)| u64::from(w) * u64::from(h))
    })
    .ok()
    .flatten()?;
    let by_prescan = prescan_dimensions(bytes).map_or(0, |(w, h)| w.saturating_mul(h));
    Some(by_decoder.max(by_prescan))
}

/// A tag's value as `f64`s, if present.
fn f64_tag(d: &mut Decoder<Cursor<&[u8]>>, tag: Tag) -> Result<Option<Vec<f64>>, FormatError> {
    d.find_tag(tag).map_err(tiff_error)?.map(|v| v.into_f64_vec().map_err(tiff_error)).transpose()
}

/// Decodes the image and reads the GeoTIFF tags (the part that runs the crate).
fn decode(bytes: &[u8], limits: &ReadLimits) -> Result<Raw, FormatError> {
    let mut lim = Limits::default();
    let budget = usize::try_from(limits.max_cells.saturating_mul(8)).unwrap_or(usize::MAX);
    lim.decoding_buffer_size = budget.max(1 << 16);
    lim.intermediate_buffer_size = budget.max(1 << 16);
    let mut d = Decoder::new(Cursor::new(bytes)).map_err(tiff_error)?.with_limits(lim.clone());
    let (w, h) = d.dimensions().map_err(tiff_error)?;
    Grid::check_size(u64::from(w), u64::from(h), limits.max_cells)?;
    match d.colortype().map_err(tiff_error)? {
        ColorType::Gray(_) | ColorType::Multiband { num_samples: 1, .. } => {}
        ColorType::Multiband { num_samples, .. } => {
            return Err(unsupported(format!("the image has {num_samples} bands; a height raster has exactly one")));
        }
        other => {
            return Err(unsupported(format!("the image is {other:?}; a height raster is a single grey band")));
        }
    }
    let pixel_scale = f64_tag(&mut d, Tag::ModelPixelScaleTag)?;
    let tiepoint = f64_tag(&mut d, Tag::ModelTiepointTag)?;
    let transform = f64_tag(&mut d, Tag::ModelTransformationTag)?;
    let geokeys = match d.find_tag(Tag::GeoKeyDirectoryTag).map_err(tiff_error)? {
        Some(v) => v.into_u16_vec().map_err(tiff_error)?,
        None => Vec::new(),
    };
    let nodata = match d.find_tag(Tag::GdalNodata).map_err(tiff_error)? {
        Some(v) => Some(v.into_string().map_err(tiff_error)?),
        None => None,
    };
    let (nodata, bad_nodata) = match parse_nodata(nodata.as_deref()) {
        Ok(v) => (v, None),
        Err(e) => (None, Some(e)),
    };
    let (width, height) = (w as usize, h as usize);
    let heights = chunks::south_first_heights(bytes, &mut d, &lim, (width, height), nodata).map_err(|e| match e {
        ChunkError::Tiff(e) => tiff_error(e),
        ChunkError::SampleCount(n) => FormatError::Malformed {
            format: FORMAT,
            message: format!("decoded {n} samples for a {width} x {height} image"),
        },
        ChunkError::Reopen(message) => FormatError::Malformed { format: FORMAT, message },
    })?;
    Ok(Raw { width, height, heights, pixel_scale, tiepoint, transform, geokeys, bad_nodata })
}

/// A short GeoKey's value (keys stored in other tags are not needed here).
fn geokey(keys: &[u16], id: u16) -> Option<u16> {
    let n = usize::from(*keys.get(3)?);
    keys.get(4..)?.chunks_exact(4).take(n).find(|k| k[0] == id && k[1] == 0).map(|k| k[3])
}

/// Cell size and upper-left corner `(sx, sy, ulx, uly)` from the georeference tags.
fn placement(raw: &Raw) -> Result<(f64, f64, f64, f64), FormatError> {
    if let Some(t) = &raw.transform {
        let t = t.get(..8).ok_or_else(|| bad("ModelTransformation", format!("has {} values, 16 expected", t.len())))?;
        let (a, b, d, e, f, h) = (t[0], t[1], t[3], t[4], t[5], t[7]);
        if b != 0.0 || e != 0.0 {
            return Err(unsupported(
                "the raster is rotated or sheared (ModelTransformation); only north-up rasters are supported".into(),
            ));
        }
        if !(a > 0.0 && f < 0.0) {
            return Err(unsupported("the raster is not north-up (ModelTransformation is flipped)".into()));
        }
        return Ok((a, -f, d, h));
    }
    let (Some(ps), Some(tp)) = (&raw.pixel_scale, &raw.tiepoint) else {
        return Err(bad(
            "ModelPixelScale / ModelTiepoint",
            "the TIFF carries no georeference (ModelPixelScale and ModelTiepoint, or ModelTransformation)".into(),
        ));
    };
    let (Some(&sx), Some(&sy)) = (ps.first(), ps.get(1)) else {
        return Err(bad("ModelPixelScale", format!("has {} values, 3 expected", ps.len())));
    };
    let tp6 = tp.get(..6).ok_or_else(|| bad("ModelTiepoint", format!("has {} values, 6 expected", tp.len())))?;
    if !(sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0) {
        return Err(bad("ModelPixelScale", format!("the scale ({sx}, {sy}) must be finite and positive (north-up)")));
    }
    let (i, j, x, y) = (tp6[0], tp6[1], tp6[3], tp6[4]);
    let (mut ulx, mut uly) = (x - i * sx, y + j * sy);
    if geokey(&raw.geokeys, 1025) == Some(2) {
        // pixel-is-point: the tiepoint is the pixel's centre
        ulx -= sx / 2.0;
        uly += sy / 2.0;
    }
    Ok((sx, sy, ulx, uly))
}

/// The CRS the GeoKeys name (`None`: no CRS, a local frame).
///
/// `GTModelTypeGeoKey` 2 (geographic) needs `GeographicTypeGeoKey` (2048); otherwise
/// `ProjectedCSTypeGeoKey` (3072) names the CRS, or `GeographicTypeGeoKey` alone.
/// `ProjLinearUnitsGeoKey` (3076) overrides the CRS's linear unit,
/// `VerticalCSTypeGeoKey` (4096) names the vertical CRS and `VerticalUnitsGeoKey`
/// (4099) the height unit (overriding the vertical CRS's).
///
/// # Errors
/// [`CrsError`] naming the key or code for a user-defined (32767) or unknown CRS or
/// an unsupported unit.
fn file_crs(keys: &[u16]) -> Result<Option<TerrainCrs>, CrsError> {
    const USER_DEFINED: u16 = 32767;
    let user = |key| Err(CrsError::UserDefined { key });
    let code = if geokey(keys, 1024) == Some(2) {
        match geokey(keys, 2048) {
            None => return Err(CrsError::NoGeographicCode),
            Some(USER_DEFINED) => return user("GeographicTypeGeoKey (2048)"),
            Some(c) => c,
        }
    } else {
        match (geokey(keys, 3072), geokey(keys, 2048)) {
            (Some(USER_DEFINED), _) => return user("ProjectedCSTypeGeoKey (3072)"),
            (Some(c), _) => c,
            (None, Some(USER_DEFINED)) => return user("GeographicTypeGeoKey (2048)"),
            (None, Some(c)) => c,
            (None, None) => return Ok(None),
        }
    };
    let height_unit = geokey(keys, 4099).map(|u| LengthUnit::from_epsg("VerticalUnitsGeoKey (4099)", u)).transpose()?;
    let vertical = match geokey(keys, 4096) {
        None | Some(0) => None,
        Some(USER_DEFINED) if height_unit.is_some() => None,
        Some(USER_DEFINED) => return user("VerticalCSTypeGeoKey (4096)"),
        Some(v) => Some(v),
    };
    let mut crs = TerrainCrs::from_epsg(code, vertical)?;
    if let Some(u) = geokey(keys, 3076).filter(|_| !crs.geographic) {
        crs.linear_unit = LengthUnit::from_epsg("ProjLinearUnitsGeoKey (3076)", u)?;
    }
    if let Some(u) = height_unit {
        crs.height_unit = u;
    }
    Ok(Some(crs))
}

/// `GDAL_NODATA` as a number (`None`: absent or blank).
fn parse_nodata(text: Option<&str>) -> Result<Option<f64>, FormatError> {
    match text.map(|s| s.trim_matches(|c: char| c == '\0' || c.is_whitespace())) {
        None | Some("") => Ok(None),
        Some(s) => s.parse::<f64>().map(Some).map_err(|_| bad("GDAL_NODATA", format!("`{s}` is not a number"))),
    }
}

/// Reads a single-band GeoTIFF, in the file's own coordinates and units, with the
/// CRS its GeoKeys name (placed in metres by the caller).
///
/// # Errors
/// [`FormatError::Grid`] (e.g. too many cells, checked before decoding),
/// [`FormatError::Unsupported`] (several bands, rotation, an unknown compression),
/// [`FormatError::BadHeader`] (no or bad georeference), [`FormatError::Malformed`]
/// (damaged file; a panic inside the decoder is also reported this way),
/// [`FormatError::Crs`] (an unknown or unsupported CRS).
pub(super) fn read(bytes: &[u8], limits: &ReadLimits) -> Result<(Grid, Option<TerrainCrs>), FormatError> {
    if let Some((w, h)) = prescan_dimensions(bytes) {
        Grid::check_size(w, h, limits.max_cells)?;
    }
    let raw = catch_unwind(AssertUnwindSafe(|| decode(bytes, limits))).map_err(|_| FormatError::Malformed {
        format: FORMAT,
        message: "the TIFF decoder could not make sense of the file".into(),
    })??;
    let (sx, sy, ulx, uly) = placement(&raw)?;
    let (cols, rows) = (raw.width, raw.height);
    let crs = file_crs(&raw.geokeys)?;
    let lower_left = Point2::new(ulx, uly - rows as f64 * sy);
    if let Some(e) = raw.bad_nodata {
        return Err(e);
    }
    Ok((Grid::new(cols, rows, sx, sy, lower_left, raw.heights)?, crs))
}
