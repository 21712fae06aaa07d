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
    /// When the UAV is here, seconds from the mission's time zero (launch time,
    /// flight at its speed and any holding before this point included).
    t_s: f64,
    /// Ground speed, m/s, on the leg from this point to the next (the last point:
    /// the leg into it) at the track's airspeed in the mission's wind; absent in
    /// calm air (where it is the track's `speed_mps`).
    #[schema(nullable = false)]
    groundspeed_mps: Option<f64>,
}

/// A point an autopilot flies to: an end of the track or a turn.
#[derive(ToSchema)]
#[schema(as = RoutePoint)]
pub struct RoutePointDoc {
    /// East, metres.
    x: f64,
    /// North, metres.
    y: f64,
    /// Altitude, metres (flying straight between route points is never below the flown track).
    z: f64,
    /// Latitude, WGS 84 degrees north; absent when the terrain has no position.
    #[schema(nullable = false)]
    lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[schema(nullable = false)]
    lon: Option<f64>,
    /// Radius of the turn flown at this corner, metres; absent at the ends.
    #[schema(nullable = false)]
    turn_radius_m: Option<f64>,
    /// Index of the flown track point it is timed at.
    at_point: u64,
    /// When the UAV passes, seconds from the mission's time zero.
    t_s: f64,
}

/// A holding pattern before the target.
#[derive(ToSchema)]
#[schema(as = HoldingPattern)]
pub struct HoldingPatternDoc {
    /// Centre of the orbit.
    center: WaypointDoc,
    /// Altitude of the orbit, metres.
    z: f64,
    /// Orbit radius, metres (at least the turn radius).
    radius_m: f64,
    /// Index of the track point where the UAV leaves the track to hold.
    at_point: u64,
    /// When the holding starts, seconds from the mission's time zero.
    start_t_s: f64,
    /// How long the UAV holds, seconds: `laps` whole laps at `speed_mps`.
    hold_s: f64,
    /// Whole laps of the orbit.
    laps: u32,
    /// The speed the orbit is flown at, m/s, within the UAV's speed range (its turn
    /// radius at most `radius_m`).
    speed_mps: f64,
    /// Seconds per lap in wind (`hold_s = laps * lap_s`); absent in calm air, where
    /// a lap is `2 pi radius_m / speed_mps`.
    #[schema(nullable = false)]
    lap_s: Option<f64>,
}

/// Time inside one threat's range.
#[derive(ToSchema)]
#[schema(as = ThreatExposure)]
pub struct ThreatExposureDoc {
    /// The threat's id.
    threat_id: String,
    /// Seconds inside its range.
    exposure_s: f64,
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
    /// The flown 3D track: straight legs and turn arcs (radius at least
    /// `turn_radius_m`), sampled at most one cell apart, exact start to exact target.
    points: Vec<TrackPointDoc>,
    /// The points an autopilot flies: the ends and one per turn.
    route: Vec<RoutePointDoc>,
    /// The ABC waypoints (hybrid only; empty otherwise).
    waypoints: Vec<WaypointDoc>,
    /// 3D length along the points, metres.
    length_m: f64,
    /// Cost of the flown track: `fuel`, `height`, `threat`, `total`.
    #[schema(value_type = Object)]
    cost: serde_json::Value,
    /// Cost of the planner's grid track before smoothing (the method's output).
    #[schema(value_type = Object)]
    grid_cost: serde_json::Value,
    /// 3D length of the grid track, metres.
    grid_length_m: f64,
    /// The minimum turn radius the track was made for, metres.
    turn_radius_m: f64,
    /// The speed flown, m/s (coordinated, or the maximum when infeasible).
    speed_mps: f64,
    /// Take-off time, seconds from the mission's time zero.
    launch_time_s: f64,
    /// The holding pattern, when the UAV holds.
    #[schema(nullable = false)]
    holding: Option<HoldingPatternDoc>,
    /// Seconds inside each threat's range, in threat order.
    threat_exposure_s: Vec<ThreatExposureDoc>,
    /// `rtl`, `land` or `loiter`.
    end: String,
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
    /// What the coarse-to-fine search did (only when `hybrid` planned coarse to fine).
    #[schema(required = false, nullable = false)]
    coarse_to_fine: Option<CoarseToFineDoc>,
    /// How the flown track was made: `method` (`lattice` or `fillet`), each
    /// candidate's `J` and whether its report holds, what the lattice search did
    /// (docs/model.md, flyable tracks).
    #[schema(required = false, nullable = false)]
    flyable: Option<FlyableDoc>,
    /// Wall-clock time per stage, milliseconds (only when asked for).
    #[schema(required = false)]
    timings_ms: BTreeMap<String, f64>,
}

/// How a `hybrid` track was planned coarse to fine (docs/large-terrains.md).
#[derive(ToSchema)]
#[schema(as = CoarseToFine)]
pub struct CoarseToFineDoc {
    /// Coarse cells are `factor` x `factor` terrain cells.
    factor: u64,
    /// Terrain cells of the last corridor searched (all of them when the search
    /// took the whole terrain).
    corridor_cells: u64,
    /// The widest margin of the last corridor, terrain cells: around the coarse
    /// track before any widening, around the places the track touched the
    /// corridor's edge after; absent when the search took the whole terrain.
    #[schema(required = false, nullable = false)]
    margin_cells: Option<u64>,
    /// Times the corridor was widened because the track came within a cell of
    /// its edge.
    widenings: u64,
}

/// How the flown track was made (docs/spec.md §8).
#[derive(ToSchema)]
#[schema(as = Flyable)]
pub struct FlyableDoc {
    /// `lattice` (the curvature-aware search) or `fillet` (the grid track shortcut
    /// and filleted): the lower `J` of the candidates whose reports hold.
    #[schema(pattern = "^(lattice|fillet)$")]
    method: String,
    /// The fillet candidate: `cost` (its `J`) and `ok` (its constraint report holds).
    fillet: FlownCandidateDoc,
    /// The lattice candidate, when the search found and joined one.
    #[schema(nullable = false, required = false)]
    lattice: Option<FlownCandidateDoc>,
    /// What the lattice search did.
    lattice_search: LatticeRunDoc,
}

/// One candidate flown track.
#[derive(ToSchema)]
#[schema(as = FlownCandidate)]
pub struct FlownCandidateDoc {
    /// Its `J`.
    cost: f64,
    /// Whether its constraint report holds.
    ok: bool,
}

/// What the lattice search did for one track.
#[derive(ToSchema)]
#[schema(as = LatticeRun)]
pub struct LatticeRunDoc {
    /// `found`, `no_track`, `over_budget` (the corridor is over the search's cell
    /// budget on every grid it may use, or its searches expanded 1,048,576 states
    /// before a track), `no_primitives` or `ends_not_joined`.
    outcome: String,
    /// `corridor` or `whole_grid`; null when it did not run.
    scope: Option<String>,
    /// The corridor's margin around the grid track, lattice cells; null for the whole grid.
    margin_cells: Option<u64>,
    /// Times the corridor was doubled.
    widenings: u64,
    /// States expanded by its searches, all of them.
    expanded: u64,
    /// Terrain cells a side of a lattice cell: 1 when the lattice ran on the
    /// terrain's grid, `k` when on its minimum threat surface max-pooled over `k x k`
    /// blocks (a turn radius of 64 or more cells).
    #[schema(minimum = 1)]
    coarsening: u64,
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
    /// The window of the terrain the tracks were planned on, when the mission was
    /// cropped (`planner.crop_to_mission`); the figures above are the window's.
    #[schema(required = false)]
    window: Option<PlannedWindowDoc>,
}

/// The window of the terrain a cropped mission was planned on.
#[derive(ToSchema)]
#[schema(as = PlannedWindow)]
pub struct PlannedWindowDoc {
    /// First column of the terrain in the window.
    col: u64,
    /// First row (row 0 south).
    row: u64,
    /// Columns.
    cols: u64,
    /// Rows.
    rows: u64,
    /// Windows planned on: more than 1 when the first did not hold every path
    /// cheaper than the tracks found and was grown.
    #[schema(minimum = 1)]
    attempts: u64,
}

/// The result of a succeeded mission job.
#[derive(ToSchema)]
#[schema(as = PlanResult)]
pub struct PlanResultDoc {
    /// One track per UAV, in mission order.
    tracks: Vec<TrackDoc>,
    /// Arrival coordination: `state`, `arrivals`, `interval_s`, `conflicts`,
    /// `closest_approach {horizontal_m, vertical_m, uav_ids, t_s}` and `resolution`
    /// (the separation steps taken).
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
