//! The flown track against the polygon no-fly zones themselves (docs/model.md,
//! "No-fly zones"): the cells a polygon touches are impassable where its band
//! applies, and beside that every 3D segment of a candidate track is checked
//! against the polygon and its band, so a track that climbs into a band between
//! cells, or whose profile rose above the surface into one, is caught.

use crate::planning::model::mission::NoFlyZone;
use crate::planning::model::report::{Check, ConstraintReport, Violation};
use crate::terrain::grid::Point2;
use crate::terrain::polygon::Polygon;

/// The name of the check in the constraint report.
pub const CHECK: &str = "no_fly_zones";

/// The part of the segment from `za` to `zb` (altitudes, metres) that lies in the
/// closed band `[floor, ceiling]`, as parameters `0 <= t0 <= t1 <= 1`; `None` when
/// none does.
pub fn in_band((za, zb): (f64, f64), (floor, ceiling): (f64, f64)) -> Option<(f64, f64)> {
    if za == zb {
        return (za >= floor && za <= ceiling).then_some((0.0, 1.0));
    }
    let (ta, tb) = ((floor - za) / (zb - za), (ceiling - za) / (zb - za));
    let (t0, t1) = (ta.min(tb).max(0.0), ta.max(tb).min(1.0));
    (t0 <= t1).then_some((t0, t1))
}

/// Whether the 3D segment `a -> b` (planar point, altitude) enters the zone of
/// `area` and `band`: some point of it inside the polygon at an altitude in the band.
pub fn segment_enters(area: &Polygon, band: (f64, f64), (a, za): (Point2, f64), (b, zb): (Point2, f64)) -> bool {
    in_band((za, zb), band).is_some_and(|(t0, t1)| area.meets_segment(a + (b - a) * t0, a + (b - a) * t1))
}

/// The polygon zones of `zones` with their bands (circle zones are held by their
/// cells alone).
pub fn zone_areas(zones: &[NoFlyZone]) -> Vec<(Polygon, (f64, f64))> {
    zones.iter().filter_map(|zone| Some((zone.area_polygon()?, zone.band()))).collect()
}

/// Whether the closed ring `ring` (a holding orbit's samples), flown level at `z`,
/// enters one of `areas`.
pub fn ring_enters(areas: &[(Polygon, (f64, f64))], ring: &[Point2], z: f64) -> bool {
    let segments = (0..ring.len()).map(|i| (ring[i], ring[(i + 1) % ring.len()]));
    segments.into_iter().any(|(a, b)| areas.iter().any(|(area, band)| segment_enters(area, *band, (a, z), (b, z))))
}

/// Adds the `no_fly_zones` check to `report` when the mission has polygon zones:
/// the number of segments of the track (`points` with altitudes `z`) that enter
/// one (limit 0), and a violation at the first such segment. Circle zones are held
/// by their cells ([`crate::planning::space::surface::Surface`]) and add no check.
/// O(segments x vertices).
pub fn check_zones(report: &mut ConstraintReport, points: &[Point2], z: &[f64], zones: &[NoFlyZone]) {
    let areas = zone_areas(zones);
    if areas.is_empty() {
        return;
    }
    let mut entering = (0..points.len().saturating_sub(1)).filter(|&i| {
        let (a, b) = ((points[i], z[i]), (points[i + 1], z[i + 1]));
        areas.iter().any(|(area, band)| segment_enters(area, *band, a, b))
    });
    let first = entering.next();
    let count = first.map_or(0, |_| 1 + entering.count());
    let holds = count == 0;
    report.checks.push(Check { constraint: CHECK.to_string(), value: Some(count as f64), limit: Some(0.0), holds });
    if let Some(at_point) = first {
        report.violations.push(Violation {
            constraint: CHECK.to_string(),
            limit: 0.0,
            worst: count as f64,
            at_point,
            count,
        });
        report.ok = false;
    }
}

#[cfg(test)]
#[path = "airspace_tests.rs"]
mod tests;
