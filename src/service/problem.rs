//! The one error-code table, the RFC 9457 problem body, and [`Failure`]: what went
//! wrong, as a code of the table with its detail, field and limit. Nothing here
//! knows HTTP's machinery: a job stores a failure as its problem JSON, a request
//! answers it through `service::api::error::ApiError`, which adds the response headers.
//!
//! Every error the API answers, synchronously or stored on a failed job, is a
//! [`Problem`] built from a [`Code`]: the code fixes status, title and type URI.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::planning::PlanError;
use crate::request::{ErrorKind, RequestError};

/// The HTTP statuses of the table (numbers: this module has no HTTP types).
mod status {
    pub const BAD_REQUEST: u16 = 400;
    pub const UNAUTHORIZED: u16 = 401;
    pub const FORBIDDEN: u16 = 403;
    pub const NOT_FOUND: u16 = 404;
    pub const METHOD_NOT_ALLOWED: u16 = 405;
    pub const REQUEST_TIMEOUT: u16 = 408;
    pub const CONFLICT: u16 = 409;
    pub const PAYLOAD_TOO_LARGE: u16 = 413;
    pub const UNSUPPORTED_MEDIA_TYPE: u16 = 415;
    pub const MISDIRECTED_REQUEST: u16 = 421;
    pub const UNPROCESSABLE_ENTITY: u16 = 422;
    pub const TOO_MANY_REQUESTS: u16 = 429;
    pub const INTERNAL_SERVER_ERROR: u16 = 500;
    pub const SERVICE_UNAVAILABLE: u16 = 503;
    pub const INSUFFICIENT_STORAGE: u16 = 507;
}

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
    /// Without API keys: a state-changing request from a page of another origin.
    ForbiddenOrigin,
    /// Without API keys (or with `--allowed-hosts`): a `Host` this service does not
    /// answer for (DNS rebinding).
    UnknownHost,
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
    /// The database does not answer within the request's budget (an outage): retry.
    StoreUnavailable,
    /// The storage is full: nothing was written; retry once space is freed.
    InsufficientStorage,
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
    pub const ALL: [Code; 35] = [
        Code::MalformedJson,
        Code::BadRequest,
        Code::Unauthorized,
        Code::ForbiddenOrigin,
        Code::UnknownHost,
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
        Code::StoreUnavailable,
        Code::InsufficientStorage,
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
    pub fn spec(self) -> (u16, &'static str, &'static str) {
        use status as S;
        match self {
            Code::MalformedJson => (S::BAD_REQUEST, "Malformed JSON", "malformed_json"),
            Code::BadRequest => (S::BAD_REQUEST, "Bad request", "bad_request"),
            Code::Unauthorized => (S::UNAUTHORIZED, "Unauthorized", "unauthorized"),
            Code::ForbiddenOrigin => (S::FORBIDDEN, "Cross-origin request refused", "forbidden_origin"),
            Code::UnknownHost => (S::MISDIRECTED_REQUEST, "Host not served", "unknown_host"),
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
            Code::StoreUnavailable => (S::SERVICE_UNAVAILABLE, "Store unavailable", "store_unavailable"),
            Code::InsufficientStorage => (S::INSUFFICIENT_STORAGE, "Insufficient storage", "insufficient_storage"),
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

    /// The HTTP status a problem of this code answers with.
    pub fn status(self) -> u16 {
        self.spec().0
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

/// What went wrong: a code of the table with this case's detail, the field at fault
/// and the limit hit. The one failure type of requests and jobs: a worker stores it
/// as its [`Problem`] JSON, the HTTP layer answers it.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What kind (fixes status, title and type).
    pub code: Code,
    /// Shown to the client (for [`Code::Internal`], only that the server failed).
    pub detail: String,
    /// The field at fault.
    pub field: Option<String>,
    /// The limit hit.
    pub limit: Option<String>,
    /// What went wrong on the server, for its log and never for the client: set by
    /// [`Failure::internal`], logged by whoever ends the request or the job.
    pub cause: Option<String>,
}

impl Failure {
    /// A failure with a detail.
    pub fn new(code: Code, detail: impl Into<String>) -> Failure {
        Failure { code, detail: detail.into(), field: None, limit: None, cause: None }
    }

    /// Names the field.
    pub fn field(mut self, field: impl Into<String>) -> Failure {
        self.field = Some(field.into());
        self
    }

    /// Names the limit.
    pub fn limit(mut self, limit: impl Into<String>) -> Failure {
        self.limit = Some(limit.into());
        self
    }

    /// A server fault: hidden from the client, its cause kept for the log (the HTTP
    /// middleware and the worker log it; building one logs nothing).
    pub fn internal(cause: impl std::fmt::Display) -> Failure {
        Failure { cause: Some(cause.to_string()), ..Failure::new(Code::Internal, "the server failed; see its log") }
    }

    /// The failure of a core error (a job's, or a synchronous 422).
    pub fn of_plan(e: &PlanError) -> Failure {
        match e {
            PlanError::Invalid(f) => Failure::new(Code::InvalidField, f.to_string()).field(&f.field),
            PlanError::OffTerrain(f) => Failure::new(Code::OutOfBounds, f.to_string()).field(&f.field),
            PlanError::Unreachable(f) => Failure::new(Code::Unreachable, f.to_string()).field(&f.field),
            PlanError::Canceled => Failure::new(Code::Internal, "canceled"),
            PlanError::Terrain(g) => Failure::new(Code::InvalidTerrain, g.to_string()),
        }
    }

    /// The problem body (no violations: those are the HTTP layer's).
    pub fn problem(&self) -> Problem {
        Problem {
            type_uri: self.code.type_uri(),
            title: self.code.spec().1.to_string(),
            status: self.code.status(),
            detail: self.detail.clone(),
            code: self.code,
            field: self.field.clone(),
            limit: self.limit.clone(),
            violations: None,
        }
    }

    /// The problem JSON a failed job stores.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.problem()).unwrap_or_default()
    }
}

/// A request that cannot be read: `malformed_json` or `invalid_field`, naming the field.
impl From<RequestError> for Failure {
    fn from(e: RequestError) -> Failure {
        let code = match e.kind {
            ErrorKind::Malformed => Code::MalformedJson,
            ErrorKind::Invalid => Code::InvalidField,
        };
        Failure { field: e.field, ..Failure::new(code, e.detail) }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.code.name(), self.detail)
    }
}

impl std::error::Error for Failure {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stored problems are the bytes the HTTP errors of the same codes answered
    /// before the two shared one type.
    #[test]
    fn a_stored_problem_keeps_its_bytes() {
        let timeout = Failure::new(Code::JobTimeout, "ran out").limit("job_timeout");
        let want = r#"{"type":"urn:uav-planner:problem:job_timeout","title":"Job timed out","status":422,"detail":"ran out","code":"job_timeout","limit":"job_timeout"}"#;
        assert_eq!(timeout.to_json(), want);
        let gone = Failure::new(Code::UnknownTerrain, "gone").field("terrain_id");
        let want = r#"{"type":"urn:uav-planner:problem:unknown_terrain","title":"Unknown terrain","status":422,"detail":"gone","code":"unknown_terrain","field":"terrain_id"}"#;
        assert_eq!(gone.to_json(), want);
    }

    #[test]
    fn an_internal_failure_keeps_its_cause_from_the_client() {
        let f = Failure::internal("disk full");
        assert_eq!(f.cause.as_deref(), Some("disk full"));
        assert!(!f.to_json().contains("disk"), "{}", f.to_json());
        assert_eq!(f.problem().status, 500);
    }

    #[test]
    fn every_code_has_its_own_name_and_an_error_status() {
        let names: std::collections::BTreeSet<&str> = Code::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names.len(), Code::ALL.len());
        assert!(Code::ALL.iter().all(|c| (400..600).contains(&c.status())));
    }
}
