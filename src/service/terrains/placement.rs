//! How a terrain is placed on Earth: the position given at upload (a CRS, or a
//! point's latitude and longitude) and the CRS a stored row was placed in.

use super::error::TerrainError;
use crate::planning::{Georef, Grid, Point2};
use crate::service::store::TerrainRecord;
use crate::terrain::crs::TerrainCrs;

/// Which point of a terrain a geodetic position given at upload is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AnchorPoint {
    /// The lower-left corner of the lower-left cell (the terrain's `origin`).
    #[default]
    LowerLeft,
    /// The centre of the terrain's extent (the transverse Mercator is exact there, so its error grows least).
    Center,
}

/// The WGS 84 position of a point of the terrain, given at upload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchorRequest {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Which point it is.
    pub at: AnchorPoint,
}

/// Ties the grid to the position given at upload: its frame becomes a transverse
/// Mercator about that point (see [`Georef::anchored`]).
///
/// # Errors
/// [`TerrainError::Invalid`] when the grid already has a position (a CRS, from the
/// file or given) or the terrain would reach past a pole.
pub(super) fn anchor_grid(grid: &mut Grid, req: Option<AnchorRequest>) -> Result<Option<String>, TerrainError> {
    if grid.georef.frame.is_some() {
        let crs = grid.georef.crs.clone().unwrap_or_default();
        return match req {
            Some(_) => {
                Err(TerrainError::Invalid(format!("the terrain's CRS ({crs}) places it exactly; drop lat and lon")))
            }
            None => Ok(Some("crs".into())),
        };
    }
    let Some(req) = req else { return Ok(None) };
    let (lo, hi) = (grid.origin(), grid.far_corner());
    let at = match req.at {
        AnchorPoint::LowerLeft => lo,
        AnchorPoint::Center => Point2::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0),
    };
    let georef = Georef::anchored(at, req.lat_deg, req.lon_deg);
    let lat = |p: Point2| georef.lat_lon_of(p).map_or(f64::NAN, |(lat, _)| lat);
    let (lat_lo, lat_hi) = (lat(lo), lat(hi));
    if !(-89.0..=89.0).contains(&lat_lo) || !(-89.0..=89.0).contains(&lat_hi) {
        return Err(TerrainError::Invalid(format!(
            "placed there the terrain spans latitudes {lat_lo:.3} to {lat_hi:.3}; it must stay within -89 to 89"
        )));
    }
    grid.georef = georef;
    Ok(Some("upload".into()))
}

/// The CRS a stored terrain was placed in (`crs` + `vertical_crs` of its row):
/// given at upload for a format that names none, or the GeoTIFF's own.
pub(super) fn stored_crs(rec: &TerrainRecord) -> Result<Option<TerrainCrs>, TerrainError> {
    let Some(h) = &rec.crs else { return Ok(None) };
    let name = match rec.vertical_crs.as_deref().and_then(|v| v.strip_prefix("EPSG:")) {
        Some(v) => format!("{h}+{v}"),
        None => h.clone(),
    };
    TerrainCrs::parse(&name).map(Some).map_err(|e| TerrainError::Crs(e.to_string()))
}

/// How an upload is placed on Earth.
#[derive(Debug, Clone, Default)]
pub enum Position {
    /// Not at all (or by the file's own CRS, if it names one).
    #[default]
    None,
    /// In a CRS given at upload (`?crs=`); a GeoTIFF's own must match.
    Crs(TerrainCrs),
    /// By a point of an unknown local frame (`?lat=&lon=&anchor=`), approximately.
    Anchor(AnchorRequest),
}
