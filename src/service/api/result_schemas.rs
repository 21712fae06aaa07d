//! OpenAPI schemas of the core's result types (the core has no utoipa): what a
//! succeeded job's `result` holds. These types only document; the test
//! `result_schemas_match_the_core` checks them against a real result. The parts a
//! client reads to fly (tracks, their points and waypoints) are spelt out; the
//! reports beside them (cost, constraints, coordination, run statistics) are
//! described as objects.
#![allow(dead_code)]

use std::collections::BTreeMap;

use utoipa::ToSchema;

/// A 3D track point.
#[derive(ToSchema)]
#[schema(as = TrackPoint)]
pub struct TrackPointDoc {
    /// East, metres (the terrain's planar frame).
    x: f64,
    /// North, metres.
    y: f64,
    /// Altitude, metres, on the DEM's vertical datum (above mean sea level for the
    /// usual DEMs).
    z: f64,
    /// Latitude, WGS 84 degrees north; absent when the terrain has no position on
    /// Earth (the same conversion as every export's).
    #[schema(nullable = false)]
    lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[schema(nullable = false)]
    lon: Option<f64>,
    /// Height above the ground, metres: `z` minus the raw DEM's bilinear height
    /// under the point (not the fused terrain with the threat mountains).
    agl_m: f64,
}

/// An ABC waypoint (hybrid tracks).
#[derive(ToSchema)]
#[schema(as = Waypoint)]
pub struct WaypointDoc {
    /// East, metres.
    x: f64,
    /// North, metres.
    y: f64,
    /// Latitude, WGS 84 degrees north; absent when the terrain has no position.
    #[schema(nullable = false)]
    lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[schema(nullable = false)]
    lon: Option<f64>,
}

/// One UAV's planned track.
#[derive(ToSchema)]
#[schema(as = Track)]
pub struct TrackDoc {
    /// Which UAV.
    uav_id: String,
    /// `astar`, `hybrid` or `optimal`.
    algorithm: String,
    /// The 3D polyline: exact start, grid cell centres, exact target.
    points: Vec<TrackPointDoc>,
    /// The ABC waypoints (hybrid only; empty otherwise).
    waypoints: Vec<WaypointDoc>,
    /// 3D length along the points, metres.
    length_m: f64,
    /// Cost of the track: `fuel`, `height`, `threat`, `total`.
    #[schema(value_type = Object)]
    cost: serde_json::Value,
    /// The constraint report: `ok` and the `checks`.
    #[schema(value_type = Object)]
    constraints: serde_json::Value,
    /// Best-so-far straight-track `J` per ABC iteration (hybrid only).
    convergence: Vec<f64>,
    /// Spread of the ABC objective over runs (hybrid only).
    #[schema(value_type = Option<Object>, nullable = false)]
    stats: Option<serde_json::Value>,
    /// Grid nodes the searches expanded.
    expanded_nodes: u64,
    /// Wall-clock time per stage, milliseconds (only when asked for).
    #[schema(required = false)]
    timings_ms: BTreeMap<String, f64>,
}

/// Facts about the surface the tracks were planned on.
#[derive(ToSchema)]
#[schema(as = SurfaceSummary)]
pub struct SurfaceSummaryDoc {
    /// Lowest surface height, metres.
    min_m: f64,
    /// Highest surface height, metres.
    max_m: f64,
    /// Cells no track may cross.
    impassable_cells: u64,
    /// `tan(max_climb)` used for the slope limit.
    slope_limit: f64,
}

/// The result of a succeeded mission job.
#[derive(ToSchema)]
#[schema(as = PlanResult)]
pub struct PlanResultDoc {
    /// One track per UAV, in mission order.
    tracks: Vec<TrackDoc>,
    /// Arrival coordination: `state`, `arrivals`, `interval_s`, `conflicts`.
    #[schema(value_type = Object)]
    coordination: serde_json::Value,
    /// The surface.
    surface: SurfaceSummaryDoc,
    /// The seed every stochastic step drew from.
    seed: u64,
    /// Wall-clock time per stage, milliseconds (only when asked for).
    #[schema(required = false)]
    timings_ms: BTreeMap<String, f64>,
}
