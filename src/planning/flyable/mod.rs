//! Flyable tracks: the planner's grid track made into one a fixed-wing aircraft
//! can fly (docs/spec.md §8), in four steps:
//!
//! 1. **Shortcut** ([`shortcut`]): greedily from each kept point, the farthest later
//!    grid point reachable by a straight horizontal segment is kept next, when that
//!    segment is on passable cells at every profile sample (samples at most a cell
//!    apart, `blocked == 0`) and its `J` (`space.polyline_cost`) is at most the `J` of
//!    the grid sub-path it replaces. The surface carries the clearance, so a segment
//!    on it keeps clearance; `J` of the whole track never rises.
//! 2. **Fillet** ([`fillet`]): each corner becomes a circular arc of radius `R`
//!    tangent to both legs (tangent length `R tan(theta / 2)` for a heading change
//!    `theta`). Where the tangent lengths of neighbouring corners (or a corner and an
//!    end) overlap on a leg, the corners are merged: the two corners become one at
//!    the crossing of the outer legs, or one corner is dropped, whichever straight
//!    legs are passable (a further line-of-sight check; `J` may rise here, flyability
//!    first). When nothing fits, the radius is shrunk to what the legs allow and the
//!    constraint report names the violation. Every arc is sampled and checked for
//!    passable cells; an arc that is not is shrunk (halved, down to the bare corner)
//!    and the report shows the smaller radius.
//! 3. **Profile** ([`profile`]): legs are sampled at most one cell apart, arcs at at
//!    most one cell and 5 degrees per step; `z = surface.height_at`, then the chord
//!    between samples is lifted where it dips below `clearance` over the fused
//!    terrain (its lowest point found exactly by
//!    [`constraints::ground_above_chord`]), then a forward pass (`z_i >= z_{i-1} - tan(climb) ds`, the dive limit)
//!    and a backward pass (`z_i >= z_{i+1} - tan(climb) ds`, the climb limit) that only
//!    raise `z`: climb and dive hold on the 3D track and clearance only grows.
//! 4. **Route** ([`route`]): the start, one corner per arc (the corner of its legs,
//!    its radius, the arc's middle point) and the target; at most `L / (2R) + 2`
//!    entries (`L` the flown horizontal length): beyond that the corners with the
//!    smallest heading change are dropped. Route altitudes are raised so that the
//!    straight 3D chord between consecutive route points is never below the flown
//!    track and never steeper than the climb limit.
//!
//! Beside these four steps the curvature-aware search ([`lattice`], docs/spec.md §8)
//! makes a second candidate; [`track`] flies the better of the two.
//!
//! Every loop over the input polls the [`RunControl`].

pub mod airspace;
pub mod constraints;
pub mod corridor;
pub mod fillet;
pub mod headings;
pub mod joins;
pub mod lattice;
pub mod lattice_grid;
pub mod profile;
pub mod route;
pub mod shortcut;
pub mod track;

use crate::planning::flyable::constraints::Limits;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::space::PlanningSpace;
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
    ctl.checkpoint()?;
    let short = shortcut::shortcut(space, grid, ctl)?;
    let corners = fillet::fit_corners(space, &short, turn_radius_m, ctl)?;
    let sampled = profile::sample(space, &corners, ctl)?;
    let z = profile::altitudes(space, &sampled.points, limits, ctl)?;
    let route = route::route(&sampled, &z, turn_radius_m, limits, ctl)?;
    Ok(FlownTrack { points: sampled.points, z, route })
}
