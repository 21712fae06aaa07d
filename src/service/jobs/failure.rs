//! What a worker stores on a failed job: a code of the one code table with its
//! detail, field and limit, kept as the same problem JSON a synchronous error of
//! that code answers. Execution builds no HTTP error; the API reads the problem.

use crate::planning::PlanError;
use crate::service::error::{Code, Problem};

/// Why a job failed.
#[derive(Debug, Clone, PartialEq)]
pub struct JobFailure {
    /// The code (fixes status, title and type).
    pub code: Code,
    /// What went wrong in this case.
    pub detail: String,
    /// The field at fault.
    pub field: Option<String>,
    /// The limit hit.
    pub limit: Option<String>,
}

impl JobFailure {
    /// A failure with a detail.
    pub fn new(code: Code, detail: impl Into<String>) -> JobFailure {
        JobFailure { code, detail: detail.into(), field: None, limit: None }
    }

    /// Names the field.
    pub fn field(mut self, field: impl Into<String>) -> JobFailure {
        self.field = Some(field.into());
        self
    }

    /// Names the limit.
    pub fn limit(mut self, limit: impl Into<String>) -> JobFailure {
        self.limit = Some(limit.into());
        self
    }

    /// A server fault: logged here, hidden from the client (as a synchronous
    /// internal error is).
    pub fn internal(err: impl std::fmt::Display) -> JobFailure {
        tracing::error!(error = %err, "internal error");
        JobFailure::new(Code::Internal, "the server failed; see its log")
    }

    /// The failure of a core error (the same problem as a synchronous 422).
    pub fn of_plan(e: &PlanError) -> JobFailure {
        match e {
            PlanError::Invalid(f) => JobFailure::new(Code::InvalidField, f.to_string()).field(&f.field),
            PlanError::OffTerrain(f) => JobFailure::new(Code::OutOfBounds, f.to_string()).field(&f.field),
            PlanError::Unreachable(f) => JobFailure::new(Code::Unreachable, f.to_string()).field(&f.field),
            PlanError::Canceled => JobFailure::new(Code::Internal, "canceled"),
            PlanError::Terrain(g) => JobFailure::new(Code::InvalidTerrain, g.to_string()),
        }
    }

    /// The problem body.
    pub fn problem(&self) -> Problem {
        Problem::of(self.code, &self.detail, &self.field, &self.limit)
    }

    /// The problem JSON stored on the job.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.problem()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::error::ApiError;

    /// Stored problems stay byte-identical to those built as HTTP errors before.
    #[test]
    fn the_stored_problem_is_the_http_errors_byte_for_byte() {
        let pairs = [
            (
                JobFailure::new(Code::JobTimeout, "ran out").limit("job_timeout"),
                ApiError::new(Code::JobTimeout, "ran out").limit("job_timeout"),
            ),
            (
                JobFailure::new(Code::UnknownTerrain, "gone").field("terrain_id"),
                ApiError::new(Code::UnknownTerrain, "gone").field("terrain_id"),
            ),
            (JobFailure::new(Code::JobPanicked, "failed"), ApiError::new(Code::JobPanicked, "failed")),
            (JobFailure::internal("disk"), ApiError::internal("disk")),
        ];
        for (failure, api) in pairs {
            assert_eq!(failure.to_json(), serde_json::to_string(&api.problem()).expect("json"));
        }
    }
}
