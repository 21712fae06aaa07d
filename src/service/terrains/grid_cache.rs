//! The parsed grids a replica keeps in memory, keyed by what places them (see
//! `files::cache_key`), and the grids derived from them (a mission's fused
//! terrain, keyed by that and what it derives from), bounded together by count and
//! by bytes: one 100 M-cell grid is 800 MB, so eight of them would be 6.4 GB.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use crate::planning::Grid;

/// How many parsed grids stay in memory at most.
pub const CACHE_ENTRIES: usize = 8;
/// How many bytes of heights the cached grids hold at most besides the newest.
pub const CACHE_BYTES: usize = 1 << 31;

/// Parsed grids by key; safe to share between threads.
#[derive(Debug, Default)]
pub struct GridCache {
    grids: Mutex<HashMap<String, Arc<Grid>>>,
}

fn bytes(g: &Grid) -> usize {
    g.len() * std::mem::size_of::<f64>()
}

impl GridCache {
    /// The grid under `key`, when cached.
    pub fn get(&self, key: &str) -> Option<Arc<Grid>> {
        self.lock().get(key).cloned()
    }

    /// Caches a grid, dropping others (any) while there are [`CACHE_ENTRIES`] or
    /// they and it hold more than [`CACHE_BYTES`] of heights; the newest is kept
    /// whatever its size.
    pub fn insert(&self, key: String, grid: Arc<Grid>) {
        let mut grids = self.lock();
        grids.remove(&key);
        let mut held: usize = grids.values().map(|g| bytes(g)).sum::<usize>() + bytes(&grid);
        while grids.len() >= CACHE_ENTRIES || (held > CACHE_BYTES && !grids.is_empty()) {
            let Some(k) = grids.keys().next().cloned() else { break };
            if let Some(g) = grids.remove(&k) {
                held -= bytes(&g);
            }
        }
        grids.insert(key, grid);
    }

    /// Drops the grid under `key`.
    pub fn remove(&self, key: &str) {
        self.lock().remove(key);
    }

    /// Drops every grid whose key starts with `prefix`.
    pub fn remove_under(&self, prefix: &str) {
        self.lock().retain(|k, _| !k.starts_with(prefix));
    }

    /// Grids cached and the bytes of their heights.
    #[cfg(test)]
    pub fn held(&self) -> (usize, usize) {
        let grids = self.lock();
        (grids.len(), grids.values().map(|g| bytes(g)).sum())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<Grid>>> {
        self.grids.lock().unwrap_or_else(|p| p.into_inner())
    }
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
