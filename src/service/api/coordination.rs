//! `POST /v1/coordination`: arrival coordination, answered synchronously.

use axum::Router;
use axum::routing::post;

use super::extract::ApiJson;
use super::missions::over;
use crate::planning::coordination::{Coordination, CoordinationRequest, coordinate};
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;

/// The routes.
pub fn router() -> Router<AppState> {
    Router::new().route("/v1/coordination", post(coordinate_arrivals))
}

/// Coordinates arrival times for given track lengths.
#[utoipa::path(post, path = "/v1/coordination", tag = "coordination",
    request_body(content = crate::request::schemas::CoordinationRequestDoc, content_type = "application/json",
        description = "`{uavs: [{id, track_length_m, speed_mps?: {min, max}}], interval_s?: {min, max}}`"),
    responses(
        (status = 200, description = "`{state: simultaneous|sequential|infeasible, interval_s, arrivals, conflicts [{uav_ids, kind, pair_count, detail}]}` (at most 2 conflicts per UAV)", body = Object),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_json_bytes", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid field (also what the schema cannot say: a speed or interval range with min > max), or more UAVs than `max_uavs` (`limit_exceeded`)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn coordinate_arrivals(
    axum::extract::State(state): axum::extract::State<AppState>,
    body: ApiJson<CoordinationRequest>,
) -> Result<axum::Json<Coordination>, ApiError> {
    let request = body.value;
    over("uavs", request.uavs.len(), "max_uavs", state.cfg.limits.max_uavs)?;
    let result = state
        .blocking(move |_| {
            coordinate(&request).map_err(|e| ApiError::new(Code::InvalidField, e.to_string()).field(&e.field))
        })
        .await?;
    Ok(axum::Json(result))
}
