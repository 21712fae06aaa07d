//! [`JobEvents`] over PostgreSQL `LISTEN/NOTIFY`: every replica of one database
//! sees every signal.
//!
//! - **Publish**: [`JobEvents::publish`] only queues the signal (it never blocks,
//!   so async handlers and planner threads may call it); one publisher thread sends
//!   what is queued with `pg_notify(channel, json)`, several signals per round trip,
//!   through a pooled connection.
//! - **Listen**: one listener thread per replica on its own connection feeds the
//!   local broadcast that [`JobEvents::subscribe`] hands out. A replica hears its own
//!   notifications there, so nothing else feeds that broadcast (no duplicates).
//! - **Reconnect**: when the listening connection drops, the thread reconnects with
//!   back-off (100 ms doubling to 5 s) and then broadcasts [`Signal::Resync`]: what
//!   was sent meanwhile is lost, so schedulers claim and event streams re-read.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant};

use postgres::Client;
use postgres::fallible_iterator::FallibleIterator;
use tokio::sync::broadcast;

use super::tls::{self, PgTls};
use super::{PgPool, connect};
use crate::service::store::StoreError;
use crate::service::store::events::{CAPACITY, JobEvents, Signal};

/// The channel of the service's signals.
pub const CHANNEL: &str = "uav_planner_jobs";
/// PostgreSQL refuses a payload of 8000 bytes or more (its default build).
pub const MAX_PAYLOAD: usize = 7999;
/// Signals queued for the publisher before new ones are dropped.
const OUTBOX: usize = 4096;
/// Signals sent in one round trip at most.
const BATCH: usize = 64;
/// How often the listener looks at its stop flag while no signal comes.
const STOP_CHECK: Duration = Duration::from_millis(500);
/// An idle listening connection is checked this often (a dead TCP peer sends nothing).
const KEEPALIVE: Duration = Duration::from_secs(5);
/// How long dropping the events waits for the publisher to send what is queued.
const FLUSH_BUDGET: Duration = Duration::from_secs(5);
/// Reconnect back-off: first and longest wait.
const BACKOFF: (Duration, Duration) = (Duration::from_millis(100), Duration::from_secs(5));

/// The `LISTEN/NOTIFY` events of one database.
pub struct PgEvents {
    local: broadcast::Sender<Signal>,
    /// `None` once dropped: closing it ends the publisher after its queue.
    outbox: Option<SyncSender<String>>,
    /// Hangs up when the publisher has sent everything and ended.
    published: std::sync::Mutex<Receiver<()>>,
    stop: Arc<AtomicBool>,
}

impl PgEvents {
    /// Connects the listener (listening before this returns) and starts the
    /// listener and publisher threads on [`CHANNEL`].
    ///
    /// # Errors
    /// When the URL does not parse or the database does not answer.
    pub fn open(url: &str) -> Result<PgEvents, StoreError> {
        PgEvents::open_on(url, CHANNEL)
    }

    /// [`PgEvents::open`] on another channel (`[a-z0-9_]`, at most 63 bytes), so
    /// that tests sharing a database stay apart.
    ///
    /// # Errors
    /// As [`PgEvents::open`], or for a channel name outside that set.
    pub fn open_on(url: &str, channel: &str) -> Result<PgEvents, StoreError> {
        let valid = !channel.is_empty()
            && channel.len() <= 63
            && channel.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
        if !valid {
            return Err(StoreError::Backend(format!("invalid channel name {channel:?}").into()));
        }
        let (mut config, tls) = tls::target(url)?;
        config.application_name(&format!("uav-planner events {channel}"));
        let client = listen(&config, &tls, channel)?;
        let pool = connect(url, 2, super::WORK_ACQUIRE)?;
        let (local, _) = broadcast::channel(CAPACITY);
        let (outbox, pending) = sync_channel(OUTBOX);
        let stop = Arc::new(AtomicBool::new(false));
        let listener = Listener { config, tls, channel: channel.to_string(), local: local.clone(), stop: stop.clone() };
        std::thread::Builder::new().name("pg-listen".into()).spawn(move || listener.run(client))?;
        let channel = channel.to_string();
        let (done, published) = sync_channel::<()>(0);
        std::thread::Builder::new().name("pg-notify".into()).spawn(move || {
            publish_loop(&pool, &channel, &pending);
            drop(done);
        })?;
        Ok(PgEvents { local, outbox: Some(outbox), published: std::sync::Mutex::new(published), stop })
    }
}

impl Drop for PgEvents {
    /// Stops the listener (within [`STOP_CHECK`]) and waits up to [`FLUSH_BUDGET`]
    /// for the publisher to send what is queued (the signals of a drain's last
    /// requeues), so a stopping replica's last signals reach the others.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        drop(self.outbox.take());
        let published = self.published.get_mut().unwrap_or_else(|p| p.into_inner());
        if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = published.recv_timeout(FLUSH_BUDGET) {
            tracing::warn!("signals still queued after {} s; not sent", FLUSH_BUDGET.as_secs());
        }
    }
}

impl JobEvents for PgEvents {
    fn publish(&self, signal: Signal) {
        let payload = match serde_json::to_string(&signal) {
            Ok(p) => p,
            Err(e) => return tracing::error!(error = %e, "signal not serialised"),
        };
        if payload.len() > MAX_PAYLOAD {
            return tracing::warn!(bytes = payload.len(), "signal over the NOTIFY payload limit; dropped");
        }
        let Some(outbox) = &self.outbox else { return };
        match outbox.try_send(payload) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => tracing::warn!("signal queue full; signal dropped"),
            Err(TrySendError::Disconnected(_)) => tracing::error!("signal publisher gone; signal dropped"),
        }
    }

    fn subscribe(&self) -> broadcast::Receiver<Signal> {
        self.local.subscribe()
    }
}

/// A connection listening on `channel`.
fn listen(config: &postgres::Config, tls: &PgTls, channel: &str) -> Result<Client, StoreError> {
    let mut client = config.connect(tls.clone()).map_err(|e| StoreError::Backend(tls::with_causes(&e).into()))?;
    client.batch_execute(&format!("LISTEN \"{channel}\""))?;
    Ok(client)
}

/// Sends queued payloads until every sender is gone, a batch per round trip; a
/// failed batch is retried once on a fresh connection, then dropped (logged).
fn publish_loop(pool: &PgPool, channel: &str, pending: &Receiver<String>) {
    while let Ok(first) = pending.recv() {
        let mut batch = vec![first];
        while batch.len() < BATCH
            && let Ok(next) = pending.try_recv()
        {
            batch.push(next);
        }
        let send = || -> Result<(), StoreError> {
            let mut conn = pool.get()?;
            conn.execute("SELECT pg_notify($1, p) FROM unnest($2::text[]) AS p", &[&channel, &batch])?;
            Ok(())
        };
        if let Err(first_err) = send() {
            tracing::warn!(error = %first_err, "publishing signals failed; retrying");
            std::thread::sleep(BACKOFF.0);
            if let Err(e) = send() {
                tracing::error!(error = %e, signals = batch.len(), "signals not published; dropped");
            }
        }
    }
}

struct Listener {
    config: postgres::Config,
    tls: PgTls,
    channel: String,
    local: broadcast::Sender<Signal>,
    stop: Arc<AtomicBool>,
}

impl Listener {
    /// Feeds the broadcast from `client`, reconnecting whenever the connection drops.
    fn run(self, mut client: Client) {
        loop {
            self.pump(&mut client);
            if self.stopped() {
                return;
            }
            tracing::warn!(channel = %self.channel, "signal listener lost its connection; reconnecting");
            let Some(fresh) = self.reconnect() else { return };
            client = fresh;
            tracing::info!(channel = %self.channel, "signal listener reconnected; resyncing");
            let _ = self.local.send(Signal::Resync);
        }
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// Broadcasts notifications until the connection is lost or the stop flag is set.
    fn pump(&self, client: &mut Client) {
        let mut idle_since = Instant::now();
        while !self.stopped() {
            let next = client.notifications().timeout_iter(STOP_CHECK).next();
            match next {
                Ok(Some(n)) => {
                    idle_since = Instant::now();
                    match serde_json::from_str::<Signal>(n.payload()) {
                        Ok(signal) => {
                            let _ = self.local.send(signal);
                        }
                        Err(e) => tracing::warn!(error = %e, "unreadable signal ignored"),
                    }
                }
                Ok(None) if client.is_closed() => return,
                Ok(None) => {
                    if idle_since.elapsed() >= KEEPALIVE {
                        if client.simple_query("SELECT 1").is_err() {
                            return;
                        }
                        idle_since = Instant::now();
                    }
                }
                Err(e) => {
                    tracing::debug!(error = %e, "signal listener connection failed");
                    return;
                }
            }
        }
    }

    /// A listening connection, retried with back-off; `None` once stopped.
    fn reconnect(&self) -> Option<Client> {
        let mut wait = BACKOFF.0;
        loop {
            let until = Instant::now() + wait;
            while Instant::now() < until {
                if self.stopped() {
                    return None;
                }
                std::thread::sleep(Duration::from_millis(50).min(wait));
            }
            match listen(&self.config, &self.tls, &self.channel) {
                Ok(client) => return Some(client),
                Err(e) => {
                    tracing::warn!(error = %e, retry_in_ms = wait.as_millis() as u64, "reconnecting the listener")
                }
            }
            wait = (wait * 2).min(BACKOFF.1);
        }
    }
}
