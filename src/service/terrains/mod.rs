//! The terrain catalogue: terrains registered, their bytes and a cache of parsed grids.
//!
//! The bytes are stored by digest in a [`BlobStore`] every replica reads (the
//! terrain directory itself, or the shared database); each replica keeps a local
//! copy under `{data_dir}/terrains/{sha256}` and a cache of parsed grids keyed by
//! the digest and the placement of the row. Everything here is blocking (call it
//! from `spawn_blocking` or a worker thread).

mod error;
mod grid_cache;
mod placement;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use memmap2::Mmap;
use sha2::{Digest, Sha256};

use crate::planning::{Georef, Grid, GridError};
use crate::service::store::blobs::{BlobStore, TEMP_SUFFIX, is_digest, place_durably};
use crate::service::store::{StoreError, TerrainRecord, TerrainStore, now_ms};
use crate::terrain::crs::CrsError;
use crate::terrain::formats::{FormatError, ReadLimits, read_terrain_in};
use crate::terrain::synthetic::{SyntheticSpec, generate};
pub use grid_cache::TerrainSurfaces;
use grid_cache::{GridCache, SurfaceCache, SurfaceUses};
use placement::{anchor_grid, stored_crs};

pub use error::TerrainError;
pub use placement::{AnchorPoint, AnchorRequest, Position};

/// Terrain bytes (shared), their local copies, the grid cache and the surface cache
/// (per replica).
pub struct TerrainFiles {
    /// `{data_dir}/terrains`: local copies named by digest, uploads being received,
    /// and the files of rows from before the bytes were content-addressed.
    dir: PathBuf,
    blobs: Arc<dyn BlobStore>,
    cache: GridCache,
    surfaces: SurfaceCache,
    surface_uses: SurfaceUses,
}

/// Whether a terrain-directory entry is a temporary file (`.{anything}.part`).
fn is_temp_name(name: &std::ffi::OsStr) -> bool {
    name.to_str().is_some_and(|n| n.starts_with('.') && n.ends_with(TEMP_SUFFIX))
}

/// Removes temporary files left in `dir` by a crash; returns how many went.
fn sweep_temp_files(dir: &Path) -> std::io::Result<usize> {
    let mut removed = 0;
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        if is_temp_name(&entry.file_name()) && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// A stored or uploaded terrain file mapped into memory: parsed and hashed without
/// a heap copy of its bytes (a 100 M-cell float32 GeoTIFF is 400 MB), the pages
/// read from the page cache as the parser reaches them.
///
/// # Errors
/// When the file cannot be opened or mapped.
pub fn map_file(path: &Path) -> std::io::Result<Mmap> {
    let file = std::fs::File::open(path)?;
    // SAFETY: the files mapped are this service's own: an upload's temporary file
    // (written completely before it is mapped, and renamed, never rewritten, after)
    // and the files stored by digest, which are written once under a temporary
    // name, renamed into place and never modified; they are removed only when no
    // row uses them, and a removed file stays mapped until the map is dropped.
    unsafe { Mmap::map(&file) }
}

fn sha256_hex(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

/// The row of a new terrain; its bytes are stored under `sha256`, which is also
/// the name of its local copy.
fn record(id: &str, name: &str, format: &str, grid: &Grid, sha256: String) -> TerrainRecord {
    let (lo, hi) = (grid.origin(), grid.far_corner());
    let (z_min, z_max) = grid.z_range();
    TerrainRecord {
        id: id.to_string(),
        name: name.to_string(),
        format: format.to_string(),
        cols: grid.cols() as i64,
        rows: grid.rows() as i64,
        cell_dx: grid.dx(),
        cell_dy: grid.dy(),
        origin_x: lo.x,
        origin_y: lo.y,
        max_x: hi.x,
        max_y: hi.y,
        z_min,
        z_max,
        nodata_cells: grid.nodata_count() as i64,
        crs: grid.georef.crs.clone(),
        vertical_crs: grid.georef.vertical_crs.clone(),
        height_unit: grid.georef.height_unit.map(|u| u.name().to_string()),
        planning_frame: grid.georef.frame.as_ref().map(|f| f.proj4().to_string()),
        geodetic_anchor: grid.georef.geodetic_anchor,
        anchor_source: None,
        file: sha256.clone(),
        sha256,
        created_at: now_ms(),
    }
}

fn format_error(e: FormatError) -> TerrainError {
    match e {
        FormatError::UnknownFormat => TerrainError::UnknownFormat(e),
        FormatError::Crs(CrsError::Contradiction { .. } | CrsError::BadExtent(_)) => {
            TerrainError::Invalid(e.to_string())
        }
        FormatError::Crs(c) => TerrainError::Crs(c.to_string()),
        FormatError::Grid(ref g) => grid_error(g, e.to_string()),
        other => TerrainError::Invalid(other.to_string()),
    }
}

/// A grid error as a terrain error, with `message` as its text.
fn grid_error(e: &GridError, message: String) -> TerrainError {
    match e {
        GridError::TooManyCells { .. } => TerrainError::TooLarge(message),
        GridError::Geometry(g) => TerrainError::Degenerate { message, bound: g.bound() },
        _ => TerrainError::Invalid(message),
    }
}

/// What a cached grid is keyed by: the bytes' digest and everything of the row
/// that places the grid (the same bytes may be stored twice, placed differently).
fn cache_key(rec: &TerrainRecord) -> String {
    format!("{}|{}|{:?}|{:?}|{:?}", rec.sha256, rec.format, rec.crs, rec.vertical_crs, rec.geodetic_anchor)
}

/// What a grid derived from a terrain's is cached under: the terrain's key, then
/// `what` (no terrain key ends where another's derived keys begin: they end with
/// the anchor's `Debug`, which `|` never continues).
fn derived_key(rec: &TerrainRecord, what: &str) -> String {
    format!("{}|derived|{what}", cache_key(rec))
}

impl TerrainFiles {
    /// Uses (creating) `{data_dir}/terrains` for local copies and removes the
    /// temporary files a crash left there (and the `{data_dir}/tmp` of earlier
    /// versions), logging how many; the bytes themselves are kept in `blobs`.
    ///
    /// # Errors
    /// When the directory cannot be created or swept.
    pub fn open(data_dir: &Path, blobs: Arc<dyn BlobStore>) -> Result<TerrainFiles, StoreError> {
        let dir = TerrainFiles::dir_in(data_dir);
        std::fs::create_dir_all(&dir)?;
        let mut removed = sweep_temp_files(&dir)?;
        let legacy = data_dir.join("tmp");
        if legacy.is_dir() {
            removed += std::fs::read_dir(&legacy)?.count();
            std::fs::remove_dir_all(&legacy)?;
        }
        if removed > 0 {
            tracing::info!(removed, dir = %dir.display(), "removed temporary files left by an interrupted upload");
        }
        Ok(TerrainFiles {
            dir,
            blobs,
            cache: GridCache::default(),
            surfaces: SurfaceCache::default(),
            surface_uses: SurfaceUses::default(),
        })
    }

    /// The terrain directory under `data_dir` (the filesystem blob store's too).
    pub fn dir_in(data_dir: &Path) -> PathBuf {
        data_dir.join("terrains")
    }

    /// A fresh temporary path in the terrain directory, for an upload being received.
    pub fn temp_path(&self) -> PathBuf {
        self.dir.join(format!(".{}{TEMP_SUFFIX}", uuid::Uuid::new_v4().simple()))
    }

    /// Parses an upload (the temporary file `temp`, memory-mapped), stores
    /// the bytes under their digest and inserts its row under a new id. On any
    /// failure the temporary file and anything written are deleted.
    ///
    /// # Errors
    /// [`TerrainError`].
    pub fn register_upload(
        &self,
        store: &dyn TerrainStore,
        temp: &Path,
        name: Option<String>,
        position: Position,
        max_cells: u64,
    ) -> Result<TerrainRecord, TerrainError> {
        let outcome = map_file(temp)
            .map_err(|e| TerrainError::Store(e.into()))
            .and_then(|bytes| self.register_upload_inner(store, temp, bytes, name, position, max_cells));
        let _ = std::fs::remove_file(temp);
        outcome
    }

    fn register_upload_inner(
        &self,
        store: &dyn TerrainStore,
        temp: &Path,
        bytes: Mmap,
        name: Option<String>,
        position: Position,
        max_cells: u64,
    ) -> Result<TerrainRecord, TerrainError> {
        let (crs, anchor) = match position {
            Position::Crs(crs) => (Some(crs), None),
            Position::Anchor(a) => (None, Some(a)),
            Position::None => (None, None),
        };
        let limits = ReadLimits { max_cells };
        let (mut grid, format) = read_terrain_in(&bytes, &limits, crs.as_ref()).map_err(format_error)?;
        let source = anchor_grid(&mut grid, anchor)?;
        let id = format!("t_{}", uuid::Uuid::now_v7().simple());
        let name = name.unwrap_or_else(|| id.clone());
        let digest = sha256_hex(&bytes);
        let rec = TerrainRecord { anchor_source: source, ..record(&id, &name, format.name(), &grid, digest) };
        drop(bytes);
        self.commit(store, &rec, Content::File(temp), grid)
    }

    /// Generates a synthetic terrain, stores its spec under `id` (generated when
    /// `None`) and inserts its row.
    ///
    /// # Errors
    /// [`TerrainError`].
    pub fn register_synthetic(
        &self,
        store: &dyn TerrainStore,
        id: Option<&str>,
        name: &str,
        spec: &SyntheticSpec,
        anchor: Option<AnchorRequest>,
        max_cells: u64,
    ) -> Result<TerrainRecord, TerrainError> {
        let mut grid = generate(spec, max_cells).map_err(|e| grid_error(&e, e.to_string()))?;
        let source = anchor_grid(&mut grid, anchor)?;
        let bytes = serde_json::to_vec(spec).map_err(StoreError::from)?;
        let id = id.map_or_else(|| format!("t_{}", uuid::Uuid::now_v7().simple()), str::to_string);
        let rec = TerrainRecord { anchor_source: source, ..record(&id, name, "synthetic", &grid, sha256_hex(&bytes)) };
        self.commit(store, &rec, Content::Bytes(&bytes), grid)
    }

    /// Puts the bytes in place locally (durably) and in the blob store, then
    /// inserts the row; on failure releases the bytes unless another row uses them.
    fn commit(
        &self,
        store: &dyn TerrainStore,
        rec: &TerrainRecord,
        content: Content<'_>,
        grid: Grid,
    ) -> Result<TerrainRecord, TerrainError> {
        let local = self.dir.join(&rec.file);
        let placed = match content {
            _ if local.is_file() => Ok(()),
            Content::File(temp) => place_durably(temp, &local),
            Content::Bytes(bytes) => self.write_durably(&local, bytes),
        };
        let written =
            placed.and_then(|()| self.blobs.put(&rec.sha256, &local)).and_then(|()| store.insert_terrain(rec));
        if let Err(e) = written {
            self.release_unused(store, &rec.sha256);
            return Err(e.into());
        }
        self.cache.insert(cache_key(rec), Arc::new(grid));
        Ok(rec.clone())
    }

    /// The bytes of a stored terrain: the local copy, fetched from the blob store
    /// first when this replica has none.
    fn bytes_of(&self, rec: &TerrainRecord) -> Result<Mmap, StoreError> {
        let local = self.dir.join(&rec.file);
        if !local.is_file() && is_digest(&rec.sha256) {
            let temp = self.temp_path();
            let fetched = self.blobs.fetch(&rec.sha256, &temp).and_then(|()| Ok(std::fs::rename(&temp, &local)?));
            if fetched.is_err() {
                let _ = std::fs::remove_file(&temp);
            }
            fetched?;
        }
        Ok(map_file(&local)?)
    }

    /// The parsed grid of a stored terrain (cached).
    ///
    /// # Errors
    /// When the bytes are gone or do not parse any more.
    pub fn load(&self, rec: &TerrainRecord) -> Result<Arc<Grid>, TerrainError> {
        let key = cache_key(rec);
        if let Some(g) = self.cache.get(&key) {
            return Ok(g);
        }
        let bytes = self.bytes_of(rec)?;
        let mut grid = if rec.format == "synthetic" {
            let spec: SyntheticSpec = serde_json::from_slice(&bytes).map_err(StoreError::from)?;
            generate(&spec, u64::MAX).map_err(|e| TerrainError::Invalid(e.to_string()))?
        } else {
            let crs = stored_crs(rec)?;
            read_terrain_in(&bytes, &ReadLimits { max_cells: u64::MAX }, crs.as_ref()).map_err(format_error)?.0
        };
        if !grid.georef.is_positioned()
            && let Some(a) = rec.geodetic_anchor
        {
            // placed at upload (rows from before planning frames were stored too)
            grid.georef = Georef::anchored(a.planar(), a.lat_deg, a.lon_deg);
        }
        let grid = Arc::new(grid);
        self.cache.insert(key, grid.clone());
        Ok(grid)
    }

    /// A grid derived from a stored terrain's (`what` names it and everything it
    /// derives from besides the terrain), when this replica has it cached.
    pub fn derived(&self, rec: &TerrainRecord, what: &str) -> Option<Arc<Grid>> {
        self.cache.get(&derived_key(rec, what))
    }

    /// Caches a grid derived from a stored terrain's under `what` ([`TerrainFiles::derived`]),
    /// beside the terrain's grid and within the same budget; [`TerrainFiles::forget`]
    /// drops it with the terrain.
    pub fn keep_derived(&self, rec: &TerrainRecord, what: &str, grid: Arc<Grid>) {
        self.cache.insert(derived_key(rec, what), grid);
    }

    /// The planning surfaces built on a stored terrain, for the plans on it: kept in
    /// this replica's surface cache, so a second mission with the same threat
    /// mountains, surface constraints, no-fly zones and window skips the build.
    pub fn surfaces<'a>(&'a self, rec: &'a TerrainRecord) -> TerrainSurfaces<'a> {
        TerrainSurfaces { files: self, rec }
    }

    /// Plans that took their surface from this replica's cache, and plans that built it.
    pub fn surface_uses(&self) -> (u64, u64) {
        let u = &self.surface_uses;
        (u.reused.load(std::sync::atomic::Ordering::Relaxed), u.built.load(std::sync::atomic::Ordering::Relaxed))
    }

    /// After a terrain's row is gone: drops its cached grid (and those derived from
    /// it), and its bytes (the blob and the local copy) unless another terrain row
    /// has the same digest.
    pub fn forget(&self, store: &dyn TerrainStore, rec: &TerrainRecord) {
        self.cache.remove(&cache_key(rec));
        self.cache.remove_under(&derived_key(rec, ""));
        self.surfaces.remove_under(&derived_key(rec, ""));
        self.release_unused(store, &rec.sha256);
        if rec.file != rec.sha256 {
            // a row from before the bytes were content-addressed
            let _ = std::fs::remove_file(self.dir.join(&rec.file));
        }
    }

    /// Deletes the bytes of `digest` unless a terrain row uses them.
    fn release_unused(&self, store: &dyn TerrainStore, digest: &str) {
        let in_use = match store.list_terrains() {
            Ok(rows) => rows.iter().any(|r| r.sha256 == digest),
            Err(e) => {
                tracing::warn!(error = %e, digest, "terrain bytes kept: the catalogue did not answer");
                true
            }
        };
        if in_use || !is_digest(digest) {
            return;
        }
        if let Err(e) = self.blobs.delete(digest) {
            tracing::warn!(error = %e, digest, "terrain bytes not deleted");
        }
        let _ = std::fs::remove_file(self.dir.join(digest));
    }
}

/// What [`TerrainFiles::commit`] puts in place: a received temporary file, or bytes.
enum Content<'a> {
    File(&'a Path),
    Bytes(&'a [u8]),
}

impl TerrainFiles {
    /// Writes `bytes` to a temporary name beside `path`, then places it there.
    fn write_durably(&self, path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
        use std::io::Write;
        let temp = self.temp_path();
        let written = std::fs::File::create(&temp)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(StoreError::from)
            .and_then(|()| place_durably(&temp, path));
        if written.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        written
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_file_maps_to_no_bytes_and_a_missing_one_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let empty = dir.path().join("empty");
        std::fs::write(&empty, b"").unwrap();
        assert!(map_file(&empty).unwrap().is_empty());
        let some = dir.path().join("some");
        std::fs::write(&some, b"ncols 1").unwrap();
        assert_eq!(&map_file(&some).unwrap()[..], b"ncols 1");
        assert!(map_file(&dir.path().join("missing")).is_err());
    }
}
