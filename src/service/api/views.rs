//! API views: built from stored types, never the other way.

use serde::Serialize;
use serde_json::value::RawValue;
use utoipa::ToSchema;

use crate::planning::Phase;
use crate::service::api::error::Problem;
use crate::service::store::{Job, JobKind, JobStatus, Millis, TerrainRecord};
use crate::terrain::crs::PlanningFrame;
use crate::terrain::{Georef, Point2};

/// RFC 3339 UTC with milliseconds, from epoch milliseconds.
pub fn rfc3339(ms: Millis) -> String {
    let secs = ms.div_euclid(1000);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil from days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{:03}Z", rem / 3600, rem % 3600 / 60, rem % 60, ms.rem_euclid(1000))
}

/// A planar point, metres.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct XyView {
    /// East.
    pub x: f64,
    /// North.
    pub y: f64,
}

/// The planar extent, metres.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct BoundsView {
    /// West edge.
    pub min_x: f64,
    /// South edge.
    pub min_y: f64,
    /// East edge.
    pub max_x: f64,
    /// North edge.
    pub max_y: f64,
}

/// A stored terrain.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct TerrainView {
    /// Id (`demo` for the demo terrain).
    pub id: String,
    /// Name.
    pub name: String,
    /// `esri_ascii`, `surfer_dsaa`, `surfer_dsbb`, `surfer_dsrb`, `geotiff` or `synthetic`.
    pub format: String,
    /// Columns.
    pub cols: u64,
    /// Rows.
    pub rows: u64,
    /// Cell size east and north, metres.
    pub cell_size_m: XyView,
    /// Lower-left corner.
    pub origin: XyView,
    /// Extent.
    pub bounds: BoundsView,
    /// Lowest height, metres.
    pub z_min: f64,
    /// Highest height, metres.
    pub z_max: f64,
    /// No-data cells.
    pub nodata_cells: u64,
    /// The horizontal CRS, named by the file or given as `?crs=` (e.g. `EPSG:32616`).
    pub crs: Option<String>,
    /// The heights' vertical CRS (e.g. `EPSG:6360`), when known.
    pub vertical_crs: Option<String>,
    /// The unit the file gave heights in (`metre`, `foot`, `us_survey_foot`); every
    /// height and cell size shown and planned is in metres. Null without a CRS.
    pub height_unit_in_file: Option<String>,
    /// How positions on Earth are computed, when the terrain has one (needed by the
    /// GeoJSON, KML and QGC exports); null otherwise.
    pub position: Option<PositionView>,
    /// A planar point with its WGS 84 position (the centre of a terrain with a CRS,
    /// or the point given at upload); null without a position.
    pub geodetic_anchor: Option<GeodeticAnchorView>,
    /// SHA-256 of the stored file (hex).
    pub sha256: String,
    /// Created, RFC 3339.
    pub created_at: String,
}

/// A planar point of the terrain tied to its WGS 84 position.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct GeodeticAnchorView {
    /// Planar x of the point, metres.
    pub x_m: f64,
    /// Planar y of the point, metres.
    pub y_m: f64,
    /// Its latitude, degrees north.
    pub lat_deg: f64,
    /// Its longitude, degrees east.
    pub lon_deg: f64,
    /// `crs` (the terrain's CRS: the centre of its extent), `upload` (`?lat=&lon=`),
    /// or `file` (a geographic GeoTIFF stored before CRSs were read).
    pub source: String,
}

impl GeodeticAnchorView {
    fn from_record(t: &TerrainRecord) -> Option<GeodeticAnchorView> {
        let a = t.geodetic_anchor?;
        Some(GeodeticAnchorView {
            x_m: a.x_m,
            y_m: a.y_m,
            lat_deg: a.lat_deg,
            lon_deg: a.lon_deg,
            source: t.anchor_source.clone().unwrap_or_else(|| "file".into()),
        })
    }
}

/// How a terrain's planar points convert to WGS 84 and back.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct PositionView {
    /// `exact` (the terrain's CRS, from the file or `?crs=`: one PROJ-equivalent
    /// transform) or `approximate` (placed by `?lat=&lon=`: the local frame is taken
    /// as true-scale and north-up about that point).
    pub accuracy: String,
    /// The planning frame, a proj4 definition in metres (x east, y north).
    pub planning_frame: String,
    /// What is still approximate, metres: 0 for an exact CRS; for a terrain placed
    /// by `?lat=&lon=`, the largest position error over its extent of the
    /// transverse Mercator about the anchor (distance from the anchor, planar
    /// against ellipsoidal), assuming its frame is true-scale and north-up.
    pub max_position_error_m: f64,
    /// The planning frame's largest scale error over the extent, parts per million
    /// (planned distances against distances on the ellipsoid; UTM is up to 400).
    pub frame_scale_error_ppm: f64,
}

impl PositionView {
    fn from_record(t: &TerrainRecord) -> Option<PositionView> {
        let georef = Georef { geodetic_anchor: t.geodetic_anchor, ..Georef::default() };
        let frame = match t.planning_frame.as_deref().map(PlanningFrame::parse) {
            Some(Ok(f)) => f,
            _ => georef.planning_frame()?,
        };
        let (lo, hi) = (Point2::new(t.origin_x, t.origin_y), Point2::new(t.max_x, t.max_y));
        let exact = t.anchor_source.as_deref() == Some("crs");
        let max_position_error_m = match (exact, t.geodetic_anchor) {
            (false, Some(a)) => frame.anchor_error_m(a.planar(), lo, hi).unwrap_or(f64::NAN),
            _ => 0.0,
        };
        Some(PositionView {
            accuracy: if exact { "exact" } else { "approximate" }.into(),
            planning_frame: frame.proj4().to_string(),
            max_position_error_m,
            frame_scale_error_ppm: frame.scale_error_ppm(lo, hi).unwrap_or(f64::NAN),
        })
    }
}

impl From<&TerrainRecord> for TerrainView {
    fn from(t: &TerrainRecord) -> TerrainView {
        TerrainView {
            id: t.id.clone(),
            name: t.name.clone(),
            format: t.format.clone(),
            cols: t.cols as u64,
            rows: t.rows as u64,
            cell_size_m: XyView { x: t.cell_dx, y: t.cell_dy },
            origin: XyView { x: t.origin_x, y: t.origin_y },
            bounds: BoundsView { min_x: t.origin_x, min_y: t.origin_y, max_x: t.max_x, max_y: t.max_y },
            z_min: t.z_min,
            z_max: t.z_max,
            nodata_cells: t.nodata_cells as u64,
            crs: t.crs.clone(),
            vertical_crs: t.vertical_crs.clone(),
            height_unit_in_file: t.height_unit.clone(),
            position: PositionView::from_record(t),
            geodetic_anchor: GeodeticAnchorView::from_record(t),
            sha256: t.sha256.clone(),
            created_at: rfc3339(t.created_at),
        }
    }
}

/// The terrain list.
#[derive(Debug, Serialize, ToSchema)]
pub struct TerrainList {
    /// Newest first.
    pub terrains: Vec<TerrainView>,
}

/// A job's progress.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct ProgressView {
    /// `surface`, `planning`, `refining`, `coordinating`; null before it starts.
    #[schema(value_type = Option<String>)]
    pub phase: Option<Phase>,
    /// Fraction done, in [0, 1].
    pub fraction: f64,
}

/// A job, in full.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobView {
    /// Id.
    pub id: String,
    /// Kind.
    pub kind: JobKind,
    /// Status.
    pub status: JobStatus,
    /// The terrain planned over.
    pub terrain_id: String,
    /// Progress.
    pub progress: ProgressView,
    /// Created, RFC 3339.
    pub created_at: String,
    /// Started (last attempt).
    pub started_at: Option<String>,
    /// Finished.
    pub finished_at: Option<String>,
    /// Times a worker took the job.
    pub attempts: u32,
    /// A cancel was asked for.
    pub cancel_requested: bool,
    /// The problem, when failed.
    pub error: Option<Problem>,
    /// The mission as submitted.
    #[schema(value_type = Option<Object>)]
    pub mission: Option<Box<RawValue>>,
    /// The plan result (tracks, coordination, surface, seed), when succeeded.
    #[schema(value_type = Option<super::result_schemas::PlanResultDoc>)]
    pub result: Option<Box<RawValue>>,
}

impl From<&Job> for JobView {
    fn from(j: &Job) -> JobView {
        let mut v = JobView::from_without_result(j);
        v.result = j.result.as_deref().and_then(|r| RawValue::from_string(r.to_string()).ok());
        v
    }
}

impl JobView {
    fn from_without_result(j: &Job) -> JobView {
        JobView {
            id: j.id.clone(),
            kind: j.kind,
            status: j.status,
            terrain_id: j.terrain_id.clone(),
            progress: ProgressView { phase: j.progress_phase, fraction: j.progress_fraction },
            created_at: rfc3339(j.created_at),
            started_at: j.started_at.map(rfc3339),
            finished_at: j.finished_at.map(rfc3339),
            attempts: j.attempts,
            cancel_requested: j.cancel_requested,
            error: j.error.as_deref().and_then(|e| serde_json::from_str(e).ok()),
            mission: RawValue::from_string(j.payload.clone()).ok(),
            result: None,
        }
    }
}

/// The JSON of a [`JobView`], splicing the stored result text in as is (no
/// re-parse of a result that may be large; `result` is the view's last field).
///
/// # Errors
/// When serialisation fails.
pub fn job_json(job: &Job) -> Result<String, serde_json::Error> {
    let mut view = JobView::from_without_result(job);
    view.result = None;
    let mut text = serde_json::to_string(&view)?;
    if let Some(result) = &job.result {
        let tail = "\"result\":null}";
        if text.ends_with(tail) {
            text.truncate(text.len() - "null}".len());
            text.push_str(result);
            text.push('}');
        }
    }
    Ok(text)
}

/// The small receipt of an accepted mission.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobReceipt {
    /// Id.
    pub id: String,
    /// Kind.
    pub kind: JobKind,
    /// Status (`queued` for a new job).
    pub status: JobStatus,
    /// The terrain.
    pub terrain_id: String,
    /// Created, RFC 3339.
    pub created_at: String,
    /// Where to poll.
    pub location: String,
}

impl From<&Job> for JobReceipt {
    fn from(j: &Job) -> JobReceipt {
        JobReceipt {
            id: j.id.clone(),
            kind: j.kind,
            status: j.status,
            terrain_id: j.terrain_id.clone(),
            created_at: rfc3339(j.created_at),
            location: format!("/v1/jobs/{}", j.id),
        }
    }
}

/// A job in a list (no result).
#[derive(Debug, Serialize, ToSchema)]
pub struct JobSummary {
    /// Id.
    pub id: String,
    /// Kind.
    pub kind: JobKind,
    /// Status.
    pub status: JobStatus,
    /// Terrain.
    pub terrain_id: String,
    /// Progress.
    pub progress: ProgressView,
    /// Created.
    pub created_at: String,
    /// Finished.
    pub finished_at: Option<String>,
}

impl From<&Job> for JobSummary {
    fn from(j: &Job) -> JobSummary {
        JobSummary {
            id: j.id.clone(),
            kind: j.kind,
            status: j.status,
            terrain_id: j.terrain_id.clone(),
            progress: ProgressView { phase: j.progress_phase, fraction: j.progress_fraction },
            created_at: rfc3339(j.created_at),
            finished_at: j.finished_at.map(rfc3339),
        }
    }
}

/// A page of jobs, newest first.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobList {
    /// The jobs.
    pub jobs: Vec<JobSummary>,
    /// Pass as `cursor` for the next page; null on the last.
    pub next_cursor: Option<String>,
}

/// `/livez` and `/readyz`.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok`, `draining` or `store_unavailable`.
    pub status: String,
}
