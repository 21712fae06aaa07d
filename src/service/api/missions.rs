//! `POST /v1/missions`: parse the request envelope, validate it (once, before any
//! I/O), resolve its points to the terrain's frame and check its endpoints there
//! (once), persist the planar mission, answer `202` with a receipt. The worker plans
//! the stored mission without checking it again (`planning::plan_checked`).

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use sha2::{Digest, Sha256};

use super::extract::ApiJson;
use super::views::JobReceipt;
use crate::planning::Mission;
use crate::planning::position::PositionError;
use crate::planning::validate::FieldError;
use crate::request::{MissionBody, MissionRequest, OnTerrainError, on_terrain};
use crate::service::api::error::{ApiError, Code, Failure, Problem};
use crate::service::api::state::AppState;
use crate::service::config::Limits;
use crate::service::store::{JobKind, NewJob};
use crate::service::terrains::TerrainError;

/// The terrain of a mission that names none.
pub const DEFAULT_TERRAIN: &str = "demo";

/// The routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/missions", post(create_mission))
}

fn invalid(f: FieldError) -> Failure {
    Failure::new(Code::InvalidField, f.to_string()).field(&f.field)
}

/// The 422 of a mission point that is not on passable terrain (the one wording of
/// [`crate::planning::endpoints::locate`], with the lat/lon it was given as).
pub fn off_terrain(f: FieldError) -> ApiError {
    ApiError::new(Code::OutOfBounds, f.to_string()).field(&f.field)
}

/// The 422 of a point that could not be made planar on terrain `terrain_id`.
pub fn position_error(e: PositionError, terrain_id: &str) -> ApiError {
    match e {
        PositionError::NoGeodeticOrigin { field } => ApiError::new(
            Code::NoGeodeticOrigin,
            format!(
                "{field} is given as lat/lon, but terrain {terrain_id:?} has no position on Earth: give it as \
                 {{x, y}}, or plan on a terrain with a position (one given at upload with ?lat=&lon=)"
            ),
        )
        .field(field),
        PositionError::Invalid(f) | PositionError::OutOfRange(f) => invalid(f).into(),
    }
}

/// A 422 `limit_exceeded` naming the field and the limit when `value > limit`.
pub(super) fn over(field: &str, value: usize, limit_name: &str, limit: usize) -> Result<(), Failure> {
    if value > limit {
        return Err(Failure::new(
            Code::LimitExceeded,
            format!("{field} is {value}, above the server's limit {limit_name} = {limit}"),
        )
        .field(field)
        .limit(limit_name));
    }
    Ok(())
}

/// Checks the configured limits.
///
/// # Errors
/// A 422 `limit_exceeded` naming the field and the limit.
pub fn check_limits<P>(m: &Mission<P>, l: &Limits) -> Result<(), Failure> {
    over("uavs", m.uavs.len(), "max_uavs", l.max_uavs)?;
    let p = &m.planner;
    over("planner.population", p.population, "max_population", l.max_population)?;
    over("planner.iterations", p.iterations, "max_iterations", l.max_iterations)?;
    over("planner.waypoints", p.waypoints, "max_waypoints", l.max_waypoints)?;
    over("planner.runs", p.runs, "max_runs", l.max_runs)
}

fn idempotency_key(headers: &HeaderMap) -> Option<String> {
    // Stored as a digest, so any header bytes work; an empty key means none.
    let v = headers.get("idempotency-key")?;
    (!v.as_bytes().is_empty()).then(|| hex::encode(Sha256::digest(v.as_bytes())))
}

/// Submits a mission as a planning job.
#[utoipa::path(post, path = "/v1/missions", tag = "missions",
    request_body(content = crate::request::schemas::MissionDoc, content_type = "application/json",
        description = "The mission JSON of the planning core (points as `{x, y}` or `{lat, lon}`), plus optional `terrain_id` (default `demo`) and `time_budget_s`"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Same key + same body: the same job; same key + another body: 422 (empty: ignored)")),
    responses(
        (status = 202, description = "Queued (committed)", body = JobReceipt,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON or header", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_json_bytes", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid field (also what the schema cannot say: a threat with neither radius_m nor peak; a range with min > max), unknown terrain, a target or start outside the terrain or on impassable terrain (no-data, a no-fly zone, over max_altitude_m: `out_of_bounds`), lat/lon on a terrain without a position (`no_geodetic_origin`), limit exceeded, idempotency key reused", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Too many requests", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Queue full or shutting down", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds"))),
    ))]
pub async fn create_mission(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: ApiJson<MissionBody>,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers);
    let request = MissionRequest::from_document(body.value.0)?;
    // The server's limits first: over one, the problem names the limit.
    check_limits(&request.mission, &state.cfg.limits)?;
    request.validate()?;
    if state.draining() {
        return Err(ApiError::new(Code::ShuttingDown, "the server is shutting down; retry on another").retry_after(5));
    }
    let terrain_id = request.terrain_id.clone().unwrap_or_else(|| DEFAULT_TERRAIN.to_string());
    let digest = hex::encode(Sha256::digest(&body.raw));
    let max_queued = state.cfg.max_queued;
    let submitted = state
        .blocking(move |s| {
            let terrain = s.store.get_terrain(&terrain_id)?.ok_or_else(|| {
                ApiError::new(Code::UnknownTerrain, format!("no terrain with id {terrain_id:?}")).field("terrain_id")
            })?;
            let grid = s.files.load(&terrain).map_err(|e| match e {
                // stored before the cell-geometry bounds: refused as an upload now is
                TerrainError::Degenerate { message, bound } => {
                    ApiError::new(Code::InvalidTerrain, message).limit(bound).field("terrain_id")
                }
                e => ApiError::internal(format!("stored terrain: {e}")),
            })?;
            // Points made planar (the converted ones range-checked); outside, no-data,
            // no-fly and over-altitude endpoints refused on the cached grid, before
            // the job is accepted.
            let resolved = on_terrain(request.mission, &grid).map_err(|e| match e {
                OnTerrainError::Position(e) => position_error(e, &terrain_id),
                OnTerrainError::OffTerrain(f) => off_terrain(f),
            })?;
            let job = NewJob {
                id: format!("j_{}", uuid::Uuid::now_v7().simple()),
                kind: JobKind::Plan,
                terrain_id,
                time_budget_s: request.time_budget_s,
                payload: serde_json::to_string(&resolved.mission).map_err(ApiError::internal)?,
                idempotency: key.map(|k| (k, digest)),
            };
            Ok::<_, ApiError>(s.queue.submit(job, max_queued)?)
        })
        .await?;
    let receipt = JobReceipt::from(&submitted.job);
    let mut resp =
        (StatusCode::ACCEPTED, [(header::LOCATION, receipt.location.clone())], axum::Json(receipt)).into_response();
    if submitted.replayed {
        resp.headers_mut().insert("idempotent-replayed", header::HeaderValue::from_static("true"));
    }
    Ok(resp)
}
