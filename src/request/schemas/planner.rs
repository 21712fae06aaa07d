//! OpenAPI schemas of the mission's planner, cost and constraint settings (the core
//! has no utoipa). Like their parent's, they only document: the parser deserialises
//! the core's types, and `request_schemas_match_the_core` checks every field exists.
#![allow(dead_code)]

use utoipa::ToSchema;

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

/// Planner settings. The maxima of the counts are the server's limits (here the
/// defaults; the `/openapi.json` a server serves gives its own).
#[derive(ToSchema)]
#[schema(as = Planner)]
pub struct PlannerDoc {
    /// `astar`, `hybrid` (default) or `optimal`.
    #[schema(required = false)]
    algorithm: AlgorithmDoc,
    /// ABC colony size, 4 to `--max-population`; default 50.
    #[schema(required = false, minimum = 4, maximum = 1000)]
    population: u64,
    /// ABC iterations, 1 to `--max-iterations`; default 60.
    #[schema(required = false, minimum = 1, maximum = 5000)]
    iterations: u64,
    /// ABC waypoints, 1 to `--max-waypoints`; default 5.
    #[schema(required = false, minimum = 1, maximum = 100)]
    waypoints: u64,
    /// Independent ABC runs, 1 to `--max-runs`; default 10.
    #[schema(required = false, minimum = 1, maximum = 200)]
    runs: u64,
    /// Seed, 0 to 2^53 - 1; default 1.
    #[schema(required = false, minimum = 0, maximum = 9007199254740991_u64)]
    seed: u64,
    /// Scout limit, 1 to 1e6; default food sources x waypoints.
    #[schema(minimum = 1, maximum = 1000000)]
    abc_limit: Option<u64>,
    /// Coarse-to-fine factor of `hybrid`, 1 to 32: 1 plans at full resolution (the
    /// method exactly); `k` plans on `k` x `k`-cell blocks first, then searches the
    /// exact optimum at full resolution in a corridor around that track
    /// (docs/large-terrains.md). Default: 1 on terrains up to 8 M cells, else the smallest
    /// `k` that brings the terrain to 2 M cells or fewer.
    #[schema(minimum = 1, maximum = 32)]
    coarsening: Option<u64>,
    /// Plan on the window of the terrain the mission can use, grown until it holds
    /// every path cheaper than the tracks found (docs/large-terrains.md): `true`
    /// always, `false` never. Default: on terrains above 8 M cells. Never with
    /// `threat_weight` 1 for `optimal` and `hybrid` (length then bounds nothing).
    crop_to_mission: Option<bool>,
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
    /// Cells above this altitude are impassable; metres, [-1e5, 1e5].
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    max_altitude_m: Option<f64>,
    /// Metres, [0, 1e6]: a floor on the turn radius from `max_bank_deg`.
    #[schema(minimum = 0.0, maximum = 1000000.0)]
    min_turn_radius_m: Option<f64>,
    /// Largest bank angle, degrees, [1, 89]; default 30. Turn radius `v^2 / (g tan(bank))`.
    #[schema(required = false, minimum = 1.0, maximum = 89.0)]
    max_bank_deg: f64,
    /// Box filter half-width, cells, [0, 50]; default 1.
    #[schema(required = false, minimum = 0, maximum = 50)]
    smoothing_cells: u64,
}
