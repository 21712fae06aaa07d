//! The HTTP service shell around the planning core.
//!
//! - [`api`]: the HTTP layer: one router per resource, views, the JSON extractor,
//!   the application state, the HTTP error and the decode budget; [`api::app`]
//!   puts every route and middleware together. Handlers validate and enqueue.
//! - [`jobs`]: the scheduler thread and the dedicated worker pool that run the core.
//! - [`terrains`]: the terrain catalogue: registration, bytes, the grid cache (an
//!   application service over the store's ports).
//! - [`store`]: the ports (traits) of the durable job queue, the terrain rows and
//!   the blobs, with their SQLite and PostgreSQL backends.
//! - [`problem`]: the one error-code table and the problem body, without HTTP.
//! - [`server`]: the connections: timeouts for slow clients, graceful shutdown.
//! - [`basemap`]: the map drawn under the terrain (an MBTiles file or a tile URL).
//! - [`config`], [`telemetry`]: the command-line configuration, metrics and logs;
//!   [`authority`]: host names and origins as `--allowed-hosts` and the guard compare them.

pub mod api;
pub mod authority;
pub mod basemap;
pub mod config;
pub mod jobs;
pub mod problem;
pub mod server;
pub mod store;
pub mod telemetry;
pub mod terrains;

use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::{Context, Result};
use tokio::sync::{Semaphore, oneshot};

use crate::planning::GeodeticAnchor;
use crate::terrain::synthetic::paper_preset;
use api::state::AppState;
use config::{DemoPosition, ServeArgs};
use jobs::queue::JobQueue;
use jobs::scheduler::Scheduler;
use jobs::{JobPorts, Jobs, JobsConfig, POLL_LOCAL, POLL_SHARED};
use store::blobs::{BlobStore, FsBlobs};
use store::events::{JobEvents, LocalEvents};
use store::health::{HealthCheck, StoreHealth};
use store::postgres::{PgStore, PoolSizes};
use store::sqlite::SqliteStore;
use store::{Store, StoreError, TerrainStore};
use telemetry::Metrics;
use terrains::TerrainError;
use terrains::{AnchorPoint, AnchorRequest, TerrainFiles};

/// A started server: the bound address and a way to stop it.
pub struct Running {
    /// Where it listens.
    pub addr: SocketAddr,
    /// The shared state (tests read it).
    pub state: AppState,
    stop: Option<oneshot::Sender<()>>,
    server: tokio::task::JoinHandle<std::io::Result<()>>,
    scheduler: Option<Scheduler>,
    _health_check: HealthCheck,
}

/// Registers the `demo` terrain (the paper preset) with its centre at `position`. A
/// demo row placed elsewhere (an older build's, or another `--demo-position`) is
/// replaced; while a queued or running job uses it, it keeps its old position.
fn register_demo(store: &dyn TerrainStore, files: &TerrainFiles, position: DemoPosition) -> Result<()> {
    let spec = paper_preset();
    let mid = |lo: f64, cells: usize| (lo + (lo + cells as f64 * spec.cell_m)) / 2.0;
    let centre = (mid(spec.origin.x, spec.cols), mid(spec.origin.y, spec.rows));
    let wanted = GeodeticAnchor { x_m: centre.0, y_m: centre.1, lat_deg: position.lat_deg, lon_deg: position.lon_deg };
    if let Some(old) = store.get_terrain("demo")? {
        if old.geodetic_anchor == Some(wanted) {
            return Ok(());
        }
        match store.delete_terrain("demo") {
            Ok(Some(old)) => files.forget(store, &old),
            Ok(None) => {}
            Err(StoreError::TerrainInUse(_)) => {
                tracing::warn!(
                    ?position,
                    "the demo terrain is in use by a queued or running job; it keeps its position"
                );
                return Ok(());
            }
            Err(e) => return Err(e).context("replacing the demo terrain"),
        }
    }
    let anchor = AnchorRequest { lat_deg: position.lat_deg, lon_deg: position.lon_deg, at: AnchorPoint::Center };
    match files.register_synthetic(store, Some("demo"), "demo (paper preset)", &spec, Some(anchor), u64::MAX) {
        Ok(_) => {}
        // A sibling replica starting at the same time registered it first.
        Err(TerrainError::Store(StoreError::Duplicate(_))) => return Ok(()),
        Err(e) => return Err(e).context("demo terrain"),
    }
    tracing::info!(lat = position.lat_deg, lon = position.lon_deg, "registered the demo terrain");
    Ok(())
}

/// The store `cfg` names: PostgreSQL when `--database-url` is set (jobs and
/// terrains shared by every replica, pools of [`PoolSizes::for_workers`]), else
/// SQLite under `--data-dir`.
///
/// # Errors
/// When the database cannot be reached, opened or migrated.
pub fn open_store(cfg: &ServeArgs) -> Result<Arc<dyn Store>> {
    match cfg.database_url.as_deref().filter(|u| !u.trim().is_empty()) {
        Some(url) => {
            let sizes = PoolSizes::for_workers(cfg.worker_count());
            let store = PgStore::open(url, sizes).context("opening the PostgreSQL store (--database-url)")?;
            tracing::info!(requests = sizes.requests, work = sizes.work, "jobs and terrains on PostgreSQL");
            Ok(Arc::new(store))
        }
        None => {
            let path = cfg.data_dir.join("uav-planner.sqlite3");
            Ok(Arc::new(SqliteStore::open(&path).context("opening the store")?))
        }
    }
}

/// The events port: `LISTEN/NOTIFY` on `--database-url` (every replica hears every
/// signal), else in-process. Blocking.
fn open_events(cfg: &ServeArgs) -> Result<Arc<dyn JobEvents>> {
    Ok(match &cfg.database_url {
        Some(url) => Arc::new(store::postgres::events::PgEvents::open(url).context("listening for job signals")?),
        None => Arc::new(LocalEvents::default()),
    })
}

/// Where terrain bytes are kept: chunks in the shared database on
/// `--database-url`, else the terrain directory under `--data-dir`. Blocking.
fn open_blobs(cfg: &ServeArgs) -> Result<Arc<dyn BlobStore>> {
    Ok(match &cfg.database_url {
        Some(url) => {
            let pool =
                store::postgres::connect(url, 4, store::postgres::REQUEST_ACQUIRE).context("terrain bytes database")?;
            Arc::new(store::postgres::blobs::PgBlobs::new(pool))
        }
        None => Arc::new(FsBlobs::new(&TerrainFiles::dir_in(&cfg.data_dir))),
    })
}

/// The service without a listener: the state every handler gets and the scheduler
/// running its jobs. [`start`] serves [`Service::router`] on a socket; tests can
/// also send it requests in process (`tower::ServiceExt::oneshot`, no socket).
pub struct Service {
    /// The shared state.
    pub state: AppState,
    scheduler: Option<Scheduler>,
    health_check: HealthCheck,
}

impl Service {
    /// Creates the data directory, opens the store, registers the demo terrain,
    /// recovers jobs and starts the workers: everything [`start`] does but listen.
    ///
    /// `panic_on_seed` is a fault-injection point for tests (see [`JobsConfig`]).
    ///
    /// # Errors
    /// When the data directory or the store cannot be set up.
    pub async fn open(cfg: ServeArgs, panic_on_seed: Option<u64>) -> Result<Service> {
        let basemap = open_basemap(&cfg).await?;
        Service::open_with_basemap(cfg, basemap, panic_on_seed).await
    }

    /// [`Service::open`] with the basemap already opened ([`open_basemap`]).
    ///
    /// # Errors
    /// When the data directory or the store cannot be set up.
    async fn open_with_basemap(
        cfg: ServeArgs,
        basemap: Option<Arc<basemap::Basemap>>,
        panic_on_seed: Option<u64>,
    ) -> Result<Service> {
        let cfg = Arc::new(cfg);
        std::fs::create_dir_all(&cfg.data_dir).with_context(|| format!("data dir {}", cfg.data_dir.display()))?;
        let (store, files, events) = {
            let cfg = cfg.clone();
            type Opened = (Arc<dyn Store>, Arc<TerrainFiles>, Arc<dyn JobEvents>);
            tokio::task::spawn_blocking(move || -> Result<Opened> {
                let store = open_store(&cfg)?;
                let files = TerrainFiles::open(&cfg.data_dir, open_blobs(&cfg)?).context("terrain directory")?;
                register_demo(&*store, &files, cfg.demo_position)?;
                Ok((store, Arc::new(files), open_events(&cfg)?))
            })
            .await??
        };
        let metrics = Arc::new(Metrics::default());
        let health = Arc::new(StoreHealth::default());
        let health_check = HealthCheck::start(store.clone(), health.clone())?;
        let jobs_cfg = JobsConfig {
            workers: cfg.worker_count(),
            job_timeout: cfg.job_timeout(),
            lease: cfg.lease(),
            retention: cfg.retention(),
            panic_on_seed,
            poll: if cfg.database_url.is_some() { POLL_SHARED } else { POLL_LOCAL },
        };
        let ports = JobPorts { store: store.clone(), files: files.clone(), metrics: metrics.clone(), events };
        let jobs = Arc::new(Jobs::new(ports, health.clone(), cfg.replica_id(), jobs_cfg));
        let scheduler = {
            let jobs = jobs.clone();
            tokio::task::spawn_blocking(move || Scheduler::start(jobs)).await??
        };
        let state = AppState {
            inflight: Arc::new(Semaphore::new(cfg.max_inflight.max(1))),
            uploads: Arc::new(Semaphore::new(cfg.max_concurrent_uploads.max(1))),
            decode_budget: Arc::new(api::budget::DecodeBudget::new(cfg.limits.max_decode_bytes)),
            health,
            basemap,
            cfg,
            store,
            files,
            queue: JobQueue::new(jobs),
            metrics,
        };
        Ok(Service { state, scheduler: Some(scheduler), health_check })
    }

    /// The whole application over this state: every route and middleware ([`api::app`]).
    pub fn router(&self) -> axum::Router {
        api::app(self.state.clone())
    }

    /// Stops the scheduler as [`Running::shutdown`] does: no new jobs are taken,
    /// running ones get the drain budget, then go back to queued.
    pub async fn shutdown(mut self) {
        stop_scheduler(self.scheduler.take(), self.state.cfg.drain_budget()).await;
    }
}

/// The basemap `--basemap-mbtiles` or `--basemap-url` configures (the file opened
/// and checked off the async threads).
///
/// # Errors
/// Both flags, a malformed template, or a missing or malformed MBTiles file.
async fn open_basemap(cfg: &ServeArgs) -> Result<Option<Arc<basemap::Basemap>>> {
    let args = cfg.basemap.clone();
    let opened = tokio::task::spawn_blocking(move || {
        basemap::Basemap::from_config(args.mbtiles.as_deref(), args.url.as_deref(), args.attribution.as_deref())
    })
    .await??;
    if let Some(b) = &opened {
        tracing::info!(basemap = ?b, "basemap");
    }
    Ok(opened.map(Arc::new))
}

/// Joins the scheduler after a graceful stop with `budget` for running jobs.
async fn stop_scheduler(scheduler: Option<Scheduler>, budget: std::time::Duration) {
    if let Some(s) = scheduler {
        let _ = tokio::task::spawn_blocking(move || s.shutdown(budget)).await;
    }
}

/// Opens the [`Service`] and binds the listener.
///
/// `panic_on_seed` is a fault-injection point for tests (see [`JobsConfig`]).
///
/// # Errors
/// When the data directory, the store or the listener cannot be set up.
pub async fn start(cfg: ServeArgs, panic_on_seed: Option<u64>) -> Result<Running> {
    // Every connection is a file descriptor: let the process have all it may.
    let open_files = server::raise_open_file_limit();
    // Bound before the store is opened: a replica that cannot listen must not
    // recover (requeue) anything first.
    // A basemap flag in error stops the start before anything is bound or opened.
    let basemap = open_basemap(&cfg).await?;
    let listener =
        tokio::net::TcpListener::bind(cfg.listen).await.with_context(|| format!("binding {}", cfg.listen))?;
    let Service { state, scheduler, health_check } = Service::open_with_basemap(cfg, basemap, panic_on_seed).await?;
    let cfg = state.cfg.clone();
    let addr = listener.local_addr()?;
    let (stop, stopped) = oneshot::channel::<()>();
    let app = api::app(state.clone());
    let timeouts = server::ConnTimeouts { header_read: cfg.timeouts.header_read(), idle: cfg.timeouts.idle() };
    let server = tokio::spawn(server::run(listener, app, timeouts, async move {
        let _ = stopped.await;
    }));
    tracing::info!(%addr, workers = state.queue.workers(), open_files, "listening");
    Ok(Running { addr, state, stop: Some(stop), server, scheduler, _health_check: health_check })
}

impl Running {
    /// Graceful stop: `/readyz` turns 503 and no new jobs are taken; running jobs
    /// get the drain budget, then go back to queued; then the listener closes.
    pub async fn shutdown(mut self) {
        stop_scheduler(self.scheduler.take(), self.state.cfg.drain_budget()).await;
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        match tokio::time::timeout(std::time::Duration::from_secs(5), &mut self.server).await {
            Ok(Ok(Ok(()))) => {}
            Ok(Ok(Err(e))) => tracing::error!(error = %e, "server error"),
            Ok(Err(e)) => tracing::error!(error = %e, "server task"),
            Err(_) => {
                tracing::warn!("connections still open after the drain; closing them");
                self.server.abort();
            }
        }
        tracing::info!("stopped");
    }
}

async fn signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(s) => s,
            Err(_) => return std::future::pending().await,
        };
        tokio::select! {
            _ = ctrl_c => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}

/// Runs the service until SIGTERM or SIGINT, then shuts down gracefully.
///
/// # Errors
/// Start-up failures.
pub fn serve(cfg: ServeArgs) -> Result<()> {
    telemetry::init_tracing(cfg.json_logs);
    let panic_on_seed = std::env::var("UAV_TEST_PANIC_ON_SEED").ok().and_then(|s| s.parse().ok());
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    rt.block_on(async move {
        let running = start(cfg, panic_on_seed).await?;
        signal().await;
        tracing::info!("signal received; draining");
        running.shutdown().await;
        Ok(())
    })
}

/// `uav-planner healthcheck`: GET /livez on the configured address (no curl needed).
///
/// # Errors
/// When the server does not answer 200.
pub fn healthcheck(listen: SocketAddr) -> Result<()> {
    use std::io::{Read, Write};
    let mut addr = listen;
    if addr.ip().is_unspecified() {
        addr.set_ip(std::net::Ipv4Addr::LOCALHOST.into());
    }
    let timeout = std::time::Duration::from_secs(3);
    let mut s = std::net::TcpStream::connect_timeout(&addr, timeout).with_context(|| format!("connect {addr}"))?;
    s.set_read_timeout(Some(timeout))?;
    write!(s, "GET /livez HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n")?;
    let mut buf = String::new();
    let _ = s.read_to_string(&mut buf);
    if buf.starts_with("HTTP/1.1 200") {
        Ok(())
    } else {
        anyhow::bail!("unhealthy: {}", buf.lines().next().unwrap_or("no answer"))
    }
}
