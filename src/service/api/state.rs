//! The one cloneable application state handed to every handler.

use std::sync::Arc;

use tokio::sync::Semaphore;

use crate::service::api::budget::DecodeBudget;
use crate::service::api::error::ApiError;
use crate::service::basemap::Basemap;
use crate::service::config::ServeArgs;
use crate::service::jobs::queue::JobQueue;
use crate::service::store::health::StoreHealth;
use crate::service::store::{Store, TerrainRecord};
use crate::service::telemetry::Metrics;
use crate::service::terrains::TerrainFiles;
use crate::terrain::grid::Grid;

/// Shared state: configuration, store, files, execution, metrics.
#[derive(Clone)]
pub struct AppState {
    /// Parsed configuration.
    pub cfg: Arc<ServeArgs>,
    /// The store (trait object: SQLite now, PostgreSQL later).
    pub store: Arc<dyn Store>,
    /// Terrain files and grid cache.
    pub files: Arc<TerrainFiles>,
    /// The job queue: submit, cancel, follow (and the draining flag).
    pub queue: JobQueue,
    /// Metrics.
    pub metrics: Arc<Metrics>,
    /// Bounds the requests handled at once (`--max-inflight`).
    pub inflight: Arc<Semaphore>,
    /// Bounds the terrain uploads handled at once (`--max-concurrent-uploads`).
    pub uploads: Arc<Semaphore>,
    /// The memory budget of concurrent terrain decodes.
    pub decode_budget: Arc<DecodeBudget>,
    /// What `/readyz` says about the store (kept by a background check).
    pub health: Arc<StoreHealth>,
    /// The map drawn under the terrain, when one is configured.
    pub basemap: Option<Arc<Basemap>>,
}

impl AppState {
    /// Whether the server is shutting down.
    pub fn draining(&self) -> bool {
        self.queue.draining()
    }

    /// A stored terrain's record and its parsed grid (from the grid cache when it is
    /// there); `None` when there is no terrain `id`. Blocking: call it inside
    /// [`AppState::blocking`].
    ///
    /// # Errors
    /// The store's error, or an internal error when the stored file does not load.
    pub fn load_terrain(&self, id: &str) -> Result<Option<(TerrainRecord, Arc<Grid>)>, ApiError> {
        let Some(rec) = self.store.get_terrain(id)? else { return Ok(None) };
        let grid =
            self.files.load(&rec).map_err(|e| ApiError::internal(format!("stored terrain does not load: {e}")))?;
        Ok(Some((rec, grid)))
    }

    /// Runs a blocking store or file call off the async threads.
    ///
    /// # Errors
    /// The call's own error, or an internal error when the task dies.
    pub async fn blocking<T, E>(
        &self,
        f: impl FnOnce(&AppState) -> Result<T, E> + Send + 'static,
    ) -> Result<T, ApiError>
    where
        T: Send + 'static,
        E: Into<ApiError> + Send + 'static,
    {
        let state = self.clone();
        match tokio::task::spawn_blocking(move || f(&state)).await {
            Ok(r) => r.map_err(Into::into),
            Err(e) => Err(ApiError::internal(format!("blocking task: {e}"))),
        }
    }
}
