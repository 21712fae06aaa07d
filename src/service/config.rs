//! Configuration: parsed once from flags and `UAV_*` environment variables into
//! per-part option structs.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use clap::Args;

use crate::terrain::DEFAULT_MAX_CELLS;

/// Arguments of `serve` (also the default without a subcommand).
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address and port to listen on.
    #[arg(long, env = "UAV_LISTEN", default_value = "127.0.0.1:8080")]
    pub listen: SocketAddr,
    /// Directory of the SQLite store and the terrain files (created if missing).
    #[arg(long, env = "UAV_DATA_DIR", default_value = "./data")]
    pub data_dir: PathBuf,
    /// Planning worker threads (default: the number of cores).
    #[arg(long, env = "UAV_WORKERS")]
    pub workers: Option<usize>,
    /// Most jobs waiting in the queue; beyond it `POST /v1/missions` answers 503.
    #[arg(long, env = "UAV_MAX_QUEUED", default_value_t = 1000)]
    pub max_queued: u64,
    /// Longest a job may run, seconds (a mission's `time_budget_s` is capped by it).
    #[arg(long, env = "UAV_JOB_TIMEOUT", default_value_t = 600.0)]
    pub job_timeout: f64,
    /// Longest an export (render, GeoJSON, KML, QGC, layers) may run, seconds;
    /// beyond it the request answers `422 export_timeout`.
    #[arg(long, env = "UAV_EXPORT_TIMEOUT", default_value_t = 30.0)]
    pub export_timeout: f64,
    /// How long finished jobs are kept, seconds (default 7 days).
    #[arg(long, env = "UAV_RETENTION", default_value_t = 604_800.0)]
    pub retention: f64,
    /// Bearer API key required on `/v1/*` (repeatable; env: comma-separated). None: open.
    #[arg(long = "api-key", env = "UAV_API_KEY", value_delimiter = ',', hide_env_values = true)]
    pub api_keys: Vec<String>,
    /// Host names (optionally `name:port`) this service answers for (env:
    /// comma-separated); others get 421. Default without API keys: localhost,
    /// 127.0.0.1, [::1] and the listen IP, or any host on an unspecified listen
    /// address; with API keys, any host.
    #[arg(long = "allowed-hosts", env = "UAV_ALLOWED_HOSTS", value_delimiter = ',',
        value_parser = crate::service::authority::parse_allowed_host)]
    pub allowed_hosts: Vec<String>,
    /// Origins (`https://host[:port]`) besides the service's own whose pages may
    /// change state without an API key (env: comma-separated).
    #[arg(long = "allowed-origins", env = "UAV_ALLOWED_ORIGINS", value_delimiter = ',',
        value_parser = crate::service::authority::parse_allowed_origin)]
    pub allowed_origins: Vec<String>,
    /// Log one JSON object per line instead of text.
    #[arg(long, env = "UAV_JSON_LOGS")]
    pub json_logs: bool,
    /// Seconds running jobs get to finish on SIGTERM/SIGINT before they are requeued.
    #[arg(long, env = "UAV_DRAIN_BUDGET", default_value_t = 10.0)]
    pub drain_budget: f64,
    /// PostgreSQL for jobs *and* terrains, shared by every replica
    /// (`postgres://user:password@host/db`); without it, SQLite under `--data-dir`.
    #[arg(long, env = "UAV_DATABASE_URL", hide_env_values = true)]
    pub database_url: Option<String>,
    /// This replica's stable id, the owner name of the leases it holds; unique among
    /// live replicas (default: the host name, which differs per container).
    #[arg(long, env = "UAV_REPLICA_ID")]
    pub replica_id: Option<String>,
    /// Lease of a running job, seconds: renewed while it runs; an expired lease lets
    /// another replica take the job over.
    #[arg(long, env = "UAV_LEASE", default_value_t = 30.0)]
    pub lease: f64,
    /// Most HTTP requests handled at once; beyond it requests get 429. The probes
    /// and `/metrics` are outside this limit.
    #[arg(long, env = "UAV_MAX_INFLIGHT", default_value_t = 1024)]
    pub max_inflight: usize,
    /// Most terrain uploads (`POST /v1/terrains`) handled at once; beyond it 429.
    #[arg(long, env = "UAV_MAX_CONCURRENT_UPLOADS", default_value_t = 4)]
    pub max_concurrent_uploads: usize,
    /// WGS 84 position of the `demo` terrain's centre, `LAT,LON` in degrees (default:
    /// PX4 SITL's home, so the demo's exports open in QGroundControl); a changed value
    /// moves the demo on the next start.
    #[arg(long, env = "UAV_DEMO_POSITION", default_value = "47.397742,8.545594", value_parser = DemoPosition::parse)]
    pub demo_position: DemoPosition,
    /// Connection timeouts.
    #[command(flatten)]
    pub timeouts: Timeouts,
    /// Input limits.
    #[command(flatten)]
    pub limits: Limits,
    /// The map drawn under the terrain.
    #[command(flatten)]
    pub basemap: BasemapArgs,
}

/// The basemap the viewer draws under terrains placed exactly on Earth: tiles of a
/// local MBTiles file, or of an online XYZ server; neither by default.
#[derive(Debug, Clone, Default, Args)]
pub struct BasemapArgs {
    /// MBTiles file (SQLite) of raster tiles (PNG, JPEG or WebP), served on
    /// `/v1/basemap/tiles/{z}/{x}/{y}`; opened read-only at start (a missing or
    /// malformed file stops the start).
    #[arg(long = "basemap-mbtiles", env = "UAV_BASEMAP_MBTILES", conflicts_with = "basemap_url")]
    pub mbtiles: Option<PathBuf>,
    /// Online basemap instead: an XYZ tile URL template, `http(s)://host/.../{z}/{x}/{y}...`;
    /// the page's content security policy then allows that origin's images.
    #[arg(long = "basemap-url", id = "basemap_url", env = "UAV_BASEMAP_URL",
        value_parser = crate::service::basemap::TileUrl::parse_template)]
    pub url: Option<String>,
    /// Attribution shown under the map for `--basemap-url`'s tiles (an MBTiles
    /// file's comes from its metadata).
    #[arg(long = "basemap-attribution", env = "UAV_BASEMAP_ATTRIBUTION")]
    pub attribution: Option<String>,
}

/// Where the `demo` terrain lies on Earth (`--demo-position`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemoPosition {
    /// Latitude of the centre, degrees north.
    pub lat_deg: f64,
    /// Longitude of the centre, degrees east.
    pub lon_deg: f64,
}

impl DemoPosition {
    /// PX4 SITL's default home (Zurich), the default.
    pub const PX4_SITL_HOME: DemoPosition = DemoPosition { lat_deg: 47.397742, lon_deg: 8.545594 };

    /// Parses `LAT,LON` (degrees; latitude in [-89, 89], longitude in [-180, 180]).
    ///
    /// # Errors
    /// A message for the flag's error.
    pub fn parse(s: &str) -> Result<DemoPosition, String> {
        let (lat, lon) = s.split_once(',').ok_or_else(|| format!("{s:?} is not LAT,LON"))?;
        let num = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}"));
        let (lat_deg, lon_deg) = (num(lat)?, num(lon)?);
        if !(-89.0..=89.0).contains(&lat_deg) || !(-180.0..=180.0).contains(&lon_deg) {
            return Err(format!("{s:?}: latitude must be in [-89, 89] and longitude in [-180, 180]"));
        }
        Ok(DemoPosition { lat_deg, lon_deg })
    }
}

/// Default `--max-upload-bytes`: 1 GiB, a float32 GeoTIFF of [`DEFAULT_MAX_CELLS`]
/// cells (480 MB) or a float64 one of 100 M (800 MB).
pub const DEFAULT_MAX_UPLOAD_BYTES: u64 = 1 << 30;
/// Default `--max-decode-bytes`: 3 GiB, one float64 GeoTIFF of 100 M cells
/// (its 800 MB body plus 16 bytes a cell), or two float32 ones of 60 M cells.
pub const DEFAULT_MAX_DECODE_BYTES: u64 = 3 << 30;

/// Default `--max-decode-ratio`: 100 decoded bytes per body byte. Real DEMs measure
/// 8 to 17 (the ridge fixtures 8.4 and 13.5; the 344 x 403 Jacksboro 3" DEM in
/// deflate 11 to 17 with or without a predictor); a tile half of one value (sea)
/// about 70. A 467 KB GeoTIFF declaring 120 M cells is over 4000.
pub const DEFAULT_MAX_DECODE_RATIO: u64 = 100;

/// Input limits; each is named in the 413/422 problem when it is hit.
#[derive(Debug, Clone, Args)]
pub struct Limits {
    /// Largest terrain upload, bytes.
    #[arg(long, env = "UAV_MAX_UPLOAD_BYTES", default_value_t = DEFAULT_MAX_UPLOAD_BYTES)]
    pub max_upload_bytes: u64,
    /// Largest terrain, cells (uploaded or synthetic).
    #[arg(long, env = "UAV_MAX_TERRAIN_CELLS", default_value_t = DEFAULT_MAX_CELLS)]
    pub max_terrain_cells: u64,
    /// Memory, bytes, that terrain uploads being decoded may hold at once (each
    /// reserves its body plus its decoded grid; beyond it uploads get 503).
    #[arg(long, env = "UAV_MAX_DECODE_BYTES", default_value_t = DEFAULT_MAX_DECODE_BYTES)]
    pub max_decode_bytes: u64,
    /// Largest decompression ratio of an upload: decoded bytes (16 a cell for a
    /// GeoTIFF, estimated from its header before anything is decompressed) per body
    /// byte; beyond it 422 `limit_exceeded`. 0 turns the check off.
    #[arg(long, env = "UAV_MAX_DECODE_RATIO", default_value_t = DEFAULT_MAX_DECODE_RATIO)]
    pub max_decode_ratio: u64,
    /// Largest JSON request body, bytes.
    #[arg(long, env = "UAV_MAX_JSON_BYTES", default_value_t = 1024 * 1024)]
    pub max_json_bytes: usize,
    /// Most UAVs in one mission.
    #[arg(long, env = "UAV_MAX_UAVS", default_value_t = 64)]
    pub max_uavs: usize,
    /// Largest `planner.population`.
    #[arg(long, env = "UAV_MAX_POPULATION", default_value_t = 1000)]
    pub max_population: usize,
    /// Largest `planner.iterations`.
    #[arg(long, env = "UAV_MAX_ITERATIONS", default_value_t = 5000)]
    pub max_iterations: usize,
    /// Largest `planner.waypoints`.
    #[arg(long, env = "UAV_MAX_WAYPOINTS", default_value_t = 100)]
    pub max_waypoints: usize,
    /// Largest `planner.runs`.
    #[arg(long, env = "UAV_MAX_RUNS", default_value_t = 200)]
    pub max_runs: usize,
}

/// How long a client may keep the server waiting, seconds.
#[derive(Debug, Clone, Args)]
pub struct Timeouts {
    /// Longest wait for a request's headers, from the connection's start or the
    /// previous response; then the connection is closed.
    #[arg(long, env = "UAV_HEADER_READ_TIMEOUT", default_value_t = 10.0)]
    pub header_read_timeout: f64,
    /// A connection on which no byte moves while none of its requests is being
    /// handled (a client that stopped reading, an idle HTTP/2 connection) is closed
    /// after this.
    #[arg(long, env = "UAV_IDLE_TIMEOUT", default_value_t = 60.0)]
    pub idle_timeout: f64,
    /// Longest wait for the next piece of a request body; then 408.
    #[arg(long, env = "UAV_BODY_TIMEOUT", default_value_t = 30.0)]
    pub body_timeout: f64,
    /// Least average rate of a request body, bytes per second, counted after its
    /// first `--body-timeout` seconds; a slower body is cut with 408 (0: off).
    #[arg(long, env = "UAV_MIN_BODY_RATE", default_value_t = 1024.0)]
    pub min_body_rate: f64,
}

impl Default for Timeouts {
    fn default() -> Self {
        Timeouts { header_read_timeout: 10.0, idle_timeout: 60.0, body_timeout: 30.0, min_body_rate: 1024.0 }
    }
}

impl Timeouts {
    /// `--header-read-timeout` as a duration (at least a millisecond).
    pub fn header_read(&self) -> Duration {
        secs(self.header_read_timeout.max(0.001))
    }

    /// `--idle-timeout` as a duration (at least a millisecond).
    pub fn idle(&self) -> Duration {
        secs(self.idle_timeout.max(0.001))
    }

    /// `--body-timeout` as a duration (at least a millisecond).
    pub fn body(&self) -> Duration {
        secs(self.body_timeout.max(0.001))
    }
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_upload_bytes: DEFAULT_MAX_UPLOAD_BYTES,
            max_terrain_cells: DEFAULT_MAX_CELLS,
            max_decode_bytes: DEFAULT_MAX_DECODE_BYTES,
            max_decode_ratio: DEFAULT_MAX_DECODE_RATIO,
            max_json_bytes: 1024 * 1024,
            max_uavs: 64,
            max_population: 1000,
            max_iterations: 5000,
            max_waypoints: 100,
            max_runs: 200,
        }
    }
}

impl ServeArgs {
    /// Defaults for a data directory (tests and embedding), listening on `listen`.
    pub fn new(listen: SocketAddr, data_dir: PathBuf) -> ServeArgs {
        ServeArgs {
            listen,
            data_dir,
            workers: None,
            max_queued: 1000,
            job_timeout: 600.0,
            export_timeout: 30.0,
            retention: 604_800.0,
            api_keys: Vec::new(),
            allowed_hosts: Vec::new(),
            allowed_origins: Vec::new(),
            json_logs: false,
            drain_budget: 10.0,
            database_url: None,
            replica_id: None,
            lease: 30.0,
            max_inflight: 1024,
            max_concurrent_uploads: 4,
            demo_position: DemoPosition::PX4_SITL_HOME,
            timeouts: Timeouts::default(),
            limits: Limits::default(),
            basemap: BasemapArgs::default(),
        }
    }

    /// The worker count, defaulting to the cores (at least 1).
    pub fn worker_count(&self) -> usize {
        self.workers.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1)
    }

    /// `--job-timeout` as a duration (clamped to something sane).
    pub fn job_timeout(&self) -> Duration {
        secs(self.job_timeout)
    }

    /// `--export-timeout` as a duration.
    pub fn export_timeout(&self) -> Duration {
        secs(self.export_timeout)
    }

    /// `--drain-budget` as a duration.
    pub fn drain_budget(&self) -> Duration {
        secs(self.drain_budget)
    }

    /// `--retention` as a duration.
    pub fn retention(&self) -> Duration {
        secs(self.retention)
    }

    /// `--replica-id`, or the host name (`replica` when it has none).
    pub fn replica_id(&self) -> String {
        self.replica_id.clone().filter(|s| !s.trim().is_empty()).unwrap_or_else(host_name)
    }

    /// `--lease` as a duration (at least one second).
    pub fn lease(&self) -> Duration {
        secs(self.lease.max(1.0))
    }
}

/// The host name (`gethostname(2)`), or `replica`.
fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most that many bytes.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    match std::str::from_utf8(&buf[..end]) {
        Ok(name) if rc == 0 && !name.is_empty() => name.to_string(),
        _ => "replica".to_string(),
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(if s.is_finite() { s.clamp(0.0, 1e9) } else { 1e9 })
}
