//! The browser viewer at `/` (static files embedded in the binary; no CDN) and the
//! downsampled terrain heights it draws.

use axum::Router;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use crate::export::render::TRACK_PALETTE;
use crate::service::api::drawing::{DrawQuery, HeightsView, decimate, fused_view};
use crate::service::api::error::{ApiError, Problem};
use crate::service::api::state::AppState;

const INDEX: &str = include_str!("../../../assets/viewer/index.html");
const APP_JS: &str = include_str!("../../../assets/viewer/app.js");
const API_JS: &str = include_str!("../../../assets/viewer/api.js");
const FLIGHT_JS: &str = include_str!("../../../assets/viewer/flight.js");
const FLEET_JS: &str = include_str!("../../../assets/viewer/fleet.js");
const PLOTS_JS: &str = include_str!("../../../assets/viewer/plots.js");
const FORM_JS: &str = include_str!("../../../assets/viewer/form.js");
const EXPORTS_JS: &str = include_str!("../../../assets/viewer/exports.js");
const MAP_JS: &str = include_str!("../../../assets/viewer/map.js");
const BASEMAP_JS: &str = include_str!("../../../assets/viewer/basemap.js");
const ZOOM_JS: &str = include_str!("../../../assets/viewer/zoom.js");
const POINTS_JS: &str = include_str!("../../../assets/viewer/points.js");
const INFEASIBLE_JS: &str = include_str!("../../../assets/viewer/infeasible.js");
const UPLOAD_JS: &str = include_str!("../../../assets/viewer/upload.js");
const STYLE: &str = include_str!("../../../assets/viewer/style.css");
/// plotly.js-dist-min 4.1.2 (MIT), vendored from the npm registry.
const PLOTLY: &str = include_str!("../../../assets/vendor/plotly-4.1.2.min.js");
const FAVICON: &str =
    "<svg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 16 16'><path d='M1 14 8 2l7 12z' fill='#1d2530'/></svg>";
const EXAMPLES: [(&str, &str); 4] = [
    ("paper-mission.json", include_str!("../../../examples/paper-mission.json")),
    ("paper-3uav-simultaneous.json", include_str!("../../../examples/paper-3uav-simultaneous.json")),
    ("paper-3uav-sequential.json", include_str!("../../../examples/paper-3uav-sequential.json")),
    ("ridge-3uav.json", include_str!("../../../examples/ridge-3uav.json")),
];
/// The terrain `ridge-3uav.json` is made for (the ridge DEM fixture, 7 kB): the page
/// uploads it when that example is chosen.
const RIDGE_DEM: &[u8] = include_bytes!("../../../tests/fixtures/dem/ridge-utm.tif");

/// The viewer's static routes (outside `/v1`, no API key).
pub fn static_router() -> Router<AppState> {
    Router::new()
        .route("/", get(|| async { file("text/html; charset=utf-8", INDEX) }))
        .route("/viewer/app.js", get(|| async { file("text/javascript; charset=utf-8", APP_JS) }))
        .route("/viewer/api.js", get(|| async { file("text/javascript; charset=utf-8", API_JS) }))
        .route("/viewer/flight.js", get(|| async { file("text/javascript; charset=utf-8", FLIGHT_JS) }))
        .route("/viewer/fleet.js", get(|| async { file("text/javascript; charset=utf-8", FLEET_JS) }))
        .route("/viewer/plots.js", get(|| async { file("text/javascript; charset=utf-8", PLOTS_JS) }))
        .route("/viewer/form.js", get(|| async { file("text/javascript; charset=utf-8", FORM_JS) }))
        .route("/viewer/exports.js", get(|| async { file("text/javascript; charset=utf-8", EXPORTS_JS) }))
        .route("/viewer/map.js", get(|| async { file("text/javascript; charset=utf-8", MAP_JS) }))
        .route("/viewer/basemap.js", get(|| async { file("text/javascript; charset=utf-8", BASEMAP_JS) }))
        .route("/viewer/zoom.js", get(|| async { file("text/javascript; charset=utf-8", ZOOM_JS) }))
        .route("/viewer/points.js", get(|| async { file("text/javascript; charset=utf-8", POINTS_JS) }))
        .route("/viewer/infeasible.js", get(|| async { file("text/javascript; charset=utf-8", INFEASIBLE_JS) }))
        .route("/viewer/upload.js", get(|| async { file("text/javascript; charset=utf-8", UPLOAD_JS) }))
        .route("/viewer/colours.js", get(|| async { colours_js() }))
        .route("/viewer/style.css", get(|| async { file("text/css; charset=utf-8", STYLE) }))
        .route("/viewer/plotly.min.js", get(|| async { file("text/javascript; charset=utf-8", PLOTLY) }))
        .route("/viewer/examples/{name}", get(example))
        .route("/favicon.ico", get(|| async { file("image/svg+xml", FAVICON) }))
}

/// The drawing routes (under `/v1`, behind the API key like the rest): a terrain's
/// heights and a job's fused terrain, decimated ([`super::drawing`]).
pub fn api_router() -> Router<AppState> {
    Router::new()
        .route("/v1/terrains/{id}/heights", get(terrain_heights))
        .route("/v1/jobs/{id}/layers/fused.json", get(fused_view))
}

/// `COLOURS`, the tracks' colours of the renders and the KML, so that a UAV has one
/// colour on the page and in every export.
fn colours_js() -> Response {
    let list = TRACK_PALETTE.map(|c| format!("\"{c}\"")).join(", ");
    let body = format!(
        "// The tracks' colours, from the server's render palette.\n\"use strict\";\nconst COLOURS = [{list}];\n"
    );
    ([(header::CONTENT_TYPE, "text/javascript; charset=utf-8"), (header::CACHE_CONTROL, "public, max-age=300")], body)
        .into_response()
}

fn file(content_type: &'static str, body: &'static str) -> Response {
    ([(header::CONTENT_TYPE, content_type), (header::CACHE_CONTROL, "public, max-age=300")], body).into_response()
}

async fn example(Path(name): Path<String>) -> Result<Response, ApiError> {
    if name == "ridge-utm.tif" {
        let headers = [(header::CONTENT_TYPE, "image/tiff"), (header::CACHE_CONTROL, "public, max-age=300")];
        return Ok((headers, RIDGE_DEM).into_response());
    }
    EXAMPLES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, body)| file("application/json", body))
        .ok_or_else(|| ApiError::not_found("example", &name))
}

/// Decimated heights of a terrain, for drawing it: every `stride`-th cell of the
/// window (default the whole terrain).
#[utoipa::path(get, path = "/v1/terrains/{id}/heights", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id"), DrawQuery),
    responses(
        (status = 200, description = "Decimated heights", body = HeightsView),
        (status = 400, description = "Malformed query", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such terrain", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "max_cells out of range or a window off the terrain", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn terrain_heights(
    State(state): State<AppState>,
    Path(id): Path<String>,
    super::extract::ApiQuery(q): super::extract::ApiQuery<DrawQuery>,
) -> Result<axum::Json<HeightsView>, ApiError> {
    q.check()?;
    let key = id.clone();
    let (_, grid) =
        state.blocking(move |s| s.load_terrain(&key)).await?.ok_or_else(|| ApiError::not_found("terrain", &id))?;
    Ok(axum::Json(decimate(&grid, &q)?))
}
