//! One UAV's track from its planner's output: the grid track, its flyable form
//! ([`crate::planning::flyable`]), positions on Earth, costs and the constraint report.

use std::collections::BTreeMap;
use std::time::Instant;

use super::constraints::{Limits, check_track};
use crate::planning::flyable::airspace::check_zones;
use crate::planning::flyable::headings::{EndHeadings, check_end_headings};
use crate::planning::flyable::lattice::{LatticeFlight, fly_lattice};
use crate::planning::flyable::lattice_grid::{LatticeBudget, LatticeReach};
use crate::planning::flyable::{FlownTrack, make_flyable};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::{Algorithm, Mission, NoFlyZone, UavSpec, turn_radius_in_wind_m};
use crate::planning::model::report::{ConstraintReport, FlownCandidate, FlyableMethod, FlyableReport, TrackCost};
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

/// The 3D length of the polyline `points` flown on the minimum threat surface,
/// metres: the grid track's length needs only its planar points and their surface
/// heights (no position on Earth, no ground height: those are for the flown track's
/// points).
pub fn length_on_surface(space: &PlanningSpace, points: &[Point2]) -> f64 {
    let z: Vec<f64> = points.iter().map(|p| space.surface.height_at(*p)).collect();
    (points.windows(2).zip(z.windows(2)))
        .map(|(p, z)| ((p[1].x - p[0].x).powi(2) + (p[1].y - p[0].y).powi(2) + (z[1] - z[0]).powi(2)).sqrt())
        .sum()
}

/// The limits of the mission for a UAV flying at airspeed `speed_mps`: its turn
/// radius at its largest ground speed in the mission's wind (the airspeed in calm
/// air, [`turn_radius_in_wind_m`]) is the minimum radius checked.
pub fn limits_at(mission: &Mission, speed_mps: f64) -> Limits {
    let c = &mission.constraints;
    Limits {
        clearance_m: c.clearance_m,
        max_climb_deg: c.max_climb_deg,
        max_turn_deg: c.max_turn_deg,
        min_turn_radius_m: Some(turn_radius_in_wind_m(speed_mps, c, &mission.wind)),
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
    let grid_length_m = length_on_surface(space, &grid);
    ctl.checkpoint()?;
    let limits = limits_at(mission, uav.speed_mps.max);
    let radius = limits.min_turn_radius_m.unwrap_or(0.0);
    let headings = EndHeadings { start_deg: uav.start_heading_deg, arrival_deg: mission.approach_heading_deg };
    let reach = if mission.planner.algorithm == Algorithm::Optimal {
        LatticeReach::Reference
    } else {
        LatticeReach::AroundTrack
    };
    let flight = Flight { space, terrain, limits: &limits, headings: &headings, zones: &mission.no_fly_zones, ctl };
    let (flown, flyable) = flight.best(&plan.cells, &grid, (start, goal), radius, reach)?;
    let Candidate { track: FlownTrack { route, .. }, points, constraints, cost } = flown;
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
        flyable: Some(flyable),
        timings_ms,
    })
}

/// A flown track that competes for the UAV, measured.
struct Candidate {
    track: FlownTrack,
    points: Vec<TrackPoint>,
    constraints: ConstraintReport,
    cost: TrackCost,
}

/// What the flyable stage needs of one UAV besides its tracks.
struct Flight<'a> {
    space: &'a PlanningSpace,
    terrain: &'a Grid,
    limits: &'a Limits,
    headings: &'a EndHeadings,
    zones: &'a [NoFlyZone],
    ctl: &'a RunControl<'a>,
}

impl Flight<'_> {
    /// `track` with its points on Earth, its cost and its constraint report (with
    /// the checks of given end headings and of polygon zones).
    fn measure(&self, track: FlownTrack) -> Result<Candidate, Canceled> {
        let cost = self.space.track_cost(&track.points);
        let points: Vec<TrackPoint> =
            track.points.iter().zip(&track.z).map(|(p, &z)| track_point(self.terrain, *p, z)).collect();
        let mut constraints = check_points(self.space, &points, self.limits, self.ctl)?;
        check_end_headings(&mut constraints, &track.points, self.headings);
        check_zones(&mut constraints, &track.points, &track.z, self.zones);
        Ok(Candidate { track, points, constraints, cost })
    }

    /// The flown track (docs/spec.md §8): the fillet track of the grid polyline
    /// `grid` and the lattice track around the grid cells `cells`, the lattice's kept
    /// when its constraint report holds and its `J` is lower (or the fillet's report
    /// does not hold), with the report of both.
    fn best(
        &self,
        cells: &[usize],
        grid: &[Point2],
        ends: (Point2, Point2),
        radius: f64,
        reach: LatticeReach,
    ) -> Result<(Candidate, FlyableReport), Canceled> {
        let fillet = self.measure(make_flyable(self.space, grid, radius, self.limits, self.ctl)?)?;
        let LatticeFlight { track, run } = fly_lattice(
            self.space,
            cells,
            ends,
            radius,
            self.headings,
            (reach, LatticeBudget::DEFAULT),
            self.limits,
            self.ctl,
        )?;
        let lattice = track.map(|t| self.measure(t)).transpose()?;
        let summary = |c: &Candidate| FlownCandidate { cost: c.cost.total, ok: c.constraints.ok };
        let report = FlyableReport {
            method: FlyableMethod::Fillet,
            fillet: summary(&fillet),
            lattice: lattice.as_ref().map(summary),
            lattice_search: run,
        };
        Ok(match lattice {
            Some(l) if l.constraints.ok && (!fillet.constraints.ok || l.cost.total < fillet.cost.total) => {
                (l, FlyableReport { method: FlyableMethod::Lattice, ..report })
            }
            _ => (fillet, report),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::space::surface::{Surface, SurfaceParams};
    use crate::planning::space::threat::ThreatField;

    /// 10 x 10 cells of 30 m on a plane rising 0.5 m a metre eastwards, no clearance
    /// or smoothing (so the surface is the plane).
    fn tilted() -> PlanningSpace {
        let heights = (0..100).map(|k| 0.5 * (30.0 * (k % 10) as f64 + 15.0)).collect();
        let grid = Grid::new(10, 10, 30.0, 30.0, Point2::new(0.0, 0.0), heights).unwrap();
        let params = SurfaceParams { clearance: 0.0, max_climb: 1.0, smoothing_cells: 0, max_altitude: None };
        PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&[], 30.0), 0.5)
    }

    /// A cell path's polyline starts and ends exactly at the given points, with
    /// the centres of the cells between; a path of fewer than two cells is the
    /// straight segment; a repeated point is flown once.
    #[test]
    fn a_cell_path_is_flown_from_the_exact_start_through_the_centres_to_the_exact_goal() {
        let space = tilted();
        let g = &space.surface.fused;
        let (start, goal) = (Point2::new(20.0, 20.0), Point2::new(100.0, 40.0));
        let cells = [g.index(0, 0), g.index(1, 0), g.index(2, 1), g.index(3, 1)];
        let want = vec![start, Point2::new(45.0, 15.0), Point2::new(75.0, 45.0), goal];
        assert_eq!(polyline(&space, &cells, start, goal), want);
        assert_eq!(polyline(&space, &cells[..2], start, goal), vec![start, goal]);
        assert_eq!(polyline(&space, &cells[..1], start, goal), vec![start, goal]);
        assert_eq!(polyline(&space, &[], start, goal), vec![start, goal]);
        assert_eq!(polyline(&space, &cells[..1], start, start), vec![start]);
    }

    /// On the plane rising 0.5 m a metre, 30 m east climbs 15 m and 40 m north
    /// none: the length is `sqrt(30^2 + 15^2) + 40`.
    #[test]
    fn the_grid_track_length_is_measured_in_3d_on_the_surface() {
        let space = tilted();
        let points = [Point2::new(45.0, 45.0), Point2::new(75.0, 45.0), Point2::new(75.0, 85.0)];
        let want = (30.0f64.powi(2) + 15.0f64.powi(2)).sqrt() + 40.0;
        assert!((length_on_surface(&space, &points) - want).abs() < 1e-9, "{}", length_on_surface(&space, &points));
        assert_eq!(length_on_surface(&space, &points[..1]), 0.0);
    }
}
