//! The JSON extractor: body size limit, content type and serde errors all answer
//! the same problem shape as every other error.

use axum::body::{Body, Bytes};
use axum::extract::{FromRequest, Request};
use axum::http::{HeaderMap, header};
use serde::de::DeserializeOwned;

use super::shape::{self, Schema};
use crate::service::error::{ApiError, Code, Failure};
use crate::service::state::AppState;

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

/// Parses JSON with the failing field's path in the error, refusing data after the
/// document and values whose JSON type the schema does not allow (an array for an
/// object: serde alone would read it as a struct).
///
/// # Errors
/// 400 for malformed JSON or trailing data, 422 naming the field for a well-formed
/// document that does not fit (unknown field, wrong type or shape, missing field,
/// NaN or Infinity).
pub fn parse_json<T: DeserializeOwned + Schema>(bytes: &[u8]) -> Result<T, Failure> {
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize::<_, T>(&mut *de).map_err(|e| serde_problem(bytes, e))?;
    de.end().map_err(|e| Failure::new(Code::MalformedJson, format!("data after the JSON document: {e}")))?;
    let doc: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| Failure::new(Code::MalformedJson, e.to_string()))?;
    if let Some((field, reason)) = shape::mismatch(&doc, T::NAME) {
        let e = Failure::new(Code::InvalidField, reason);
        return Err(if field.is_empty() { e } else { e.field(field) });
    }
    Ok(value)
}

pub(crate) fn serde_problem(bytes: &[u8], err: serde_path_to_error::Error<serde_json::Error>) -> Failure {
    let path = err.path().to_string();
    let inner = err.into_inner();
    let field = if path == "." { None } else { Some(path) };
    let with_field = |e: Failure, field: Option<String>| match field {
        Some(f) => e.field(f),
        None => e,
    };
    match inner.classify() {
        serde_json::error::Category::Data => {
            let mut field = field;
            let msg = inner.to_string();
            if let Some(name) = msg.strip_prefix("unknown field `").and_then(|s| s.split('`').next()) {
                field = Some(match field {
                    Some(p) if !p.ends_with(name) => format!("{p}.{name}"),
                    Some(p) => p,
                    None => name.to_string(),
                });
            }
            with_field(Failure::new(Code::InvalidField, strip_position(&msg)), field)
        }
        // serde_json reports some type errors (e.g. `null` for an enum) as
        // syntax errors: a document that parses as a `Value` is well-formed.
        serde_json::error::Category::Syntax if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok() => {
            let msg = format!("wrong type or value: {}", strip_position(&inner.to_string()));
            with_field(Failure::new(Code::InvalidField, msg), field)
        }
        serde_json::error::Category::Syntax if non_finite_at(bytes, &inner) => {
            with_field(Failure::new(Code::InvalidField, "must be a finite number (NaN and Infinity are not)"), field)
        }
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof | serde_json::error::Category::Io => {
            Failure::new(Code::MalformedJson, inner.to_string())
        }
    }
}

fn strip_position(msg: &str) -> String {
    msg.split(" at line ").next().unwrap_or(msg).to_string()
}

/// Whether the syntax error sits on a `NaN` / `Infinity` token.
fn non_finite_at(bytes: &[u8], e: &serde_json::Error) -> bool {
    let Some(line) = bytes.split(|b| *b == b'\n').nth(e.line().saturating_sub(1)) else { return false };
    let col = e.column().saturating_sub(1);
    let from = col.saturating_sub(9);
    let window = String::from_utf8_lossy(&line[from.min(line.len())..(col + 9).min(line.len())]).to_string();
    window.contains("NaN") || window.contains("Infinity")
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
        let value = parse_json(&raw).map_err(ApiError::from)?;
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
