//! The route of a flown track: its ends and one corner per turn, then altitude
//! points on the straight legs where the profile departs from the chord between the
//! route points around it by more than 5 m, above or below (the point of the largest
//! departure first, while the count allows: Douglas-Peucker on the profile), with
//! altitudes whose straight 3D chords stay above the flown track
//! within the climb limit. The altitude points let the exported route follow the
//! terrain as the flown track does instead of flying each leg at the height of its
//! highest ground.

use super::RouteCorner;
use super::profile::{ArcMark, Sampled, limit_slopes};
use crate::planning::flyable::constraints::Limits;
use crate::planning::model::control::{Canceled, RunControl};
use crate::terrain::grid::Point2;

/// The most route entries a flown track of horizontal length `length` may have at
/// turn radius `radius`: one per `2 R` plus the ends.
pub fn max_entries(length: f64, radius: f64) -> usize {
    if radius > 0.0 { (length / (2.0 * radius)).floor() as usize + 2 } else { usize::MAX }
}

/// Altitude of the chord `a -> b` (altitudes `za`, `zb`) over the horizontal
/// projection of `p` onto it (clamped to the chord).
pub fn chord_altitude(a: Point2, za: f64, b: Point2, zb: f64, p: Point2) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 { ((p - a).dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    za + (zb - za) * t
}

/// Drops the corners with the smallest heading change until `arcs` fits in
/// `keep` entries.
fn fewest_arcs(arcs: &[ArcMark], keep: usize) -> Vec<ArcMark> {
    let mut arcs = arcs.to_vec();
    while arcs.len() > keep {
        let Some(i) = (0..arcs.len()).min_by(|&a, &b| arcs[a].turn.total_cmp(&arcs[b].turn)) else { break };
        arcs.remove(i);
    }
    arcs
}

/// Departure of the flown profile from a route chord (above or below) below which no
/// altitude point is added, metres.
const ALTITUDE_POINT_MIN_EXCESS_M: f64 = 5.0;

/// Whether sample `k` lies on a straight leg (its neighbours are collinear with it).
fn on_straight_leg(points: &[Point2], k: usize) -> bool {
    if k == 0 || k + 1 >= points.len() {
        return false;
    }
    let (u, v) = (points[k] - points[k - 1], points[k + 1] - points[k]);
    u.perp(&v).abs() <= 1e-9 * u.norm() * v.norm() && u.dot(&v) > 0.0
}

/// Adds altitude points (see the module doc) to `route` until it has `max` entries
/// or no leg's profile departs [`ALTITUDE_POINT_MIN_EXCESS_M`] from its chord.
#[allow(clippy::needless_range_loop)] // `k` indexes the altitudes and the samples alike
fn add_altitude_points(
    s: &Sampled,
    z: &[f64],
    route: &mut Vec<RouteCorner>,
    max: usize,
    ctl: &RunControl,
) -> Result<(), Canceled> {
    while route.len() < max {
        ctl.checkpoint()?;
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..route.len() - 1 {
            let (a, b) = (route[i], route[i + 1]);
            for k in a.point_index + 1..b.point_index {
                let excess = (z[k] - chord_altitude(a.at, a.z, b.at, b.z, s.points[k])).abs();
                if excess > best.map_or(ALTITUDE_POINT_MIN_EXCESS_M, |b| b.0) && on_straight_leg(&s.points, k) {
                    best = Some((excess, i + 1, k));
                }
            }
        }
        let Some((_, at, k)) = best else { break };
        route.insert(at, RouteCorner { at: s.points[k], z: z[k], turn_radius_m: None, point_index: k });
    }
    Ok(())
}

/// The route of the sampled track `s` with altitudes `z` (see the module doc of
/// [`super`]). Polls `ctl` once per route leg.
///
/// # Errors
/// [`Canceled`].
pub fn route(
    s: &Sampled,
    z: &[f64],
    radius: f64,
    limits: &Limits,
    ctl: &RunControl,
) -> Result<Vec<RouteCorner>, Canceled> {
    let (Some(&start), Some(&end)) = (s.points.first(), s.points.last()) else { return Ok(Vec::new()) };
    let last = s.points.len() - 1;
    let length: f64 = s.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let keep = max_entries(length, radius).saturating_sub(2);
    let mut route = vec![RouteCorner { at: start, z: z[0], turn_radius_m: None, point_index: 0 }];
    for a in fewest_arcs(&s.arcs, keep) {
        route.push(RouteCorner {
            at: a.corner,
            z: z[a.mid_index],
            turn_radius_m: Some(a.radius),
            point_index: a.mid_index,
        });
    }
    if last > 0 {
        route.push(RouteCorner { at: end, z: z[last], turn_radius_m: None, point_index: last });
    }
    add_altitude_points(s, z, &mut route, keep + 2, ctl)?;
    for i in 0..route.len().saturating_sub(1) {
        ctl.checkpoint()?;
        let (a, b) = (route[i], route[i + 1]);
        let deficit = (a.point_index..=b.point_index)
            .map(|k| z[k] - chord_altitude(a.at, a.z, b.at, b.z, s.points[k]))
            .fold(0.0, f64::max);
        route[i].z += deficit;
        route[i + 1].z += deficit;
    }
    let at: Vec<Point2> = route.iter().map(|c| c.at).collect();
    let mut heights: Vec<f64> = route.iter().map(|c| c.z).collect();
    limit_slopes(&at, &mut heights, limits.max_climb_deg.to_radians().tan());
    for (c, h) in route.iter_mut().zip(heights) {
        c.z = h;
    }
    Ok(route)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The highest the route flies above the track: its chord over every sample
    /// minus the sample's altitude.
    #[allow(clippy::needless_range_loop)] // `k` indexes the altitudes and the samples alike
    fn overshoot(s: &Sampled, z: &[f64], route: &[RouteCorner]) -> f64 {
        let mut worst: f64 = 0.0;
        for w in route.windows(2) {
            for k in w[0].point_index..=w[1].point_index {
                let chord = chord_altitude(w[0].at, w[0].z, w[1].at, w[1].z, s.points[k]);
                assert!(chord >= z[k] - 1e-9, "the chord dips below the track at sample {k}");
                worst = worst.max(chord - z[k]);
            }
        }
        worst
    }

    #[test]
    fn a_straight_leg_over_a_hill_gets_altitude_points_instead_of_flying_at_the_hilltop() {
        // 2 km straight east, a 200 m hill in the middle (gentle: 3 degrees at most).
        let points: Vec<Point2> = (0..=200).map(|i| Point2::new(10.0 * i as f64, 0.0)).collect();
        let z: Vec<f64> = points.iter().map(|p| 100.0 + 200.0 * (-((p.x - 1000.0) / 400.0).powi(2)).exp()).collect();
        let s = Sampled { points, arcs: Vec::new() };
        let limits = Limits {
            clearance_m: 50.0,
            max_climb_deg: 30.0,
            max_turn_deg: 60.0,
            min_turn_radius_m: None,
            max_altitude_m: None,
        };
        let route = route(&s, &z, 100.0, &limits, &RunControl::unattended()).unwrap();
        // Without altitude points the one chord would fly 200 m above both ends.
        assert!(route.len() > 2 && route.len() <= max_entries(2000.0, 100.0), "{} points", route.len());
        assert!(route.iter().all(|c| c.turn_radius_m.is_none()));
        let worst = overshoot(&s, &z, &route);
        assert!(worst <= 2.0 * ALTITUDE_POINT_MIN_EXCESS_M, "the route flies {worst} m above the track");
        // With room for the ends only, the chord is raised over the hill instead.
        let tight = super::route(&s, &z, 2000.0, &limits, &RunControl::unattended()).unwrap();
        assert_eq!(tight.len(), 2);
        assert!(overshoot(&s, &z, &tight) >= 199.0);
    }
}
