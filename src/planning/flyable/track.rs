//! One UAV's track from its planner's output: the grid track, its flyable form
//! ([`crate::planning::flyable`]), positions on Earth, costs and the constraint report.

use std::collections::BTreeMap;
use std::time::Instant;

use super::constraints::{Limits, check_track};
use crate::planning::flyable::{FlownTrack, make_flyable};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::{Mission, UavSpec, turn_radius_m};
use crate::planning::model::report::ConstraintReport;
use crate::planning::model::track::{RoutePoint, Track, TrackPoint};
use crate::planning::model::track::{length_3d, track_point, waypoint};
use crate::planning::planners::UavPlan;
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::{Grid, Point2};

/// The polyline of a cell path: the exact start, the cell centres between, and the
/// exact target (so a start off a cell centre is flown from where it is).
pub fn polyline(space: &PlanningSpace, cells: &[usize], start: Point2, goal: Point2) -> Vec<Point2> {
    let mut pts: Vec<Point2> = cells.iter().map(|&c| space.surface.center(c)).collect();
    if pts.len() < 2 {
        pts = vec![start, goal];
    } else {
        pts[0] = start;
        let last = pts.len() - 1;
        pts[last] = goal;
    }
    pts.dedup();
    pts
}

/// The limits of the mission for a UAV flying at `speed_mps`: its turn radius there
/// is the minimum radius checked.
pub fn limits_at(mission: &Mission, speed_mps: f64) -> Limits {
    let c = &mission.constraints;
    Limits {
        clearance_m: c.clearance_m,
        max_climb_deg: c.max_climb_deg,
        max_turn_deg: c.max_turn_deg,
        min_turn_radius_m: Some(turn_radius_m(speed_mps, c.max_bank_deg, c.min_turn_radius_m)),
        max_altitude_m: c.max_altitude_m,
    }
}

/// The constraint report of track points over the fused terrain of `space`.
///
/// # Errors
/// [`Canceled`].
pub fn check_points(
    space: &PlanningSpace,
    points: &[TrackPoint],
    limits: &Limits,
    ctl: &RunControl,
) -> Result<ConstraintReport, Canceled> {
    let planar: Vec<Point2> = points.iter().map(TrackPoint::planar).collect();
    let z: Vec<f64> = points.iter().map(|p| p.z).collect();
    check_track(&planar, &z, &space.surface.fused, limits, ctl)
}

/// The track of one UAV before the fleet stage: flyable at the UAV's maximum speed,
/// with its cost, its grid track's cost and its constraint report (at that speed);
/// polls `ctl` between its passes. `terrain` is the raw DEM (positions on Earth and
/// heights above ground come from it). Times, speed and holding are set by
/// [`crate::planning::fleet::fly_fleet`].
///
/// # Errors
/// [`Canceled`].
#[allow(clippy::too_many_arguments)]
pub fn build_track(
    terrain: &Grid,
    space: &PlanningSpace,
    mission: &Mission,
    uav: &UavSpec,
    plan: UavPlan,
    (start, goal): (Point2, Point2),
    record_timings: bool,
    ctl: &RunControl,
) -> Result<Track, Canceled> {
    let t0 = Instant::now();
    ctl.checkpoint()?;
    let grid = polyline(space, &plan.cells, start, goal);
    let grid_cost = space.track_cost(&grid);
    // Its length needs only the planar points and their surface heights (no
    // position on Earth, no ground height: those are for the flown track's points).
    let grid_z: Vec<f64> = grid.iter().map(|p| space.surface.height_at(*p)).collect();
    let grid_length_m: f64 = (grid.windows(2).zip(grid_z.windows(2)))
        .map(|(p, z)| ((p[1].x - p[0].x).powi(2) + (p[1].y - p[0].y).powi(2) + (z[1] - z[0]).powi(2)).sqrt())
        .sum();
    ctl.checkpoint()?;
    let limits = limits_at(mission, uav.speed_mps.max);
    let radius = limits.min_turn_radius_m.unwrap_or(0.0);
    let FlownTrack { points: flown, z, route } = make_flyable(space, &grid, radius, &limits, ctl)?;
    let cost = space.track_cost(&flown);
    let points: Vec<TrackPoint> = flown.iter().zip(&z).map(|(p, &z)| track_point(terrain, *p, z)).collect();
    let constraints = check_points(space, &points, &limits, ctl)?;
    let route = route
        .iter()
        .map(|c| {
            let w = waypoint(terrain, c.at);
            RoutePoint {
                x: w.x,
                y: w.y,
                z: c.z,
                lat: w.lat,
                lon: w.lon,
                turn_radius_m: c.turn_radius_m,
                at_point: c.point_index,
                t_s: 0.0,
            }
        })
        .collect();
    let mut timings_ms = BTreeMap::new();
    if record_timings {
        timings_ms = plan.timings_ms.into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        timings_ms.insert("flyable".to_string(), t0.elapsed().as_secs_f64() * 1e3);
    }
    Ok(Track {
        uav_id: uav.id.clone(),
        algorithm: mission.planner.algorithm,
        length_m: length_3d(&points),
        points,
        route,
        waypoints: plan.waypoints.into_iter().map(|w| waypoint(terrain, w)).collect(),
        cost,
        grid_cost,
        grid_length_m,
        turn_radius_m: radius,
        speed_mps: uav.speed_mps.max,
        launch_time_s: uav.launch_time_s,
        holding: None,
        threat_exposure_s: Vec::new(),
        end: uav.end,
        constraints,
        convergence: plan.convergence,
        stats: plan.stats,
        expanded_nodes: plan.expanded,
        coarse_to_fine: plan.coarse,
        timings_ms,
    })
}
