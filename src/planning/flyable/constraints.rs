//! The flight-constraint report of a final 3D track (docs/spec.md §6).
//!
//! Measured quantities: ground clearance along every segment (the straight 3D chord
//! between track points, sampled at most one cell apart, against the fused terrain),
//! climb and dive angle per segment, heading change (turn angle) at interior points,
//! and turn radius there: the horizontal circumradius of the point and its two
//! neighbours, `r = |AB| |BC| |CA| / (4 area(ABC))` (exact for points sampled on a
//! circular arc, so the radius is measured everywhere on a densely sampled track;
//! collinear triples do not turn, a reversal has radius 0), and the altitude of every
//! point (against `max_altitude_m`). A limit holds when the measured
//! value is within it up to `1e-6 * max(|limit|, 1)` (rounding). A violation counts
//! the segments (clearance, climb, dive) or points (turn, turn radius, altitude) that
//! break the limit.

use crate::planning::model::control::{CANCEL_POLL_SAMPLES, Canceled, RunControl};
use crate::terrain::grid::{Grid, Point2};

pub use crate::planning::model::report::{Check, ConstraintReport, Violation};

/// Rounding allowance when comparing a measured value with its limit.
pub const TOLERANCE: f64 = 1e-6;

/// The limits a track is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Minimum ground clearance, metres.
    pub clearance_m: f64,
    /// Maximum climb and dive angle, degrees.
    pub max_climb_deg: f64,
    /// Maximum heading change at a point, degrees.
    pub max_turn_deg: f64,
    /// Minimum turn radius, metres (unchecked when `None`).
    pub min_turn_radius_m: Option<f64>,
    /// Highest altitude a track point may fly at, metres (unchecked when `None`).
    pub max_altitude_m: Option<f64>,
}

#[derive(Default)]
struct Worst {
    value: Option<f64>,
    at: usize,
    count: usize,
}

impl Worst {
    /// Tracks the extreme (`larger_is_worse`) and counts values beyond `limit`.
    fn see(&mut self, v: f64, at: usize, limit: Option<f64>, larger_is_worse: bool) {
        let worse = |a: f64, b: f64| if larger_is_worse { a > b } else { a < b };
        if self.value.is_none_or(|w| worse(v, w)) {
            self.value = Some(v);
            self.at = at;
        }
        if let Some(l) = limit
            && beyond(v, l, larger_is_worse)
        {
            self.count += 1;
        }
    }
}

fn beyond(v: f64, limit: f64, larger_is_worse: bool) -> bool {
    let slack = TOLERANCE * limit.abs().max(1.0);
    if larger_is_worse { v > limit + slack } else { v < limit - slack }
}

/// Horizontal radius of the circle through `a`, `b`, `c` (the turn radius at `b`):
/// `None` when the three are collinear in order (no turn), 0 when the track
/// reverses at `b`.
pub fn circumradius(a: Point2, b: Point2, c: Point2) -> Option<f64> {
    let (u, v) = (b - a, c - b);
    let cross = u.perp(&v);
    let sides = u.norm() * v.norm() * (c - a).norm();
    if cross.abs() <= 1e-12 * u.norm() * v.norm() {
        return (u.dot(&v) < 0.0).then_some(0.0);
    }
    Some(sides / (2.0 * cross.abs()))
}

/// Checks a 3D track (`(x, y)` plus altitude `z` per point) over the fused terrain.
/// The cancel flag of `ctl` is polled every [`CANCEL_POLL_SAMPLES`] clearance
/// samples and once per point.
///
/// # Errors
/// [`Canceled`] when the flag is set.
///
/// Complexity: O(length / cell + points).
pub fn check_track(
    points: &[Point2],
    z: &[f64],
    ground: &Grid,
    limits: &Limits,
    ctl: &RunControl,
) -> Result<ConstraintReport, Canceled> {
    let step = ground.dx().min(ground.dy());
    let mut since_poll = 0usize;
    let (mut clearance, mut climb, mut dive) = (Worst::default(), Worst::default(), Worst::default());
    if let (&[p], &[h]) = (points, z)
        && let Some(zg) = ground.sample(p)
    {
        clearance.see(h - zg, 0, Some(limits.clearance_m), false);
    }
    for i in 0..points.len().saturating_sub(1) {
        ctl.checkpoint()?;
        let (a, b) = (points[i], points[i + 1]);
        let run = (b - a).norm();
        let samples = ((run / step).ceil() as usize).max(1);
        // A segment counts once however many of its samples are too low.
        let mut lowest: Option<f64> = None;
        for k in 0..=samples {
            since_poll += 1;
            if since_poll == CANCEL_POLL_SAMPLES {
                since_poll = 0;
                ctl.checkpoint()?;
            }
            let t = k as f64 / samples as f64;
            if let Some(zg) = ground.sample(a + (b - a) * t) {
                let c = z[i] + (z[i + 1] - z[i]) * t - zg;
                lowest = Some(lowest.map_or(c, |l| l.min(c)));
            }
        }
        if let Some(c) = lowest {
            clearance.see(c, i, Some(limits.clearance_m), false);
        }
        let angle = (z[i + 1] - z[i]).atan2(run).to_degrees();
        climb.see(angle.max(0.0), i, Some(limits.max_climb_deg), true);
        dive.see((-angle).max(0.0), i, Some(limits.max_climb_deg), true);
    }
    let (mut turn, mut radius) = (Worst::default(), Worst::default());
    for i in 1..points.len().saturating_sub(1) {
        let (u, v) = (points[i] - points[i - 1], points[i + 1] - points[i]);
        let (a, b) = (u.norm(), v.norm());
        if a == 0.0 || b == 0.0 {
            continue;
        }
        let theta = (u.perp(&v)).atan2(u.dot(&v)).abs();
        turn.see(theta.to_degrees(), i, Some(limits.max_turn_deg), true);
        if let Some(r) = circumradius(points[i - 1], points[i], points[i + 1]) {
            radius.see(r, i, limits.min_turn_radius_m, false);
        }
    }
    let mut altitude = Worst::default();
    for (i, &h) in z.iter().enumerate() {
        altitude.see(h, i, limits.max_altitude_m, true);
    }
    let entries = [
        ("clearance", clearance, Some(limits.clearance_m)),
        ("climb", climb, Some(limits.max_climb_deg)),
        ("dive", dive, Some(limits.max_climb_deg)),
        ("turn", turn, Some(limits.max_turn_deg)),
        ("turn_radius", radius, limits.min_turn_radius_m),
        ("altitude", altitude, limits.max_altitude_m),
    ];
    let mut checks = Vec::new();
    let mut violations = Vec::new();
    for (name, w, limit) in &entries {
        let holds = w.count == 0;
        checks.push(Check { constraint: name.to_string(), value: w.value, limit: *limit, holds });
        if let (false, Some(l), Some(v)) = (holds, limit, w.value) {
            violations.push(Violation {
                constraint: name.to_string(),
                limit: *l,
                worst: v,
                at_point: w.at,
                count: w.count,
            });
        }
    }
    Ok(ConstraintReport {
        min_clearance_m: entries[0].1.value.unwrap_or(f64::INFINITY),
        max_climb_deg: entries[1].1.value.unwrap_or(0.0),
        max_dive_deg: entries[2].1.value.unwrap_or(0.0),
        max_turn_deg: entries[3].1.value.unwrap_or(0.0),
        min_turn_radius_m: entries[4].1.value,
        ok: violations.is_empty(),
        checks,
        violations,
    })
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;

    use super::*;

    /// A thin-celled strip (1 m by 0.01 m cells) and one straight chord along it:
    /// about 100 clearance samples per metre.
    fn strip() -> (Grid, Vec<Point2>, Vec<f64>) {
        let (cols, rows) = (20_000, 2);
        let grid = Grid::new(cols, rows, 1.0, 0.01, Point2::new(0.0, 0.0), vec![0.0; cols * rows]).unwrap();
        (grid, vec![Point2::new(0.5, 0.01), Point2::new(19_999.5, 0.01)], vec![100.0, 100.0])
    }

    const LIMITS: Limits = Limits {
        clearance_m: 10.0,
        max_climb_deg: 30.0,
        max_turn_deg: 60.0,
        min_turn_radius_m: None,
        max_altitude_m: None,
    };

    #[test]
    fn a_set_cancel_flag_stops_the_check_of_a_long_track() {
        let (grid, points, z) = strip();
        let never = |_| {};
        let flag = AtomicBool::new(true);
        let canceled = RunControl::new(&flag, &never);
        assert_eq!(check_track(&points, &z, &grid, &LIMITS, &canceled), Err(Canceled));
        let report = check_track(&points, &z, &grid, &LIMITS, &RunControl::unattended()).unwrap();
        assert_eq!(report.min_clearance_m, 100.0);
        assert!(report.ok);
    }

    #[test]
    fn points_above_max_altitude_are_a_violation_at_the_highest() {
        let loose = Limits { max_climb_deg: 89.0, ..LIMITS };
        let grid = Grid::new(10, 2, 100.0, 100.0, Point2::new(0.0, 0.0), vec![0.0; 20]).unwrap();
        let points: Vec<Point2> = (0..5).map(|i| Point2::new(50.0 + 200.0 * i as f64, 50.0)).collect();
        let z = [300.0, 330.0, 360.0, 300.0 + 1e-7, 280.0];
        let limits = Limits { max_altitude_m: Some(300.0), ..loose };
        let r = check_track(&points, &z, &grid, &limits, &RunControl::unattended()).unwrap();
        let check = r.checks.iter().find(|c| c.constraint == "altitude").unwrap();
        assert_eq!((check.value, check.limit, check.holds), (Some(360.0), Some(300.0), false));
        let v = r.violations.iter().find(|v| v.constraint == "altitude").unwrap();
        assert_eq!((v.worst, v.at_point, v.count), (360.0, 2, 2));
        assert!(!r.ok);
        // Unchecked without a limit; within it up to rounding.
        let free = check_track(&points, &z, &grid, &loose, &RunControl::unattended()).unwrap();
        assert!(free.ok && free.checks.iter().any(|c| c.constraint == "altitude" && c.limit.is_none()));
        let at_top = [300.0, 300.0 + 1e-7, 300.0, 290.0, 280.0];
        assert!(check_track(&points, &at_top, &grid, &limits, &RunControl::unattended()).unwrap().ok);
    }
}
