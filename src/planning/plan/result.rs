//! The whole answer to a mission (the result JSON of the API): the tracks, their
//! coordination and the surface they were planned on.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::planning::coordination::Coordination;
use crate::planning::model::track::Track;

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
    /// The window of the terrain the tracks were planned on, when the mission was
    /// cropped to it (`planner.crop_to_mission`); the figures above are the window's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<PlannedWindow>,
}

/// The window of the terrain a cropped mission was planned on
/// ([`crate::planning::plan::crop`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlannedWindow {
    /// First column of the terrain in the window.
    pub col: usize,
    /// First row (row 0 south).
    pub row: usize,
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// Windows planned on: more than 1 when the first did not hold every path
    /// cheaper than the tracks found and was grown.
    pub attempts: usize,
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
