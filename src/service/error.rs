//! The one error-code table, the RFC 9457 problem body, and the HTTP error type.
//!
//! Every error the API answers, synchronously or stored on a failed job, is a
//! [`Problem`] built from a [`Code`]: the code fixes status, title and type URI.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A stable machine error code (serialised snake_case in `code`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Code {
    /// The body is not well-formed JSON.
    MalformedJson,
    /// A query parameter or header is malformed.
    BadRequest,
    /// API keys are configured and the request has none or a wrong one.
    Unauthorized,
    /// No such resource.
    NotFound,
    /// The route exists but not with this method.
    MethodNotAllowed,
    /// The terrain is used by a queued or running job.
    TerrainInUse,
    /// The job has already finished.
    JobFinished,
    /// The body is larger than a configured limit.
    PayloadTooLarge,
    /// The request's content type is not accepted here.
    UnsupportedMediaType,
    /// The uploaded terrain is in no supported format.
    UnsupportedTerrainFormat,
    /// A field is missing, unknown, of the wrong type or out of range.
    InvalidField,
    /// A field exceeds a configured limit.
    LimitExceeded,
    /// The mission names a terrain that does not exist.
    UnknownTerrain,
    /// A target or start lies outside the terrain or on impassable terrain.
    OutOfBounds,
    /// The target cannot be reached.
    Unreachable,
    /// The uploaded terrain could not be read.
    InvalidTerrain,
    /// The terrain's CRS (named by the file or given as `crs`) is unknown or unsupported.
    UnsupportedCrs,
    /// The same `Idempotency-Key` was used with another body.
    IdempotencyKeyReused,
    /// The request body stopped arriving (`--body-timeout`).
    RequestTimeout,
    /// Too many requests at once.
    TooManyRequests,
    /// The job queue is full.
    QueueFull,
    /// Terrain decodes in progress hold the whole memory budget (`max_decode_bytes`).
    DecodeBudgetFull,
    /// The server is shutting down.
    ShuttingDown,
    /// A job ran past its time budget.
    JobTimeout,
    /// A job panicked inside the planner.
    JobPanicked,
    /// A job was started too many times (the server died each time).
    JobAbandoned,
    /// The job has no result (yet): exports need a succeeded job.
    JobNotSucceeded,
    /// A geodetic export of a terrain without a geodetic origin.
    NoGeodeticOrigin,
    /// An export ran past the server's `--export-timeout`.
    ExportTimeout,
    /// A flyable export of a track whose constraint report is not ok (without
    /// `?force=true`); the problem's `violations` name them.
    ConstraintViolation,
    /// Something went wrong on the server.
    Internal,
}

impl Code {
    /// Every code, for the documentation table.
    pub const ALL: [Code; 31] = [
        Code::MalformedJson,
        Code::BadRequest,
        Code::Unauthorized,
        Code::NotFound,
        Code::MethodNotAllowed,
        Code::TerrainInUse,
        Code::JobFinished,
        Code::PayloadTooLarge,
        Code::UnsupportedMediaType,
        Code::UnsupportedTerrainFormat,
        Code::InvalidField,
        Code::LimitExceeded,
        Code::UnknownTerrain,
        Code::OutOfBounds,
        Code::Unreachable,
        Code::InvalidTerrain,
        Code::UnsupportedCrs,
        Code::IdempotencyKeyReused,
        Code::RequestTimeout,
        Code::TooManyRequests,
        Code::QueueFull,
        Code::DecodeBudgetFull,
        Code::ShuttingDown,
        Code::JobTimeout,
        Code::JobPanicked,
        Code::JobAbandoned,
        Code::JobNotSucceeded,
        Code::NoGeodeticOrigin,
        Code::ExportTimeout,
        Code::ConstraintViolation,
        Code::Internal,
    ];

    /// The table: HTTP status, title and snake_case name of each code.
    pub fn spec(self) -> (StatusCode, &'static str, &'static str) {
        use StatusCode as S;
        match self {
            Code::MalformedJson => (S::BAD_REQUEST, "Malformed JSON", "malformed_json"),
            Code::BadRequest => (S::BAD_REQUEST, "Bad request", "bad_request"),
            Code::Unauthorized => (S::UNAUTHORIZED, "Unauthorized", "unauthorized"),
            Code::NotFound => (S::NOT_FOUND, "Not found", "not_found"),
            Code::MethodNotAllowed => (S::METHOD_NOT_ALLOWED, "Method not allowed", "method_not_allowed"),
            Code::TerrainInUse => (S::CONFLICT, "Terrain in use", "terrain_in_use"),
            Code::JobFinished => (S::CONFLICT, "Job already finished", "job_finished"),
            Code::PayloadTooLarge => (S::PAYLOAD_TOO_LARGE, "Payload too large", "payload_too_large"),
            Code::UnsupportedMediaType => {
                (S::UNSUPPORTED_MEDIA_TYPE, "Unsupported media type", "unsupported_media_type")
            }
            Code::UnsupportedTerrainFormat => {
                (S::UNSUPPORTED_MEDIA_TYPE, "Unsupported terrain format", "unsupported_terrain_format")
            }
            Code::InvalidField => (S::UNPROCESSABLE_ENTITY, "Invalid field", "invalid_field"),
            Code::LimitExceeded => (S::UNPROCESSABLE_ENTITY, "Limit exceeded", "limit_exceeded"),
            Code::UnknownTerrain => (S::UNPROCESSABLE_ENTITY, "Unknown terrain", "unknown_terrain"),
            Code::OutOfBounds => (S::UNPROCESSABLE_ENTITY, "Not on passable terrain", "out_of_bounds"),
            Code::Unreachable => (S::UNPROCESSABLE_ENTITY, "Target unreachable", "unreachable"),
            Code::InvalidTerrain => (S::UNPROCESSABLE_ENTITY, "Invalid terrain", "invalid_terrain"),
            Code::UnsupportedCrs => (S::UNPROCESSABLE_ENTITY, "Unsupported CRS", "unsupported_crs"),
            Code::IdempotencyKeyReused => (S::UNPROCESSABLE_ENTITY, "Idempotency key reused", "idempotency_key_reused"),
            Code::RequestTimeout => (S::REQUEST_TIMEOUT, "Request timeout", "request_timeout"),
            Code::TooManyRequests => (S::TOO_MANY_REQUESTS, "Too many requests", "too_many_requests"),
            Code::QueueFull => (S::SERVICE_UNAVAILABLE, "Queue full", "queue_full"),
            Code::DecodeBudgetFull => (S::SERVICE_UNAVAILABLE, "Decode budget full", "decode_budget_full"),
            Code::ShuttingDown => (S::SERVICE_UNAVAILABLE, "Shutting down", "shutting_down"),
            Code::JobTimeout => (S::UNPROCESSABLE_ENTITY, "Job timed out", "job_timeout"),
            Code::JobPanicked => (S::INTERNAL_SERVER_ERROR, "Job failed", "job_panicked"),
            Code::JobAbandoned => (S::INTERNAL_SERVER_ERROR, "Job abandoned", "job_abandoned"),
            Code::JobNotSucceeded => (S::CONFLICT, "Job has no result", "job_not_succeeded"),
            Code::NoGeodeticOrigin => (S::UNPROCESSABLE_ENTITY, "No geodetic origin", "no_geodetic_origin"),
            Code::ExportTimeout => (S::UNPROCESSABLE_ENTITY, "Export timed out", "export_timeout"),
            Code::ConstraintViolation => (S::CONFLICT, "Constraint violation", "constraint_violation"),
            Code::Internal => (S::INTERNAL_SERVER_ERROR, "Internal error", "internal"),
        }
    }

    /// The snake_case name.
    pub fn name(self) -> &'static str {
        self.spec().2
    }

    /// The problem type URI.
    pub fn type_uri(self) -> String {
        format!("urn:uav-planner:problem:{}", self.name())
    }
}

/// An RFC 9457 problem body (`application/problem+json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Problem {
    /// `urn:uav-planner:problem:{code}`.
    #[serde(rename = "type")]
    pub type_uri: String,
    /// Short, fixed per code.
    pub title: String,
    /// The HTTP status.
    pub status: u16,
    /// What went wrong in this case.
    pub detail: String,
    /// The stable machine code.
    pub code: Code,
    /// The JSON path of the field at fault, when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The configured limit that was hit, when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limit: Option<String>,
    /// The broken constraints (`constraint_violation` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violations: Option<Vec<ProblemViolation>>,
}

impl Problem {
    /// The problem of `code` (its status, title and type from the error-code
    /// table) with this case's `detail`, `field` and `limit`, and no violations.
    pub fn of(code: Code, detail: &str, field: &Option<String>, limit: &Option<String>) -> Problem {
        let (status, title, _) = code.spec();
        Problem {
            type_uri: code.type_uri(),
            title: title.to_string(),
            status: status.as_u16(),
            detail: detail.to_string(),
            code,
            field: field.clone(),
            limit: limit.clone(),
            violations: None,
        }
    }
}

/// One broken constraint of a track, as a `constraint_violation` problem names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProblemViolation {
    /// Which UAV's track.
    pub uav_id: String,
    /// Which constraint (as in the result's constraint report).
    pub constraint: String,
    /// The worst value along the track.
    pub worst: f64,
    /// The limit.
    pub limit: f64,
    /// How many points or segments break it.
    pub count: usize,
    /// Index of the track point where it is worst.
    pub at_point: usize,
}

/// An error as the HTTP layer answers it.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// What kind.
    pub code: Code,
    /// Shown to the client (hidden for [`Code::Internal`]).
    pub detail: String,
    /// The field at fault.
    pub field: Option<String>,
    /// The limit hit.
    pub limit: Option<String>,
    /// Seconds for `Retry-After`.
    pub retry_after: Option<u64>,
    /// The broken constraints (`constraint_violation`).
    pub violations: Option<Vec<ProblemViolation>>,
}

impl ApiError {
    /// An error with a detail.
    pub fn new(code: Code, detail: impl Into<String>) -> ApiError {
        ApiError { code, detail: detail.into(), field: None, limit: None, retry_after: None, violations: None }
    }

    /// Names the field.
    pub fn field(mut self, field: impl Into<String>) -> ApiError {
        self.field = Some(field.into());
        self
    }

    /// Names the limit.
    pub fn limit(mut self, limit: impl Into<String>) -> ApiError {
        self.limit = Some(limit.into());
        self
    }

    /// Names the broken constraints.
    pub fn violations(mut self, violations: Vec<ProblemViolation>) -> ApiError {
        self.violations = Some(violations);
        self
    }

    /// Adds `Retry-After`.
    pub fn retry_after(mut self, secs: u64) -> ApiError {
        self.retry_after = Some(secs);
        self
    }

    /// A server fault: logged here, hidden from the client.
    pub fn internal(err: impl std::fmt::Display) -> ApiError {
        tracing::error!(error = %err, "internal error");
        ApiError::new(Code::Internal, "the server failed; see its log")
    }

    /// A 404 for a resource.
    pub fn not_found(what: &str, id: &str) -> ApiError {
        ApiError::new(Code::NotFound, format!("no {what} with id {id:?}"))
    }

    /// The problem body.
    pub fn problem(&self) -> Problem {
        Problem {
            violations: self.violations.clone(),
            ..Problem::of(self.code, &self.detail, &self.field, &self.limit)
        }
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.code.name(), self.detail)
    }
}

impl std::error::Error for ApiError {}

/// The content type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let problem = self.problem();
        let status = self.code.spec().0;
        let body = serde_json::to_vec(&problem).unwrap_or_default();
        let mut resp = (status, [(header::CONTENT_TYPE, PROBLEM_JSON)], body).into_response();
        if let Some(s) = self.retry_after {
            resp.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if self.code == Code::Unauthorized {
            resp.headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer realm=\"uav-planner\""));
        }
        resp
    }
}

/// Store failures (the store layer's own error), never a client mistake.
impl From<crate::service::store::StoreError> for ApiError {
    fn from(e: crate::service::store::StoreError) -> ApiError {
        use crate::service::store::StoreError as E;
        match e {
            E::QueueFull { max } => {
                ApiError::new(Code::QueueFull, format!("{max} jobs are already queued; retry later"))
                    .limit("max_queued")
                    .retry_after(5)
            }
            E::IdempotencyMismatch => {
                ApiError::new(Code::IdempotencyKeyReused, "this Idempotency-Key was used with a different body")
                    .field("Idempotency-Key")
            }
            E::TerrainInUse(id) => {
                ApiError::new(Code::TerrainInUse, format!("terrain {id:?} is used by a queued or running job"))
            }
            E::UnknownTerrain(id) => {
                ApiError::new(Code::UnknownTerrain, format!("no terrain with id {id:?}")).field("terrain_id")
            }
            E::Duplicate(id) => ApiError::internal(format!("duplicate id {id}")),
            E::Backend(_) | E::Io(_) | E::Json(_) | E::Task(_) | E::UnknownStored { .. } => ApiError::internal(e),
        }
    }
}
