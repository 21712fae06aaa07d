//! Corner fillets: circular arcs tangent to both legs of a corner, and the fitting
//! of neighbouring corners whose tangent lengths overlap on a leg.

use super::shortcut::passable_line;
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::Point2;

/// Heading changes below this (radians) are not corners.
const STRAIGHT: f64 = 1e-9;

/// Halvings of an arc's radius tried before the bare corner is kept.
const SHRINK_STEPS: usize = 6;

/// Largest heading change between two arc samples, degrees.
pub const MAX_ARC_STEP_DEG: f64 = 5.0;

/// A polyline whose interior points are corners flown as arcs.
#[derive(Debug, Clone, PartialEq)]
pub struct Corners {
    /// The ends and the corners (the crossings of the straight legs).
    pub points: Vec<Point2>,
    /// Arc radius at every point (0 at the ends and at corners kept sharp).
    pub radii: Vec<f64>,
}

/// The fillet of the corner `at` between the leg arriving from `from` and the one
/// leaving to `to`, with radius `r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fillet {
    /// Tangent point on the arriving leg.
    pub enter: Point2,
    /// Tangent point on the leaving leg.
    pub exit: Point2,
    /// Centre of the arc.
    pub center: Point2,
    /// Signed heading change, radians (positive: a left turn).
    pub turn: f64,
    /// Radius.
    pub radius: f64,
}

/// Signed heading change at `at` between the legs `from -> at` and `at -> to`.
pub fn heading_change(from: Point2, at: Point2, to: Point2) -> f64 {
    let (u, v) = (at - from, to - at);
    u.perp(&v).atan2(u.dot(&v))
}

/// Length of each tangent of a fillet of radius `r` at a heading change `turn`.
pub fn tangent_length(r: f64, turn: f64) -> f64 {
    r * (turn.abs() / 2.0).tan()
}

/// The fillet of radius `r` at corner `at` (see [`Fillet`]).
pub fn fillet(from: Point2, at: Point2, to: Point2, r: f64) -> Fillet {
    let turn = heading_change(from, at, to);
    let (u, w) = ((at - from).normalize(), (to - at).normalize());
    let t = tangent_length(r, turn);
    let enter = at - u * t;
    let left = Point2::new(-u.y, u.x);
    let normal = if turn >= 0.0 { left } else { -left };
    Fillet { enter, exit: at + w * t, center: enter + normal * r, turn, radius: r }
}

/// Points of the arc of `f` after its entry point, up to and including its exit:
/// at most `step` metres and [`MAX_ARC_STEP_DEG`] apart.
pub fn arc_points(f: &Fillet, step: f64) -> Vec<Point2> {
    let sweep = f.turn.abs();
    let n = ((sweep / MAX_ARC_STEP_DEG.to_radians()).max(sweep * f.radius / step).ceil() as usize).max(1);
    let start = f.enter - f.center;
    (1..=n)
        .map(|k| {
            let a = f.turn * k as f64 / n as f64;
            let (s, c) = a.sin_cos();
            f.center + Point2::new(c * start.x - s * start.y, s * start.x + c * start.y)
        })
        .collect()
}

/// Whether the straight segment `a -> b` crosses passable cells only.
fn clear(space: &PlanningSpace, a: Point2, b: Point2) -> bool {
    space.surface.profile(a, b).1 == 0 && passable_line(space, a, b)
}

/// Whether the flown chords of the arc of `f` cross passable cells only.
fn arc_clear(space: &PlanningSpace, f: &Fillet, step: f64) -> bool {
    let mut from = f.enter;
    arc_points(f, step).into_iter().all(|p| {
        let ok = passable_line(space, from, p);
        from = p;
        ok
    })
}

/// Tangent length of point `i` of `c` (0 at the ends).
fn tangent_at(c: &Corners, i: usize) -> f64 {
    if i == 0 || i + 1 == c.points.len() {
        return 0.0;
    }
    tangent_length(c.radii[i], heading_change(c.points[i - 1], c.points[i], c.points[i + 1]))
}

/// The first leg `k -> k + 1` on which the tangents of its two ends overlap.
fn overlapping_leg(c: &Corners) -> Option<usize> {
    (0..c.points.len() - 1).find(|&k| {
        let len = (c.points[k + 1] - c.points[k]).norm();
        tangent_at(c, k) + tangent_at(c, k + 1) > len * (1.0 + 1e-12)
    })
}

/// The crossing of the line through `a -> b` (ahead of `b`) with the line through
/// `d -> c` (ahead of `c`), when both lie ahead.
fn crossing(a: Point2, b: Point2, c: Point2, d: Point2) -> Option<Point2> {
    let (u, w) = (b - a, c - d);
    let den = u.perp(&w);
    if den.abs() < 1e-12 * u.norm() * w.norm() {
        return None;
    }
    let s = (d - b).perp(&w) / den;
    let t = (d - b).perp(&u) / den;
    (s > 0.0 && t > 0.0).then(|| b + u * s)
}

/// Tries to remove the overlap on leg `k -> k + 1` by merging its two corners into
/// one at the crossing of the outer legs, or by dropping one of them; each new leg
/// must be passable. Returns whether `c` changed.
fn merge(space: &PlanningSpace, c: &mut Corners, k: usize, radius: f64) -> bool {
    let (p, n) = (&c.points, c.points.len());
    if k >= 1
        && k + 2 < n
        && let Some(q) = crossing(p[k - 1], p[k], p[k + 1], p[k + 2])
        && clear(space, p[k - 1], q)
        && clear(space, q, p[k + 2])
    {
        c.points.splice(k..k + 2, [q]);
        c.radii.splice(k..k + 2, [radius]);
        return true;
    }
    // Drop the corner with the smaller heading change first.
    let mut candidates: Vec<usize> = [k, k + 1].into_iter().filter(|&i| i >= 1 && i + 1 < n).collect();
    candidates.sort_by(|&a, &b| {
        let turn = |i: usize| heading_change(p[i - 1], p[i], p[i + 1]).abs();
        turn(a).total_cmp(&turn(b))
    });
    for i in candidates {
        if clear(space, c.points[i - 1], c.points[i + 1]) {
            c.points.remove(i);
            c.radii.remove(i);
            return true;
        }
    }
    false
}

/// Shrinks the radii of the two ends of leg `k` so that their tangents just fit.
fn shrink_to_fit(c: &mut Corners, k: usize) {
    let len = (c.points[k + 1] - c.points[k]).norm();
    let need = tangent_at(c, k) + tangent_at(c, k + 1);
    let f = len / need;
    c.radii[k] *= f;
    c.radii[k + 1] *= f;
}

/// Drops interior points where the heading does not change.
fn without_straight_points(points: &[Point2]) -> Vec<Point2> {
    let mut out: Vec<Point2> = Vec::with_capacity(points.len());
    for (i, &p) in points.iter().enumerate() {
        if out.last().is_some_and(|&q| (p - q).norm() == 0.0) {
            continue;
        }
        let straight =
            i + 1 < points.len() && out.last().is_some_and(|&q| heading_change(q, p, points[i + 1]).abs() < STRAIGHT);
        if !straight {
            out.push(p);
        }
    }
    out
}

/// Fits a fillet of radius `radius` at every corner of `points` (see the module doc
/// of [`super`]): merges corners whose tangents overlap, shrinks radii where nothing
/// else fits, and shrinks arcs that leave the passable cells. Polls `ctl` once per
/// fitting step and per corner.
///
/// # Errors
/// [`Canceled`].
pub fn fit_corners(
    space: &PlanningSpace,
    points: &[Point2],
    radius: f64,
    ctl: &RunControl,
) -> Result<Corners, Canceled> {
    let points = without_straight_points(points);
    let n = points.len();
    let mut radii = vec![radius; n];
    if let (Some(first), Some(last)) = (radii.first_mut(), n.checked_sub(1)) {
        *first = 0.0;
        radii[last] = 0.0;
    }
    let mut c = Corners { points, radii };
    if c.points.len() < 3 {
        return Ok(c);
    }
    // Each step removes a point or makes one leg fit for good (radii only shrink).
    for _ in 0..4 * n + 4 {
        ctl.checkpoint()?;
        let Some(k) = overlapping_leg(&c) else { break };
        if !merge(space, &mut c, k, radius) {
            shrink_to_fit(&mut c, k);
        }
    }
    let step = space.surface.fused.dx().min(space.surface.fused.dy());
    for i in 1..c.points.len() - 1 {
        ctl.checkpoint()?;
        let (from, at, to) = (c.points[i - 1], c.points[i], c.points[i + 1]);
        let mut tries = 0;
        while c.radii[i] > 0.0 {
            let f = fillet(from, at, to, c.radii[i]);
            if arc_clear(space, &f, step) {
                break;
            }
            tries += 1;
            c.radii[i] = if tries > SHRINK_STEPS { 0.0 } else { c.radii[i] / 2.0 };
        }
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::flyable::shortcut::tests::{flat_space, zoned_space};
    use crate::planning::model::mission::NoFlyZone;
    use crate::terrain::grid::Xy;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9 * a.abs().max(b.abs()).max(1.0)
    }

    fn heading(v: Point2) -> f64 {
        v.y.atan2(v.x)
    }

    #[test]
    fn a_fillet_touches_both_legs_at_its_tangent_points_with_its_radius() {
        // A left turn of 60 degrees at (500, 100).
        let (from, at) = (Point2::new(100.0, 100.0), Point2::new(500.0, 100.0));
        let to = at + Point2::new(60f64.to_radians().cos(), 60f64.to_radians().sin()) * 400.0;
        let f = fillet(from, at, to, 200.0);
        assert!(close(f.turn, 60f64.to_radians()));
        let t = 200.0 * 30f64.to_radians().tan();
        assert!(close((f.enter - at).norm(), t) && close((f.exit - at).norm(), t));
        assert!(close(f.enter.y, 100.0) && f.enter.x < at.x);
        // The centre is the radius away from both tangent points, perpendicular to each leg.
        assert!(close((f.center - f.enter).norm(), 200.0) && close((f.center - f.exit).norm(), 200.0));
        assert!(close((f.center - f.enter).dot(&(at - from)), 0.0));
        assert!(close((f.center - f.exit).dot(&(to - at)), 0.0));
        assert!(f.center.y > 100.0, "left turn: centre on the left");
    }

    #[test]
    fn arc_samples_lie_on_the_circle_and_the_heading_turns_smoothly() {
        let (from, at, to) = (Point2::new(0.0, 0.0), Point2::new(1000.0, 0.0), Point2::new(1000.0, -1000.0));
        let f = fillet(from, at, to, 300.0);
        assert!(close(f.turn, -90f64.to_radians()));
        let arc = arc_points(&f, 30.0);
        assert!(close((*arc.last().unwrap() - f.exit).norm(), 0.0));
        assert!(arc.iter().all(|p| close((p - f.center).norm(), 300.0)));
        let mut pts = vec![from, f.enter];
        pts.extend(&arc);
        pts.push(to);
        let headings: Vec<f64> = pts.windows(2).map(|w| heading(w[1] - w[0])).collect();
        for w in headings.windows(2) {
            let d = (w[1] - w[0] + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
            assert!(d <= 0.0 && d.abs() <= MAX_ARC_STEP_DEG.to_radians() + 1e-12, "heading step {d}");
        }
        // Entering and leaving along the legs: the chords from the tangent points
        // turn by half a step at most.
        assert!((heading(arc[0] - f.enter)).abs() <= MAX_ARC_STEP_DEG.to_radians() / 2.0 + 1e-12);
    }

    #[test]
    fn corners_too_close_for_their_tangents_are_merged_at_the_crossing_of_the_outer_legs() {
        let space = flat_space(&[]);
        // Two left turns of 45 degrees, 60 m apart: each needs 124 m of tangent at R = 300.
        let pts = [
            Point2::new(75.0, 75.0),
            Point2::new(500.0, 75.0),
            Point2::new(542.4264, 117.4264),
            Point2::new(542.4264, 1000.0),
        ];
        let c = fit_corners(&space, &pts, 300.0, &RunControl::unattended()).unwrap();
        assert_eq!(c.points.len(), 3, "{c:?}");
        assert!(close(c.points[1].y, 75.0) && (c.points[1].x - 542.4264).abs() < 1e-6);
        assert_eq!(c.radii, vec![0.0, 300.0, 0.0]);
    }

    #[test]
    fn a_corner_without_room_keeps_a_smaller_radius() {
        // A zone across the straight way from the start to the end: the corner stays.
        let zone = NoFlyZone::circle(Xy { x: 100.0, y: 600.0 }, 60.0);
        let space = zoned_space(&[], &[zone]);
        // A 90 degree turn 100 m after the start: the tangent fits only at R = 100.
        let pts = [Point2::new(75.0, 75.0), Point2::new(175.0, 75.0), Point2::new(175.0, 1000.0)];
        let c = fit_corners(&space, &pts, 300.0, &RunControl::unattended()).unwrap();
        assert_eq!(c.points.len(), 3);
        assert!(close(c.radii[1], 100.0), "{:?}", c.radii);
    }
}
