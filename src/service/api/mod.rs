//! The HTTP layer: one router per resource, merged with all middleware in [`app`];
//! the [`state`] every handler is given, the [`error`] a handler answers (a
//! [`crate::service::problem::Failure`] with its response headers) and the memory
//! [`budget`] of concurrent terrain decodes. Nothing below this folder names it.

pub mod basemap;
pub mod body_rate;
pub mod budget;
pub mod coordination;
pub mod drawing;
pub mod error;
pub mod exports;
pub mod extract;
pub mod guards;
pub mod health;
pub mod jobs;
pub mod missions;
pub mod origin;
pub mod position;
pub mod result_schemas;
pub mod schemas;
pub mod state;
pub mod terrains;
pub mod viewer;
pub mod views;

use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::{DefaultBodyLimit, MatchedPath, Request, State};
use axum::http::{HeaderName, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use tower::ServiceBuilder;
use tower_http::compression::CompressionLayer;
use tower_http::compression::predicate::{DefaultPredicate, Predicate};
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::{DefaultOnResponse, TraceLayer};
use utoipa::OpenApi;

use crate::service::api::error::{ApiError, Code};
use crate::service::api::origin::OriginResponses;
use crate::service::api::state::AppState;

const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(title = "uav-planner", description = "Threat-avoiding 3D track planning for UAV teams: terrains, \
        mission jobs on a worker pool, arrival coordination. Errors are RFC 9457 problems \
        (`application/problem+json`) with a stable `code`."),
    paths(
        terrains::create_terrain, terrains::list_terrains, terrains::get_terrain, terrains::delete_terrain,
        viewer::terrain_heights, drawing::fused_view, position::terrain_position, position::terrain_lon_lat,
        basemap::basemap_info, basemap::basemap_tile,
        exports::render_svg, exports::render_png, exports::tracks_geojson, exports::tracks_planar,
        exports::tracks_kml,
        exports::uav_mission, exports::layer,
        missions::create_mission,
        jobs::list_jobs, jobs::get_job, jobs::cancel_job, jobs::job_events,
        coordination::coordinate_arrivals,
        health::livez, health::readyz, health::metrics,
    ),
    components(schemas(crate::service::api::error::Problem, crate::service::api::error::Code)),
    modifiers(&BearerAuth, &OriginResponses),
    tags(
        (name = "terrains", description = "Terrain uploads"),
        (name = "missions", description = "Mission submission"),
        (name = "jobs", description = "Planning jobs"),
        (name = "coordination", description = "Arrival coordination"),
        (name = "exports", description = "Maps, tracks and flyable missions of a succeeded job"),
        (name = "basemap", description = "The map drawn under the terrain"),
        (name = "health", description = "Probes and metrics"),
    )
)]
pub struct ApiDoc;

struct BearerAuth;

impl utoipa::Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(HttpBuilder::new().scheme(HttpAuthScheme::Bearer).build()),
        );
        for (path, item) in openapi.paths.paths.iter_mut() {
            if !path.starts_with("/v1/") && path != "/metrics" {
                continue;
            }
            for op in [&mut item.get, &mut item.post, &mut item.delete].into_iter().flatten() {
                op.security = Some(vec![SecurityRequirement::default(), SecurityRequirement::new("bearer", [""; 0])]);
            }
        }
    }
}

/// The spec as YAML (what `openapi/openapi.yaml` holds).
pub fn openapi_yaml() -> String {
    ApiDoc::openapi().to_yaml().unwrap_or_default()
}

/// The spec a server serves: [`ApiDoc`] with this server's limits as the maxima of
/// the planner's counts and of a mission's UAVs (`openapi/openapi.yaml` has the
/// defaults).
pub fn served_spec(limits: &crate::service::config::Limits) -> serde_json::Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).unwrap_or_default();
    let schemas = &mut doc["components"]["schemas"];
    for (field, max) in [
        ("population", limits.max_population),
        ("iterations", limits.max_iterations),
        ("waypoints", limits.max_waypoints),
        ("runs", limits.max_runs),
    ] {
        schemas["Planner"]["properties"][field]["maximum"] = max.into();
    }
    schemas["Mission"]["properties"]["uavs"]["maxItems"] = limits.max_uavs.into();
    doc
}

async fn openapi_json(State(state): State<AppState>) -> Response {
    let body = serde_json::to_string_pretty(&served_spec(&state.cfg.limits)).unwrap_or_default();
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

const DOCS_HTML: &str = r##"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>uav-planner API</title>
<link rel="stylesheet" href="/docs/swagger-ui.css"></head>
<body><div id="swagger-ui"></div><script src="/docs/swagger-ui-bundle.js"></script>
<script src="/docs/init.js"></script>
</body></html>"##;

/// Starts Swagger UI (a file, not an inline script: the page policy allows none).
const DOCS_INIT_JS: &str = r##"window.ui = SwaggerUIBundle({ url: "/openapi.json", dom_id: "#swagger-ui" });"##;

async fn docs() -> Html<&'static str> {
    Html(DOCS_HTML)
}

async fn docs_js() -> Response {
    static JS: &[u8] = include_bytes!("../../../assets/swagger-ui/swagger-ui-bundle.js");
    ([(header::CONTENT_TYPE, "application/javascript"), (header::CACHE_CONTROL, "max-age=86400")], JS).into_response()
}

async fn docs_init_js() -> Response {
    ([(header::CONTENT_TYPE, "application/javascript"), (header::CACHE_CONTROL, "max-age=300")], DOCS_INIT_JS)
        .into_response()
}

async fn docs_css() -> Response {
    static CSS: &[u8] = include_bytes!("../../../assets/swagger-ui/swagger-ui.css");
    ([(header::CONTENT_TYPE, "text/css"), (header::CACHE_CONTROL, "max-age=86400")], CSS).into_response()
}

async fn not_found(req: Request) -> ApiError {
    ApiError::new(Code::NotFound, format!("no route {}", req.uri().path()))
}

async fn method_not_allowed(req: Request) -> ApiError {
    ApiError::new(Code::MethodNotAllowed, format!("{} is not allowed on {}", req.method(), req.uri().path()))
}

/// Bearer API keys on `/v1/*` and `/metrics` when configured.
async fn require_key(State(state): State<AppState>, req: Request, next: Next) -> Result<Response, ApiError> {
    if state.cfg.api_keys.is_empty() {
        return Ok(next.run(req).await);
    }
    let given = req.headers().get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|v| {
        let (scheme, token) = v.split_once(' ')?;
        scheme.eq_ignore_ascii_case("bearer").then(|| token.trim().to_string())
    });
    let ok = given.is_some_and(|g| state.cfg.api_keys.iter().any(|k| constant_time_eq(k.as_bytes(), g.as_bytes())));
    if ok {
        Ok(next.run(req).await)
    } else {
        Err(ApiError::new(Code::Unauthorized, "send Authorization: Bearer <api key>"))
    }
}

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// HTTP metrics of every matched route.
async fn observe(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let t0 = Instant::now();
    let method = req.method().to_string();
    let route = req.extensions().get::<MatchedPath>().map_or("unmatched", |m| m.as_str()).to_string();
    let resp = next.run(req).await;
    state.metrics.http_request(&method, &route, resp.status().as_u16(), t0.elapsed().as_secs_f64());
    resp
}

/// The HTML pages and what they load, under the page policy.
fn pages(state: &AppState) -> Router<AppState> {
    let tile_origin = state.basemap.as_deref().and_then(crate::service::basemap::Basemap::foreign_origin);
    Router::new()
        .merge(viewer::static_router())
        .route("/docs", get(docs))
        .route("/docs/init.js", get(docs_init_js))
        .route("/docs/swagger-ui-bundle.js", get(docs_js))
        .route("/docs/swagger-ui.css", get(docs_css))
        .layer(guards::page_policy(tile_origin))
}

/// The whole application: every route and every middleware, in one place.
pub fn app(state: AppState) -> Router {
    let key = || middleware::from_fn_with_state(state.clone(), require_key);
    let policy = std::sync::Arc::new(origin::OriginPolicy::of(&state.cfg));
    let origin_check = || middleware::from_fn_with_state(policy.clone(), origin::check_origin);
    let v1 = Router::new()
        .merge(terrains::router().route_layer(middleware::from_fn_with_state(state.clone(), guards::limit_uploads)))
        .merge(missions::router())
        .merge(jobs::router())
        .merge(coordination::router())
        .merge(viewer::api_router())
        .merge(position::router())
        .merge(basemap::router())
        .merge(exports::router())
        .route_layer(key());
    let trace = TraceLayer::new_for_http()
        .make_span_with(|req: &Request| {
            let id = req.headers().get(REQUEST_ID).and_then(|v| v.to_str().ok()).unwrap_or("-");
            tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
        })
        .on_request(())
        .on_response(DefaultOnResponse::new().level(tracing::Level::INFO).latency_unit(tower_http::LatencyUnit::Micros))
        .on_failure(guards::log_failure);
    let limited = Router::new()
        .merge(v1)
        .merge(pages(&state))
        .route("/openapi.json", get(openapi_json))
        .route_layer(middleware::from_fn_with_state(state.clone(), guards::limit_inflight))
        .route_layer(origin_check());
    Router::new()
        .merge(limited)
        .merge(health::probes_router())
        .merge(health::metrics_router().route_layer(key()).route_layer(origin_check()))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::disable())
        .layer(middleware::from_fn(guards::log_internal))
        .layer(middleware::from_fn_with_state(state.clone(), guards::record_store_outages))
        .route_layer(middleware::from_fn_with_state(state.clone(), observe))
        .layer(
            ServiceBuilder::new()
                .layer(guards::nosniff())
                .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
                .layer(trace)
                .layer(PropagateRequestIdLayer::new(REQUEST_ID))
                .layer(middleware::from_fn_with_state(state.clone(), guards::cut_slow_bodies))
                .layer(tower_http::timeout::TimeoutLayer::with_status_code(
                    StatusCode::REQUEST_TIMEOUT,
                    Duration::from_secs(300),
                ))
                // gzip or br when the client accepts it; not the event streams, images
                // or bodies of 32 bytes and less (the default predicate), nor bodies
                // over MAX_COMPRESSED_BODY.
                .layer(CompressionLayer::new().compress_when(DefaultPredicate::new().and(NotHuge))),
        )
        .with_state(state)
}

/// Bodies larger than this go out uncompressed: compression on the fly runs at
/// about 10 MB/s of one core, so a 6.35 M-cell terrain's 116 MB `fused.asc` took
/// 12 s compressed against 1.2 s as it is (docs/performance.md, "The viewer").
/// The viewer's scripts and drawing routes stay well below it.
pub const MAX_COMPRESSED_BODY: u64 = 8 << 20;

/// The predicate that keeps bodies over [`MAX_COMPRESSED_BODY`] (of known size)
/// uncompressed.
#[derive(Debug, Clone, Copy)]
struct NotHuge;

impl Predicate for NotHuge {
    fn should_compress<B: http_body::Body>(&self, response: &axum::http::Response<B>) -> bool {
        response.body().size_hint().exact().is_none_or(|n| n <= MAX_COMPRESSED_BODY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::coordination::CoordinationRequest;
    use crate::request::MissionBody;
    use crate::request::shape::Schema;

    /// Bodies of known size up to [`MAX_COMPRESSED_BODY`] may be compressed, larger
    /// ones not; a streamed body (size unknown) may.
    #[test]
    fn only_bodies_over_the_cap_are_kept_uncompressed() {
        let sized = |n: u64| axum::http::Response::new(axum::body::Body::from(vec![b'x'; usize::try_from(n).unwrap()]));
        assert!(NotHuge.should_compress(&sized(MAX_COMPRESSED_BODY)));
        assert!(!NotHuge.should_compress(&sized(MAX_COMPRESSED_BODY + 1)));
        let chunks = futures_util::stream::iter([Ok::<_, std::io::Error>(axum::body::Bytes::from_static(b"x"))]);
        assert!(NotHuge.should_compress(&axum::http::Response::new(axum::body::Body::from_stream(chunks))));
    }

    /// What a body's JSON shape is checked against is what the document says.
    fn same_as_the_document<T: Schema>(doc: &serde_json::Value) {
        let own = T::components().as_object().expect("a map of schemas");
        assert!(own.contains_key(T::NAME), "{} brings its own schema", T::NAME);
        for (name, schema) in own {
            assert_eq!(schema, &doc["components"]["schemas"][name], "{}: schema {name}", T::NAME);
        }
    }

    #[test]
    fn the_request_schemas_are_the_documents() {
        let doc = serde_json::to_value(ApiDoc::openapi()).unwrap();
        same_as_the_document::<MissionBody>(&doc);
        same_as_the_document::<crate::planning::Mission>(&doc);
        same_as_the_document::<CoordinationRequest>(&doc);
        same_as_the_document::<terrains::SyntheticRequest>(&doc);
    }
}
