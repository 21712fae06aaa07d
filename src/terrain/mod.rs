//! The terrain, the ground floor of the crate: the checked height grid, its file
//! formats, its place on Earth (CRS and geodesy), synthetic terrains, the peaks fused
//! into a terrain, and the field errors and ranges of every request.
//!
//! It imports nothing from the rest of the crate: [`crate::planning`] stands on it,
//! [`crate::export`] and the service above that (`tests/core_purity.rs` checks it).
//! Readers take bytes and return a [`Grid`]; nothing here does I/O.

pub mod crs;
pub mod fields;
pub mod formats;
pub mod geo;
pub mod geodesy;
pub mod grid;
pub mod peaks;
pub mod place;
pub mod polygon;
pub mod synthetic;

pub use formats::{
    DEFAULT_MAX_CELLS, FormatError, ReadLimits, TerrainFormat, decode_footprint, detect_format, read_terrain,
};
pub use geodesy::vincenty_distance_m;
pub use grid::{CellGeometryError, GeodeticAnchor, Georef, Grid, GridError, Point2, Projection, Xy};
