//! OpenAPI schemas of the request bodies the core reads: a mission (with its
//! envelope) and a coordination request (the core has no utoipa). These types only
//! document: the parser deserialises the core's own types, checks a body's JSON
//! shape against these schemas ([`super::shape`]), and the test
//! `request_schemas_match_the_core` checks that every documented field exists.
#![allow(dead_code)]

pub mod airspace;
pub mod planner;

use std::sync::OnceLock;

use serde_json::Value;
use utoipa::ToSchema;

use super::shape::{Schema, components_of};
use crate::planning::Mission;
use crate::planning::coordination::CoordinationRequest;
use airspace::{NoFlyZonesDoc, WindDoc};
use planner::{ConstraintsDoc, CostDoc, PlannerDoc};

/// The schemas of a mission request ([`MissionDoc`] and every schema it refers to).
pub fn mission_components() -> &'static Value {
    static COMPONENTS: OnceLock<Value> = OnceLock::new();
    COMPONENTS.get_or_init(components_of::<MissionDoc>)
}

impl Schema for Mission {
    const NAME: &'static str = "Mission";

    fn components() -> &'static Value {
        mission_components()
    }
}

impl Schema for CoordinationRequest {
    const NAME: &'static str = "CoordinationRequest";

    fn components() -> &'static Value {
        static COMPONENTS: OnceLock<Value> = OnceLock::new();
        COMPONENTS.get_or_init(components_of::<CoordinationRequestDoc>)
    }
}

/// A planar position in the terrain's frame, metres.
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = Xy)]
pub struct XyDoc {
    /// East, in [-1e8, 1e8].
    #[schema(minimum = -100000000.0, maximum = 100000000.0)]
    x: f64,
    /// North, in [-1e8, 1e8].
    #[schema(minimum = -100000000.0, maximum = 100000000.0)]
    y: f64,
}

/// A WGS 84 position, degrees (only on a terrain with a position on Earth; else
/// `422 no_geodetic_origin`).
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = LatLon)]
pub struct LatLonDoc {
    /// Latitude, degrees north, in [-90, 90].
    #[schema(minimum = -90.0, maximum = 90.0)]
    lat: f64,
    /// Longitude, degrees east, in [-180, 180].
    #[schema(minimum = -180.0, maximum = 180.0)]
    lon: f64,
}

/// A mission point: planar metres `{x, y}` or WGS 84 degrees `{lat, lon}`, exactly
/// one of the two shapes (mixed or partial keys: 422 naming the point). Lat/lon is
/// converted to the terrain's frame when the mission is submitted.
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = Point)]
#[serde(untagged)]
pub enum PointDoc {
    /// Planar metres.
    Planar(XyDoc),
    /// WGS 84 degrees.
    Geodetic(LatLonDoc),
}

/// A radius or spread pair, metres, each in [1, 1e6].
#[derive(ToSchema)]
#[schema(as = Spread)]
pub struct SpreadDoc {
    /// Along x.
    #[schema(minimum = 1.0, maximum = 1000000.0)]
    x: f64,
    /// Along y.
    #[schema(minimum = 1.0, maximum = 1000000.0)]
    y: f64,
}

/// An airspeed range, m/s: both ends in [0.1, 1000], `min <= max`.
#[derive(ToSchema)]
#[schema(as = SpeedRange)]
pub struct SpeedRangeDoc {
    /// Lower end (inclusive).
    #[schema(minimum = 0.1, maximum = 1000.0)]
    min: f64,
    /// Upper end (inclusive).
    #[schema(minimum = 0.1, maximum = 1000.0)]
    max: f64,
}

/// A range of the sequential arrival interval, seconds: both ends in [0, 86400],
/// `min <= max`.
#[derive(ToSchema)]
#[schema(as = IntervalRange)]
pub struct IntervalRangeDoc {
    /// Lower end (inclusive).
    #[schema(minimum = 0.0, maximum = 86400.0)]
    min: f64,
    /// Upper end (inclusive).
    #[schema(minimum = 0.0, maximum = 86400.0)]
    max: f64,
}

/// One UAV.
#[derive(ToSchema)]
#[schema(as = Uav)]
pub struct UavDoc {
    /// Unique; 1 to 64 of `A-Z a-z 0-9 . _ -`, no leading dot (a path segment of its exports).
    #[schema(pattern = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$")]
    id: String,
    /// Take-off point (on the terrain).
    start: PointDoc,
    /// Airspeed range, m/s; default `[100, 150]`.
    #[schema(required = false)]
    speed_mps: SpeedRangeDoc,
    /// Take-off time, seconds after the mission's time zero, [0, 86400]; default 0.
    #[schema(required = false, minimum = 0.0, maximum = 86400.0)]
    launch_time_s: f64,
    /// What the UAV does at the target: `rtl` (default), `land` or `loiter`.
    #[schema(required = false)]
    end: EndActionDoc,
    /// Heading it leaves the start on (a launcher or runway), degrees clockwise from
    /// the terrain's grid north, [0, 360]; free when omitted. Flown to the nearest
    /// of the curvature-aware search's 16 headings (docs/model.md, flyable tracks).
    #[schema(required = false, minimum = 0.0, maximum = 360.0)]
    start_heading_deg: f64,
}

/// What a UAV does at the target.
#[derive(ToSchema)]
#[schema(as = EndAction)]
#[allow(dead_code)]
pub enum EndActionDoc {
    /// Return to launch.
    #[schema(rename = "rtl")]
    Rtl,
    /// Land at the target.
    #[schema(rename = "land")]
    Land,
    /// Loiter over the target.
    #[schema(rename = "loiter")]
    Loiter,
}

/// Whether UAVs may hold before the target.
#[derive(ToSchema)]
#[schema(as = Holding)]
#[allow(dead_code)]
pub enum HoldingDoc {
    /// Add holding patterns when the arrival windows do not meet.
    #[schema(rename = "allow")]
    Allow,
    /// Never hold (the paper's three states).
    #[schema(rename = "none")]
    None,
}

/// Minimum separation between two UAVs.
#[derive(ToSchema)]
#[schema(as = Separation)]
pub struct SeparationDoc {
    /// Metres, [0, 1e5]; default 300.
    #[schema(required = false, minimum = 0.0, maximum = 100000.0)]
    horizontal_m: f64,
    /// Metres, [0, 1e5]; default 100.
    #[schema(required = false, minimum = 0.0, maximum = 100000.0)]
    vertical_m: f64,
}

/// A threat mountain's peak.
#[derive(ToSchema)]
#[schema(as = Peak)]
pub struct PeakDoc {
    /// Peak height, metres, in [-1e5, 1e5].
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    height_m: f64,
    /// Spreads, metres.
    spread_m: SpreadDoc,
}

/// A threat (circular range, inverse-fourth-power cost), optionally a mountain.
#[derive(ToSchema)]
#[schema(as = Threat)]
pub struct ThreatDoc {
    /// Unique name (same pattern as a UAV's); default `T1`, `T2`, ... by position.
    #[schema(pattern = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$")]
    id: Option<String>,
    /// Centre.
    center: PointDoc,
    /// Radius, metres, in [1, 1e6]; required without a peak (422 otherwise).
    #[schema(minimum = 1.0, maximum = 1000000.0)]
    radius_m: Option<f64>,
    /// Weight, in [0, 1e6]; default 1.
    #[schema(required = false, minimum = 0.0, maximum = 1000000.0)]
    weight: f64,
    /// Makes it a threat mountain.
    peak: Option<PeakDoc>,
}

/// Arrival coordination settings.
#[derive(ToSchema)]
#[schema(as = MissionCoordination)]
pub struct MissionCoordinationDoc {
    /// Range of the sequential interval, seconds; default
    /// `[separation.horizontal_m / slowest speed_mps.min, max(600, that)]`.
    #[schema(required = false)]
    interval_s: IntervalRangeDoc,
    /// Minimum separation between UAVs; default 300 m horizontally, 100 m vertically.
    #[schema(required = false)]
    separation: SeparationDoc,
    /// `allow` (default) or `none`.
    #[schema(required = false)]
    holding: HoldingDoc,
}

/// A mission request: the core's mission plus the envelope's `terrain_id` and
/// `time_budget_s`. Unknown fields are refused (422 naming the field).
#[derive(ToSchema)]
#[schema(as = Mission)]
pub struct MissionDoc {
    /// The terrain to plan over; default `demo`.
    terrain_id: Option<String>,
    /// Wall-clock budget, seconds, in [0.1, 86400], capped by `--job-timeout`.
    #[schema(minimum = 0.1, maximum = 86400.0)]
    time_budget_s: Option<f64>,
    /// The common target.
    target: PointDoc,
    /// Heading every UAV arrives on at the target, degrees clockwise from the
    /// terrain's grid north, [0, 360]; free when omitted. Flown to the nearest of the
    /// curvature-aware search's 16 headings (docs/model.md, flyable tracks).
    #[schema(required = false, minimum = 0.0, maximum = 360.0)]
    approach_heading_deg: f64,
    /// The team, 1 to `--max-uavs`, ids unique.
    #[schema(min_items = 1, max_items = 64)]
    uavs: Vec<UavDoc>,
    /// Threats, at most 100, ids unique.
    #[schema(required = false, max_items = 100)]
    threats: Vec<ThreatDoc>,
    /// No-fly zones: an array (at most 100, ids unique) or a GeoJSON FeatureCollection.
    #[schema(required = false)]
    no_fly_zones: NoFlyZonesDoc,
    /// Planner.
    #[schema(required = false)]
    planner: PlannerDoc,
    /// Cost.
    #[schema(required = false)]
    cost: CostDoc,
    /// Constraints.
    #[schema(required = false)]
    constraints: ConstraintsDoc,
    /// Coordination.
    #[schema(required = false)]
    coordination: MissionCoordinationDoc,
    /// The wind (docs/model.md, "Wind"); default calm.
    #[schema(required = false)]
    wind: WindDoc,
}

/// One UAV to coordinate.
#[derive(ToSchema)]
#[schema(as = CoordinationUav)]
pub struct CoordinationUavDoc {
    /// Unique; the pattern of a mission's UAV ids.
    #[schema(pattern = "^[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}$")]
    id: String,
    /// Track length, metres, in [1, 1e8].
    #[schema(minimum = 1.0, maximum = 100000000.0)]
    track_length_m: f64,
    /// Speed range, m/s; default `[100, 150]`.
    #[schema(required = false)]
    speed_mps: SpeedRangeDoc,
}

/// A coordination request.
#[derive(ToSchema)]
#[schema(as = CoordinationRequest)]
pub struct CoordinationRequestDoc {
    /// At least one.
    #[schema(min_items = 1)]
    uavs: Vec<CoordinationUavDoc>,
    /// Allowed sequential interval, seconds; default `[0, 600]`.
    #[schema(required = false)]
    interval_s: IntervalRangeDoc,
}
