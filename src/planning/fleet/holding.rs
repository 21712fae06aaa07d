//! Holding: where on its track an early UAV can orbit until the fleet's common
//! arrival time, and the orbit it flies there.

use crate::planning::control::{Canceled, RunControl};
use crate::planning::mission::Mission;
use crate::planning::result::{HoldingPattern, Track};
use crate::planning::space::PlanningSpace;
use crate::planning::threat::Threat;
use crate::planning::track::waypoint;
use crate::terrain::grid::{Grid, Point2};

/// An orbit that works at one track point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitSite {
    /// The track point the orbit starts and ends at (tangent to the track there).
    pub at_point: usize,
    /// The orbit's centre.
    pub center: Point2,
    /// Orbit altitude, metres.
    pub z: f64,
}

/// Why no orbit works, for the conflict's detail.
pub fn no_site_reason(track: &Track, radius_m: f64) -> String {
    format!(
        "no point of the track of '{}' before the target has a holding orbit of radius {radius_m:.0} m that \
         stays on passable cells, outside every threat's range, with clearance and under max_altitude_m",
        track.uav_id
    )
}

/// Searches back along `track` from the target for the first point where an
/// orbit of radius `radius_m`, tangent to the track (on its left, else its right),
/// lies wholly outside every threat's range (exactly: centre distance at least the
/// sum of the radii), on passable cells of the surface, and under
/// `max_altitude_m` at an altitude `z` that keeps `clearance_m` over the fused
/// terrain along the orbit (the track's altitude there, raised when needed).
/// Polls `ctl` per point. O(points * orbit samples) in the worst case.
///
/// # Errors
/// [`Canceled`].
pub fn find_site(
    space: &PlanningSpace,
    mission: &Mission,
    threats: &[Threat],
    track: &Track,
    radius_m: f64,
    ctl: &RunControl,
) -> Result<Option<OrbitSite>, Canceled> {
    let n = track.points.len();
    for i in (0..n.saturating_sub(1)).rev() {
        ctl.checkpoint()?;
        let p = track.points[i].planar();
        let d = track.points[i + 1].planar() - p;
        let len = d.norm();
        if len == 0.0 {
            continue;
        }
        let left = nalgebra::Vector2::new(-d.y / len, d.x / len);
        for side in [1.0, -1.0] {
            let center = p + left * (side * radius_m);
            if let Some(z) = orbit_altitude(space, mission, threats, center, radius_m, track.points[i].z) {
                return Ok(Some(OrbitSite { at_point: i, center, z }));
            }
        }
    }
    Ok(None)
}

/// The altitude an orbit can be flown at, or `None` when it cannot be flown.
fn orbit_altitude(
    space: &PlanningSpace,
    mission: &Mission,
    threats: &[Threat],
    center: Point2,
    radius_m: f64,
    track_z: f64,
) -> Option<f64> {
    if threats.iter().any(|t| (center - t.center).norm() < radius_m + t.radius) {
        return None;
    }
    let fused = &space.surface.fused;
    let mut ground = f64::NEG_INFINITY;
    for q in orbit_samples(fused, center, radius_m) {
        if !fused.contains(q) || !space.surface.passable_at(q) {
            return None;
        }
        ground = ground.max(fused.sample(q)?);
    }
    let z = track_z.max(ground + mission.constraints.clearance_m);
    match mission.constraints.max_altitude_m {
        Some(top) if z > top => None,
        _ => Some(z),
    }
}

/// Points around the circle at most half a cell apart (at least 16).
pub fn orbit_samples(grid: &Grid, center: Point2, radius_m: f64) -> impl Iterator<Item = Point2> {
    let step = 0.5 * grid.dx().min(grid.dy());
    let n = ((std::f64::consts::TAU * radius_m / step).ceil() as usize).clamp(16, 1 << 20);
    (0..n).map(move |k| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        center + nalgebra::Vector2::new(radius_m * a.cos(), radius_m * a.sin())
    })
}

/// The holding pattern at `site` for `hold_s` seconds (its start time is set when
/// the track is timed).
pub fn pattern(terrain: &Grid, site: &OrbitSite, radius_m: f64, hold_s: f64) -> HoldingPattern {
    HoldingPattern {
        center: waypoint(terrain, site.center),
        z: site.z,
        radius_m,
        at_point: site.at_point,
        start_t_s: 0.0,
        hold_s,
    }
}
