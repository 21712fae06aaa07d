//! The checks on a mission's target and starts that need the terrain but not the
//! planning surface: cheap enough for the HTTP layer to run before it accepts a job
//! (O(endpoints x (threats + zones))), and run again by [`plan_mission`] itself.
//!
//! A point is refused when it lies outside the terrain, on a no-data cell, in a
//! no-fly zone (its cell's centre, as the surface marks cells), or where even the
//! lowest surface the planner could build is above `max_altitude_m`: the surface is
//! never below the fused terrain plus the clearance (SPEC 3), so
//! `fused + clearance > max_altitude_m` is impassable for sure. A point can still be
//! impassable after smoothing and slope limiting have raised the surface; that is
//! only known once the surface is built, and [`plan_mission`] reports it then.
//!
//! [`plan_mission`]: super::plan::plan_mission

use super::mission::{Mission, Xy};
use super::threat::{Threat, fused_height};
use super::validate::FieldError;
use crate::terrain::grid::Grid;

/// The mission's points with the field names errors use: `target`, `uavs[i].start`
/// (target first, then the starts in mission order).
pub fn endpoints(mission: &Mission) -> impl Iterator<Item = (String, Xy)> + '_ {
    std::iter::once(("target".to_string(), mission.target))
        .chain(mission.uavs.iter().enumerate().map(|(i, u)| (format!("uavs[{i}].start"), u.start)))
}

/// Checks every endpoint of a (validated) mission against the terrain.
///
/// # Errors
/// The first failing point in mission order (target first), naming its field and why.
///
/// Complexity: O(endpoints x (threats + zones)).
pub fn check_endpoints(terrain: &Grid, mission: &Mission) -> Result<(), FieldError> {
    let threats: Vec<Threat> = mission.threats.iter().enumerate().map(|(i, t)| Threat::from_spec(i, t)).collect();
    endpoints(mission).try_for_each(|(field, p)| {
        check_point(terrain, mission, &threats, p).map_err(|why| FieldError::new(field, why))
    })
}

fn check_point(terrain: &Grid, mission: &Mission, threats: &[Threat], p: Xy) -> Result<(), String> {
    let at = format!("({}, {})", p.x, p.y);
    if !terrain.contains(p.point()) {
        let (lo, hi) = (terrain.origin(), terrain.far_corner());
        return Err(format!("{at} lies outside the terrain (x {} to {}, y {} to {})", lo.x, hi.x, lo.y, hi.y));
    }
    let (col, row) = terrain.cell_of(p.point());
    let centre = terrain.cell_center(col, row);
    let z = fused_height(terrain, threats, col, row);
    if z.is_nan() {
        return Err(format!("{at} lies on a no-data cell of the terrain (impassable)"));
    }
    if let Some((k, zone)) = mission.no_fly_zones.iter().enumerate().find(|(_, zone)| zone.covers(centre)) {
        let name = zone.id.clone().unwrap_or_else(|| format!("Z{}", k + 1));
        return Err(format!("{at} lies inside no-fly zone {name} (impassable)"));
    }
    let c = &mission.constraints;
    if let Some(top) = c.max_altitude_m
        && z + c.clearance_m > top
    {
        return Err(format!(
            "{at}: terrain {z:.1} m plus clearance {} m is above max_altitude_m = {top} (impassable)",
            c.clearance_m
        ));
    }
    Ok(())
}
