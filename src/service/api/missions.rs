//! `POST /v1/missions`: validate, persist, answer `202` with a receipt.

use axum::Router;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use sha2::{Digest, Sha256};

use super::extract::ApiJson;
use super::views::JobReceipt;
use crate::planning::Mission;
use crate::planning::endpoints::{check_endpoints, endpoints};
use crate::planning::validate::validate_mission;
use crate::service::config::Limits;
use crate::service::error::{ApiError, Code, Problem};
use crate::service::state::AppState;
use crate::service::store::files::TerrainError;
use crate::service::store::{JobKind, NewJob, TerrainRecord};

/// The terrain of a mission that names none.
pub const DEFAULT_TERRAIN: &str = "demo";

/// The routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/missions", post(create_mission))
}

/// A 422 `limit_exceeded` naming the field and the limit when `value > limit`.
pub(super) fn over(field: &str, value: usize, limit_name: &str, limit: usize) -> Result<(), ApiError> {
    if value > limit {
        return Err(ApiError::new(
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
pub fn check_limits(m: &Mission, l: &Limits) -> Result<(), ApiError> {
    over("uavs", m.uavs.len(), "max_uavs", l.max_uavs)?;
    let p = &m.planner;
    over("planner.population", p.population, "max_population", l.max_population)?;
    over("planner.iterations", p.iterations, "max_iterations", l.max_iterations)?;
    over("planner.waypoints", p.waypoints, "max_waypoints", l.max_waypoints)?;
    over("planner.runs", p.runs, "max_runs", l.max_runs)
}

/// Checks that the target and every start lie on the terrain.
///
/// # Errors
/// A 422 `out_of_bounds` naming the point.
pub fn check_bounds(m: &Mission, t: &TerrainRecord) -> Result<(), ApiError> {
    for (field, p) in endpoints(m) {
        if !(p.x >= t.origin_x && p.x <= t.max_x && p.y >= t.origin_y && p.y <= t.max_y) {
            return Err(ApiError::new(
                Code::OutOfBounds,
                format!(
                    "({}, {}) lies outside terrain {:?} (x {} to {}, y {} to {})",
                    p.x, p.y, t.id, t.origin_x, t.max_x, t.origin_y, t.max_y
                ),
            )
            .field(field));
        }
    }
    Ok(())
}

fn idempotency_key(headers: &HeaderMap) -> Option<String> {
    // Stored as a digest, so any header bytes work; an empty key means none.
    let v = headers.get("idempotency-key")?;
    (!v.as_bytes().is_empty()).then(|| hex::encode(Sha256::digest(v.as_bytes())))
}

/// Submits a mission as a planning job.
#[utoipa::path(post, path = "/v1/missions", tag = "missions",
    request_body(content = super::schemas::MissionDoc, content_type = "application/json",
        description = "The mission JSON of the planning core, plus optional `terrain_id` (default `demo`) and `time_budget_s`"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Same key + same body: the same job; same key + another body: 422 (empty: ignored)")),
    responses(
        (status = 202, description = "Queued (committed)", body = JobReceipt,
            headers(("Location" = String, description = "/v1/jobs/{id}"))),
        (status = 400, description = "Malformed JSON or header", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_json_bytes", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid field (also what the schema cannot say: a target or start on no-data, in a no-fly zone or over max_altitude_m; a threat with neither radius_m nor peak; a range with min > max), unknown terrain, outside the terrain, limit exceeded, idempotency key reused", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Too many requests", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Queue full or shutting down", body = Problem, content_type = "application/problem+json",
            headers(("Retry-After" = u64, description = "Seconds"))),
    ))]
pub async fn create_mission(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: ApiJson<Mission>,
) -> Result<Response, ApiError> {
    let key = idempotency_key(&headers);
    let mut mission = body.value;
    // The server's limits first: over one, the problem names the limit.
    check_limits(&mission, &state.cfg.limits)?;
    validate_mission(&mission).map_err(|f| ApiError::new(Code::InvalidField, f.to_string()).field(&f.field))?;
    if state.draining() {
        return Err(ApiError::new(Code::ShuttingDown, "the server is shutting down; retry on another").retry_after(5));
    }
    let terrain_id = mission.terrain_id.clone().unwrap_or_else(|| DEFAULT_TERRAIN.to_string());
    mission.terrain_id = Some(terrain_id.clone());
    let payload = serde_json::to_string(&mission).map_err(ApiError::internal)?;
    let digest = hex::encode(Sha256::digest(&body.raw));
    let max_queued = state.cfg.max_queued;
    let (job, new) = state
        .blocking(move |s| {
            let terrain = s.store.get_terrain(&terrain_id)?.ok_or_else(|| {
                ApiError::new(Code::UnknownTerrain, format!("no terrain with id {terrain_id:?}")).field("terrain_id")
            })?;
            check_bounds(&mission, &terrain)?;
            // No-data, no-fly and over-altitude endpoints, on the cached grid: the
            // same 422 the job would fail with, before it is accepted.
            let grid = s.files.load(&terrain).map_err(|e| match e {
                // stored before the cell-geometry bounds: refused as an upload now is
                TerrainError::Degenerate { message, bound } => {
                    ApiError::new(Code::InvalidTerrain, message).limit(bound).field("terrain_id")
                }
                e => ApiError::internal(format!("stored terrain: {e}")),
            })?;
            check_endpoints(&grid, &mission)
                .map_err(|f| ApiError::new(Code::InvalidField, f.to_string()).field(&f.field))?;
            let job = NewJob {
                id: format!("j_{}", uuid::Uuid::now_v7().simple()),
                kind: JobKind::Plan,
                terrain_id,
                payload,
                idempotency: key.map(|k| (k, digest)),
            };
            Ok::<_, ApiError>(s.store.enqueue(job, max_queued)?)
        })
        .await?;
    if new {
        state.jobs.wake.notify();
    }
    let receipt = JobReceipt::from(&job);
    let mut resp =
        (StatusCode::ACCEPTED, [(header::LOCATION, receipt.location.clone())], axum::Json(receipt)).into_response();
    if !new {
        resp.headers_mut().insert("idempotent-replayed", header::HeaderValue::from_static("true"));
    }
    Ok(resp)
}
