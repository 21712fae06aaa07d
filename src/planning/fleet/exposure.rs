//! Threat exposure: the time a timed track spends inside each threat's range
//! (horizontal distance below the range radius), integrated exactly.

use crate::planning::model::track::{ThreatExposure, Track};
use crate::planning::space::threat::Threat;
use crate::terrain::grid::Point2;

/// Seconds inside each threat's range, in threat order: along every segment the
/// part of it whose horizontal distance to the centre is below the radius (exact
/// line-circle intersection), flown at the segment's constant ground speed
/// between its times; while holding, the share of the orbit inside the range
/// (exact circle-circle intersection) times `hold_s` (in wind, by angle: the
/// orbit at its mean angular rate, as [`super::timing::Flight`] flies it). O(points * threats).
pub fn threat_exposure(track: &Track, threats: &[Threat]) -> Vec<ThreatExposure> {
    threats.iter().map(|t| ThreatExposure { threat_id: t.id.clone(), exposure_s: exposure_to(track, t) }).collect()
}

fn exposure_to(track: &Track, threat: &Threat) -> f64 {
    let mut total = 0.0;
    for w in track.points.windows(2) {
        let (a, b) = (w[0].planar(), w[1].planar());
        // The hold (if any) sits between the two points' times: leave it out here.
        let flight = segment_flight_time(track, &w[0], &w[1]);
        total += flight * inside_fraction(a, b, threat.center, threat.radius);
    }
    if let Some(h) = track.holding {
        let c = Point2::new(h.center.x, h.center.y);
        total += h.hold_s * orbit_fraction_inside(c, h.radius_m, threat.center, threat.radius);
    }
    total
}

/// The flight time of one segment at the track's speed (its 3D length over the
/// speed; in wind, over the segment's ground speed, `p.groundspeed_mps`).
fn segment_flight_time(
    track: &Track,
    p: &crate::planning::model::track::TrackPoint,
    q: &crate::planning::model::track::TrackPoint,
) -> f64 {
    crate::planning::model::track::distance_3d(p, q) / p.groundspeed_mps.unwrap_or(track.speed_mps)
}

/// The fraction of the segment `a -> b` (by its parameter) strictly inside the
/// disc of centre `c` and radius `r`.
pub fn inside_fraction(a: Point2, b: Point2, c: Point2, r: f64) -> f64 {
    let d = b - a;
    let f = a - c;
    let (qa, qb, qc) = (d.dot(&d), 2.0 * f.dot(&d), f.dot(&f) - r * r);
    if qa == 0.0 {
        return if qc < 0.0 { 1.0 } else { 0.0 };
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc <= 0.0 {
        return 0.0;
    }
    let sq = disc.sqrt();
    let (u0, u1) = ((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa));
    (u1.min(1.0) - u0.max(0.0)).max(0.0)
}

/// The fraction of the circle of centre `o`, radius `big_r` inside the disc of
/// centre `c`, radius `r`.
pub fn orbit_fraction_inside(o: Point2, big_r: f64, c: Point2, r: f64) -> f64 {
    let d = (o - c).norm();
    if d >= big_r + r || d + r <= big_r {
        return 0.0;
    }
    if d + big_r <= r {
        return 1.0;
    }
    let cos_half = ((d * d + big_r * big_r - r * r) / (2.0 * d * big_r)).clamp(-1.0, 1.0);
    cos_half.acos() / std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chord_through_the_centre_is_inside_for_its_diameter() {
        let c = Point2::new(0.0, 0.0);
        let f = inside_fraction(Point2::new(-100.0, 0.0), Point2::new(100.0, 0.0), c, 50.0);
        assert!((f - 0.5).abs() < 1e-12, "{f}");
        assert_eq!(inside_fraction(Point2::new(-100.0, 60.0), Point2::new(100.0, 60.0), c, 50.0), 0.0);
        assert_eq!(inside_fraction(Point2::new(-10.0, 0.0), Point2::new(10.0, 0.0), c, 50.0), 1.0);
    }

    #[test]
    fn an_orbit_through_the_threat_centre_is_a_third_inside_when_radii_match() {
        // Two equal circles, each through the other's centre: the arc inside spans 120 degrees.
        let f = orbit_fraction_inside(Point2::new(0.0, 0.0), 100.0, Point2::new(100.0, 0.0), 100.0);
        assert!((f - 1.0 / 3.0).abs() < 1e-12, "{f}");
        assert_eq!(orbit_fraction_inside(Point2::new(0.0, 0.0), 100.0, Point2::new(500.0, 0.0), 100.0), 0.0);
    }
}
