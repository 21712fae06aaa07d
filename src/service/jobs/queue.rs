//! The job queue as the handlers see it: submitting enqueues and signals every
//! replica in one call, canceling stores the request and stops the job wherever it
//! runs, and subscribing follows every job's progress and status.
//!
//! The calls are blocking (the store and, on PostgreSQL, the database): handlers
//! run them through `spawn_blocking`, except [`JobQueue::subscribe`].

use std::sync::Arc;

use tokio::sync::broadcast;

use super::{Jobs, StopReason};
use crate::service::store::events::Signal;
use crate::service::store::{CancelOutcome, Job, JobStatus, NewJob, StoreError};

/// The façade over the store, the events and this replica's running jobs.
#[derive(Clone)]
pub struct JobQueue {
    jobs: Arc<Jobs>,
}

/// What [`JobQueue::submit`] did.
#[derive(Debug, Clone)]
pub struct Submitted {
    /// The job (the earlier one when replayed).
    pub job: Job,
    /// The idempotency key named an existing job with the same body: nothing was queued.
    pub replayed: bool,
}

impl JobQueue {
    /// The queue of this replica's execution state.
    pub fn new(jobs: Arc<Jobs>) -> JobQueue {
        JobQueue { jobs }
    }

    /// Enqueues a job (see [`crate::service::store::JobStore::enqueue`]) and, when it
    /// is new, wakes this replica's scheduler and signals every other one.
    ///
    /// # Errors
    /// The store's refusal (queue full, idempotency key reused, unknown terrain) or failure.
    pub fn submit(&self, job: NewJob, max_queued: u64) -> Result<Submitted, StoreError> {
        let (job, new) = self.jobs.store.enqueue(job, max_queued)?;
        if new {
            // A local worker need not wait for the signal's round trip.
            self.jobs.wake.notify();
            self.jobs.events.publish(Signal::Queued);
        }
        Ok(Submitted { job, replayed: !new })
    }

    /// Cancels a queued job, or asks the replica running it to stop it now.
    ///
    /// # Errors
    /// When the store fails.
    pub fn cancel(&self, id: &str) -> Result<CancelOutcome, StoreError> {
        let outcome = self.jobs.store.cancel(id)?;
        match outcome {
            CancelOutcome::Canceled => self.jobs.signal_status(id, JobStatus::Canceled),
            CancelOutcome::Requested => {
                self.jobs.stop(id, StopReason::Client);
                self.jobs.events.publish(Signal::Cancel { job_id: id.to_string() });
            }
            CancelOutcome::AlreadyFinished(_) | CancelOutcome::NotFound => {}
        }
        Ok(outcome)
    }

    /// Every signal from now on (progress and status of every job, on any replica).
    pub fn subscribe(&self) -> broadcast::Receiver<Signal> {
        self.jobs.events.subscribe()
    }

    /// Whether this replica is shutting down.
    pub fn draining(&self) -> bool {
        self.jobs.draining()
    }

    /// How many jobs run on this replica.
    pub fn running_count(&self) -> usize {
        self.jobs.running_count()
    }

    /// This replica's worker threads.
    pub fn workers(&self) -> usize {
        self.jobs.cfg.workers
    }
}
