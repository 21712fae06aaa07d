//! Derived layers of a planning space as ESRI ASCII grids, on the terrain's own
//! lattice and georeference (written by [`write_esri_ascii`], so they read back
//! bit for bit).
//!
//! - `fused`: the DEM with the threat mountains fused in (SPEC 2).
//! - `surface`: the minimum threat surface `S` (SPEC 3).
//! - `threat`: the point threat cost `f` at every cell centre (SPEC 2),
//!   dimensionless, `0` outside every threat's range.
//!
//! In every layer the DEM's no-data cells are written as the file's
//! `NODATA_value` (the planner holds a finite surface there, but the cells are
//! impassable and have no terrain to show).

use super::super::formats::write_esri_ascii;
use super::super::space::PlanningSpace;
use super::ExportError;

/// Which layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Layer {
    /// The fused terrain.
    Fused,
    /// The minimum threat surface.
    Surface,
    /// The point threat field.
    Threat,
}

impl Layer {
    /// From the route's name: `fused`, `surface` or `threat`.
    pub fn from_name(name: &str) -> Option<Layer> {
        match name {
            "fused" => Some(Layer::Fused),
            "surface" => Some(Layer::Surface),
            "threat" => Some(Layer::Threat),
            _ => None,
        }
    }
}

/// The fused terrain as ESRI ASCII. O(cells).
pub fn fused_asc(space: &PlanningSpace) -> String {
    write_esri_ascii(&space.surface.fused)
}

/// `values` on the fused terrain's lattice as ESRI ASCII, with the DEM's no-data
/// cells as no-data.
fn on_lattice_asc(space: &PlanningSpace, mut values: Vec<f64>) -> Result<String, ExportError> {
    let g = &space.surface.fused;
    for (i, v) in values.iter_mut().enumerate() {
        if g.is_nodata(i) {
            *v = f64::NAN;
        }
    }
    Ok(write_esri_ascii(&g.with_values(values)?))
}

/// The minimum threat surface as ESRI ASCII. O(cells).
///
/// # Errors
/// [`ExportError::Layer`] (never for a built space).
pub fn surface_asc(space: &PlanningSpace) -> Result<String, ExportError> {
    on_lattice_asc(space, space.surface.values().to_vec())
}

/// The point threat field `f` at the cell centres as ESRI ASCII. O(cells * threats).
///
/// # Errors
/// [`ExportError::Layer`] (never for a built space).
pub fn threat_asc(space: &PlanningSpace) -> Result<String, ExportError> {
    let g = &space.surface.fused;
    let values = (0..g.len())
        .map(|i| {
            let (c, r) = g.col_row(i);
            space.threats.point_cost(g.cell_center(c, r))
        })
        .collect();
    on_lattice_asc(space, values)
}

/// One layer by kind.
///
/// # Errors
/// As [`surface_asc`] and [`threat_asc`].
pub fn layer_asc(space: &PlanningSpace, layer: Layer) -> Result<String, ExportError> {
    match layer {
        Layer::Fused => Ok(fused_asc(space)),
        Layer::Surface => surface_asc(space),
        Layer::Threat => threat_asc(space),
    }
}
