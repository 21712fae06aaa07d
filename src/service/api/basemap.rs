//! `GET /v1/basemap`: which map the viewer may draw under a terrain, and
//! `GET /v1/basemap/tiles/{z}/{x}/{y}`: the tiles of a `--basemap-mbtiles` file.

use axum::Router;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde::Serialize;
use utoipa::ToSchema;

use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;
use crate::service::basemap::{Basemap, MAX_ZOOM};

/// The tile route, as the page's template.
pub const TILE_TEMPLATE: &str = "/v1/basemap/tiles/{z}/{x}/{y}";

/// The zoom range `GET /v1/basemap` gives for `--basemap-url` (the usual XYZ one).
const URL_ZOOMS: (u32, u32) = (0, 19);

/// The routes (under `/v1`, behind the API key like the rest).
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/basemap", get(basemap_info)).route(TILE_TEMPLATE, get(basemap_tile))
}

/// The configured basemap.
#[derive(Debug, Serialize, ToSchema)]
pub struct BasemapView {
    /// Whether a basemap is configured (`--basemap-mbtiles` or `--basemap-url`);
    /// without one every other field is null.
    pub configured: bool,
    /// `mbtiles` (tiles served by this server) or `url` (an online tile server).
    pub source: Option<String>,
    /// The tile URL template, with `{z}`, `{x}`, `{y}` (XYZ: row 0 north).
    pub tiles: Option<String>,
    /// `png`, `jpeg` or `webp`; null for `--basemap-url`.
    pub format: Option<String>,
    /// The coarsest zoom level with tiles.
    pub min_zoom: Option<u32>,
    /// The finest zoom level with tiles.
    pub max_zoom: Option<u32>,
    /// West, south, east, north (WGS 84 degrees) when the MBTiles metadata has them.
    pub bounds: Option<[f64; 4]>,
    /// The text to show under the map (MBTiles `attribution`, or `--basemap-attribution`).
    pub attribution: Option<String>,
    /// The tileset's name (MBTiles `name`).
    pub name: Option<String>,
}

impl BasemapView {
    fn of(basemap: Option<&Basemap>) -> BasemapView {
        let none = BasemapView {
            configured: false,
            source: None,
            tiles: None,
            format: None,
            min_zoom: None,
            max_zoom: None,
            bounds: None,
            attribution: None,
            name: None,
        };
        match basemap {
            None => none,
            Some(Basemap::MbTiles(m)) => {
                let t = &m.tileset;
                BasemapView {
                    configured: true,
                    source: Some("mbtiles".into()),
                    tiles: Some(TILE_TEMPLATE.into()),
                    format: Some(t.format.name().into()),
                    min_zoom: Some(t.min_zoom),
                    max_zoom: Some(t.max_zoom),
                    bounds: t.bounds,
                    attribution: t.attribution.clone(),
                    name: t.name.clone(),
                }
            }
            Some(Basemap::Url { url, attribution }) => BasemapView {
                configured: true,
                source: Some("url".into()),
                tiles: Some(url.template.clone()),
                min_zoom: Some(URL_ZOOMS.0),
                max_zoom: Some(URL_ZOOMS.1),
                attribution: attribution.clone(),
                ..none
            },
        }
    }
}

/// The basemap the viewer may draw under terrains placed exactly on Earth.
#[utoipa::path(get, path = "/v1/basemap", tag = "basemap",
    responses(
        (status = 200, description = "The configured basemap (configured: false without one)", body = BasemapView),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn basemap_info(State(state): State<AppState>) -> axum::Json<BasemapView> {
    axum::Json(BasemapView::of(state.basemap.as_deref()))
}

/// One tile of the `--basemap-mbtiles` file, XYZ-addressed (row 0 north; the file's
/// TMS rows are flipped).
#[utoipa::path(get, path = "/v1/basemap/tiles/{z}/{x}/{y}", tag = "basemap",
    params(
        ("z" = u32, Path, description = "Zoom level, 0 to 30"),
        ("x" = u32, Path, description = "Column, 0 to 2^z - 1, from the west"),
        ("y" = u32, Path, description = "Row, 0 to 2^z - 1, from the north"),
    ),
    responses(
        (status = 200, description = "The tile's bytes (PNG, JPEG or WebP: the Content-Type says which)",
            content((Vec<u8> = "image/png"), (Vec<u8> = "image/jpeg"), (Vec<u8> = "image/webp"))),
        (status = 400, description = "z, x or y not a whole number", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such tile, or no MBTiles basemap", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "z over 30, or x or y off the zoom's grid", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn basemap_tile(
    State(state): State<AppState>,
    Path((z, x, y)): Path<(String, String, String)>,
) -> Result<Response, ApiError> {
    let (z, x, y) = tile_address(&z, &x, &y)?;
    let Some(Basemap::MbTiles(_)) = state.basemap.as_deref() else {
        return Err(ApiError::new(Code::NotFound, "this server has no MBTiles basemap (--basemap-mbtiles)"));
    };
    let tile = state
        .blocking(move |s| match s.basemap.as_deref() {
            Some(Basemap::MbTiles(m)) => {
                m.tile(z, x, y).map_err(|e| ApiError::internal(format!("reading basemap tile {z}/{x}/{y}: {e}")))
            }
            _ => Ok(None),
        })
        .await?;
    let Some((format, bytes)) = tile else {
        return Err(ApiError::new(Code::NotFound, format!("the basemap has no tile {z}/{x}/{y}")));
    };
    let headers = [(header::CONTENT_TYPE, format.content_type()), (header::CACHE_CONTROL, "private, max-age=86400")];
    Ok((headers, bytes).into_response())
}

/// Parses and checks a tile's `z`, `x`, `y`: whole numbers (else 400), `z` at most
/// 30 and `x`, `y` below `2^z` (else 422 naming the field).
fn tile_address(z: &str, x: &str, y: &str) -> Result<(u32, u32, u32), ApiError> {
    let whole = |field: &str, v: &str| {
        v.parse::<u32>().map_err(|_| {
            ApiError::new(Code::BadRequest, format!("{field} must be a whole number, not {v:?}")).field(field)
        })
    };
    let (z, x, y) = (whole("z", z)?, whole("x", x)?, whole("y", y)?);
    if z > MAX_ZOOM {
        return Err(ApiError::new(Code::InvalidField, format!("z must be 0 to {MAX_ZOOM}")).field("z"));
    }
    let side = 1u64 << z;
    for (field, v) in [("x", x), ("y", y)] {
        if u64::from(v) >= side {
            let why = format!("{field} must be 0 to {} at zoom {z}", side - 1);
            return Err(ApiError::new(Code::InvalidField, why).field(field));
        }
    }
    Ok((z, x, y))
}
