//! The pure planning core (see `SPEC.md` in the project notes and the README).
//!
//! Nothing here names the service, tokio, axum, a database or the file system:
//! readers take bytes, planners take a seed, a cancel flag and a progress callback.

pub mod coordination;
pub mod formats;
pub mod geo;
pub mod grid;

pub use formats::{FormatError, ReadLimits, TerrainFormat, detect_format, read_terrain};
pub use geo::{EquirectangularFrame, vincenty_distance_m};
pub use grid::{GeodeticOrigin, Georef, Grid, GridError, Point2, Projection};
