//! What `/readyz` says about the store, known without waiting for it: a
//! background check pings the store every [`CHECK_EVERY`] and records the answer,
//! requests and the scheduler record the outages they meet, and readiness is read
//! from those records at once. A probe is never held for the database's timeouts.
//!
//! - **Unavailable**: the last ping failed, a call since met
//!   [`StoreError::Unavailable`], or a ping has been waiting longer than
//!   [`PROBE_BUDGET`]. The next ping that answers clears it.
//! - **Storage full**: a write met [`StoreError::Full`]. While it lasts the check
//!   also tries a small write ([`super::JobStore::probe_write`]); the first write
//!   that succeeds clears it.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{RecvTimeoutError, Sender, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::{Store, StoreError};

/// How often the background check pings the store.
pub const CHECK_EVERY: Duration = Duration::from_millis(500);
/// A ping still unanswered after this long counts as an outage.
pub const PROBE_BUDGET: Duration = Duration::from_millis(750);

/// What the store's state allows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Readiness {
    /// Reads and writes work.
    Ready,
    /// The database does not answer.
    Unavailable,
    /// Writes fail for lack of space.
    StorageFull,
}

impl Readiness {
    /// The word `/readyz` answers.
    pub fn name(self) -> &'static str {
        match self {
            Readiness::Ready => "ok",
            Readiness::Unavailable => "store_unavailable",
            Readiness::StorageFull => "insufficient_storage",
        }
    }
}

/// The recorded state of the store.
#[derive(Debug)]
pub struct StoreHealth {
    epoch: Instant,
    unavailable: AtomicBool,
    storage_full: AtomicBool,
    /// When the ping in flight started (ms since `epoch`, plus one); 0: none.
    ping_started: AtomicU64,
}

impl Default for StoreHealth {
    fn default() -> StoreHealth {
        StoreHealth {
            epoch: Instant::now(),
            unavailable: AtomicBool::new(false),
            storage_full: AtomicBool::new(false),
            ping_started: AtomicU64::new(0),
        }
    }
}

impl StoreHealth {
    /// The state now, without calling the store.
    pub fn readiness(&self) -> Readiness {
        let started = self.ping_started.load(Ordering::SeqCst);
        let stuck = started > 0 && self.millis() >= started - 1 + PROBE_BUDGET.as_millis() as u64;
        if stuck || self.unavailable.load(Ordering::SeqCst) {
            Readiness::Unavailable
        } else if self.storage_full.load(Ordering::SeqCst) {
            Readiness::StorageFull
        } else {
            Readiness::Ready
        }
    }

    /// Records the outage `e` is, if it is one (see [`StoreError::is_outage`]).
    pub fn record(&self, e: &StoreError) {
        match e {
            StoreError::Unavailable(_) => self.mark_unavailable(),
            StoreError::Full(_) => self.mark_storage_full(),
            _ => {}
        }
    }

    /// A call met the database unreachable.
    pub fn mark_unavailable(&self) {
        self.unavailable.store(true, Ordering::SeqCst);
    }

    /// A write met the storage full.
    pub fn mark_storage_full(&self) {
        self.storage_full.store(true, Ordering::SeqCst);
    }

    fn millis(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    /// One round of the background check on `store`.
    pub fn check(&self, store: &dyn Store) {
        self.check_with(|| store.ping(), || store.probe_write());
    }

    /// One round of the check: `ping` always, `write` while the storage is full.
    pub fn check_with(
        &self,
        ping: impl FnOnce() -> Result<(), StoreError>,
        write: impl FnOnce() -> Result<(), StoreError>,
    ) {
        let was = self.readiness();
        self.ping_started.store(self.millis() + 1, Ordering::SeqCst);
        let pinged = ping();
        self.ping_started.store(0, Ordering::SeqCst);
        self.unavailable.store(pinged.is_err(), Ordering::SeqCst);
        if pinged.is_ok() && self.storage_full.load(Ordering::SeqCst) {
            match write() {
                Ok(()) => self.storage_full.store(false, Ordering::SeqCst),
                Err(e) => self.record(&e),
            }
        }
        let now = self.readiness();
        if now != was {
            match (now, &pinged) {
                (Readiness::Ready, _) => tracing::info!("store ready again"),
                (_, Err(e)) => tracing::warn!(error = %e, state = now.name(), "store not ready"),
                (_, Ok(())) => tracing::warn!(state = now.name(), "store not ready"),
            }
        }
    }
}

/// The background check's thread; dropping it stops the thread.
pub struct HealthCheck {
    stop: Option<Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl HealthCheck {
    /// Starts checking `store` into `health` every [`CHECK_EVERY`].
    ///
    /// # Errors
    /// When the thread cannot be spawned.
    pub fn start(store: Arc<dyn Store>, health: Arc<StoreHealth>) -> std::io::Result<HealthCheck> {
        let (stop, stopped) = channel::<()>();
        let thread = std::thread::Builder::new().name("store-health".into()).spawn(move || {
            loop {
                health.check(&*store);
                if !matches!(stopped.recv_timeout(CHECK_EVERY), Err(RecvTimeoutError::Timeout)) {
                    return;
                }
            }
        })?;
        Ok(HealthCheck { stop: Some(stop), thread: Some(thread) })
    }
}

impl Drop for HealthCheck {
    fn drop(&mut self) {
        drop(self.stop.take());
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
#[path = "health_tests.rs"]
mod tests;
