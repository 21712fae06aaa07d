//! Flyable tracks: the planner's grid track made into one a fixed-wing aircraft
//! can fly (issue 10): shortcut on the minimum threat surface, corners replaced by
//! arcs of at least the turn radius, projected onto the surface.
//!
//! BASE STUB: returns the grid polyline unchanged, on the surface, with every
//! heading change as a route corner. Replaced by the smoothing.

use super::constraints::Limits;
use super::control::{Canceled, RunControl};
use super::space::PlanningSpace;
use crate::terrain::grid::Point2;

/// A corner (or end) of the flown track that the exports fly to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteCorner {
    /// Planar position (for a turn: the corner of the two straight legs).
    pub at: Point2,
    /// Altitude to fly there, metres.
    pub z: f64,
    /// Radius of the arc flown there; `None` at the ends.
    pub turn_radius_m: Option<f64>,
    /// Index of the flown track point closest to it (its time is that point's).
    pub point_index: usize,
}

/// The flown track of one UAV.
#[derive(Debug, Clone, PartialEq)]
pub struct FlownTrack {
    /// Planar points, from the exact start to the exact target.
    pub points: Vec<Point2>,
    /// Altitude of every point, metres.
    pub z: Vec<f64>,
    /// The route the exports fly: the ends and one corner per turn.
    pub route: Vec<RouteCorner>,
}

/// Makes the grid polyline `grid` flyable with turn radius `turn_radius_m` under
/// `limits` (see the module doc).
///
/// # Errors
/// [`Canceled`] when the flag of `ctl` is set.
pub fn make_flyable(
    space: &PlanningSpace,
    grid: &[Point2],
    turn_radius_m: f64,
    limits: &Limits,
    ctl: &RunControl,
) -> Result<FlownTrack, Canceled> {
    let _ = (turn_radius_m, limits);
    ctl.checkpoint()?;
    let z: Vec<f64> = grid.iter().map(|p| space.surface.height_at(*p)).collect();
    let mut route = Vec::new();
    for i in 0..grid.len() {
        let end = i == 0 || i + 1 == grid.len();
        let turns = !end && {
            let (u, v) = (grid[i] - grid[i - 1], grid[i + 1] - grid[i]);
            u.perp(&v).abs() > 1e-9 * u.norm() * v.norm()
        };
        if end || turns {
            route.push(RouteCorner { at: grid[i], z: z[i], turn_radius_m: None, point_index: i });
        }
    }
    Ok(FlownTrack { points: grid.to_vec(), z, route })
}
