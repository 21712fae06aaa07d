//! What a plan returns (the result JSON of the API).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::terrain::grid::{Grid, Point2};

use super::mission::Algorithm;
use crate::planning::model::report::{ConstraintReport, RunStats, TrackCost};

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
    /// When the UAV is here, seconds from the mission's time zero: its launch time,
    /// plus the flight along the track at its speed, plus any holding before this
    /// point.
    pub t_s: f64,
    /// Ground speed, m/s, on the leg from this point to the next (the last point:
    /// on the leg into it), at the track's airspeed `speed_mps` in the mission's
    /// wind; absent in calm air, where it is `speed_mps` (docs/model.md, "Wind").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub groundspeed_mps: Option<f64>,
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

/// A point an autopilot flies to: the ends of the track and its turn points, with
/// the radius of the turn flown there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoutePoint {
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Altitude, metres, on the DEM's vertical datum: flying straight (in 3D)
    /// between consecutive route points is never below the flown track.
    pub z: f64,
    /// Latitude, WGS 84 degrees north; absent when the terrain has no position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lat: Option<f64>,
    /// Longitude, WGS 84 degrees east; absent with `lat`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lon: Option<f64>,
    /// The radius of the turn (arc) that replaces this corner, metres; `None` at
    /// the ends and where the track does not turn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_radius_m: Option<f64>,
    /// Index of the flown track point this route point is timed at (the middle of
    /// its arc for a turn).
    pub at_point: usize,
    /// When the UAV passes here (at the point `at_point`), seconds from the
    /// mission's time zero.
    pub t_s: f64,
}

/// A holding pattern: orbits flown before the target so the fleet's arrivals meet.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldingPattern {
    /// Centre of the orbit.
    pub center: Waypoint,
    /// Altitude of the orbit, metres (the track's altitude where it leaves it).
    pub z: f64,
    /// Orbit radius, metres (at least the UAV's turn radius).
    pub radius_m: f64,
    /// Index of the track point where the UAV leaves the track to hold and
    /// rejoins it.
    pub at_point: usize,
    /// When the holding starts, seconds from the mission's time zero.
    pub start_t_s: f64,
    /// How long the UAV holds, seconds: `laps` whole laps at `speed_mps`, so
    /// `laps * 2 pi radius_m / speed_mps` in calm air (`laps * lap_s` in wind).
    pub hold_s: f64,
    /// Whole laps of the orbit (0 in results from before the field).
    #[serde(default)]
    pub laps: u32,
    /// The speed the orbit is flown at, m/s, within the UAV's speed range (its
    /// turn radius at most `radius_m`); 0 in results from before the field, which
    /// flew it at the track's `speed_mps`.
    #[serde(default)]
    pub speed_mps: f64,
    /// Seconds per lap in wind, where the ground speed changes round the orbit
    /// (docs/model.md, "Wind"), so `hold_s = laps * lap_s`; absent in calm air,
    /// where a lap is `2 pi radius_m / speed_mps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lap_s: Option<f64>,
}

impl HoldingPattern {
    /// The speed the orbit is flown at: its own, else (older results) `track_speed_mps`.
    pub fn lap_speed(&self, track_speed_mps: f64) -> f64 {
        if self.speed_mps > 0.0 { self.speed_mps } else { track_speed_mps }
    }
}

/// Time a track spends inside one threat's range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThreatExposure {
    /// The threat's id.
    pub threat_id: String,
    /// Seconds inside its range (horizontal distance below `radius_m`).
    pub exposure_s: f64,
}

/// One UAV's planned track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Which UAV.
    pub uav_id: String,
    /// Which planner made it.
    pub algorithm: Algorithm,
    /// The flown 3D track: the planner's grid track shortcut and smoothed into
    /// straight legs and turn arcs (radius at least `turn_radius_m`), sampled at
    /// most one cell apart, from the exact start to the exact target.
    pub points: Vec<TrackPoint>,
    /// The points an autopilot flies: the ends and one per turn.
    pub route: Vec<RoutePoint>,
    /// The ABC waypoints (hybrid only; empty otherwise).
    pub waypoints: Vec<Waypoint>,
    /// 3D length along the points, metres (the arrival coordination uses it).
    pub length_m: f64,
    /// docs/spec.md §4 cost of the flown track.
    pub cost: TrackCost,
    /// docs/spec.md §4 cost of the planner's grid track (the method's output before
    /// smoothing), so quality against the grid optimum stays visible.
    pub grid_cost: TrackCost,
    /// 3D length of the planner's grid track, metres.
    pub grid_length_m: f64,
    /// The minimum turn radius the track was made for, metres: `v^2 / (g tan(bank))`
    /// at the UAV's largest ground speed (its maximum airspeed plus the strongest
    /// wind; in calm air its maximum speed), at least `min_turn_radius_m`.
    pub turn_radius_m: f64,
    /// The airspeed the UAV flies, m/s: its coordinated airspeed, or its maximum
    /// when the coordination is infeasible (in calm air also its ground speed; in
    /// wind, each point's `groundspeed_mps`).
    pub speed_mps: f64,
    /// Take-off time, seconds from the mission's time zero.
    pub launch_time_s: f64,
    /// The holding pattern, when the UAV holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub holding: Option<HoldingPattern>,
    /// Time inside each threat's range, in threat order.
    pub threat_exposure_s: Vec<ThreatExposure>,
    /// What the UAV does at the target.
    pub end: super::mission::EndAction,
    /// docs/spec.md §6 report.
    pub constraints: ConstraintReport,
    /// Best-so-far straight-track `J` per ABC iteration of the kept run (hybrid only).
    pub convergence: Vec<f64>,
    /// Spread of the ABC objective over runs (hybrid only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stats: Option<RunStats>,
    /// Grid nodes the searches expanded.
    pub expanded_nodes: usize,
    /// What the coarse-to-fine search did, when the hybrid planned coarse to fine
    /// (docs/large-terrains.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coarse_to_fine: Option<crate::planning::model::report::CoarseToFine>,
    /// How the flown track was made (lattice or fillet) and both candidates' `J`
    /// (docs/spec.md §8); `None` only in results stored before it was reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flyable: Option<crate::planning::model::report::FlyableReport>,
    /// Wall-clock time per stage, milliseconds (only when asked for: it is the one
    /// part of a result that differs between identical runs).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub timings_ms: BTreeMap<String, f64>,
}

/// A track point at `p` with altitude `z`: its position on Earth through the
/// terrain's [`Georef::lat_lon_of`](crate::terrain::grid::Georef::lat_lon_of) and its height
/// above the raw DEM `terrain` (bilinear). Its time is set by the fleet stage.
pub fn track_point(terrain: &Grid, p: Point2, z: f64) -> TrackPoint {
    let position = terrain.georef.lat_lon_of(p);
    let ground = terrain.sample(p).unwrap_or(z);
    TrackPoint {
        x: p.x,
        y: p.y,
        z,
        lat: position.map(|l| l.0),
        lon: position.map(|l| l.1),
        agl_m: z - ground,
        t_s: 0.0,
        groundspeed_mps: None,
    }
}

/// A planar point with its position on Earth (when the terrain has one).
pub fn waypoint(terrain: &Grid, p: Point2) -> Waypoint {
    let position = terrain.georef.lat_lon_of(p);
    Waypoint { x: p.x, y: p.y, lat: position.map(|l| l.0), lon: position.map(|l| l.1) }
}

/// The straight 3D distance between two track points, metres.
pub fn distance_3d(a: &TrackPoint, b: &TrackPoint) -> f64 {
    ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
}

/// 3D length along track points, metres.
pub fn length_3d(points: &[TrackPoint]) -> f64 {
    points.windows(2).map(|w| distance_3d(&w[0], &w[1])).sum()
}
