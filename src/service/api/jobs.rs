//! `/v1/jobs`: get, list, cancel, server-sent events (with ids that grow along the
//! job's life, so a reconnecting client gets only what it lacks).

use std::convert::Infallible;
use std::time::Duration;

use axum::Router;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use futures_util::{Stream, StreamExt};
use serde::Deserialize;
use tokio::sync::broadcast;

use super::extract::ApiQuery;
use super::views::{JobList, JobSummary, JobView, ProgressView};
use crate::planning::Phase;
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

/// The `retry:` the first event of a stream carries: how long a client waits before
/// it reconnects (the base of its back-off).
pub const RETRY: Duration = Duration::from_millis(1000);

/// The ids of one attempt (a worker's run) of a job span this many numbers.
const RUN_SPAN: u64 = 10_000_000;

/// The SSE `id` of a job's status: ids grow along a job's life on every replica
/// and across reconnects, as they are made of its state (attempt, status,
/// progress), not counted by a stream. `queued` before attempt `a + 1` is
/// `(a + 1) * RUN_SPAN`, `running` (attempt `a`) `a * RUN_SPAN + 1`, its progress
/// above that ([`progress_id`]), a final status `(a + 2) * RUN_SPAN - 1`.
pub fn status_id(job: &Job) -> u64 {
    let a = u64::from(job.attempts);
    match job.status {
        JobStatus::Queued => queued_id(job.attempts),
        JobStatus::Running => a * RUN_SPAN + 1,
        JobStatus::Succeeded | JobStatus::Failed | JobStatus::Canceled => (a + 2) * RUN_SPAN - 1,
    }
}

/// The SSE `id` of `queued` after `attempts` runs.
fn queued_id(attempts: u32) -> u64 {
    (u64::from(attempts) + 1) * RUN_SPAN
}

/// The SSE `id` of progress in attempt `attempts`: above its `running`, growing
/// with the fraction (in millionths) and then the phase; below the next `queued`.
pub fn progress_id(attempts: u32, phase: Phase, fraction: f64) -> u64 {
    let ppm = (fraction.clamp(0.0, 1.0) * 1e6).round() as u64;
    let rank = Phase::ALL.iter().position(|p| *p == phase).unwrap_or(0) as u64;
    u64::from(attempts) * RUN_SPAN + 2 + 4 * ppm + rank
}

/// Where a stream is.
enum Step {
    Start,
    Live,
    Done,
}

/// One stream's state: the job as last read, the highest id the client has (its
/// `Last-Event-ID`, then what was sent), whether `retry:` went out.
struct Follow {
    state: AppState,
    id: String,
    rx: broadcast::Receiver<Signal>,
    job: Job,
    last: Option<u64>,
    retry_sent: bool,
    step: Step,
}

impl Follow {
    /// The event with its id (and the stream's one `retry:`), unless the client
    /// has it already (`id` not above the last); a final one always goes out.
    fn emit(&mut self, ev: Event, id: u64, last: bool) -> Option<Event> {
        if !last && self.last.is_some_and(|l| id <= l) {
            return None;
        }
        self.last = Some(self.last.map_or(id, |l| l.max(id)));
        let ev = ev.id(id.to_string());
        if self.retry_sent {
            return Some(ev);
        }
        self.retry_sent = true;
        Some(ev.retry(RETRY))
    }

    /// The job's status now (a final one ends the stream), then its stored
    /// progress while it runs.
    fn start(&mut self) -> Vec<Event> {
        let job = &self.job;
        let finished = job.status.is_finished();
        let (status, sid) = (status_event(job), status_id(job));
        let progress = match (job.status, job.progress_phase) {
            (JobStatus::Running, Some(phase)) => Some((
                progress_event(&ProgressView { phase: Some(phase), fraction: job.progress_fraction }),
                progress_id(job.attempts, phase, job.progress_fraction),
            )),
            _ => None,
        };
        self.step = if finished { Step::Done } else { Step::Live };
        let mut out: Vec<Event> = self.emit(status, sid, finished).into_iter().collect();
        if let Some((ev, pid)) = progress.filter(|_| !finished) {
            out.extend(self.emit(ev, pid, false));
        }
        out
    }

    /// The next events; `None` ends the stream.
    async fn next(&mut self) -> Option<Vec<Event>> {
        loop {
            match self.step {
                Step::Done => return None,
                Step::Start => {
                    let out = self.start();
                    if !out.is_empty() {
                        return Some(out);
                    }
                }
                Step::Live => {
                    let (ev, id, finished) = next_event(self).await?;
                    if finished {
                        self.step = Step::Done;
                    }
                    if let Some(ev) = self.emit(ev, id, finished) {
                        return Some(vec![ev]);
                    }
                }
            }
        }
    }
}

/// The `Last-Event-ID` a reconnecting client sent, if it is one of ours.
fn last_event_id(headers: &HeaderMap) -> Option<u64> {
    headers.get("last-event-id")?.to_str().ok()?.trim().parse().ok()
}

/// Progress and status of a job as server-sent events, ending when it ends.
#[utoipa::path(get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id"),
        ("Last-Event-ID" = Option<String>, Header, description = "The `id` of the last event received, when reconnecting: events the client has (an id not above it) are not sent again, except the final status")),
    responses(
        (status = 200, description = "`event: progress` `{phase, fraction}` and `event: status` `{id, status, error}`, each with an `id` that grows along the job's life (the first event also carries `retry`, the reconnect delay in ms); it starts with the job's status and, while it runs, its stored progress; the stream ends after the final status, or, when the server shuts down, after a `status` `queued` event with a `note` (the job resumes later: reconnect)", content_type = "text/event-stream", body = super::schemas::JobEventDoc),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn job_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let rx = state.queue.subscribe();
    let job = load(&state, &id).await?;
    let follow = Follow { state, id, rx, job, last: last_event_id(&headers), retry_sent: false, step: Step::Start };
    let batches = futures_util::stream::unfold(follow, |mut f| async move { f.next().await.map(|evs| (evs, f)) });
    let stream = batches.flat_map(|evs| futures_util::stream::iter(evs.into_iter().map(Ok)));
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
/// replica): the event, its id and whether it is the last; `None` ends the stream.
async fn next_event(f: &mut Follow) -> Option<(Event, u64, bool)> {
    let (state, id) = (&f.state, f.id.as_str());
    loop {
        tokio::select! {
            msg = f.rx.recv() => match msg {
                Ok(Signal::Progress { job_id, phase, fraction }) if job_id == id => {
                    // The attempt the progress is of: re-read unless running was seen.
                    if f.job.status != JobStatus::Running {
                        f.job = reload(state, id).await?;
                    }
                    let pid = progress_id(f.job.attempts, phase, fraction);
                    return Some((progress_event(&ProgressView { phase: Some(phase), fraction }), pid, false));
                }
                Ok(Signal::Status { job_id, status: JobStatus::Queued }) if job_id == id && state.draining() => {
                    return Some((requeued_event(id), queued_id(f.job.attempts), true));
                }
                Ok(Signal::Status { job_id, .. }) if job_id == id => {
                    f.job = reload(state, id).await?;
                    return Some((status_event(&f.job), status_id(&f.job), f.job.status.is_finished()));
                }
                // Signals may have been missed: the job may have ended meanwhile.
                Ok(Signal::Resync) | Err(broadcast::error::RecvError::Lagged(_)) => {
                    f.job = reload(state, id).await?;
                    if f.job.status.is_finished() {
                        return Some((status_event(&f.job), status_id(&f.job), true));
                    }
                }
                Ok(_) => {}
                Err(broadcast::error::RecvError::Closed) => return None,
            },
            () = tokio::time::sleep(Duration::from_secs(1)) => {
                f.job = reload(state, id).await?;
                if f.job.status.is_finished() {
                    return Some((status_event(&f.job), status_id(&f.job), true));
                }
                if state.draining() && f.job.status == JobStatus::Queued {
                    return Some((requeued_event(id), status_id(&f.job), true));
                }
            }
        }
    }
}
