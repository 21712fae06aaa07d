//! What a plan returns (the result JSON of the API).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::constraints::ConstraintReport;
use super::coordination::Coordination;
use super::hybrid::RunStats;
use super::mission::Algorithm;
use super::space::TrackCost;

/// A 3D track point: on the minimum threat surface, with its position on Earth
/// (when the terrain has one) and its height above the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackPoint {
    /// East, metres (the terrain's planar frame).
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Altitude, metres: the surface `S(x, y)`, on the DEM's vertical datum (mean
    /// sea level for the usual DEMs: SRTM, Copernicus, national grids).
    pub z: f64,
    /// Latitude, WGS 84 degrees north ([`Georef::lat_lon_of`](crate::terrain::grid::Georef::lat_lon_of)
    /// of `(x, y)`); absent when the terrain has no position on Earth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// Height above the ground, metres: `z` minus the raw DEM's bilinear height
    /// under the point (the ground a pilot sees, not the fused terrain with the
    /// threat mountains). `0` where the DEM has no value around the point (never
    /// on a passable cell).
    pub agl_m: f64,
}

impl TrackPoint {
    /// The planar point.
    pub fn planar(&self) -> crate::terrain::grid::Point2 {
        crate::terrain::grid::Point2::new(self.x, self.y)
    }
}

/// An ABC waypoint of a hybrid track: planar, with its position on Earth when the
/// terrain has one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Latitude, WGS 84 degrees north; absent when the terrain has no position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
}

/// One UAV's planned track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Which UAV.
    pub uav_id: String,
    /// Which planner made it.
    pub algorithm: Algorithm,
    /// The 3D polyline: exact start, grid cell centres, exact target.
    pub points: Vec<TrackPoint>,
    /// The ABC waypoints (hybrid only; empty otherwise).
    pub waypoints: Vec<Waypoint>,
    /// 3D length along the points, metres (the arrival coordination uses it).
    pub length_m: f64,
    /// SPEC 4 cost of the final polyline.
    pub cost: TrackCost,
    /// SPEC 6 report.
    pub constraints: ConstraintReport,
    /// Best-so-far straight-track `J` per ABC iteration of the kept run (hybrid only).
    pub convergence: Vec<f64>,
    /// Spread of the ABC objective over runs (hybrid only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stats: Option<RunStats>,
    /// Grid nodes the searches expanded.
    pub expanded_nodes: usize,
    /// Wall-clock time per stage, milliseconds (only when asked for: it is the one
    /// part of a result that differs between identical runs).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub timings_ms: BTreeMap<String, f64>,
}

/// Facts about the surface the tracks were planned on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceSummary {
    /// Lowest surface height, metres.
    pub min_m: f64,
    /// Highest surface height, metres.
    pub max_m: f64,
    /// Cells no track may cross (no-data, no-fly, above the altitude limit).
    pub impassable_cells: usize,
    /// `tan(max_climb)` used for the slope limit.
    pub slope_limit: f64,
}

/// The whole answer to a mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanResult {
    /// One track per UAV, in mission order.
    pub tracks: Vec<Track>,
    /// Arrival coordination over the tracks' lengths.
    pub coordination: Coordination,
    /// The surface.
    pub surface: SurfaceSummary,
    /// The seed every stochastic step drew from.
    pub seed: u64,
    /// Wall-clock time per stage of the whole plan, milliseconds (when asked for).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub timings_ms: BTreeMap<String, f64>,
}
