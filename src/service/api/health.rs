//! `/livez`, `/readyz` (open, outside every limit) and `/metrics` (behind the API
//! key when keys are set, outside the in-flight limit).

use axum::Router;
use axum::extract::State;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use super::views::Health;
use crate::service::api::state::AppState;
use crate::service::store::health::Readiness;

/// The probes.
pub fn probes_router() -> Router<AppState> {
    Router::new().route("/livez", get(livez)).route("/readyz", get(readyz))
}

/// `/metrics`.
pub fn metrics_router() -> Router<AppState> {
    Router::new().route("/metrics", get(metrics))
}

fn health(status: StatusCode, text: &str) -> Response {
    (status, axum::Json(Health { status: text.to_string() })).into_response()
}

/// The process is up.
#[utoipa::path(get, path = "/livez", tag = "health",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn livez() -> Response {
    health(StatusCode::OK, "ok")
}

/// The store answers (as its background check last found it: never waits for
/// the database) and the server is not draining.
#[utoipa::path(get, path = "/readyz", tag = "health",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "Draining, store unavailable or storage full", body = Health),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Response {
    if state.draining() {
        return health(StatusCode::SERVICE_UNAVAILABLE, "draining");
    }
    match state.health.readiness() {
        Readiness::Ready => health(StatusCode::OK, "ok"),
        not_ready => health(StatusCode::SERVICE_UNAVAILABLE, not_ready.name()),
    }
}

/// Prometheus metrics (send the API key when keys are set).
#[utoipa::path(get, path = "/metrics", tag = "health",
    responses(
        (status = 200, description = "Prometheus text format", body = String, content_type = "text/plain"),
        (status = 401, description = "API key missing or wrong", body = crate::service::api::error::Problem,
            content_type = "application/problem+json"),
    ))]
pub async fn metrics(State(state): State<AppState>) -> Response {
    let counts = state.blocking(|s| s.store.count_by_status()).await.unwrap_or_default();
    let mut text = state.metrics.render(&counts, state.queue.running_count(), state.draining());
    let (reused, built) = state.files.surface_uses();
    text.push_str("# HELP uav_surfaces_total Planning surfaces built, or reused from this replica's cache.\n");
    text.push_str("# TYPE uav_surfaces_total counter\n");
    text.push_str(&format!(
        "uav_surfaces_total{{outcome=\"reused\"}} {reused}\nuav_surfaces_total{{outcome=\"built\"}} {built}\n"
    ));
    ([(header::CONTENT_TYPE, "text/plain; version=0.0.4")], text).into_response()
}
