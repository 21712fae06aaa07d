//! Given start and arrival headings (`uavs[].start_heading_deg`,
//! `approach_heading_deg`): degrees clockwise from the terrain's grid north, and
//! their checks in the constraint report (docs/spec.md §8).
//!
//! A flown track leaves on the heading of its first segment and arrives on that of
//! its last. The curvature-aware search flies the nearest of its 16 headings (at
//! most 13.3 degrees off on square cells), so a given heading holds within
//! [`HEADING_TOLERANCE_DEG`]; the check is `start_heading` (`approach_heading`), its
//! value the flown heading's difference from the given one, degrees.

use crate::planning::model::report::{Check, ConstraintReport, Violation};
use crate::terrain::grid::Point2;

/// How far the flown heading may be from a given one, degrees.
pub const HEADING_TOLERANCE_DEG: f64 = 15.0;

/// The headings a UAV must leave the start on and arrive at the target on, degrees
/// clockwise from grid north (`None`: free).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EndHeadings {
    /// At the start.
    pub start_deg: Option<f64>,
    /// At the target.
    pub arrival_deg: Option<f64>,
}

/// The planar unit direction of a heading in degrees clockwise from grid north.
pub fn heading_direction(deg: f64) -> Point2 {
    let a = deg.to_radians();
    Point2::new(a.sin(), a.cos())
}

/// The heading of the direction `v`, degrees clockwise from grid north in `[0, 360)`.
pub fn heading_of(v: Point2) -> f64 {
    v.x.atan2(v.y).to_degrees().rem_euclid(360.0)
}

/// The angle between two headings, degrees in `[0, 180]`.
pub fn heading_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// Adds the `start_heading` and `approach_heading` checks of `headings` (those
/// given) to `report` for the flown planar track `points`: the heading of its first
/// (last) segment of non-zero length against the given one.
pub fn check_end_headings(report: &mut ConstraintReport, points: &[Point2], headings: &EndHeadings) {
    let first = points.windows(2).position(|w| w[1] != w[0]);
    let last = points.windows(2).rposition(|w| w[1] != w[0]);
    let ends = [("start_heading", headings.start_deg, first), ("approach_heading", headings.arrival_deg, last)];
    for (name, given, segment) in ends {
        let (Some(want), Some(i)) = (given, segment) else { continue };
        let off = heading_difference(heading_of(points[i + 1] - points[i]), want);
        let holds = off <= HEADING_TOLERANCE_DEG;
        let limit = Some(HEADING_TOLERANCE_DEG);
        report.checks.push(Check { constraint: name.to_string(), value: Some(off), limit, holds });
        if !holds {
            let v = Violation {
                constraint: name.to_string(),
                limit: HEADING_TOLERANCE_DEG,
                worst: off,
                at_point: i,
                count: 1,
            };
            report.violations.push(v);
            report.ok = false;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report() -> ConstraintReport {
        ConstraintReport {
            min_clearance_m: 100.0,
            max_climb_deg: 0.0,
            max_dive_deg: 0.0,
            max_turn_deg: 0.0,
            min_turn_radius_m: None,
            checks: Vec::new(),
            ok: true,
            violations: Vec::new(),
        }
    }

    /// North is 0 and east 90, clockwise; differences go the short way round.
    #[test]
    fn headings_are_clockwise_from_grid_north_and_differ_the_short_way() {
        assert_eq!(heading_of(Point2::new(0.0, 1.0)), 0.0);
        assert!((heading_of(Point2::new(1.0, 0.0)) - 90.0).abs() < 1e-12);
        assert!((heading_of(Point2::new(-1.0, -1.0)) - 225.0).abs() < 1e-12);
        assert!((heading_of(heading_direction(300.0)) - 300.0).abs() < 1e-9);
        assert!((heading_difference(350.0, 10.0) - 20.0).abs() < 1e-12);
        assert!((heading_difference(10.0, 190.0) - 180.0).abs() < 1e-12);
        assert_eq!(heading_difference(360.0, 0.0), 0.0);
    }

    /// A track leaving north-east and arriving east: a start heading of 50 holds
    /// (5 off), an approach of 110 does not (20 off) and is the violation, at the
    /// last segment; repeated points at the ends are skipped; free headings add no check.
    #[test]
    fn the_end_heading_checks_measure_the_first_and_last_segments() {
        let p = |x: f64, y: f64| Point2::new(x, y);
        let points = [p(0.0, 0.0), p(0.0, 0.0), p(10.0, 10.0), p(20.0, 10.0), p(30.0, 10.0), p(30.0, 10.0)];
        let mut r = report();
        check_end_headings(&mut r, &points, &EndHeadings { start_deg: Some(50.0), arrival_deg: Some(110.0) });
        assert_eq!(r.checks.len(), 2);
        assert!(r.checks[0].holds && (r.checks[0].value.unwrap() - 5.0).abs() < 1e-9);
        assert!(!r.checks[1].holds && (r.checks[1].value.unwrap() - 20.0).abs() < 1e-9);
        assert!(!r.ok && r.violations.len() == 1 && r.violations[0].at_point == 3);
        let mut free = report();
        check_end_headings(&mut free, &points, &EndHeadings::default());
        assert!(free.ok && free.checks.is_empty());
        let mut within = report();
        check_end_headings(&mut within, &points, &EndHeadings { start_deg: None, arrival_deg: Some(75.0) });
        assert!(within.ok && within.checks.len() == 1);
    }
}
