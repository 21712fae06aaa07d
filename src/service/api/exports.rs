//! Pictures and exports of a succeeded job: rendered maps, GeoJSON, KML,
//! QGroundControl plans and the derived layers. The core builds every byte; these
//! handlers load the job, its mission and terrain, and call it off the async threads
//! under a deadline (`--export-timeout`): a timer sets the cancel flag the core polls,
//! and an export still running then answers `422 export_timeout`.
//!
//! The maps and the fused layer are drawn from the stored result and the
//! mission's fused terrain, which each replica keeps in its grid cache (keyed by
//! the terrain and the threat mountains fused into it); the threat layer from the
//! terrain's lattice and the threats alone; the surface layer from the minimum
//! threat surface built on that cached fused terrain (on the whole terrain, as the
//! map shows it): no planning space is built for any export.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use axum::Router;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde::Deserialize;

use super::extract::ApiQuery;
use crate::export::{ExportError, geojson, kml, layers, qgc, render};
use crate::planning::surface::Surface;
use crate::planning::threat::{Threat, fusion_key};
use crate::planning::{
    Grid, Mission, PlanError, PlanResult, RunControl, SurfaceStore, fused_terrain, surface_key, surface_params,
    threat_field,
};
use crate::service::api::error::{ApiError, Code, Problem, ProblemViolation};
use crate::service::api::missions::DEFAULT_TERRAIN;
use crate::service::api::state::AppState;
use crate::service::store::{JobStatus, TerrainRecord};
use crate::service::terrains::TerrainFiles;

/// The font `render.png` draws its text with: DejaVu Sans (Debian's
/// `fonts-dejavu-core` 2.37, Bitstream Vera licence in `assets/fonts/DejaVu-LICENSE`),
/// compiled in so a render has labels on any host, a slim container included.
pub const MAP_FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// The export routes (under `/v1`).
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/jobs/{id}/render.svg", get(render_svg))
        .route("/v1/jobs/{id}/render.png", get(render_png))
        .route("/v1/jobs/{id}/tracks.geojson", get(tracks_geojson))
        .route("/v1/jobs/{id}/tracks.planar.json", get(tracks_planar))
        .route("/v1/jobs/{id}/tracks.kml", get(tracks_kml))
        .route("/v1/jobs/{id}/uavs/{uav_id}/{file}", get(uav_mission))
        .route("/v1/jobs/{id}/layers/{file}", get(layer))
}

/// What every export needs: the result, the mission, the terrain (its row, its
/// grid, and the files whose cache holds its fused terrains).
pub(super) struct Finished {
    result: PlanResult,
    mission: Mission,
    grid: Arc<Grid>,
    terrain: TerrainRecord,
    files: Arc<TerrainFiles>,
}

impl Finished {
    /// The mission's fused terrain ([`fused_terrain`]): the terrain's grid itself
    /// when the mission has no threat mountain, otherwise from the replica's grid
    /// cache, fused and cached there the first time.
    pub(super) fn fused(&self, ctl: &RunControl) -> Result<Arc<Grid>, ApiError> {
        let key = fusion_key(&Threat::all(&self.mission.threats));
        if key.is_empty() {
            return Ok(self.grid.clone());
        }
        let what = format!("fused {key}");
        if let Some(g) = self.files.derived(&self.terrain, &what) {
            return Ok(g);
        }
        let fused = Arc::new(fused_terrain(&self.grid, &self.mission, ctl).map_err(plan_error)?);
        self.files.keep_derived(&self.terrain, &what, fused.clone());
        Ok(fused)
    }
}

fn export_error(e: ExportError) -> ApiError {
    match e {
        ExportError::NoGeodeticOrigin => ApiError::new(Code::NoGeodeticOrigin, e.to_string()),
        ExportError::UnknownUav { ref uav_id } => ApiError::not_found("UAV", uav_id),
        ExportError::Canceled => timed_out(),
        ExportError::Layer(_) | ExportError::Render(_) | ExportError::EmptyTrack { .. } => {
            ApiError::internal(e.to_string())
        }
    }
}

/// The problem of an export stopped at its deadline.
fn timed_out() -> ApiError {
    ApiError::new(Code::ExportTimeout, "the export ran past the server's export time limit").limit("export_timeout")
}

/// Runs `f` on the finished job off the async threads, with a [`RunControl`] whose
/// flag a timer sets at `--export-timeout`.
pub(super) async fn with_job<T: Send + 'static>(
    state: &AppState,
    id: &str,
    f: impl FnOnce(&Finished, &RunControl) -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let key = id.to_string();
    let after = state.cfg.export_timeout();
    let ends = std::time::Instant::now() + after;
    let deadline = Arc::new(AtomicBool::new(false));
    let timer = {
        let flag = deadline.clone();
        tokio::spawn(async move {
            tokio::time::sleep(after).await;
            flag.store(true, Ordering::Relaxed);
        })
    };
    let outcome = state
        .blocking(move |s| {
            let never = |_| {};
            let ctl = RunControl::new(&deadline, &never);
            let job = s.store.get_job(&key)?.ok_or_else(|| ApiError::not_found("job", &key))?;
            let (JobStatus::Succeeded, Some(result)) = (job.status, job.result.as_deref()) else {
                let status = job.status.name();
                return Err(ApiError::new(
                    Code::JobNotSucceeded,
                    format!("job {key} is {status}; exports need a result"),
                ));
            };
            let result: PlanResult = serde_json::from_str(result).map_err(ApiError::internal)?;
            let mission: Mission = serde_json::from_str(&job.payload).map_err(ApiError::internal)?;
            let (terrain, grid) =
                s.load_terrain(&job.terrain_id)?.ok_or_else(|| ApiError::not_found("terrain", &job.terrain_id))?;
            // Loading took the whole time (or there was none): stop before the work.
            if std::time::Instant::now() >= ends {
                return Err(timed_out());
            }
            f(&Finished { result, mission, grid, terrain, files: s.files.clone() }, &ctl)
        })
        .await;
    timer.abort();
    outcome
}

/// A failure of the core in an export: its deadline, or an internal error.
fn plan_error(e: PlanError) -> ApiError {
    match e {
        PlanError::Canceled => timed_out(),
        e => ApiError::internal(e.to_string()),
    }
}

/// The minimum threat surface over the whole terrain (for the surface layer
/// only): the one the job planned on when this replica still has it in its surface
/// cache (an uncropped job's), otherwise built on the mission's cached fused
/// terrain with the mission's parameters (`planning::surface_params`) and kept
/// there (`tests/http/http_export_bytes.rs` checks the layer against a rebuilt
/// space's byte for byte): no second fusion, no threat field.
fn surface(f: &Finished, ctl: &RunControl) -> Result<Arc<Surface>, ApiError> {
    let surfaces = f.files.surfaces(&f.terrain);
    let key = surface_key(&f.mission, None);
    if let Some(s) = surfaces.get(&key) {
        return Ok(s);
    }
    let fused = Grid::clone(&*f.fused(ctl)?);
    let built = Surface::build_with(fused, &surface_params(&f.mission), &f.mission.no_fly_zones, ctl)
        .map_err(|_| timed_out())?;
    let built = Arc::new(built);
    surfaces.keep(&key, built.clone());
    Ok(built)
}

fn body(content_type: &'static str, bytes: impl IntoResponse) -> Response {
    ([(header::CONTENT_TYPE, content_type)], bytes).into_response()
}

/// The map of a job as SVG: terrain shading, threats, tracks, markers, legend, scale.
#[utoipa::path(get, path = "/v1/jobs/{id}/render.svg", tag = "exports",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "SVG map", content_type = "image/svg+xml", body = String),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Past --export-timeout (`export_timeout`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn render_svg(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let svg = with_job(&state, &id, |f, ctl| Ok(render::render_svg(&f.result, &*f.fused(ctl)?, &f.mission))).await?;
    Ok(body("image/svg+xml", svg))
}

/// The same map as PNG.
#[utoipa::path(get, path = "/v1/jobs/{id}/render.png", tag = "exports",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "PNG map", content_type = "image/png", body = Vec<u8>),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Past --export-timeout (`export_timeout`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn render_png(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let png = with_job(&state, &id, |f, ctl| {
        render::render_png(&f.result, &*f.fused(ctl)?, &f.mission, &[MAP_FONT]).map_err(export_error)
    })
    .await?;
    Ok(body("image/png", png))
}

/// Tracks as an RFC 7946 GeoJSON FeatureCollection: one LineString per UAV,
/// `[lon, lat, h]` with `h` the height above the WGS 84 ellipsoid (AMSL + EGM96
/// geoid undulation), with per-point times.
#[utoipa::path(get, path = "/v1/jobs/{id}/tracks.geojson", tag = "exports",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "GeoJSON", content_type = "application/geo+json", body = Object),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The terrain has no geodetic origin (`no_geodetic_origin`), or past --export-timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn tracks_geojson(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let text = with_job(&state, &id, |f, ctl| {
        geojson::tracks_geojson(&f.result, &f.mission, &f.grid.georef, ctl).map_err(export_error)
    })
    .await?;
    Ok(body("application/geo+json", text))
}

/// The same tracks in the terrain's planar frame (`[x, y, z]` metres; not GeoJSON):
/// a FeatureCollection-shaped JSON with `"coordinates": "planar"` and `"crs"`, for
/// any terrain, positioned or not.
#[utoipa::path(get, path = "/v1/jobs/{id}/tracks.planar.json", tag = "exports",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "Planar tracks", content_type = "application/json", body = Object),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Past --export-timeout (`export_timeout`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn tracks_planar(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let text =
        with_job(&state, &id, |f, _| Ok(geojson::tracks_planar_json(&f.result, &f.mission, &f.grid.georef))).await?;
    Ok(body("application/json", text))
}

/// Tracks as KML with absolute altitudes, one placemark per UAV.
#[utoipa::path(get, path = "/v1/jobs/{id}/tracks.kml", tag = "exports",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "KML", content_type = "application/vnd.google-earth.kml+xml", body = String),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The terrain has no geodetic origin, or past --export-timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn tracks_kml(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let text =
        with_job(&state, &id, |f, _| kml::tracks_kml(&f.result, &f.mission, &f.grid.georef).map_err(export_error))
            .await?;
    Ok(body("application/vnd.google-earth.kml+xml", text))
}

/// Options of the flyable exports.
#[derive(Debug, Default, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct MissionQuery {
    /// Write the mission even when the track's constraint report is not ok (its
    /// `uav_planner` metadata then lists the violations). Default `false`:
    /// `409 constraint_violation`.
    pub force: Option<bool>,
    /// The altitude frame of the positions: `amsl` (above mean sea level, the DEM's
    /// datum), `relative` (above home: `MAV_FRAME_GLOBAL_RELATIVE_ALT`) or `terrain`
    /// (above the DEM under each point: `MAV_FRAME_GLOBAL_TERRAIN_ALT`). Default
    /// `amsl`; `relative` on the `demo` terrain, whose heights are not the ground of
    /// the place it is put at (PX4 SITL's home), so its AMSL plans would sit below a
    /// simulator's home.
    pub altitude: Option<AltitudeQuery>,
}

/// `?altitude=` of the mission exports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum AltitudeQuery {
    /// Above mean sea level.
    Amsl,
    /// Above home.
    Relative,
    /// Above the DEM under each point.
    Terrain,
}

impl AltitudeQuery {
    /// The frame of a terrain's plans when none is asked for: `relative` on the
    /// synthetic `demo` terrain, `amsl` elsewhere.
    pub fn default_for(terrain_id: &str) -> AltitudeQuery {
        if terrain_id == DEFAULT_TERRAIN { AltitudeQuery::Relative } else { AltitudeQuery::Amsl }
    }
}

/// The `409 constraint_violation` of a track whose report is not ok, naming every
/// violation; `None` when the report is ok.
fn refused(result: &PlanResult, uav_id: &str) -> Option<ApiError> {
    let track = result.tracks.iter().find(|t| t.uav_id == uav_id)?;
    if track.constraints.ok {
        return None;
    }
    let violations: Vec<ProblemViolation> = track
        .constraints
        .violations
        .iter()
        .map(|v| ProblemViolation {
            uav_id: uav_id.to_string(),
            constraint: v.constraint.clone(),
            worst: v.worst,
            limit: v.limit,
            count: v.count,
            at_point: v.at_point,
        })
        .collect();
    let named: Vec<String> = violations
        .iter()
        .map(|v| format!("{} (worst {}, limit {}, {} times)", v.constraint, v.worst, v.limit, v.count))
        .collect();
    let detail = format!(
        "the track of UAV {uav_id:?} breaks its constraints: {}; add ?force=true to export it anyway",
        named.join("; ")
    );
    Some(ApiError::new(Code::ConstraintViolation, detail).violations(violations))
}

/// One UAV's flyable mission: `mission.plan` (QGroundControl JSON) or
/// `mission.waypoints` (QGC WPL 110): take-off, ground speed, the route with pass
/// radii, holding, end action (and the no-fly zones as geofence in `.plan`). A track
/// whose constraint report is not ok is refused (`409 constraint_violation`, the
/// problem's `violations` naming each) unless `?force=true`.
#[utoipa::path(get, path = "/v1/jobs/{id}/uavs/{uav_id}/{file}", tag = "exports",
    params(("id" = String, Path, description = "Job id"), ("uav_id" = String, Path, description = "UAV id"),
        ("file" = String, Path, description = "`mission.plan` or `mission.waypoints`"), MissionQuery),
    responses(
        (status = 200, description = "The mission file", content_type = "text/plain", body = String),
        (status = 400, description = "Malformed query (`bad_request`)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job, UAV or file", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result (`job_not_succeeded`), or the track breaks its constraints and `force` is not set (`constraint_violation`, with `violations`)", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "The terrain has no geodetic origin, or past --export-timeout", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn uav_mission(
    State(state): State<AppState>,
    Path((id, uav_id, file)): Path<(String, String, String)>,
    ApiQuery(query): ApiQuery<MissionQuery>,
) -> Result<Response, ApiError> {
    let plan = match file.as_str() {
        "mission.plan" => true,
        "mission.waypoints" => false,
        _ => return Err(ApiError::not_found("file", &file)),
    };
    let force = query.force.unwrap_or(false);
    let altitude = query.altitude;
    let text = with_job(&state, &id, move |f, _| {
        let g = &f.grid.georef;
        let frame = match altitude.unwrap_or_else(|| AltitudeQuery::default_for(&f.terrain.id)) {
            AltitudeQuery::Amsl => qgc::AltitudeFrame::Amsl,
            AltitudeQuery::Relative => qgc::AltitudeFrame::Relative,
            AltitudeQuery::Terrain => qgc::AltitudeFrame::Terrain(&f.grid),
        };
        // Made first, so an export that cannot be made (no position, no UAV) says so.
        let text = if plan {
            let extent = Some((f.grid.origin(), f.grid.far_corner()));
            qgc::mission_plan(&f.result, &uav_id, g, &qgc::Fence { zones: &f.mission.no_fly_zones, extent }, frame)
        } else {
            qgc::mission_waypoints(&f.result, &uav_id, g, frame)
        }
        .map_err(export_error)?;
        match refused(&f.result, &uav_id) {
            Some(e) if !force => Err(e),
            _ => Ok(text),
        }
    })
    .await?;
    Ok(body(if plan { "application/json" } else { "text/plain; charset=utf-8" }, text))
}

/// A derived layer as an ESRI ASCII grid: `fused.asc`, `surface.asc` or `threat.asc`.
#[utoipa::path(get, path = "/v1/jobs/{id}/layers/{file}", tag = "exports",
    params(("id" = String, Path, description = "Job id"),
        ("file" = String, Path, description = "`fused.asc`, `surface.asc` or `threat.asc`")),
    responses(
        (status = 200, description = "ESRI ASCII grid", content_type = "text/plain", body = String),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job or layer", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has no result", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Past --export-timeout (`export_timeout`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn layer(
    State(state): State<AppState>,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let which = file.strip_suffix(".asc").and_then(layers::Layer::from_name);
    let Some(which) = which else { return Err(ApiError::not_found("layer", &file)) };
    let text = with_job(&state, &id, move |f, ctl| {
        match which {
            layers::Layer::Surface => layers::surface_asc_of(&*surface(f, ctl)?),
            layers::Layer::Fused => Ok(layers::fused_asc(&*f.fused(ctl)?)),
            // On the terrain's lattice, which the fused terrain shares: no fusing.
            layers::Layer::Threat => layers::threat_asc_with(&f.grid, &threat_field(&f.mission, &f.grid), ctl),
        }
        .map_err(export_error)
    })
    .await?;
    Ok(body("text/plain; charset=utf-8", text))
}
