//! The planning space of a mission over a terrain: the threats fused into it, the
//! minimum threat surface, the threat field and the cost weight (spec sections 2-4).

use crate::planning::model::control::RunControl;
use crate::planning::model::error::PlanError;
use crate::planning::model::mission::Mission;
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::{Surface, SurfaceParams};
use crate::planning::space::threat::{Threat, ThreatField, fused_heights};
use crate::terrain::grid::Grid;
use crate::terrain::grid::window::{Window, cells_of};

/// Fuses the mission's threat mountains into the terrain and builds the minimum
/// threat surface, the threat field and the cost model (SPEC 2-4).
///
/// # Errors
/// [`PlanError::Terrain`] (never for a checked grid).
///
/// Complexity: O(cells * (threats + passes)).
pub fn build_space(terrain: &Grid, mission: &Mission) -> Result<PlanningSpace, PlanError> {
    build_space_with(terrain, mission, &RunControl::unattended())
}

/// [`build_space`], polling the cancel flag of `ctl` in every pass over the cells.
///
/// # Errors
/// [`PlanError::Terrain`] (never for a checked grid), [`PlanError::Canceled`].
pub fn build_space_with(terrain: &Grid, mission: &Mission, ctl: &RunControl) -> Result<PlanningSpace, PlanError> {
    build_space_cut(terrain, mission, None, ctl)
}

/// [`build_space_with`], the surface cut to `cut` (cells of `terrain`) when given.
pub fn build_space_cut(
    terrain: &Grid,
    mission: &Mission,
    cut: Option<Window>,
    ctl: &RunControl,
) -> Result<PlanningSpace, PlanError> {
    let threats = Threat::all(&mission.threats);
    let fused = terrain.with_values(fused_heights(terrain, &threats, ctl)?)?;
    let c = &mission.constraints;
    let params = SurfaceParams {
        clearance: c.clearance_m,
        max_climb: c.max_climb_deg.to_radians(),
        smoothing_cells: c.smoothing_cells,
        max_altitude: c.max_altitude_m,
    };
    let field = ThreatField::new(&threats, fused.dx().min(fused.dy()));
    let mut surface = Surface::build_with(fused, &params, &mission.no_fly_zones, ctl)?;
    if let Some(w) = cut {
        surface = surface.window((w.col, w.row), (w.cols, w.rows))?;
    }
    Ok(PlanningSpace::new(surface, field, mission.cost.threat_weight))
}

/// The space over `window` of `terrain` ([`crop`]): built on the window grown by
/// `margin` cells, then cut back to it, so that its surface is the whole terrain's.
pub fn build_space_in(
    terrain: &Grid,
    mission: &Mission,
    window: Window,
    margin: usize,
    ctl: &RunControl,
) -> Result<PlanningSpace, PlanError> {
    if window.is_whole(terrain) {
        return build_space_with(terrain, mission, ctl);
    }
    let built = window.grown(margin, terrain);
    let part = cells_of(terrain, built)?;
    let cut = Window { col: window.col - built.col, row: window.row - built.row, ..window };
    build_space_cut(&part, mission, Some(cut), ctl)
}
