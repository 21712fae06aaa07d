//! The events port: signals about jobs that every replica must see at once. A job
//! was queued (wake the schedulers), a cancel was asked for (the replica running
//! the job stops it now, not at its next renewal), a job progressed, or its status
//! changed (server-sent events on any replica).
//!
//! [`LocalEvents`] is the in-process implementation (one replica, the SQLite
//! default); `postgres::events::PgEvents` carries the signals over
//! `LISTEN/NOTIFY`. Signals are hints: a lost one costs latency, never
//! correctness (the scheduler still polls the store, SSE still re-reads the status).

use serde::{Deserialize, Serialize};
use tokio::sync::broadcast;

use super::JobStatus;
use crate::planning::Phase;

/// How many signals a slow subscriber may fall behind before it skips some.
pub const CAPACITY: usize = 1024;

/// A signal about jobs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "signal", rename_all = "snake_case")]
pub enum Signal {
    /// A job was queued: a free worker anywhere should claim it.
    Queued,
    /// A client asked to cancel this running job.
    Cancel {
        /// Which job.
        job_id: String,
    },
    /// The job's progress.
    Progress {
        /// Which job.
        job_id: String,
        /// The phase (its name on the wire).
        phase: Phase,
        /// Fraction done.
        fraction: f64,
    },
    /// The job's status changed (re-read it from the store for the details).
    Status {
        /// Which job.
        job_id: String,
        /// Its new status.
        status: JobStatus,
    },
    /// Signals may have been missed (the listener reconnected): schedulers claim,
    /// event streams re-read their job's status.
    Resync,
}

impl Signal {
    /// The job it is about, if one.
    pub fn job_id(&self) -> Option<&str> {
        match self {
            Signal::Cancel { job_id } | Signal::Progress { job_id, .. } | Signal::Status { job_id, .. } => Some(job_id),
            Signal::Queued | Signal::Resync => None,
        }
    }
}

/// Publishes signals to every replica and subscribes to them.
pub trait JobEvents: Send + Sync {
    /// Sends a signal to every subscriber of every replica (this one included).
    /// Never blocks and never fails: a signal that cannot be sent is logged and dropped.
    fn publish(&self, signal: Signal);
    /// A receiver of every signal published from now on.
    fn subscribe(&self) -> broadcast::Receiver<Signal>;
}

/// In-process signals: one replica.
#[derive(Debug)]
pub struct LocalEvents {
    tx: broadcast::Sender<Signal>,
}

impl Default for LocalEvents {
    fn default() -> LocalEvents {
        LocalEvents { tx: broadcast::channel(CAPACITY).0 }
    }
}

impl JobEvents for LocalEvents {
    fn publish(&self, signal: Signal) {
        // No subscriber is fine.
        let _ = self.tx.send(signal);
    }

    fn subscribe(&self) -> broadcast::Receiver<Signal> {
        self.tx.subscribe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_subscriber_gets_every_signal_in_order() {
        let events = LocalEvents::default();
        let (mut a, mut b) = (events.subscribe(), events.subscribe());
        let sent = [
            Signal::Queued,
            Signal::Cancel { job_id: "j_1".into() },
            Signal::Progress { job_id: "j_1".into(), phase: Phase::Planning, fraction: 0.5 },
            Signal::Status { job_id: "j_1".into(), status: JobStatus::Canceled },
        ];
        for s in &sent {
            events.publish(s.clone());
        }
        for rx in [&mut a, &mut b] {
            for s in &sent {
                assert_eq!(&rx.try_recv().expect("a signal"), s);
            }
            assert!(rx.try_recv().is_err(), "nothing more");
        }
    }

    #[test]
    fn a_subscriber_sees_only_what_follows_its_subscription() {
        let events = LocalEvents::default();
        events.publish(Signal::Queued);
        let mut rx = events.subscribe();
        events.publish(Signal::Resync);
        assert_eq!(rx.try_recv().expect("a signal"), Signal::Resync);
        assert!(rx.try_recv().is_err());
    }

    #[test]
    fn publishing_without_subscribers_is_fine() {
        LocalEvents::default().publish(Signal::Queued);
    }

    #[test]
    fn signals_round_trip_as_json_naming_their_kind() {
        let s = Signal::Status { job_id: "j_2".into(), status: JobStatus::Succeeded };
        let json = serde_json::to_string(&s).expect("json");
        assert_eq!(json, r#"{"signal":"status","job_id":"j_2","status":"succeeded"}"#);
        assert_eq!(serde_json::from_str::<Signal>(&json).expect("parse"), s);
        assert_eq!(s.job_id(), Some("j_2"));
        assert_eq!(Signal::Queued.job_id(), None);
        let p = Signal::Progress { job_id: "j_3".into(), phase: Phase::Surface, fraction: 0.25 };
        let json = serde_json::to_string(&p).expect("json");
        assert_eq!(json, r#"{"signal":"progress","job_id":"j_3","phase":"surface","fraction":0.25}"#);
        assert_eq!(serde_json::from_str::<Signal>(&json).expect("parse"), p);
    }
}
