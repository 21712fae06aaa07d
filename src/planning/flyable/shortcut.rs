//! Greedy line-of-sight shortcut of a grid polyline on the planning surface.

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::space::{PlanningSpace, SegmentCost};
use crate::terrain::grid::Point2;

/// Consecutive refused candidates after which the scan from a kept point stops
/// (bounds the work at O(points * (accepted run + this)) segment profiles).
const MAX_REFUSALS: usize = 16;

/// Relative rounding allowance of the `J` comparison (a collinear shortcut has the
/// sub-path's `J` up to rounding).
const J_TOLERANCE: f64 = 1e-9;

/// Prefix sums of the grid polyline's segment costs: `J` of any sub-path in O(1).
struct Prefix {
    fuel: Vec<f64>,
    height: Vec<f64>,
    threat: Vec<f64>,
}

impl Prefix {
    fn new(segments: &[SegmentCost]) -> Prefix {
        let mut p = Prefix { fuel: vec![0.0], height: vec![0.0], threat: vec![0.0] };
        for s in segments {
            p.fuel.push(p.fuel.last().unwrap_or(&0.0) + s.fuel);
            p.height.push(p.height.last().unwrap_or(&0.0) + s.height);
            p.threat.push(p.threat.last().unwrap_or(&0.0) + s.threat);
        }
        p
    }

    /// `J` of the sub-path from point `i` to point `j`.
    fn cost(&self, space: &PlanningSpace, i: usize, j: usize) -> f64 {
        space.combine(self.fuel[j] - self.fuel[i], self.height[j] - self.height[i], self.threat[j] - self.threat[i])
    }
}

/// Whether the straight segment `a -> b` may replace a sub-path of cost `sub_cost`:
/// every profile sample on a passable cell (`blocked == 0`), every cell it crosses
/// passable ([`passable_line`]) and its `J` not above `sub_cost`.
pub fn acceptable(space: &PlanningSpace, a: Point2, b: Point2, sub_cost: f64) -> bool {
    let s = space.segment(a, b);
    s.blocked == 0
        && space.combine(s.fuel, s.height, s.threat) <= sub_cost + J_TOLERANCE * sub_cost.abs().max(1.0)
        && passable_line(space, a, b)
}

/// Whether every cell the straight segment `a -> b` passes through is passable
/// (a grid traversal, so no corner of an impassable cell is clipped between
/// samples). O(cells crossed).
pub fn passable_line(space: &PlanningSpace, a: Point2, b: Point2) -> bool {
    let s = &space.surface;
    if !s.any_impassable() {
        return true;
    }
    let g = &s.fused;
    let (o, dx, dy) = (g.origin(), g.dx(), g.dy());
    let (ua, va) = ((a.x - o.x) / dx, (a.y - o.y) / dy);
    let (du, dv) = ((b.x - a.x) / dx, (b.y - a.y) / dy);
    let clamp = |x: f64, n: usize| (x.floor().max(0.0) as usize).min(n - 1);
    let (mut c, mut r) = (clamp(ua, g.cols()), clamp(va, g.rows()));
    let end = (clamp(ua + du, g.cols()), clamp(va + dv, g.rows()));
    // Parameter (0..1 along the segment) of the next column and row boundary.
    let next = |x: f64, d: f64| {
        if d > 0.0 {
            (x.floor() + 1.0 - x) / d
        } else if d < 0.0 {
            (x.floor() - x) / d
        } else {
            f64::INFINITY
        }
    };
    let (mut tu, mut tv) = (next(ua, du), next(va, dv));
    let (step_u, step_v) = (1.0 / du.abs(), 1.0 / dv.abs());
    for _ in 0..=end.0.abs_diff(c) + end.1.abs_diff(r) + 2 {
        if !s.is_passable(g.index(c, r)) {
            return false;
        }
        if (c, r) == end {
            return true;
        }
        if tu < tv {
            c = if du > 0.0 { (c + 1).min(g.cols() - 1) } else { c.saturating_sub(1) };
            tu += step_u;
        } else {
            r = if dv > 0.0 { (r + 1).min(g.rows() - 1) } else { r.saturating_sub(1) };
            tv += step_v;
        }
    }
    true
}

/// The shortcut polyline of `grid` (see the module doc of [`super`]): from each kept
/// point, the farthest later point whose straight segment is [`acceptable`] is kept
/// next. The ends are kept; `J` of the result is at most `J` of `grid`. Polls `ctl`
/// once per candidate segment.
///
/// # Errors
/// [`Canceled`].
pub fn shortcut(space: &PlanningSpace, grid: &[Point2], ctl: &RunControl) -> Result<Vec<Point2>, Canceled> {
    if grid.len() <= 2 {
        return Ok(grid.to_vec());
    }
    let segments: Vec<SegmentCost> = grid.windows(2).map(|w| space.segment(w[0], w[1])).collect();
    let prefix = Prefix::new(&segments);
    let mut out = vec![grid[0]];
    let mut i = 0;
    while i + 1 < grid.len() {
        let mut best = i + 1;
        let mut refusals = 0;
        for j in i + 2..grid.len() {
            ctl.checkpoint()?;
            if acceptable(space, grid[i], grid[j], prefix.cost(space, i, j)) {
                best = j;
                refusals = 0;
            } else {
                refusals += 1;
                if refusals == MAX_REFUSALS {
                    break;
                }
            }
        }
        out.push(grid[best]);
        i = best;
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::planning::model::mission::NoFlyZone;
    use crate::planning::space::surface::{Surface, SurfaceParams};
    use crate::planning::space::threat::{Threat, ThreatField};
    use crate::terrain::grid::Grid;

    /// A flat 40 x 40 grid of 30 m cells with the given threats, `beta` 0.5.
    pub(crate) fn flat_space(threats: &[Threat]) -> PlanningSpace {
        zoned_space(threats, &[])
    }

    /// [`flat_space`] with no-fly zones.
    pub(crate) fn zoned_space(threats: &[Threat], zones: &[NoFlyZone]) -> PlanningSpace {
        zoned_space_of(40, threats, zones)
    }

    /// [`zoned_space`] of `n` x `n` cells.
    pub(crate) fn zoned_space_of(n: usize, threats: &[Threat], zones: &[NoFlyZone]) -> PlanningSpace {
        let grid = Grid::new(n, n, 30.0, 30.0, Point2::new(0.0, 0.0), vec![100.0; n * n]).unwrap();
        let params = SurfaceParams { clearance: 50.0, max_climb: 0.5, smoothing_cells: 0, max_altitude: None };
        PlanningSpace::new(Surface::build(grid, &params, zones), ThreatField::new(threats, 30.0), 0.5)
    }

    /// A detour around the point (600, 600): out along y = 75, up along x = 1125.
    fn detour() -> Vec<Point2> {
        let mut pts: Vec<Point2> = (0..36).map(|k| Point2::new(75.0 + 30.0 * k as f64, 75.0)).collect();
        pts.extend((1..36).map(|k| Point2::new(1125.0, 75.0 + 30.0 * k as f64)));
        pts
    }

    #[test]
    fn without_threats_the_detour_becomes_one_straight_segment() {
        let space = flat_space(&[]);
        let short = shortcut(&space, &detour(), &RunControl::unattended()).unwrap();
        assert_eq!(short, vec![Point2::new(75.0, 75.0), Point2::new(1125.0, 1125.0)]);
    }

    #[test]
    fn a_shortcut_through_a_threat_that_raises_j_is_refused() {
        let threat =
            Threat { id: "T".into(), center: Point2::new(600.0, 600.0), radius: 400.0, weight: 50.0, peak: None };
        let space = flat_space(&[threat]);
        let grid = detour();
        let short = shortcut(&space, &grid, &RunControl::unattended()).unwrap();
        let (a, b) = (grid[0], *grid.last().unwrap());
        // The straight segment is shorter but far more threatened: refused.
        assert!(space.track_cost(&[a, b]).total > space.track_cost(&grid).total);
        assert!(short.len() > 2, "{short:?}");
        assert!(space.track_cost(&short).total <= space.track_cost(&grid).total * (1.0 + 1e-9));
        assert!(short.windows(2).all(|w| !acceptable(&space, w[0], w[1], -1.0)));
    }
}
