//! `/v1/jobs`: get, list, cancel, server-sent events.

use std::convert::Infallible;
use std::time::Duration;

use axum::Router;
use axum::extract::{Path, State};
use axum::http::header;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use futures_util::Stream;
use serde::Deserialize;
use tokio::sync::broadcast;

use super::extract::ApiQuery;
use super::views::{JobList, JobSummary, JobView, ProgressView};
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;
use crate::service::store::events::Signal;
use crate::service::store::{CancelOutcome, Job, JobFilter, JobStatus};

/// The routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/jobs", get(list_jobs))
        .route("/v1/jobs/{id}", get(get_job))
        .route("/v1/jobs/{id}/cancel", post(cancel_job))
        .route("/v1/jobs/{id}/events", get(job_events))
}

/// List parameters.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListQuery {
    /// Only jobs with this status.
    pub status: Option<JobStatus>,
    /// Page size, 1 to 100 (default 20).
    #[param(minimum = 1, maximum = 100)]
    pub limit: Option<u32>,
    /// `next_cursor` of the previous page.
    #[param(pattern = "^[0-9]{1,18}$")]
    pub cursor: Option<String>,
}

async fn load(state: &AppState, id: &str) -> Result<Job, ApiError> {
    let key = id.to_string();
    let job = state.blocking(move |s| s.store.get_job(&key)).await?;
    job.ok_or_else(|| ApiError::not_found("job", id))
}

/// One job, with its result or problem once finished.
#[utoipa::path(get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The job", body = JobView),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn get_job(State(state): State<AppState>, Path(id): Path<String>) -> Result<Response, ApiError> {
    let job = load(&state, &id).await?;
    let body = super::views::job_json(&job).map_err(ApiError::internal)?;
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// Lists jobs, newest first.
#[utoipa::path(get, path = "/v1/jobs", tag = "jobs",
    params(ListQuery),
    responses(
        (status = 200, description = "A page", body = JobList),
        (status = 400, description = "Bad status, limit or cursor", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "limit out of range", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn list_jobs(
    State(state): State<AppState>,
    ApiQuery(q): ApiQuery<ListQuery>,
) -> Result<axum::Json<JobList>, ApiError> {
    let limit = q.limit.unwrap_or(20);
    if !(1..=100).contains(&limit) {
        return Err(ApiError::new(Code::InvalidField, "limit must be 1 to 100").field("limit"));
    }
    let before_seq = match q.cursor.as_deref() {
        None => None,
        Some(c) => Some(
            c.parse::<i64>()
                .map_err(|_| ApiError::new(Code::BadRequest, "cursor is not one this server gave").field("cursor"))?,
        ),
    };
    let filter = JobFilter { status: q.status, limit: limit + 1, before_seq };
    let mut rows = state.blocking(move |s| s.store.list_jobs(&filter)).await?;
    let more = rows.len() > limit as usize;
    rows.truncate(limit as usize);
    let next_cursor = if more { rows.last().map(|j| j.seq.to_string()) } else { None };
    Ok(axum::Json(JobList { jobs: rows.iter().map(JobSummary::from).collect(), next_cursor }))
}

/// Cancels a queued job, or stops a running one (it then ends as `canceled`).
#[utoipa::path(post, path = "/v1/jobs/{id}/cancel", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 202, description = "Canceled (queued) or stopping (running)", body = JobView),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "The job has finished", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn cancel_job(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<(axum::http::StatusCode, axum::Json<JobView>), ApiError> {
    let key = id.clone();
    let outcome = state.blocking(move |s| s.queue.cancel(&key)).await?;
    match outcome {
        CancelOutcome::NotFound => return Err(ApiError::not_found("job", &id)),
        CancelOutcome::AlreadyFinished(s) => {
            return Err(ApiError::new(Code::JobFinished, format!("job {id:?} has already {}", s.name())));
        }
        CancelOutcome::Canceled | CancelOutcome::Requested => {}
    }
    Ok((axum::http::StatusCode::ACCEPTED, axum::Json(JobView::from(&load(&state, &id).await?))))
}

fn status_event(job: &Job) -> Event {
    let data = serde_json::json!({ "id": job.id, "status": job.status, "error": JobView::from(job).error });
    Event::default().event("status").json_data(data).unwrap_or_default()
}

/// The note of the last event of a stream closed by a shutdown.
pub const RESUME_NOTE: &str =
    "the server is shutting down; the job is queued and resumes when a server runs again: reconnect to follow it";

/// The last event of a stream on a job that is queued while the server shuts down:
/// `status` `queued` with [`RESUME_NOTE`], so a client knows to reconnect.
fn requeued_event(id: &str) -> Event {
    let data = serde_json::json!({ "id": id, "status": JobStatus::Queued, "error": null, "note": RESUME_NOTE });
    Event::default().event("status").json_data(data).unwrap_or_default()
}

fn progress_event(p: &ProgressView) -> Event {
    Event::default().event("progress").json_data(p).unwrap_or_default()
}

enum Sub {
    Start(Box<Job>),
    Live,
    Done,
}

/// Progress and status of a job as server-sent events, ending when it ends.
#[utoipa::path(get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "`event: progress` `{phase, fraction}` and `event: status` `{id, status, error}`; the stream ends after the final status, or, when the server shuts down, after a `status` `queued` event with a `note` (the job resumes later: reconnect)", content_type = "text/event-stream", body = super::schemas::JobEventDoc),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn job_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let rx = state.queue.subscribe();
    let job = load(&state, &id).await?;
    let stream = futures_util::stream::unfold((Sub::Start(Box::new(job)), rx, state), move |(sub, mut rx, state)| {
        let id = id.clone();
        async move {
            match sub {
                Sub::Done => None,
                Sub::Start(job) => {
                    let next = if job.status.is_finished() { Sub::Done } else { Sub::Live };
                    Some((Ok(status_event(&job)), (next, rx, state)))
                }
                Sub::Live => {
                    let (ev, finished) = next_event(&state, &id, &mut rx).await?;
                    Some((Ok(ev), (if finished { Sub::Done } else { Sub::Live }, rx, state)))
                }
            }
        }
    });
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

/// The job re-read for a running stream; `None` (an error) ends the stream. No
/// response carries an internal error's cause to the log here: it is logged now.
async fn reload(state: &AppState, id: &str) -> Option<Job> {
    let e = match load(state, id).await {
        Ok(job) => return Some(job),
        Err(e) => e,
    };
    if let Some(cause) = e.failure.cause {
        tracing::error!(error = %cause, "internal error");
    }
    None
}

/// Waits for the job's next change, wherever it runs (the signals of every
/// replica); `None` ends the stream.
async fn next_event(state: &AppState, id: &str, rx: &mut broadcast::Receiver<Signal>) -> Option<(Event, bool)> {
    loop {
        tokio::select! {
            msg = rx.recv() => match msg {
                Ok(Signal::Progress { job_id, phase, fraction }) if job_id == id => {
                    return Some((progress_event(&ProgressView { phase: Some(phase), fraction }), false));
                }
                Ok(Signal::Status { job_id, status: JobStatus::Queued }) if job_id == id && state.draining() => {
                    return Some((requeued_event(id), true));
                }
                Ok(Signal::Status { job_id, .. }) if job_id == id => {
                    let job = reload(state, id).await?;
                    return Some((status_event(&job), job.status.is_finished()));
                }
                // Signals may have been missed: the job may have ended meanwhile.
                Ok(Signal::Resync) | Err(broadcast::error::RecvError::Lagged(_)) => {
                    let job = reload(state, id).await?;
                    if job.status.is_finished() {
                        return Some((status_event(&job), true));
                    }
                }
                Ok(_) => {}
                Err(broadcast::error::RecvError::Closed) => return None,
            },
            () = tokio::time::sleep(Duration::from_secs(1)) => {
                let job = reload(state, id).await?;
                if job.status.is_finished() {
                    return Some((status_event(&job), true));
                }
                if state.draining() && job.status == JobStatus::Queued {
                    return Some((requeued_event(id), true));
                }
            }
        }
    }
}
