//! OpenAPI schemas of the core's request types (the core has no utoipa). These
//! types only document: the handlers deserialise the core's own types, and the
//! test `request_schemas_match_the_core` checks that every documented field exists.
#![allow(dead_code)]

use utoipa::ToSchema;

/// A planar position, metres.
#[derive(ToSchema)]
#[schema(as = Xy)]
pub struct XyDoc {
    /// East.
    x: f64,
    /// North.
    y: f64,
}

/// A closed range.
#[derive(ToSchema)]
#[schema(as = Interval)]
pub struct IntervalDoc {
    /// Lower end (inclusive).
    min: f64,
    /// Upper end (inclusive).
    max: f64,
}

/// One UAV.
#[derive(ToSchema)]
#[schema(as = Uav)]
pub struct UavDoc {
    /// Unique, non-empty.
    #[schema(min_length = 1)]
    id: String,
    /// Take-off point (on the terrain).
    start: XyDoc,
    /// Airspeed range, m/s; default `[100, 150]`.
    #[schema(required = false)]
    speed_mps: IntervalDoc,
}

/// A threat mountain's peak.
#[derive(ToSchema)]
#[schema(as = Peak)]
pub struct PeakDoc {
    /// Peak height, metres.
    height_m: f64,
    /// Spreads, metres (> 0).
    spread_m: XyDoc,
}

/// A threat (circular range, inverse-fourth-power cost), optionally a mountain.
#[derive(ToSchema)]
#[schema(as = Threat)]
pub struct ThreatDoc {
    /// Name; default `T1`, `T2`, ...
    id: Option<String>,
    /// Centre.
    center: XyDoc,
    /// Radius, metres (> 0); required without a peak.
    radius_m: Option<f64>,
    /// Weight, in [0, 1e6]; default 1.
    #[schema(required = false, minimum = 0.0, maximum = 1000000.0)]
    weight: f64,
    /// Makes it a threat mountain.
    peak: Option<PeakDoc>,
}

/// A circular no-fly zone.
#[derive(ToSchema)]
#[schema(as = NoFlyZone)]
pub struct NoFlyZoneDoc {
    /// Name.
    id: Option<String>,
    /// Centre.
    center: XyDoc,
    /// Radius, metres (> 0).
    radius_m: f64,
}

/// Which planner.
#[derive(ToSchema)]
#[schema(as = Algorithm, rename_all = "snake_case")]
pub enum AlgorithmDoc {
    /// Grid A* on fuel + height (ignores threats).
    Astar,
    /// ABC waypoints + A* refinement (the method; default).
    Hybrid,
    /// Grid A* on the full cost.
    Optimal,
}

/// Planner settings.
#[derive(ToSchema)]
#[schema(as = Planner)]
pub struct PlannerDoc {
    /// `astar`, `hybrid` (default) or `optimal`.
    #[schema(required = false)]
    algorithm: AlgorithmDoc,
    /// ABC colony size, >= 4 (default 50; capped by `--max-population`).
    #[schema(required = false, minimum = 4)]
    population: u64,
    /// ABC iterations, >= 1 (default 60; capped by `--max-iterations`).
    #[schema(required = false, minimum = 1)]
    iterations: u64,
    /// ABC waypoints, >= 1 (default 5; capped by `--max-waypoints`).
    #[schema(required = false, minimum = 1)]
    waypoints: u64,
    /// Independent ABC runs, >= 1 (default 10; capped by `--max-runs`).
    #[schema(required = false, minimum = 1)]
    runs: u64,
    /// Seed (default 1).
    #[schema(required = false)]
    seed: u64,
    /// Scout limit, >= 1.
    #[schema(minimum = 1)]
    abc_limit: Option<u64>,
}

/// Cost weights.
#[derive(ToSchema)]
#[schema(as = Cost)]
pub struct CostDoc {
    /// `beta`, in [0, 1]; default 0.5.
    #[schema(required = false, minimum = 0.0, maximum = 1.0)]
    threat_weight: f64,
}

/// Flight constraints.
#[derive(ToSchema)]
#[schema(as = Constraints)]
pub struct ConstraintsDoc {
    /// Metres above the smoothed terrain, [0, 1e5]; default 50.
    #[schema(required = false, minimum = 0.0, maximum = 100000.0)]
    clearance_m: f64,
    /// Degrees, [0.1, 89.9]; default 60.
    #[schema(required = false, minimum = 0.1, maximum = 89.9)]
    max_climb_deg: f64,
    /// Degrees, [0, 180]; default 60.
    #[schema(required = false, minimum = 0.0, maximum = 180.0)]
    max_turn_deg: f64,
    /// Cells above this altitude are impassable.
    max_altitude_m: Option<f64>,
    /// Metres, checked when given.
    min_turn_radius_m: Option<f64>,
    /// Box filter half-width, cells, <= 50; default 1.
    #[schema(required = false, maximum = 50)]
    smoothing_cells: u64,
}

/// Arrival coordination settings.
#[derive(ToSchema)]
#[schema(as = MissionCoordination)]
pub struct MissionCoordinationDoc {
    /// Range of the sequential interval, seconds; default `[0, 600]`.
    #[schema(required = false)]
    interval_s: IntervalDoc,
}

/// A mission (the core's schema plus `terrain_id` and `time_budget_s`). Unknown
/// fields are refused (422 naming the field).
#[derive(ToSchema)]
#[schema(as = Mission)]
pub struct MissionDoc {
    /// The terrain to plan over; default `demo`.
    terrain_id: Option<String>,
    /// Wall-clock budget, seconds (> 0), capped by `--job-timeout`.
    time_budget_s: Option<f64>,
    /// The common target.
    target: XyDoc,
    /// The team, at least one (at most `--max-uavs`).
    #[schema(min_items = 1)]
    uavs: Vec<UavDoc>,
    /// Threats.
    #[schema(required = false)]
    threats: Vec<ThreatDoc>,
    /// No-fly zones.
    #[schema(required = false)]
    no_fly_zones: Vec<NoFlyZoneDoc>,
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
}

/// One UAV to coordinate.
#[derive(ToSchema)]
#[schema(as = CoordinationUav)]
pub struct CoordinationUavDoc {
    /// Unique, non-empty.
    #[schema(min_length = 1)]
    id: String,
    /// Track length, metres (> 0).
    #[schema(exclusive_minimum = 0.0)]
    track_length_m: f64,
    /// Speed range, m/s; default `[100, 150]`.
    #[schema(required = false)]
    speed_mps: IntervalDoc,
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
    interval_s: IntervalDoc,
}

/// Every documented field path of a schema (for the drift test).
pub fn documented_fields(schema: &serde_json::Value, defs: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    let resolved = match schema.get("$ref").and_then(|r| r.as_str()) {
        Some(r) => &defs[r.rsplit('/').next().unwrap_or("")],
        None => schema,
    };
    if let Some(one) = resolved.get("oneOf").and_then(|o| o.as_array()) {
        for s in one {
            documented_fields(s, defs, prefix, out);
        }
    }
    if let Some(items) = resolved.get("items") {
        documented_fields(items, defs, &format!("{prefix}[0]"), out);
    }
    if let Some(props) = resolved.get("properties").and_then(|p| p.as_object()) {
        for (k, v) in props {
            let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            out.push(path.clone());
            documented_fields(v, defs, &path, out);
        }
    }
}

/// One server-sent event of `GET /v1/jobs/{id}/events` (OpenAPI < 3.2: the schema
/// describes each event).
#[derive(ToSchema)]
#[schema(as = JobEvent)]
pub struct JobEventDoc {
    /// `progress` or `status`.
    #[schema(pattern = "^(progress|status)$")]
    event: String,
    /// JSON text: `{phase, fraction}` for `progress`; `{id, status, error}` for
    /// `status` (the last event, when the status is final). A stream closed by a
    /// server shutdown ends with `{id, status: "queued", error: null, note}`: the
    /// job resumes when a server runs again, so reconnect.
    data: String,
}
