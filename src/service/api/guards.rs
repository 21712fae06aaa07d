//! Middleware that keeps hostile or slow clients from hurting the others: the
//! in-flight and upload limits, the request-body timeout, the security headers of
//! every response, and how failed responses are logged.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderName, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use http_body_util::BodyExt;
use tower_http::classify::ServerErrorsFailureClass;
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::timeout::{TimeoutBody, TimeoutError};

use crate::service::api::body_rate::{MinRate, MinRateBody};
use crate::service::api::error::{ApiError, Code, InternalCause};
use crate::service::api::state::AppState;

/// The content security policy of the HTML pages (viewer and `/docs`): scripts,
/// data and frames from this server only, no inline script, never framed.
/// Plotly and Swagger UI set inline styles and draw into `data:`/`blob:` images.
pub const PAGE_POLICY: &str = "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; \
    img-src 'self' data: blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; \
    frame-ancestors 'none'";

/// `X-Content-Type-Options: nosniff` on every response.
pub fn nosniff() -> SetResponseHeaderLayer<HeaderValue> {
    SetResponseHeaderLayer::overriding(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"))
}

/// [`PAGE_POLICY`], with `tile_origin` (an online basemap's, `--basemap-url`)
/// added to `img-src` and `connect-src` when there is one.
pub fn page_policy_text(tile_origin: Option<&str>) -> String {
    let Some(origin) = tile_origin else { return PAGE_POLICY.to_string() };
    PAGE_POLICY
        .split("; ")
        .map(|d| match d.split(' ').next() {
            Some("img-src" | "connect-src") => format!("{d} {origin}"),
            _ => d.to_string(),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// [`page_policy_text`] as a `Content-Security-Policy` header.
pub fn page_policy(tile_origin: Option<&str>) -> SetResponseHeaderLayer<HeaderValue> {
    let policy =
        HeaderValue::from_str(&page_policy_text(tile_origin)).unwrap_or_else(|_| HeaderValue::from_static(PAGE_POLICY));
    SetResponseHeaderLayer::overriding(HeaderName::from_static("content-security-policy"), policy)
}

/// 429 over `--max-inflight` (the probes and `/metrics` are not behind it).
pub async fn limit_inflight(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let Ok(_permit) = state.inflight.clone().try_acquire_owned() else {
        return ApiError::new(Code::TooManyRequests, "too many requests at once")
            .limit("max_inflight")
            .retry_after(1)
            .into_response();
    };
    next.run(req).await
}

/// 429 over `--max-concurrent-uploads` on `POST` (terrain uploads), so slow
/// uploads cannot take every in-flight place.
pub async fn limit_uploads(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if req.method() != Method::POST {
        return next.run(req).await;
    }
    let Ok(_permit) = state.uploads.clone().try_acquire_owned() else {
        let max = state.cfg.max_concurrent_uploads;
        return ApiError::new(Code::TooManyRequests, format!("{max} terrain uploads are already in progress"))
            .limit("max_concurrent_uploads")
            .retry_after(5)
            .into_response();
    };
    next.run(req).await
}

/// Cuts a request body that sends nothing for `--body-timeout`, or that after
/// that long averages less than `--min-body-rate` ([`MinRateBody`]), and answers
/// 408 naming the limit, whatever the handler made of the broken body.
pub async fn cut_slow_bodies(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let timeout = state.cfg.timeouts.body();
    // `--min-body-rate` after `--body-timeout`.
    let bound = MinRate { rate: state.cfg.timeouts.min_body_rate.max(0.0), grace: timeout };
    let timed_out = Arc::new(AtomicBool::new(false));
    let too_slow = Arc::new(AtomicBool::new(false));
    let (parts, body) = req.into_parts();
    let body = {
        let timed_out = timed_out.clone();
        TimeoutBody::new(timeout, body).map_err(move |e| {
            if e.is::<TimeoutError>() {
                timed_out.store(true, Ordering::SeqCst);
            }
            e
        })
    };
    let body = MinRateBody::new(Body::new(body), bound, too_slow.clone());
    let resp = next.run(Request::from_parts(parts, Body::new(body))).await;
    let cut = if timed_out.load(Ordering::SeqCst) {
        Some((format!("no request body data for {} s", timeout.as_secs_f64()), "body_timeout"))
    } else if too_slow.load(Ordering::SeqCst) {
        let detail = format!(
            "the request body averaged less than {} bytes per second after its first {} s",
            bound.rate,
            bound.grace.as_secs_f64()
        );
        Some((detail, "min_body_rate"))
    } else {
        None
    };
    let Some((detail, limit)) = cut else { return resp };
    let mut resp = ApiError::new(Code::RequestTimeout, detail).limit(limit).into_response();
    resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    resp
}

/// Records in the store's health the outages requests met (`store_unavailable`,
/// `insufficient_storage`), so `/readyz` says so at once.
pub async fn record_store_outages(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let resp = next.run(req).await;
    match resp.extensions().get::<Code>() {
        Some(Code::StoreUnavailable) => state.health.mark_unavailable(),
        Some(Code::InsufficientStorage) => state.health.mark_storage_full(),
        _ => {}
    }
    resp
}

/// Logs the cause of every internal error answered (its problem tells the client
/// only that the server failed): the one place a request's internal error is logged.
pub async fn log_internal(req: Request, next: Next) -> Response {
    let resp = next.run(req).await;
    if let Some(InternalCause(cause)) = resp.extensions().get() {
        tracing::error!(error = %cause, "internal error");
    }
    resp
}

/// How a failed response is logged: 503 is an answer the service gives by design
/// (queue full, shutting down, not ready while draining): a warning; any other
/// 5xx or a failure without a response is an error.
pub fn failure_level(class: &ServerErrorsFailureClass) -> tracing::Level {
    match class {
        ServerErrorsFailureClass::StatusCode(StatusCode::SERVICE_UNAVAILABLE) => tracing::Level::WARN,
        _ => tracing::Level::ERROR,
    }
}

/// The trace layer's `on_failure`: [`failure_level`], with the latency.
pub fn log_failure(class: ServerErrorsFailureClass, latency: Duration, _span: &tracing::Span) {
    let latency_us = latency.as_micros() as u64;
    if failure_level(&class) == tracing::Level::WARN {
        tracing::warn!(classification = %class, latency_us, "service unavailable");
    } else {
        tracing::error!(classification = %class, latency_us, "response failed");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tile_origin_is_added_to_images_and_connections_only() {
        assert_eq!(page_policy_text(None), PAGE_POLICY);
        let with = page_policy_text(Some("https://tile.example.org"));
        let directives: Vec<&str> = with.split("; ").collect();
        assert_eq!(directives.len(), PAGE_POLICY.split("; ").count());
        for d in directives {
            let named = d.starts_with("img-src ") || d.starts_with("connect-src ");
            assert_eq!(d.ends_with(" https://tile.example.org"), named, "{d}");
            assert!(PAGE_POLICY.contains(d.trim_end_matches(" https://tile.example.org")), "{d}");
        }
    }

    #[test]
    fn only_503_is_a_warning() {
        let of = |s: StatusCode| failure_level(&ServerErrorsFailureClass::StatusCode(s));
        assert_eq!(of(StatusCode::SERVICE_UNAVAILABLE), tracing::Level::WARN);
        assert_eq!(of(StatusCode::INTERNAL_SERVER_ERROR), tracing::Level::ERROR);
        assert_eq!(of(StatusCode::BAD_GATEWAY), tracing::Level::ERROR);
        let error = ServerErrorsFailureClass::Error("boom".into());
        assert_eq!(failure_level(&error), tracing::Level::ERROR);
    }
}
