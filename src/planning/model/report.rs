//! The measured values a track reports beside its points: its cost (docs/spec.md §4),
//! its constraint report (docs/spec.md §6), the spread of the ABC runs and what the
//! coarse-to-fine search did. Plain data; the stages above compute them.

use serde::{Deserialize, Serialize};

/// The four numbers every track reports (docs/spec.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackCost {
    /// Total horizontal length, metres.
    pub fuel: f64,
    /// Total climb plus descent on the surface, metres.
    pub height: f64,
    /// Sum of segment threat costs.
    pub threat: f64,
    /// `J = (1 - beta)(fuel + height / 2) + beta * threat`.
    pub total: f64,
}

/// One checked quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// `clearance`, `climb`, `dive`, `turn`, `turn_radius` or `altitude`.
    pub constraint: String,
    /// The worst measured value.
    pub value: Option<f64>,
    /// The limit (`None`: reported, not enforced).
    pub limit: Option<f64>,
    /// Whether the limit holds.
    pub holds: bool,
}

/// A broken limit: how often, how badly, and where it is worst.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Violation {
    /// Which constraint.
    pub constraint: String,
    /// The limit.
    pub limit: f64,
    /// The worst value.
    pub worst: f64,
    /// Index of the track point where it is worst (segment start for per-segment ones).
    pub at_point: usize,
    /// How many points or segments break it.
    pub count: usize,
}

/// The report returned with every track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintReport {
    /// Lowest clearance above the fused terrain along the track, metres.
    pub min_clearance_m: f64,
    /// Steepest climb, degrees (0 when never climbing).
    pub max_climb_deg: f64,
    /// Steepest dive, degrees, as a positive angle.
    pub max_dive_deg: f64,
    /// Largest heading change, degrees.
    pub max_turn_deg: f64,
    /// Tightest turn radius, metres (`None` when the track never turns).
    pub min_turn_radius_m: Option<f64>,
    /// Every check, with its limit.
    pub checks: Vec<Check>,
    /// Whether every limit holds.
    pub ok: bool,
    /// The limits that do not.
    pub violations: Vec<Violation>,
}

/// Spread of the kept objective over the runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Number of runs.
    pub runs: usize,
    /// Lowest straight-track `J` of any run (the kept run's).
    pub best: f64,
    /// Mean over runs.
    pub mean: f64,
    /// Highest.
    pub worst: f64,
}

/// What the coarse-to-fine search did, reported with the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CoarseToFine {
    /// Coarse cells are `factor` x `factor` fine cells.
    pub factor: usize,
    /// Fine cells of the last corridor searched (every cell when the whole grid was).
    pub corridor_cells: usize,
    /// The widest margin of the last corridor in fine cells (coarse cells times
    /// `factor`): [`crate::planning::planners::coarse::margin_after`] its widenings, around the coarse track's blocks
    /// before any widening and around the places the track touched after;
    /// `None` when the search took the whole grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_cells: Option<usize>,
    /// Times the corridor was widened; the search on the whole grid, when it came
    /// to that, counts as one more.
    pub widenings: usize,
}

/// Which stage made the flown track (docs/spec.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlyableMethod {
    /// The curvature-aware lattice search.
    Lattice,
    /// The grid track shortcut and filleted.
    Fillet,
}

/// One flown track that competed for the UAV: its `J` and whether every limit of its
/// constraint report holds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlownCandidate {
    /// `J` of the flown track (its `cost.total` had it been kept).
    pub cost: f64,
    /// Whether its constraint report is ok.
    pub ok: bool,
}

/// Where the lattice search ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatticeScope {
    /// A corridor of `margin_cells` around the planner's grid track.
    Corridor,
    /// Every cell of the grid.
    WholeGrid,
}

/// How the lattice search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatticeOutcome {
    /// It found a track (kept or not: see `method`).
    Found,
    /// No lattice track joins start and target in the largest corridor searched.
    NoTrack,
    /// Over the search's budget (the flyable stage's `LatticeBudget`): even the
    /// narrowest corridor has more cells than it may take on every grid it may use,
    /// or its searches expanded `LATTICE_MAX_EXPANSIONS` states before a track.
    OverBudget,
    /// The turn radius is too large (or too small) against the cells for motion
    /// primitives.
    NoPrimitives,
    /// The track found could not be joined to the exact start and target (too short
    /// for the joins, or they cross impassable cells).
    EndsNotJoined,
}

/// What the lattice search did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatticeRun {
    /// How it ended.
    pub outcome: LatticeOutcome,
    /// Where it ran last (`None` when it did not run).
    pub scope: Option<LatticeScope>,
    /// The corridor's margin around the grid track, lattice cells (`None` for the whole grid).
    pub margin_cells: Option<usize>,
    /// Times the corridor was widened (where the track touched its side, or no track
    /// was in it).
    pub widenings: usize,
    /// States expanded by its searches, all of them (those that found no track and
    /// one stopped at the budget too).
    pub expanded: usize,
    /// Terrain cells a side of a lattice cell: 1 when the lattice ran on the
    /// terrain's grid, `k` when on its surface max-pooled over `k x k` blocks (a turn
    /// radius of many cells, docs/spec.md §8). `margin_cells` counts lattice cells.
    pub coarsening: usize,
}

/// How the flown track was made: the method kept and both candidates (docs/spec.md §8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlyableReport {
    /// The method whose track is flown: the lower `J` of the candidates whose
    /// constraint reports hold (the fillet when none does).
    pub method: FlyableMethod,
    /// The shortcut-and-fillet track.
    pub fillet: FlownCandidate,
    /// The lattice track, when the search found one.
    pub lattice: Option<FlownCandidate>,
    /// What the lattice search did.
    pub lattice_search: LatticeRun,
}
