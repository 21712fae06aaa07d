//! Sampling of the filleted track and its altitude profile on the surface.

use super::fillet::{Corners, arc_points, fillet};
use crate::planning::flyable::constraints::{Limits, ground_above_chord};
use crate::planning::model::control::{CANCEL_POLL_SAMPLES, Canceled, RunControl};
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::Point2;

/// One flown arc, for the route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcMark {
    /// The corner of its two legs.
    pub corner: Point2,
    /// Its radius (0 for a corner kept sharp).
    pub radius: f64,
    /// Absolute heading change, radians.
    pub turn: f64,
    /// Index of its middle sample in the track.
    pub mid_index: usize,
}

/// The planar samples of a flown track and its arcs.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    /// The samples, from the start to the target.
    pub points: Vec<Point2>,
    /// Its arcs in order.
    pub arcs: Vec<ArcMark>,
}

fn push_leg(out: &mut Vec<Point2>, to: Point2, step: f64) {
    let from = *out.last().unwrap_or(&to);
    let n = ((to - from).norm() / step).ceil() as usize;
    for k in 1..=n {
        out.push(from + (to - from) * (k as f64 / n as f64));
    }
}

/// Samples the legs (at most `cell` apart) and arcs (at most a cell and 5 degrees
/// apart) of `c`. Polls `ctl` once per corner.
///
/// # Errors
/// [`Canceled`].
pub fn sample(space: &PlanningSpace, c: &Corners, ctl: &RunControl) -> Result<Sampled, Canceled> {
    let step = space.surface.fused.dx().min(space.surface.fused.dy());
    let p = &c.points;
    let Some(&first) = p.first() else { return Ok(Sampled { points: Vec::new(), arcs: Vec::new() }) };
    let mut points = vec![first];
    let mut arcs = Vec::new();
    for i in 1..p.len().saturating_sub(1) {
        ctl.checkpoint()?;
        let f = fillet(p[i - 1], p[i], p[i + 1], c.radii[i]);
        push_leg(&mut points, f.enter, step);
        let arc_start = points.len();
        if c.radii[i] > 0.0 {
            points.extend(arc_points(&f, step));
        } else if points.last() != Some(&p[i]) {
            points.push(p[i]);
        }
        let mid_index = (arc_start - 1 + points.len() - 1) / 2;
        arcs.push(ArcMark { corner: p[i], radius: c.radii[i], turn: f.turn.abs(), mid_index });
    }
    if let Some(&end) = p.last()
        && p.len() > 1
    {
        push_leg(&mut points, end, step);
    }
    Ok(Sampled { points, arcs })
}

/// Raises `z` by a forward pass (`z_i >= z_{i-1} - slope ds`) and a backward pass
/// (`z_i >= z_{i+1} - slope ds`) over horizontal positions `points`: afterwards no
/// segment climbs or dives steeper than `slope`, and no altitude was lowered.
pub fn limit_slopes(points: &[Point2], z: &mut [f64], slope: f64) {
    for i in 1..z.len() {
        let ds = (points[i] - points[i - 1]).norm();
        z[i] = z[i].max(z[i - 1] - slope * ds);
    }
    for i in (0..z.len().saturating_sub(1)).rev() {
        let ds = (points[i + 1] - points[i]).norm();
        z[i] = z[i].max(z[i + 1] - slope * ds);
    }
}

/// The altitudes of the track samples `points` (see the module doc of [`super`]):
/// on the surface, lifted where a chord dips below the clearance over the fused
/// terrain, then slope-limited by raising. Polls `ctl` every
/// [`CANCEL_POLL_SAMPLES`] samples.
///
/// # Errors
/// [`Canceled`].
pub fn altitudes(
    space: &PlanningSpace,
    points: &[Point2],
    limits: &Limits,
    ctl: &RunControl,
) -> Result<Vec<f64>, Canceled> {
    let mut z: Vec<f64> = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        if i % CANCEL_POLL_SAMPLES == 0 {
            ctl.checkpoint()?;
        }
        z.push(space.surface.height_at(p));
    }
    let ground = &space.surface.fused;
    for i in 0..points.len().saturating_sub(1) {
        if i % CANCEL_POLL_SAMPLES == 0 {
            ctl.checkpoint()?;
        }
        let above = ground_above_chord(ground, (points[i], z[i]), (points[i + 1], z[i + 1]));
        let deficit = above.map_or(0.0, |h| h + limits.clearance_m);
        if deficit > 0.0 {
            z[i] += deficit;
            z[i + 1] += deficit;
        }
    }
    let slope = limits.max_climb_deg.to_radians().tan();
    limit_slopes(points, &mut z, slope);
    Ok(z)
}
