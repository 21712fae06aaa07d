//! The checks on a mission's target and starts that need the terrain but not the
//! planning surface: cheap enough for the service to run once, before it accepts a
//! job (O(endpoints x (threats + zones))); [`plan_mission`] runs them for a caller
//! that has not.
//!
//! A point is refused when it lies outside the terrain, on a no-data cell, in a
//! no-fly zone (its cell's centre, as the surface marks cells), or where even the
//! lowest surface the planner could build is above `max_altitude_m`: the surface is
//! never below the fused terrain plus the clearance (docs/spec.md §3), so
//! `fused + clearance > max_altitude_m` is impassable for sure. A point can still be
//! impassable after smoothing and slope limiting have raised the surface; that is
//! only known once the surface is built, and [`plan_mission`] reports it then.
//!
//! [`plan_mission`]: crate::planning::plan::plan_mission

use crate::planning::model::mission::{Mission, Xy};
use crate::planning::model::validate::FieldError;
use crate::planning::space::threat::{Threat, fused_height};
use crate::terrain::grid::Grid;

/// The mission's points with the field names errors use: `target`, `uavs[i].start`
/// (target first, then the starts in mission order).
pub fn endpoints(mission: &Mission) -> impl Iterator<Item = (String, Xy)> + '_ {
    std::iter::once(("target".to_string(), mission.target))
        .chain(mission.uavs.iter().enumerate().map(|(i, u)| (format!("uavs[{i}].start"), u.start)))
}

/// Where a target or start lies on the terrain: its cell `(col, row)`, or why it
/// cannot be flown from or to. The one check of "on the terrain and passable", with
/// one wording, used before the surface exists ([`check_endpoints`]) and on it
/// ([`plan_mission`]): `impassable` says why a cell is impassable, if it is.
///
/// # Errors
/// `"(x, y) lies outside the terrain (x .. to .., y .. to ..)"` or
/// `"(x, y) lies on impassable terrain: <why>"`.
///
/// [`plan_mission`]: crate::planning::plan::plan_mission
pub fn locate(
    terrain: &Grid,
    p: Xy,
    impassable: impl FnOnce(usize, usize) -> Option<String>,
) -> Result<(usize, usize), String> {
    let at = format!("({}, {})", p.x, p.y);
    if !terrain.contains(p.point()) {
        let (lo, hi) = (terrain.origin(), terrain.far_corner());
        return Err(format!("{at} lies outside the terrain (x {} to {}, y {} to {})", lo.x, hi.x, lo.y, hi.y));
    }
    let (col, row) = terrain.cell_of(p.point());
    match impassable(col, row) {
        Some(why) => Err(format!("{at} lies on impassable terrain: {why}")),
        None => Ok((col, row)),
    }
}

/// Checks every endpoint of a (validated) mission against the terrain.
///
/// # Errors
/// The first failing point in mission order (target first), naming its field and why.
///
/// Complexity: O(endpoints x (threats + zones)).
pub fn check_endpoints(terrain: &Grid, mission: &Mission) -> Result<(), FieldError> {
    let threats = Threat::all(&mission.threats);
    endpoints(mission).try_for_each(|(field, p)| {
        locate(terrain, p, |col, row| impassable_before_surface(terrain, mission, &threats, col, row))
            .map(drop)
            .map_err(|why| FieldError::new(field, why))
    })
}

/// Why a cell is impassable for sure, before the surface is built (see the module doc).
fn impassable_before_surface(
    terrain: &Grid,
    mission: &Mission,
    threats: &[Threat],
    col: usize,
    row: usize,
) -> Option<String> {
    let centre = terrain.cell_center(col, row);
    let z = fused_height(terrain, threats, col, row);
    if z.is_nan() {
        return Some("a no-data cell".into());
    }
    if let Some((k, zone)) = mission.no_fly_zones.iter().enumerate().find(|(_, zone)| zone.covers(centre)) {
        let name = zone.id.clone().unwrap_or_else(|| format!("Z{}", k + 1));
        return Some(format!("inside no-fly zone {name}"));
    }
    let c = &mission.constraints;
    match c.max_altitude_m {
        Some(top) if z + c.clearance_m > top => {
            Some(format!("terrain {z:.1} m plus clearance {} m is above max_altitude_m = {top}", c.clearance_m))
        }
        _ => None,
    }
}
