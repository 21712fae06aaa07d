//! Why a mission has no result.

use crate::planning::model::control::Canceled;
use crate::planning::model::validate::FieldError;
use crate::terrain::grid::GridError;

/// Why a mission has no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A field of the mission is wrong.
    #[error("invalid mission: {0}")]
    Invalid(FieldError),
    /// The target or a start lies outside the terrain or on impassable cells
    /// (see [`crate::planning::plan::on_terrain::locate`]).
    #[error("not on passable terrain: {0}")]
    OffTerrain(FieldError),
    /// A UAV's target cannot be reached over passable terrain.
    #[error("unreachable: {0}")]
    Unreachable(FieldError),
    /// The caller's cancel flag was set.
    #[error("canceled")]
    Canceled,
    /// The terrain could not be fused (never for a checked grid).
    #[error("terrain: {0}")]
    Terrain(#[from] GridError),
}

impl From<Canceled> for PlanError {
    fn from(_: Canceled) -> Self {
        PlanError::Canceled
    }
}
