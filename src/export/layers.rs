//! Derived layers of a planning space as ESRI ASCII grids, on the terrain's own
//! lattice and georeference (written by [`write_esri_ascii`], so they read back
//! bit for bit).
//!
//! - `fused`: the DEM with the threat mountains fused in (docs/spec.md §2).
//! - `surface`: the minimum threat surface `S` (docs/spec.md §3).
//! - `threat`: the point threat cost `f` at every cell centre (docs/spec.md §2),
//!   dimensionless, `0` outside every threat's range.
//!
//! In every layer the DEM's no-data cells are written as the file's
//! `NODATA_value` (the planner holds a finite surface there, but the cells are
//! impassable and have no terrain to show).

use super::ExportError;
use crate::planning::control::{CANCEL_POLL_SAMPLES, RunControl};
use crate::planning::space::PlanningSpace;
use crate::terrain::formats::write_esri_ascii;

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
    threat_asc_with(space, &RunControl::unattended())
}

/// [`threat_asc`], polling the cancel flag of `ctl` every [`CANCEL_POLL_SAMPLES`] /
/// threats cells.
///
/// # Errors
/// [`ExportError::Layer`] (never for a built space), [`ExportError::Canceled`].
pub fn threat_asc_with(space: &PlanningSpace, ctl: &RunControl) -> Result<String, ExportError> {
    let g = &space.surface.fused;
    let cells_per_poll = (CANCEL_POLL_SAMPLES / space.threats.len().max(1)).max(1);
    let mut values = Vec::with_capacity(g.len());
    for i in 0..g.len() {
        if i % cells_per_poll == 0 {
            ctl.checkpoint()?;
        }
        let (c, r) = g.col_row(i);
        values.push(space.threats.point_cost(g.cell_center(c, r)));
    }
    on_lattice_asc(space, values)
}

/// One layer by kind, polling the cancel flag of `ctl` where the work per cell
/// depends on the mission.
///
/// # Errors
/// As [`surface_asc`] and [`threat_asc_with`].
pub fn layer_asc(space: &PlanningSpace, layer: Layer, ctl: &RunControl) -> Result<String, ExportError> {
    match layer {
        Layer::Fused => Ok(fused_asc(space)),
        Layer::Surface => surface_asc(space),
        Layer::Threat => threat_asc_with(space, ctl),
    }
}
