//! `GET /v1/terrains/{id}/position?x=&y=`: the WGS 84 position of a planar point of a
//! terrain, by the same transform as the tracks' `lat`/`lon` and the exports (the
//! viewer shows it under the cursor); `GET /v1/terrains/{id}/lonlat?n=`: the WGS 84
//! positions of an n x n grid over a terrain's extent (the viewer warps basemap tiles
//! onto the terrain's frame with it).

use axum::Router;
use axum::extract::{Path, State};
use axum::routing::get;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::ApiQuery;
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;
use crate::service::store::TerrainRecord;
use crate::terrain::grid::{Georef, Point2};

/// The route (under `/v1`, behind the API key like the rest).
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/terrains/{id}/position", get(terrain_position))
        .route("/v1/terrains/{id}/lonlat", get(terrain_lon_lat))
}

/// `?x=&y=` of the position route.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PositionQuery {
    /// Planar x of the point, metres east (the terrain's frame).
    pub x: f64,
    /// Planar y of the point, metres north.
    pub y: f64,
}

/// A planar point of a terrain and its position on Earth.
#[derive(Debug, Serialize, ToSchema)]
pub struct PointPosition {
    /// Planar x, metres.
    pub x_m: f64,
    /// Planar y, metres.
    pub y_m: f64,
    /// Latitude, WGS 84 degrees north.
    pub lat_deg: f64,
    /// Longitude, WGS 84 degrees east.
    pub lon_deg: f64,
    /// The terrain's horizontal CRS (e.g. `EPSG:32633`); null for a terrain placed by
    /// `?lat=&lon=` at upload.
    pub crs: Option<String>,
    /// `exact` (the terrain's CRS) or `approximate` (placed by `?lat=&lon=`), as in
    /// the terrain's `position.accuracy`.
    pub accuracy: String,
}

/// The WGS 84 position of a planar point of a terrain.
#[utoipa::path(get, path = "/v1/terrains/{id}/position", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id"), PositionQuery),
    responses(
        (status = 200, description = "The point's position", body = PointPosition),
        (status = 400, description = "Malformed query", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such terrain", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "x or y not finite, or the terrain has no position on Earth (no_geodetic_origin)",
            body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn terrain_position(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<PositionQuery>,
) -> Result<axum::Json<PointPosition>, ApiError> {
    for (field, v) in [("x", q.x), ("y", q.y)] {
        if !v.is_finite() {
            return Err(
                ApiError::new(Code::InvalidField, format!("{field} must be a finite number of metres")).field(field)
            );
        }
    }
    let key = id.clone();
    let (rec, grid) =
        state.blocking(move |s| s.load_terrain(&key)).await?.ok_or_else(|| ApiError::not_found("terrain", &id))?;
    let Some((lat_deg, lon_deg)) = grid.georef.lat_lon_of(Point2::new(q.x, q.y)) else {
        return Err(unplaced(&grid.georef, "the point is outside its CRS's domain"));
    };
    Ok(axum::Json(PointPosition {
        x_m: q.x,
        y_m: q.y,
        lat_deg,
        lon_deg,
        crs: grid.georef.crs.clone(),
        accuracy: accuracy(&rec).into(),
    }))
}

/// `422 no_geodetic_origin` for a point a terrain cannot place on Earth: the
/// terrain has no position at all, or else `outside` says what left its CRS's domain.
fn unplaced(georef: &Georef, outside: &str) -> ApiError {
    if georef.geodetic_anchor.is_none() && georef.crs.is_none() {
        ApiError::new(
            Code::NoGeodeticOrigin,
            "the terrain has no position on Earth (upload it with its CRS, ?crs=, or ?lat=&lon=)",
        )
    } else {
        ApiError::new(Code::NoGeodeticOrigin, outside)
    }
}

/// `exact` for a terrain placed by its CRS, else `approximate`.
fn accuracy(rec: &TerrainRecord) -> &'static str {
    if rec.anchor_source.as_deref() == Some("crs") { "exact" } else { "approximate" }
}

/// `?n=` of the lon/lat grid route.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct LonLatQuery {
    /// Points along each side of the grid, 2 to 65 (default 17).
    #[param(minimum = 2, maximum = 65)]
    pub n: Option<u32>,
}

/// The WGS 84 positions of an `n` x `n` grid of planar points spanning a terrain's
/// extent: point `[row][col]` is at `x = x_min + (x_max - x_min) col / (n - 1)`,
/// `y = y_min + (y_max - y_min) row / (n - 1)` (row 0 south).
#[derive(Debug, Serialize, ToSchema)]
pub struct LonLatGrid {
    /// Points along each side.
    pub n: u32,
    /// The extent's west edge, planar metres.
    pub x_min_m: f64,
    /// The extent's east edge.
    pub x_max_m: f64,
    /// The extent's south edge.
    pub y_min_m: f64,
    /// The extent's north edge.
    pub y_max_m: f64,
    /// Longitudes, degrees east, `[row][col]`.
    pub lon_deg: Vec<Vec<f64>>,
    /// Latitudes, degrees north, `[row][col]`.
    pub lat_deg: Vec<Vec<f64>>,
    /// The terrain's horizontal CRS; null for a terrain placed by `?lat=&lon=`.
    pub crs: Option<String>,
    /// `exact` (the terrain's CRS) or `approximate` (placed by `?lat=&lon=`, as the
    /// `demo`): a basemap lines up with an exact terrain only.
    pub accuracy: String,
}

/// The WGS 84 positions of a grid of points over a terrain's extent.
#[utoipa::path(get, path = "/v1/terrains/{id}/lonlat", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id"), LonLatQuery),
    responses(
        (status = 200, description = "The grid's positions", body = LonLatGrid),
        (status = 400, description = "Malformed query", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such terrain", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "n out of range, or the terrain has no position on Earth (no_geodetic_origin)",
            body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn terrain_lon_lat(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ApiQuery(q): ApiQuery<LonLatQuery>,
) -> Result<axum::Json<LonLatGrid>, ApiError> {
    let n = q.n.unwrap_or(17);
    if !(2..=65).contains(&n) {
        return Err(ApiError::new(Code::InvalidField, "n must be 2 to 65").field("n"));
    }
    let key = id.clone();
    let grid = state
        .blocking(move |s| {
            let Some((rec, grid)) = s.load_terrain(&key)? else { return Ok(None) };
            lon_lat_grid(&rec, &grid.georef, n).map(Some)
        })
        .await?;
    grid.map(axum::Json).ok_or_else(|| ApiError::not_found("terrain", &id))
}

fn lon_lat_grid(rec: &TerrainRecord, georef: &Georef, n: u32) -> Result<LonLatGrid, ApiError> {
    let (x0, x1, y0, y1) = (rec.origin_x, rec.max_x, rec.origin_y, rec.max_y);
    let at = |lo: f64, hi: f64, k: u32| lo + (hi - lo) * f64::from(k) / f64::from(n - 1);
    let (mut lon_deg, mut lat_deg) = (Vec::new(), Vec::new());
    for row in 0..n {
        let (mut lons, mut lats) = (Vec::new(), Vec::new());
        for col in 0..n {
            let Some((lat, lon)) = georef.lat_lon_of(Point2::new(at(x0, x1, col), at(y0, y1, row))) else {
                return Err(unplaced(georef, "part of the terrain's extent is outside its CRS's domain"));
            };
            lons.push(lon);
            lats.push(lat);
        }
        lon_deg.push(lons);
        lat_deg.push(lats);
    }
    Ok(LonLatGrid {
        n,
        x_min_m: x0,
        x_max_m: x1,
        y_min_m: y0,
        y_max_m: y1,
        lon_deg,
        lat_deg,
        crs: georef.crs.clone(),
        accuracy: accuracy(rec).into(),
    })
}
