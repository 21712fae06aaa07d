//! The basemap the viewer draws under a terrain: raster tiles of an MBTiles file
//! (`--basemap-mbtiles`, read-only, checked at start) or an online XYZ tile server
//! (`--basemap-url`, whose origin the page's content security policy then allows).
//!
//! MBTiles (<https://github.com/mapbox/mbtiles-spec>) is an SQLite file with a
//! `tiles` table (`zoom_level`, `tile_column`, `tile_row`, `tile_data`), rows
//! counted from the south (TMS), and a `metadata` table of name/value pairs.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};

use anyhow::{Result, anyhow, bail};
use rusqlite::{Connection, OpenFlags, OptionalExtension};

/// The deepest zoom level of the XYZ scheme accepted (2^30 tiles a side).
pub const MAX_ZOOM: u32 = 30;

/// Read-only connections kept open on the MBTiles file.
const CONNECTIONS: usize = 2;

/// A raster tile's encoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TileFormat {
    /// PNG.
    Png,
    /// JPEG.
    Jpeg,
    /// WebP.
    Webp,
}

impl TileFormat {
    /// The format an MBTiles `format` metadata value names (`png`, `jpg`, `jpeg`, `webp`).
    pub fn from_name(name: &str) -> Option<TileFormat> {
        match name.trim().to_ascii_lowercase().as_str() {
            "png" => Some(TileFormat::Png),
            "jpg" | "jpeg" => Some(TileFormat::Jpeg),
            "webp" => Some(TileFormat::Webp),
            _ => None,
        }
    }

    /// The format of encoded bytes, by their magic number.
    pub fn sniff(bytes: &[u8]) -> Option<TileFormat> {
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some(TileFormat::Png)
        } else if bytes.starts_with(&[0xff, 0xd8, 0xff]) {
            Some(TileFormat::Jpeg)
        } else if bytes.len() >= 12 && &bytes[..4] == b"RIFF" && &bytes[8..12] == b"WEBP" {
            Some(TileFormat::Webp)
        } else {
            None
        }
    }

    /// The media type of a tile.
    pub fn content_type(self) -> &'static str {
        match self {
            TileFormat::Png => "image/png",
            TileFormat::Jpeg => "image/jpeg",
            TileFormat::Webp => "image/webp",
        }
    }

    /// Its name in `GET /v1/basemap`: `png`, `jpeg` or `webp`.
    pub fn name(self) -> &'static str {
        match self {
            TileFormat::Png => "png",
            TileFormat::Jpeg => "jpeg",
            TileFormat::Webp => "webp",
        }
    }
}

/// What an MBTiles file says about its tiles.
#[derive(Debug, Clone, PartialEq)]
pub struct Tileset {
    /// `name` metadata.
    pub name: Option<String>,
    /// `attribution` metadata: the text shown under the map.
    pub attribution: Option<String>,
    /// The tiles' format (`format` metadata, else the first tile's magic number).
    pub format: TileFormat,
    /// The coarsest zoom level with tiles.
    pub min_zoom: u32,
    /// The finest zoom level with tiles.
    pub max_zoom: u32,
    /// `bounds` metadata: west, south, east, north, WGS 84 degrees.
    pub bounds: Option<[f64; 4]>,
}

/// An MBTiles file opened read-only, with a few connections for concurrent reads.
pub struct MbTiles {
    /// The file.
    pub path: PathBuf,
    /// Its metadata.
    pub tileset: Tileset,
    connections: Vec<Mutex<Connection>>,
    next: AtomicUsize,
}

impl std::fmt::Debug for MbTiles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MbTiles").field("path", &self.path).field("tileset", &self.tileset).finish()
    }
}

impl MbTiles {
    /// Opens `path` read-only and checks it is an MBTiles file of raster tiles.
    ///
    /// # Errors
    /// A message naming the flag and the file: missing, not SQLite, no `tiles` or
    /// `metadata` table, no tile, or tiles of no raster format.
    pub fn open(path: &Path) -> Result<MbTiles> {
        let fail = |why: String| anyhow!("--basemap-mbtiles {}: {why}", path.display());
        let meta = std::fs::metadata(path).map_err(|e| fail(format!("cannot be read ({e})")))?;
        if !meta.is_file() {
            return Err(fail("not a file".into()));
        }
        let open = || {
            let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
            Connection::open_with_flags(path, flags).map_err(|e| fail(format!("cannot be opened ({e})")))
        };
        let first = open()?;
        let tileset = read_tileset(&first).map_err(fail)?;
        let mut connections = vec![Mutex::new(first)];
        for _ in 1..CONNECTIONS {
            connections.push(Mutex::new(open()?));
        }
        Ok(MbTiles { path: path.to_path_buf(), tileset, connections, next: AtomicUsize::new(0) })
    }

    /// The tile at XYZ `(z, x, y)` (row 0 north) and its format; `None` when the
    /// file has none there. Blocking.
    ///
    /// # Errors
    /// SQLite's, when the file cannot be read.
    pub fn tile(&self, z: u32, x: u32, y: u32) -> rusqlite::Result<Option<(TileFormat, Vec<u8>)>> {
        let Some(tms_row) = tms_row(z, y) else { return Ok(None) };
        let conn = self.connection();
        let mut stmt = conn.prepare_cached(
            "SELECT tile_data FROM tiles WHERE zoom_level = ?1 AND tile_column = ?2 AND tile_row = ?3",
        )?;
        let data: Option<Vec<u8>> = stmt.query_row((z, x, tms_row), |r| r.get(0)).optional()?;
        Ok(data.map(|bytes| (TileFormat::sniff(&bytes).unwrap_or(self.tileset.format), bytes)))
    }

    /// A free connection, else the next one in turn (waiting for it).
    fn connection(&self) -> MutexGuard<'_, Connection> {
        for c in &self.connections {
            if let Ok(guard) = c.try_lock() {
                return guard;
            }
        }
        let k = self.next.fetch_add(1, Ordering::Relaxed) % self.connections.len();
        // A reader that panicked leaves the connection as it was: reads change nothing.
        self.connections[k].lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// The MBTiles (TMS) row of XYZ row `y` at zoom `z`: `2^z - 1 - y`; `None` off the grid.
pub fn tms_row(z: u32, y: u32) -> Option<u32> {
    if z > MAX_ZOOM {
        return None;
    }
    let side = 1u64 << z;
    (u64::from(y) < side).then(|| (side - 1 - u64::from(y)) as u32)
}

/// Checks the tables and reads the metadata of an open MBTiles file.
fn read_tileset(conn: &Connection) -> std::result::Result<Tileset, String> {
    let has = |name: &str| -> std::result::Result<bool, String> {
        conn.query_row(
            "SELECT COUNT(*) FROM sqlite_master WHERE type IN ('table', 'view') AND name = ?1",
            [name],
            |r| r.get::<_, i64>(0),
        )
        .map(|n| n > 0)
        .map_err(|e| format!("not an SQLite file ({e})"))
    };
    for table in ["tiles", "metadata"] {
        if !has(table)? {
            return Err(format!("not an MBTiles file (no {table} table)"));
        }
    }
    let sql = "SELECT zoom_level, tile_column, tile_row, tile_data FROM tiles LIMIT 1";
    let first: Option<Vec<u8>> = conn
        .query_row(sql, [], |r| r.get(3))
        .optional()
        .map_err(|e| format!("not an MBTiles file (its tiles table: {e})"))?;
    let first = first.ok_or("an MBTiles file without a tile")?;
    let metadata = read_metadata(conn)?;
    let format = match metadata.get("format") {
        Some(f) => TileFormat::from_name(f)
            .ok_or_else(|| format!("tiles of format {f:?}: only png, jpg (jpeg) and webp raster tiles are drawn"))?,
        None => TileFormat::sniff(&first).ok_or("no format metadata, and the first tile is no PNG, JPEG or WebP")?,
    };
    let (min_zoom, max_zoom): (i64, i64) = conn
        .query_row("SELECT MIN(zoom_level), MAX(zoom_level) FROM tiles", [], |r| Ok((r.get(0)?, r.get(1)?)))
        .map_err(|e| format!("its zoom levels cannot be read ({e})"))?;
    let zooms = 0..=i64::from(MAX_ZOOM);
    if !zooms.contains(&min_zoom) || !zooms.contains(&max_zoom) {
        return Err(format!("zoom levels {min_zoom} to {max_zoom}: they must lie in 0 to {MAX_ZOOM}"));
    }
    let bounds = metadata.get("bounds").and_then(|b| parse_bounds(b));
    let text = |key: &str| metadata.get(key).filter(|v| !v.trim().is_empty()).cloned();
    Ok(Tileset {
        name: text("name"),
        attribution: text("attribution"),
        format,
        min_zoom: min_zoom as u32,
        max_zoom: max_zoom as u32,
        bounds,
    })
}

fn read_metadata(conn: &Connection) -> std::result::Result<HashMap<String, String>, String> {
    let bad = |e: rusqlite::Error| format!("not an MBTiles file (its metadata table: {e})");
    let mut stmt = conn.prepare("SELECT name, value FROM metadata").map_err(bad)?;
    let rows = stmt.query_map([], |r| Ok((r.get::<_, String>(0)?, r.get::<_, String>(1)?))).map_err(bad)?;
    rows.collect::<rusqlite::Result<HashMap<_, _>>>().map_err(bad)
}

/// `west,south,east,north` degrees; `None` unless four numbers in range.
fn parse_bounds(s: &str) -> Option<[f64; 4]> {
    let v: Vec<f64> = s.split(',').map(|p| p.trim().parse::<f64>()).collect::<std::result::Result<_, _>>().ok()?;
    let [w, so, e, n]: [f64; 4] = v.try_into().ok()?;
    let lon = -180.0..=180.0;
    let lat = -90.0..=90.0;
    let ok = lon.contains(&w) && lon.contains(&e) && lat.contains(&so) && lat.contains(&n) && so < n;
    ok.then_some([w, so, e, n])
}

/// An XYZ tile URL template (`--basemap-url`) and its origin.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TileUrl {
    /// The template, with `{z}`, `{x}` and `{y}`.
    pub template: String,
    /// `scheme://host[:port]`, what the page's policy allows.
    pub origin: String,
}

impl TileUrl {
    /// Parses a template: `http` or `https`, a literal host, and `{z}`, `{x}`, `{y}`.
    ///
    /// # Errors
    /// A message saying what is wrong.
    pub fn parse(template: &str) -> std::result::Result<TileUrl, String> {
        let t = template.trim();
        let (scheme, rest) = t.split_once("://").ok_or_else(|| format!("{t:?} is not an http(s) URL"))?;
        let scheme = scheme.to_ascii_lowercase();
        if scheme != "http" && scheme != "https" {
            return Err(format!("{t:?}: the scheme must be http or https"));
        }
        let host = rest.split(['/', '?', '#']).next().unwrap_or("");
        let host_ok = |h: &str| {
            !h.is_empty()
                && !h.starts_with(':')
                && h.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':' | '[' | ']'))
        };
        if !host_ok(host) {
            return Err(format!("{t:?}: the URL needs a literal host (no template, user or odd character in it)"));
        }
        for part in ["{z}", "{x}", "{y}"] {
            if !t.contains(part) {
                return Err(format!("{t:?}: the template must contain {{z}}, {{x}} and {{y}} (no {part})"));
            }
        }
        Ok(TileUrl { template: t.to_string(), origin: format!("{scheme}://{}", host.to_ascii_lowercase()) })
    }

    /// [`TileUrl::parse`] for clap: the template itself.
    ///
    /// # Errors
    /// As [`TileUrl::parse`].
    pub fn parse_template(template: &str) -> std::result::Result<String, String> {
        TileUrl::parse(template).map(|u| u.template)
    }
}

/// The configured basemap.
#[derive(Debug)]
pub enum Basemap {
    /// Tiles of an MBTiles file, served by this server.
    MbTiles(MbTiles),
    /// Tiles of an online server the page fetches itself.
    Url {
        /// The template and its origin.
        url: TileUrl,
        /// `--basemap-attribution`.
        attribution: Option<String>,
    },
}

impl Basemap {
    /// The basemap `--basemap-mbtiles`, `--basemap-url` and `--basemap-attribution`
    /// configure; `None` without one. Blocking (opens the file).
    ///
    /// # Errors
    /// Both flags given, a malformed template, or a missing or malformed MBTiles file.
    pub fn from_config(
        mbtiles: Option<&Path>,
        url: Option<&str>,
        attribution: Option<&str>,
    ) -> Result<Option<Basemap>> {
        match (mbtiles, url) {
            (Some(_), Some(_)) => {
                bail!("--basemap-mbtiles and --basemap-url cannot both be given: choose one basemap")
            }
            (Some(path), None) => Ok(Some(Basemap::MbTiles(MbTiles::open(path)?))),
            (None, Some(t)) => {
                let url = TileUrl::parse(t).map_err(|e| anyhow!("--basemap-url: {e}"))?;
                Ok(Some(Basemap::Url { url, attribution: attribution.map(str::to_string) }))
            }
            (None, None) => Ok(None),
        }
    }

    /// The origin the page's policy must allow for it (a `--basemap-url`'s).
    pub fn foreign_origin(&self) -> Option<&str> {
        match self {
            Basemap::Url { url, .. } => Some(&url.origin),
            Basemap::MbTiles(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tms_rows_count_from_the_south() {
        assert_eq!(tms_row(0, 0), Some(0));
        assert_eq!(tms_row(1, 0), Some(1));
        assert_eq!(tms_row(14, 6392), Some(16383 - 6392));
        assert_eq!(tms_row(3, 8), None);
        assert_eq!(tms_row(31, 0), None);
        assert_eq!(tms_row(30, (1 << 30) - 1), Some(0));
    }

    #[test]
    fn formats_are_sniffed_by_their_magic_numbers() {
        assert_eq!(TileFormat::sniff(b"\x89PNG\r\n\x1a\n...."), Some(TileFormat::Png));
        assert_eq!(TileFormat::sniff(&[0xff, 0xd8, 0xff, 0xe0]), Some(TileFormat::Jpeg));
        assert_eq!(TileFormat::sniff(b"RIFF\0\0\0\0WEBPVP8 "), Some(TileFormat::Webp));
        assert_eq!(TileFormat::sniff(b"\x1f\x8b gzip pbf"), None);
        assert_eq!(TileFormat::from_name("JPG"), Some(TileFormat::Jpeg));
        assert_eq!(TileFormat::from_name("pbf"), None);
    }

    #[test]
    fn templates_need_a_scheme_a_host_and_the_three_parts() {
        let u = TileUrl::parse("https://Tile.Example.org:8443/a/{z}/{x}/{y}.png?k=1").unwrap();
        assert_eq!(u.origin, "https://tile.example.org:8443");
        for bad in [
            "ftp://h/{z}/{x}/{y}",
            "https:///{z}/{x}/{y}",
            "https://{s}.tile.org/{z}/{x}/{y}.png",
            "https://user@h/{z}/{x}/{y}",
            "https://h/{z}/{x}.png",
            "/tiles/{z}/{x}/{y}",
        ] {
            assert!(TileUrl::parse(bad).is_err(), "{bad} was accepted");
        }
    }

    #[test]
    fn bounds_are_four_degrees_in_range() {
        assert_eq!(parse_bounds("-88.1,36.6,-88.0,36.7"), Some([-88.1, 36.6, -88.0, 36.7]));
        assert_eq!(parse_bounds("-88.1,36.6,-88.0"), None);
        assert_eq!(parse_bounds("-88.1,36.7,-88.0,36.6"), None);
        assert_eq!(parse_bounds("-200,0,1,1"), None);
    }
}
