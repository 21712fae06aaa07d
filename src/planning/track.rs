//! One UAV's track from its planner's output: the grid track, its flyable form
//! ([`super::flyable`]), positions on Earth, costs and the constraint report.

use std::collections::BTreeMap;
use std::time::Instant;

use super::constraints::{ConstraintReport, Limits, check_track};
use super::control::{Canceled, RunControl};
use super::flyable::{FlownTrack, make_flyable};
use super::mission::{Mission, UavSpec, turn_radius_m};
use super::planners::UavPlan;
use super::result::{RoutePoint, Track, TrackPoint, Waypoint};
use super::space::PlanningSpace;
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

/// A track point at `p` with altitude `z`: its position on Earth through the
/// terrain's [`Georef::lat_lon_of`](crate::terrain::grid::Georef::lat_lon_of) and its height
/// above the raw DEM `terrain` (bilinear). Its time is set by the fleet stage.
pub fn track_point(terrain: &Grid, p: Point2, z: f64) -> TrackPoint {
    let position = terrain.georef.lat_lon_of(p);
    let ground = terrain.sample(p).unwrap_or(z);
    TrackPoint {
        x: p.x,
        y: p.y,
        z,
        lat: position.map(|l| l.0),
        lon: position.map(|l| l.1),
        agl_m: z - ground,
        t_s: 0.0,
    }
}

/// A planar point with its position on Earth (when the terrain has one).
pub fn waypoint(terrain: &Grid, p: Point2) -> Waypoint {
    let position = terrain.georef.lat_lon_of(p);
    Waypoint { x: p.x, y: p.y, lat: position.map(|l| l.0), lon: position.map(|l| l.1) }
}

/// The straight 3D distance between two track points, metres.
pub fn distance_3d(a: &TrackPoint, b: &TrackPoint) -> f64 {
    ((b.x - a.x).powi(2) + (b.y - a.y).powi(2) + (b.z - a.z).powi(2)).sqrt()
}

/// 3D length along track points, metres.
pub fn length_3d(points: &[TrackPoint]) -> f64 {
    points.windows(2).map(|w| distance_3d(&w[0], &w[1])).sum()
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
/// [`super::fleet::fly_fleet`].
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
