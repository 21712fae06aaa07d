//! The pure planning core, the method (docs/spec.md §2-9): threats
//! and the fused terrain, the minimum threat surface, the cost, the planners, the
//! flown tracks, the constraint report, arrival coordination and the fleet in time.
//! It stands on [`crate::terrain`] and nothing above it: [`crate::export`] and the
//! service use it.
//!
//! Nothing here names the service, tokio, axum, a database or the file system:
//! planners take a terrain, a seed, a cancel flag and a progress callback, and
//! everything returns plain owned data. [`plan::plan_mission`] is the one entry
//! point the service and the command line call.
//!
//! # Floors
//! The modules are laid out in floors; a floor names only the floors below it
//! (`tests/core/core_purity.rs` checks it):
//!
//! 1. [`model`]: what is asked and the words for it (the mission, its field ranges
//!    and validation, positions, the run control, errors, the track types).
//! 2. [`space`] (the cost world of one mission: surface, threats, tiles) and
//!    [`coordination`] (arrival times from track lengths).
//! 3. [`search`]: the grid A*, the exact optimum, the artificial bee colony, the
//!    curvature-aware lattice search.
//! 4. [`planners`]: `astar`, `hybrid` and `optimal`, coarse to fine.
//! 5. [`flyable`]: the grid track made flyable, its costs and constraint report.
//! 6. [`fleet`]: the tracks in time: launch, holding, separation, re-plans.
//! 7. [`plan`]: the entry point: endpoint checks, cropping, the result.
//!
//! The short paths below (`planning::mission`, `planning::result`, ...) are kept for
//! callers outside the core; inside it every import names its floor.

pub mod coordination;
pub mod fleet;
pub mod flyable;
pub mod model;
pub mod plan;
pub mod planners;
pub mod search;
pub mod space;

pub use flyable::{constraints, track};
pub use model::{bounds, control, mission, position, report, validate, wind};
pub use plan::crop;
pub use plan::on_terrain as endpoints;
pub use planners::{coarse, hybrid};
pub use search::abc;
pub use space::{surface, threat, tiles};

/// What a plan returns: the types of the result JSON, from the floors that own them.
pub mod result {
    pub use super::model::track::{HoldingPattern, RoutePoint, ThreatExposure, Track, TrackPoint, Waypoint};
    pub use super::plan::result::{PlanResult, PlannedWindow, SurfaceSummary};
}

pub use control::{Canceled, Phase, Progress, RunControl};
// The terrain types the planner takes, so callers of the core need one import.
pub use mission::{Algorithm, Mission};
pub use model::error::PlanError;
pub use plan::{PlanOptions, plan_checked, plan_mission, plan_reusing};
pub use result::PlanResult;
pub use space::build::{
    NoSurfaces, SurfaceStore, build_space, build_space_with, fused_terrain, surface_key, surface_params, threat_field,
};
pub use space::{PlanningSpace, TrackCost};

pub use crate::terrain::{CellGeometryError, GeodeticAnchor, Georef, Grid, GridError, Point2, Projection};
