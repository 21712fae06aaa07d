//! Derived layers of a mission's terrain as ESRI ASCII grids, on the terrain's own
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
//!
//! The fused layer needs only the fused terrain, the threat layer only the
//! terrain's lattice and the threat field, the surface layer only the surface
//! (built on the fused terrain): a service makes them without building the
//! planning space.

use super::ExportError;
use crate::planning::control::{CANCEL_POLL_SAMPLES, RunControl};
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::Surface;
use crate::planning::space::threat::ThreatField;
use crate::terrain::formats::write_esri_ascii;
use crate::terrain::grid::Grid;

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

/// The fused terrain as ESRI ASCII (`fused` as
/// `planning::space::build::fused_terrain` makes it, the planning space's
/// `surface.fused`). O(cells).
pub fn fused_asc(fused: &Grid) -> String {
    write_esri_ascii(fused)
}

/// `values` on the lattice of `g` as ESRI ASCII, with the no-data cells of `g`
/// (the DEM's) as no-data.
fn on_lattice_asc(g: &Grid, mut values: Vec<f64>) -> Result<String, ExportError> {
    for (i, v) in values.iter_mut().enumerate() {
        if g.is_nodata(i) {
            *v = f64::NAN;
        }
    }
    Ok(write_esri_ascii(&g.with_values(values)?))
}

/// The minimum threat surface as ESRI ASCII: the one layer that needs the
/// planning space's surface. O(cells).
///
/// # Errors
/// [`ExportError::Layer`] (never for a built space).
pub fn surface_asc(space: &PlanningSpace) -> Result<String, ExportError> {
    surface_asc_of(&space.surface)
}

/// [`surface_asc`] of a surface built alone (without the rest of a planning
/// space: a service builds it from the fused terrain it caches). O(cells).
///
/// # Errors
/// [`ExportError::Layer`] (never for a built surface).
pub fn surface_asc_of(surface: &Surface) -> Result<String, ExportError> {
    on_lattice_asc(&surface.fused, surface.values().to_vec())
}

/// The point threat field `f` of `threats` at the cell centres of `lattice` as
/// ESRI ASCII: the terrain's grid or its fused terrain (they share the lattice and
/// the no-data cells, fusing changes only heights), and `threats` as
/// `planning::space::build::threat_field` makes it on that lattice (the planning
/// space's `threats`). O(cells * threats).
///
/// # Errors
/// [`ExportError::Layer`] (never for a checked grid).
pub fn threat_asc(lattice: &Grid, threats: &ThreatField) -> Result<String, ExportError> {
    threat_asc_with(lattice, threats, &RunControl::unattended())
}

/// [`threat_asc`], polling the cancel flag of `ctl` every [`CANCEL_POLL_SAMPLES`] /
/// threats cells.
///
/// # Errors
/// [`ExportError::Layer`] (never for a checked grid), [`ExportError::Canceled`].
pub fn threat_asc_with(lattice: &Grid, threats: &ThreatField, ctl: &RunControl) -> Result<String, ExportError> {
    let cells_per_poll = (CANCEL_POLL_SAMPLES / threats.len().max(1)).max(1);
    let mut values = Vec::with_capacity(lattice.len());
    for i in 0..lattice.len() {
        if i % cells_per_poll == 0 {
            ctl.checkpoint()?;
        }
        let (c, r) = lattice.col_row(i);
        values.push(threats.point_cost(lattice.cell_center(c, r)));
    }
    on_lattice_asc(lattice, values)
}
