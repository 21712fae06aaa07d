//! Writes a grid as a float32 GeoTIFF.

use std::io::Cursor;

use tiff::encoder::{TiffEncoder, colortype::Gray32Float};
use tiff::tags::Tag;

use super::{FormatError, TerrainFormat};
use crate::terrain::crs::{LengthUnit, TerrainCrs};
use crate::terrain::grid::Grid;

/// The GeoKey directory for a grid: pixel-is-area, and for a projected CRS in
/// metres (the grid's planning frame is then the CRS itself), that CRS's code.
fn geokeys(grid: &Grid) -> Vec<u16> {
    let code = match (&grid.georef.crs, &grid.georef.projection) {
        (Some(crs), None) => crs.strip_prefix("EPSG:").and_then(|c| c.parse::<u16>().ok()).filter(|&c| {
            TerrainCrs::from_epsg(c, None).is_ok_and(|t| !t.geographic && t.linear_unit == LengthUnit::Metre)
        }),
        _ => None,
    };
    match code {
        Some(code) => vec![1, 1, 0, 3, 1024, 0, 1, 1, 1025, 0, 1, 1, 3072, 0, 1, code],
        None => vec![1, 1, 0, 1, 1025, 0, 1, 1],
    }
}

/// Writes a grid as a single-band float32 GeoTIFF (uncompressed, stripped).
///
/// # Arguments
/// * `grid` - the grid; heights are stored as `f32`, rows north first, no-data as
///   `NaN` with `GDAL_NODATA = "nan"`.
///
/// # Returns
/// The file's bytes, georeferenced by `ModelPixelScale` + `ModelTiepoint`
/// (pixel-is-area). When the grid's georeference names a projected `EPSG:` CRS in
/// metres, it is written as `ProjectedCSTypeGeoKey`; any other grid (one converted
/// from feet, or resampled from degrees) is written in its metric frame without a CRS.
///
/// # Errors
/// [`FormatError::Unsupported`] when the grid is wider or taller than TIFF allows
/// (`u32`), or the encoder fails.
pub fn write_geotiff_f32(grid: &Grid) -> Result<Vec<u8>, FormatError> {
    let fail = |message: String| FormatError::Unsupported { format: TerrainFormat::GeoTiff, message };
    let (w, h) = match (u32::try_from(grid.cols()), u32::try_from(grid.rows())) {
        (Ok(w), Ok(h)) => (w, h),
        _ => {
            return Err(fail(format!("a {} x {} grid is too large for TIFF", grid.cols(), grid.rows())));
        }
    };
    let mut data = Vec::with_capacity(grid.len());
    for row in grid.heights().chunks(grid.cols().max(1)).rev() {
        data.extend(row.iter().map(|&v| v as f32));
    }
    let o = grid.origin();
    let top = o.y + grid.rows() as f64 * grid.dy();
    let keys = geokeys(grid);
    let mut out = Cursor::new(Vec::new());
    let encode = |out: &mut Cursor<Vec<u8>>| -> Result<(), tiff::TiffError> {
        let mut enc = TiffEncoder::new(out)?;
        let mut img = enc.new_image::<Gray32Float>(w, h)?;
        let dir = img.encoder();
        dir.write_tag(Tag::ModelPixelScaleTag, &[grid.dx(), grid.dy(), 0.0][..])?;
        dir.write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, o.x, top, 0.0][..])?;
        dir.write_tag(Tag::GeoKeyDirectoryTag, &keys[..])?;
        if grid.nodata_count() > 0 {
            dir.write_tag(Tag::GdalNodata, "nan")?;
        }
        img.write_data(&data)
    };
    encode(&mut out).map_err(|e| fail(format!("the TIFF encoder failed: {e}")))?;
    Ok(out.into_inner())
}
