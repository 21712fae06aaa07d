//! `GET /v1/terrains/{id}/position?x=&y=`: the WGS 84 position of a planar point of a
//! terrain, by the same transform as the tracks' `lat`/`lon` and the exports (the
//! viewer shows it under the cursor).

use axum::Router;
use axum::extract::{Path, State};
use axum::routing::get;
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

use super::extract::ApiQuery;
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;
use crate::terrain::grid::Point2;

/// The route (under `/v1`, behind the API key like the rest).
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/terrains/{id}/position", get(terrain_position))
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
        let why = if grid.georef.geodetic_anchor.is_none() && grid.georef.crs.is_none() {
            "the terrain has no position on Earth (upload it with its CRS, ?crs=, or ?lat=&lon=)"
        } else {
            "the point is outside its CRS's domain"
        };
        return Err(ApiError::new(Code::NoGeodeticOrigin, why));
    };
    let accuracy = if rec.anchor_source.as_deref() == Some("crs") { "exact" } else { "approximate" };
    Ok(axum::Json(PointPosition {
        x_m: q.x,
        y_m: q.y,
        lat_deg,
        lon_deg,
        crs: grid.georef.crs.clone(),
        accuracy: accuracy.into(),
    }))
}
