//! The parsed grids a replica keeps in memory, keyed by what places them (see
//! `files::cache_key`), the grids derived from them (a mission's fused terrain,
//! keyed by that and what it derives from), and the planning surfaces built on them
//! (keyed by the terrain and everything the surface is a function of), each kind
//! bounded by count and by bytes: one 100 M-cell grid is 800 MB, so eight of them
//! would be 6.4 GB, and its surface 1.7 GB.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::planning::Grid;
use crate::planning::SurfaceStore;
use crate::planning::space::surface::Surface;
use crate::service::store::TerrainRecord;

/// How many values stay in one cache at most.
pub const CACHE_ENTRIES: usize = 8;
/// How many bytes the values of one cache hold at most besides the newest.
pub const CACHE_BYTES: usize = 1 << 31;

/// What a cached value holds in memory, in bytes (what the bound counts).
pub trait Weighed {
    /// Bytes held.
    fn bytes(&self) -> usize;
}

impl Weighed for Grid {
    fn bytes(&self) -> usize {
        self.len() * std::mem::size_of::<f64>()
    }
}

impl Weighed for Surface {
    /// The fused terrain, the surface heights and the mask, and those of the pooled
    /// surfaces kept with it so far.
    fn bytes(&self) -> usize {
        Surface::bytes(self)
    }
}

/// Values by key, within [`CACHE_ENTRIES`] and [`CACHE_BYTES`] besides the newest;
/// safe to share between threads.
#[derive(Debug)]
pub struct ByteCache<T> {
    values: Mutex<HashMap<String, Arc<T>>>,
}

/// The parsed and derived grids of a replica.
pub type GridCache = ByteCache<Grid>;
/// The planning surfaces of a replica.
pub type SurfaceCache = ByteCache<Surface>;

impl<T> Default for ByteCache<T> {
    fn default() -> Self {
        ByteCache { values: Mutex::new(HashMap::new()) }
    }
}

impl<T: Weighed> ByteCache<T> {
    /// The value under `key`, when cached.
    pub fn get(&self, key: &str) -> Option<Arc<T>> {
        self.lock().get(key).cloned()
    }

    /// Caches a value, dropping others (any) while there are [`CACHE_ENTRIES`] or
    /// they and it hold more than [`CACHE_BYTES`]; the newest is kept whatever its
    /// size.
    pub fn insert(&self, key: String, value: Arc<T>) {
        let mut values = self.lock();
        values.remove(&key);
        let mut held: usize = values.values().map(|v| v.bytes()).sum::<usize>() + value.bytes();
        while values.len() >= CACHE_ENTRIES || (held > CACHE_BYTES && !values.is_empty()) {
            let Some(k) = values.keys().next().cloned() else { break };
            if let Some(v) = values.remove(&k) {
                // A surface's weight grows while its pooled surfaces are computed
                // (by a job on another thread): never below zero.
                held = held.saturating_sub(v.bytes());
            }
        }
        values.insert(key, value);
    }

    /// Drops the value under `key`.
    pub fn remove(&self, key: &str) {
        self.lock().remove(key);
    }

    /// Drops every value whose key starts with `prefix`.
    pub fn remove_under(&self, prefix: &str) {
        self.lock().retain(|k, _| !k.starts_with(prefix));
    }

    /// Values cached and their bytes.
    #[cfg(test)]
    pub fn held(&self) -> (usize, usize) {
        let values = self.lock();
        (values.len(), values.values().map(|v| v.bytes()).sum())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<T>>> {
        self.values.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// One stored terrain's surfaces in a replica's cache ([`super::TerrainFiles::surfaces`]).
pub struct TerrainSurfaces<'a> {
    pub(super) files: &'a super::TerrainFiles,
    pub(super) rec: &'a TerrainRecord,
}

impl SurfaceStore for TerrainSurfaces<'_> {
    fn get(&self, key: &str) -> Option<Arc<Surface>> {
        let found = self.files.surfaces.get(&super::derived_key(self.rec, &format!("surface {key}")));
        if found.is_some() {
            self.files.surface_uses.reused.fetch_add(1, Ordering::Relaxed);
        }
        found
    }
    /// Kept once built: counted as built (a plan may look under two keys, its
    /// window's and the whole terrain's, before it builds one).
    fn keep(&self, key: &str, surface: Arc<Surface>) {
        self.files.surface_uses.built.fetch_add(1, Ordering::Relaxed);
        self.files.surfaces.insert(super::derived_key(self.rec, &format!("surface {key}")), surface);
    }
}

/// How often plans on this replica found their surface in the cache, and how often
/// they built it (`uav_surfaces_total` in `/metrics`).
#[derive(Debug, Default)]
pub struct SurfaceUses {
    /// Surfaces taken from the cache.
    pub reused: AtomicU64,
    /// Surfaces built and kept (not in the cache).
    pub built: AtomicU64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::Point2;

    fn grid(cells: usize) -> Arc<Grid> {
        Arc::new(Grid::new(cells, 1, 1.0, 1.0, Point2::new(0.0, 0.0), vec![0.0; cells]).unwrap())
    }

    #[test]
    fn the_cache_holds_its_bytes_or_its_entries_at_most_besides_the_newest() {
        let cache = GridCache::default();
        for k in 0..20 {
            cache.insert(format!("small {k}"), grid(10));
        }
        assert_eq!(cache.held(), (CACHE_ENTRIES, CACHE_ENTRIES * 80));
        // A grid of 3/4 of the bytes: the small ones stay.
        let big = CACHE_BYTES / 8 * 3 / 4;
        cache.insert("big".into(), grid(big));
        assert_eq!(cache.held().0, CACHE_ENTRIES);
        // A second one: together over the budget, so the first goes (and any small
        // ones picked before it).
        cache.insert("bigger".into(), grid(big));
        let (entries, held) = cache.held();
        assert!(held <= CACHE_BYTES && held >= big * 8 && entries <= CACHE_ENTRIES, "{entries} entries, {held} bytes");
        assert!(cache.get("bigger").is_some() && cache.get("big").is_none());
        // One larger than the whole budget is kept alone.
        cache.insert("huge".into(), grid(CACHE_BYTES / 8 + 1));
        assert_eq!(cache.held(), (1, CACHE_BYTES + 8));
        // The same key again replaces itself; removing empties the cache.
        cache.insert("huge".into(), grid(5));
        assert_eq!(cache.held(), (1, 40));
        cache.remove("huge");
        assert_eq!(cache.held(), (0, 0));
        // Removing under a prefix takes the keys that start with it, and only those.
        for k in ["t1", "t1|fused a", "t1|fused b", "t2|fused a"] {
            cache.insert(k.into(), grid(1));
        }
        cache.remove_under("t1|");
        assert!(cache.get("t1").is_some() && cache.get("t2|fused a").is_some());
        assert_eq!(cache.held().0, 2);
    }
}
