//! The pure planning core, the method (SPEC sections 2-7; see the README for the
//! choices made): threats and the fused terrain, the minimum threat surface, the
//! cost, the planners, the constraint report and arrival coordination. It stands on
//! [`crate::terrain`] and nothing above it: [`crate::export`] and the service use it.
//!
//! Nothing here names the service, tokio, axum, a database or the file system:
//! planners take a terrain, a seed, a cancel flag and a progress callback, and
//! everything returns plain owned data. [`plan::plan_mission`] is the one entry
//! point the service and the command line call.

pub mod abc;
pub mod bounds;
pub mod coarse;
pub mod constraints;
pub mod control;
pub mod coordination;
pub mod crop;
pub mod endpoints;
pub mod fleet;
pub mod flyable;
pub mod hybrid;
pub mod mission;
pub mod plan;
pub mod planners;
pub mod position;
pub mod result;
pub mod search;
pub mod space;
pub mod surface;
pub mod threat;
pub mod tiles;
pub mod track;
pub mod validate;

pub use control::{Canceled, Phase, Progress, RunControl};
// The terrain types the planner takes, so callers of the core need one import.
pub use crate::terrain::{CellGeometryError, GeodeticAnchor, Georef, Grid, GridError, Point2, Projection};
pub use mission::{Algorithm, Mission};
pub use plan::{PlanError, PlanOptions, build_space, build_space_with, plan_mission};
pub use result::PlanResult;
pub use space::{PlanningSpace, TrackCost};
