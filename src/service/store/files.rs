//! Terrain files under `{data_dir}/terrains`, their registration and a cache of
//! parsed grids. Everything here is blocking (call it from `spawn_blocking` or a
//! worker thread).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use sha2::{Digest, Sha256};

use super::{StoreError, TerrainRecord, TerrainStore, now_ms};
use crate::planning::{Georef, Grid, GridError, Point2};
use crate::terrain::crs::{CrsError, TerrainCrs};
use crate::terrain::formats::{FormatError, ReadLimits, read_terrain_in};
use crate::terrain::synthetic::{SyntheticSpec, generate};

/// How many parsed grids stay in memory.
const CACHE_ENTRIES: usize = 8;

/// Why a terrain could not be registered or loaded.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// The bytes are in no known format.
    #[error("{0}")]
    UnknownFormat(FormatError),
    /// The file or spec is invalid.
    #[error("{0}")]
    Invalid(String),
    /// The CRS (named by the file or given) is unknown or unsupported.
    #[error("{0}")]
    Crs(String),
    /// The grid has more cells than allowed.
    #[error("{0}")]
    TooLarge(String),
    /// The grid breaks a cell-geometry bound (named by `bound`, e.g. `min_cell_m`).
    #[error("{message}")]
    Degenerate {
        /// What is wrong, naming the bound.
        message: String,
        /// The bound's snake_case name (see `CellGeometryError::bound`).
        bound: &'static str,
    },
    /// Storage failed.
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// Which point of a terrain a geodetic position given at upload is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum AnchorPoint {
    /// The lower-left corner of the lower-left cell (the terrain's `origin`).
    #[default]
    LowerLeft,
    /// The centre of the terrain's extent (the transverse Mercator is exact there, so its error grows least).
    Center,
}

/// The WGS 84 position of a point of the terrain, given at upload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchorRequest {
    /// Latitude, degrees north.
    pub lat_deg: f64,
    /// Longitude, degrees east.
    pub lon_deg: f64,
    /// Which point it is.
    pub at: AnchorPoint,
}

/// Ties the grid to the position given at upload: its frame becomes a transverse
/// Mercator about that point (see [`Georef::anchored`]).
///
/// # Errors
/// [`TerrainError::Invalid`] when the grid already has a position (a CRS, from the
/// file or given) or the terrain would reach past a pole.
fn anchor_grid(grid: &mut Grid, req: Option<AnchorRequest>) -> Result<Option<String>, TerrainError> {
    if grid.georef.frame.is_some() {
        let crs = grid.georef.crs.clone().unwrap_or_default();
        return match req {
            Some(_) => {
                Err(TerrainError::Invalid(format!("the terrain's CRS ({crs}) places it exactly; drop lat and lon")))
            }
            None => Ok(Some("crs".into())),
        };
    }
    let Some(req) = req else { return Ok(None) };
    let (lo, hi) = (grid.origin(), grid.far_corner());
    let at = match req.at {
        AnchorPoint::LowerLeft => lo,
        AnchorPoint::Center => Point2::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0),
    };
    let georef = Georef::anchored(at, req.lat_deg, req.lon_deg);
    let lat = |p: Point2| georef.lat_lon_of(p).map_or(f64::NAN, |(lat, _)| lat);
    let (lat_lo, lat_hi) = (lat(lo), lat(hi));
    if !(-89.0..=89.0).contains(&lat_lo) || !(-89.0..=89.0).contains(&lat_hi) {
        return Err(TerrainError::Invalid(format!(
            "placed there the terrain spans latitudes {lat_lo:.3} to {lat_hi:.3}; it must stay within -89 to 89"
        )));
    }
    grid.georef = georef;
    Ok(Some("upload".into()))
}

/// The terrain directory and grid cache.
pub struct TerrainFiles {
    dir: PathBuf,
    cache: Mutex<HashMap<String, Arc<Grid>>>,
}

/// How the name of a file being written into the terrain directory ends: such a
/// file is renamed to its final name once complete and synced, so one left over
/// is from a crash and is removed at start-up.
pub const TEMP_SUFFIX: &str = ".part";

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

fn sha256_hex(bytes: &[u8]) -> String {
    hex::encode(Sha256::digest(bytes))
}

fn record(id: &str, name: &str, format: &str, grid: &Grid, sha256: String, file: String) -> TerrainRecord {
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
        sha256,
        file,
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

impl TerrainFiles {
    /// Uses (creating) `{data_dir}/terrains` and removes the temporary files a crash
    /// left there (and the `{data_dir}/tmp` of earlier versions), logging how many.
    ///
    /// # Errors
    /// When the directory cannot be created or swept.
    pub fn open(data_dir: &Path) -> Result<TerrainFiles, StoreError> {
        let dir = data_dir.join("terrains");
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
        Ok(TerrainFiles { dir, cache: Mutex::new(HashMap::new()) })
    }

    /// A fresh temporary path in the terrain directory, for an upload being received.
    pub fn temp_path(&self) -> PathBuf {
        self.dir.join(format!(".{}{TEMP_SUFFIX}", uuid::Uuid::new_v4().simple()))
    }

    /// Parses an upload (`bytes`, the contents of the temporary file `temp`), syncs
    /// and renames the file to its final name under a new id and inserts its row.
    /// On any failure the temporary file and anything written are deleted.
    ///
    /// # Errors
    /// [`TerrainError`].
    pub fn register_upload(
        &self,
        store: &dyn TerrainStore,
        temp: &Path,
        bytes: Vec<u8>,
        name: Option<String>,
        position: Position,
        max_cells: u64,
    ) -> Result<TerrainRecord, TerrainError> {
        let outcome = self.register_upload_inner(store, temp, bytes, name, position, max_cells);
        let _ = std::fs::remove_file(temp);
        outcome
    }

    fn register_upload_inner(
        &self,
        store: &dyn TerrainStore,
        temp: &Path,
        bytes: Vec<u8>,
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
        let file = format!("{id}.{}", format.name());
        let name = name.unwrap_or_else(|| id.clone());
        let rec = TerrainRecord {
            anchor_source: source,
            ..record(&id, &name, format.name(), &grid, sha256_hex(&bytes), file)
        };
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
        let file = format!("{id}.synthetic.json");
        let rec =
            TerrainRecord { anchor_source: source, ..record(&id, name, "synthetic", &grid, sha256_hex(&bytes), file) };
        self.commit(store, &rec, Content::Bytes(&bytes), grid)
    }

    /// Puts the file in place under its final name (durably), then inserts the row.
    fn commit(
        &self,
        store: &dyn TerrainStore,
        rec: &TerrainRecord,
        content: Content<'_>,
        grid: Grid,
    ) -> Result<TerrainRecord, TerrainError> {
        let path = self.dir.join(&rec.file);
        let placed = match content {
            Content::File(temp) => place_durably(temp, &path),
            Content::Bytes(bytes) => self.write_durably(&path, bytes),
        };
        let written = placed.and_then(|()| store.insert_terrain(rec));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&path);
            return Err(e.into());
        }
        self.remember(&rec.id, Arc::new(grid));
        Ok(rec.clone())
    }

    fn remember(&self, id: &str, grid: Arc<Grid>) {
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if cache.len() >= CACHE_ENTRIES
            && let Some(k) = cache.keys().next().cloned()
        {
            cache.remove(&k);
        }
        cache.insert(id.to_string(), grid);
    }

    /// The parsed grid of a stored terrain (cached).
    ///
    /// # Errors
    /// When the file is gone or does not parse any more.
    pub fn load(&self, rec: &TerrainRecord) -> Result<Arc<Grid>, TerrainError> {
        if let Some(g) = self.cache.lock().unwrap_or_else(|p| p.into_inner()).get(&rec.id) {
            return Ok(g.clone());
        }
        let bytes = std::fs::read(self.dir.join(&rec.file)).map_err(StoreError::from)?;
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
        self.remember(&rec.id, grid.clone());
        Ok(grid)
    }

    /// Deletes a terrain's file and cache entry (after its row is gone).
    pub fn forget(&self, rec: &TerrainRecord) {
        self.cache.lock().unwrap_or_else(|p| p.into_inner()).remove(&rec.id);
        let _ = std::fs::remove_file(self.dir.join(&rec.file));
    }
}

/// The CRS a stored terrain was placed in (`crs` + `vertical_crs` of its row):
/// given at upload for a format that names none, or the GeoTIFF's own.
fn stored_crs(rec: &TerrainRecord) -> Result<Option<TerrainCrs>, TerrainError> {
    let Some(h) = &rec.crs else { return Ok(None) };
    let name = match rec.vertical_crs.as_deref().and_then(|v| v.strip_prefix("EPSG:")) {
        Some(v) => format!("{h}+{v}"),
        None => h.clone(),
    };
    TerrainCrs::parse(&name).map(Some).map_err(|e| TerrainError::Crs(e.to_string()))
}

/// How an upload is placed on Earth.
#[derive(Debug, Clone, Default)]
pub enum Position {
    /// Not at all (or by the file's own CRS, if it names one).
    #[default]
    None,
    /// In a CRS given at upload (`?crs=`); a GeoTIFF's own must match.
    Crs(TerrainCrs),
    /// By a point of an unknown local frame (`?lat=&lon=&anchor=`), approximately.
    Anchor(AnchorRequest),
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

/// Syncs a complete temporary file, renames it to `path` and syncs the directory,
/// so that after a crash `path` is either absent or whole.
fn place_durably(temp: &Path, path: &Path) -> Result<(), StoreError> {
    std::fs::File::open(temp)?.sync_all()?;
    std::fs::rename(temp, path)?;
    if let Some(dir) = path.parent() {
        std::fs::File::open(dir)?.sync_all()?;
    }
    Ok(())
}
