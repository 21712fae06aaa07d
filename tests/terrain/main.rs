//! Terrains: the DEM formats against their fixtures, and every reader's CRS
//! against PROJ. One test binary, each file a module.

mod crs_positions;
mod formats;
