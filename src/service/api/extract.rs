//! The JSON extractor: body size limit, content type and serde errors all answer
//! the same problem shape as every other error.

use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, Request};
use axum::http::{HeaderMap, header};
use serde::de::DeserializeOwned;

use crate::request::json::parse_json;
use crate::request::shape::Schema;
use crate::service::api::error::{ApiError, Code};
use crate::service::api::state::AppState;

/// A JSON body, parsed with field paths in its errors.
#[derive(Debug)]
pub struct ApiJson<T> {
    /// The value.
    pub value: T,
    /// The raw body (for idempotency digests).
    pub raw: Bytes,
}

/// Whether the content type is JSON (`application/json` or `*/*+json`).
pub fn is_json(headers: &HeaderMap) -> bool {
    let Some(ct) = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()) else { return false };
    let mime = ct.split(';').next().unwrap_or("").trim().to_ascii_lowercase();
    mime == "application/json" || (mime.starts_with("application/") && mime.ends_with("+json"))
}

/// Reads a whole body up to `limit` bytes; over it, a 413 naming `limit_name`.
///
/// # Errors
/// 413 over the limit, 400 when the body cannot be read.
pub async fn read_limited(body: Body, limit: usize, limit_name: &str) -> Result<Bytes, ApiError> {
    match axum::body::to_bytes(body, limit).await {
        Ok(b) => Ok(b),
        Err(e) => {
            let inner = e.into_inner();
            let mut src: Option<&(dyn std::error::Error + 'static)> = Some(inner.as_ref());
            while let Some(s) = src {
                if s.is::<http_body_util::LengthLimitError>() {
                    return Err(too_large(limit as u64, limit_name));
                }
                src = s.source();
            }
            Err(ApiError::new(Code::BadRequest, format!("the body could not be read: {inner}")))
        }
    }
}

/// The 413 for a limit.
pub fn too_large(limit: u64, limit_name: &str) -> ApiError {
    ApiError::new(Code::PayloadTooLarge, format!("the body is larger than {limit_name} = {limit} bytes"))
        .limit(limit_name)
}

impl<T: DeserializeOwned + Schema> FromRequest<AppState> for ApiJson<T> {
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &AppState) -> Result<Self, ApiError> {
        ApiJson::from_request_inner(req, state).await
    }
}

impl<T: DeserializeOwned + Schema> ApiJson<T> {
    /// Checks the content type, reads up to `max_json_bytes` and parses.
    ///
    /// # Errors
    /// 415, 413, 400 or 422 problems.
    pub async fn from_request_inner(req: Request, state: &AppState) -> Result<Self, ApiError> {
        if !is_json(req.headers()) {
            return Err(ApiError::new(Code::UnsupportedMediaType, "send the body as Content-Type: application/json"));
        }
        let raw = read_limited(req.into_body(), state.cfg.limits.max_json_bytes, "max_json_bytes").await?;
        let value = parse_json(&raw)?;
        Ok(ApiJson { value, raw })
    }
}

/// A query string, whose rejection is a 400 problem.
#[derive(Debug)]
pub struct ApiQuery<T>(pub T);

impl<T: DeserializeOwned, S: Send + Sync> axum::extract::FromRequestParts<S> for ApiQuery<T> {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut axum::http::request::Parts, _: &S) -> Result<Self, ApiError> {
        axum::extract::Query::<T>::try_from_uri(&parts.uri)
            .map(|q| ApiQuery(q.0))
            .map_err(|e| ApiError::new(Code::BadRequest, format!("query string: {}", e.body_text())))
    }
}
