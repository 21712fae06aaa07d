//! The HTTP error: a [`Failure`] of the code table as a response, with what only a
//! response has (`Retry-After`, the broken constraints of a `constraint_violation`).
//! The table and the problem body are in [`crate::service::problem`], which knows no
//! HTTP machinery; they are re-exported here for the handlers.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};

pub use crate::service::problem::{Code, Failure, Problem, ProblemViolation};

/// An error as the HTTP layer answers it.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// What went wrong: code, detail, field, limit (and a cause for the log); boxed,
    /// so that a `Result` carrying an `ApiError` stays small.
    pub failure: Box<Failure>,
    /// Seconds for `Retry-After`.
    pub retry_after: Option<u64>,
    /// The broken constraints (`constraint_violation`).
    pub violations: Option<Vec<ProblemViolation>>,
}

impl From<Failure> for ApiError {
    fn from(failure: Failure) -> ApiError {
        ApiError { failure: Box::new(failure), retry_after: None, violations: None }
    }
}

impl From<crate::request::RequestError> for ApiError {
    fn from(e: crate::request::RequestError) -> ApiError {
        Failure::from(e).into()
    }
}

impl ApiError {
    /// An error with a detail.
    pub fn new(code: Code, detail: impl Into<String>) -> ApiError {
        Failure::new(code, detail).into()
    }

    /// Names the field.
    pub fn field(mut self, field: impl Into<String>) -> ApiError {
        self.failure.field = Some(field.into());
        self
    }

    /// Names the limit.
    pub fn limit(mut self, limit: impl Into<String>) -> ApiError {
        self.failure.limit = Some(limit.into());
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

    /// A server fault, hidden from the client; the response carries its cause to the
    /// middleware that logs it ([`InternalCause`]).
    pub fn internal(err: impl std::fmt::Display) -> ApiError {
        Failure::internal(err).into()
    }

    /// A 404 for a resource.
    pub fn not_found(what: &str, id: &str) -> ApiError {
        ApiError::new(Code::NotFound, format!("no {what} with id {id:?}"))
    }

    /// The problem body.
    pub fn problem(&self) -> Problem {
        Problem { violations: self.violations.clone(), ..self.failure.problem() }
    }
}

impl std::fmt::Display for ApiError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.failure.fmt(f)
    }
}

impl std::error::Error for ApiError {}

/// The content type of every error body.
pub const PROBLEM_JSON: &str = "application/problem+json";

/// The cause of an internal error, on its response (an extension, never sent): the
/// middleware `guards::log_internal` logs it.
#[derive(Debug, Clone)]
pub struct InternalCause(pub String);

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let problem = self.problem();
        let status = StatusCode::from_u16(self.failure.code.status()).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        let body = serde_json::to_vec(&problem).unwrap_or_default();
        let mut resp = (status, [(header::CONTENT_TYPE, PROBLEM_JSON)], body).into_response();
        resp.extensions_mut().insert(self.failure.code);
        if let Some(s) = self.retry_after {
            resp.headers_mut().insert(header::RETRY_AFTER, HeaderValue::from(s));
        }
        if self.failure.code == Code::Unauthorized {
            resp.headers_mut()
                .insert(header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer realm=\"uav-planner\""));
        }
        if let Some(cause) = self.failure.cause {
            resp.extensions_mut().insert(InternalCause(cause));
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
            E::Unavailable(why) => {
                tracing::warn!(error = %why, "store unavailable");
                ApiError::new(Code::StoreUnavailable, "the database does not answer; retry later").retry_after(2)
            }
            E::Full(why) => {
                tracing::error!(error = %why, "storage full");
                ApiError::new(Code::InsufficientStorage, "the server's storage is full; nothing was written")
                    .retry_after(30)
            }
            E::Duplicate(id) => ApiError::internal(format!("duplicate id {id}")),
            E::Backend(_) | E::Io(_) | E::Json(_) | E::Task(_) | E::UnknownStored { .. } => ApiError::internal(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_http_error_answers_its_failures_problem_with_its_own_parts() {
        let failure = Failure::new(Code::ConstraintViolation, "too steep").field("uav_id");
        let violation = ProblemViolation {
            uav_id: "a".into(),
            constraint: "climb".into(),
            worst: 2.0,
            limit: 1.0,
            count: 1,
            at_point: 3,
        };
        let e = ApiError::from(failure.clone()).violations(vec![violation.clone()]).retry_after(3);
        assert_eq!(e.problem(), Problem { violations: Some(vec![violation]), ..failure.problem() });
        let resp = e.into_response();
        assert_eq!(resp.status(), StatusCode::CONFLICT);
        assert_eq!(resp.headers()[header::RETRY_AFTER], "3");
        assert!(resp.extensions().get::<InternalCause>().is_none());
    }

    #[test]
    fn an_internal_error_carries_its_cause_to_the_log_not_to_the_client() {
        let resp = ApiError::internal("disk full").into_response();
        assert_eq!(resp.status(), StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(resp.extensions().get::<InternalCause>().map(|c| c.0.as_str()), Some("disk full"));
    }
}
