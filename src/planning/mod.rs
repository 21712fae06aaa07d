//! The pure planning core (SPEC sections 1-7; see the README for the choices made).
//!
//! Nothing here names the service, tokio, axum, a database or the file system:
//! readers take bytes, planners take a seed, a cancel flag and a progress callback,
//! and everything returns plain owned data. [`plan::plan_mission`] is the one entry
//! point the service and the command line call.

pub mod abc;
pub mod bounds;
pub mod constraints;
pub mod control;
pub mod coordination;
pub mod endpoints;
pub mod export;
pub mod formats;
pub mod geo;
pub mod grid;
pub mod hybrid;
pub mod mission;
pub mod plan;
pub mod planners;
pub mod position;
pub mod result;
pub mod search;
pub mod space;
pub mod surface;
pub mod synthetic;
pub mod threat;
pub mod validate;

pub use control::{Canceled, Phase, Progress, RunControl};
pub use formats::{FormatError, ReadLimits, TerrainFormat, decode_footprint, detect_format, read_terrain};
pub use geo::{EquirectangularFrame, vincenty_distance_m};
pub use grid::{CellGeometryError, GeodeticAnchor, Georef, Grid, GridError, Point2, Projection};
pub use mission::{Algorithm, Mission};
pub use plan::{PlanError, PlanOptions, build_space, build_space_with, plan_mission};
pub use result::PlanResult;
pub use space::{PlanningSpace, TrackCost};
