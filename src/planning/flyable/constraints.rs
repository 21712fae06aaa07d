//! The flight-constraint report of a final 3D track (docs/spec.md §6).
//!
//! Measured quantities: ground clearance along every segment (the straight 3D chord
//! between track points against the fused terrain, exactly: see
//! [`ground_above_chord`]),
//! climb and dive angle per segment, heading change (turn angle) at interior points,
//! and turn radius there: the horizontal circumradius of the point and its two
//! neighbours, `r = |AB| |BC| |CA| / (4 area(ABC))` (exact for points sampled on a
//! circular arc, so the radius is measured everywhere on a densely sampled track;
//! collinear triples do not turn, a reversal has radius 0), and the altitude of every
//! point (against `max_altitude_m`). A limit holds when the measured
//! value is within it up to `1e-6 * max(|limit|, 1)` (rounding). A violation counts
//! the segments (clearance, climb, dive) or points (turn, turn radius, altitude) that
//! break the limit.

use crate::planning::model::control::{Canceled, RunControl};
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

/// The most the ground `ground` rises above the straight 3D chord from `a` (altitude
/// `za`) to `b` (`zb`), metres (negative: the chord's lowest clearance), exact for the
/// bilinear ground: along the chord the ground is quadratic between the crossings of
/// the lines through the cell centres, so the excess is largest at an end, a
/// crossing, or the vertex of one of those quadratics. `None` when no sample has a
/// height. O(cells crossed).
pub fn ground_above_chord(ground: &Grid, (a, za): (Point2, f64), (b, zb): (Point2, f64)) -> Option<f64> {
    let o = ground.origin();
    let lattice = |p: Point2| ((p.x - o.x) / ground.dx() - 0.5, (p.y - o.y) / ground.dy() - 0.5);
    let ((ua, va), (ub, vb)) = (lattice(a), lattice(b));
    let mut ts = vec![0.0, 1.0];
    for (u0, u1) in [(ua, ub), (va, vb)] {
        if u1 != u0 && u0.is_finite() && u1.is_finite() {
            let (lo, hi) = (u0.min(u1).ceil() as i64, u0.max(u1).floor() as i64);
            ts.extend((lo..=hi).map(|k| (k as f64 - u0) / (u1 - u0)).filter(|t| *t > 0.0 && *t < 1.0));
        }
    }
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let excess = |t: f64| ground.sample(a + (b - a) * t).map(|g| g - (za + (zb - za) * t));
    let mut most: Option<f64> = None;
    let mut see = |e: Option<f64>| {
        if let Some(e) = e {
            most = Some(most.map_or(e, |m| m.max(e)));
        }
    };
    for w in ts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let (e0, em, e1) = (excess(t0), excess(0.5 * (t0 + t1)), excess(t1));
        see(e0);
        see(em);
        see(e1);
        // The quadratic through the three, in s = (t - t0) / (t1 - t0):
        // e0 + (4 em - 3 e0 - e1) s + 2 (e0 - 2 em + e1) s^2; a maximum inside when concave.
        if let (Some(e0), Some(em), Some(e1)) = (e0, em, e1) {
            let (quad, lin) = (2.0 * (e0 - 2.0 * em + e1), 4.0 * em - 3.0 * e0 - e1);
            if quad < 0.0 {
                let s = -lin / (2.0 * quad);
                if s > 0.0 && s < 1.0 {
                    see(excess(t0 + s * (t1 - t0)));
                }
            }
        }
    }
    most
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
/// The cancel flag of `ctl` is polled once per segment.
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
        // A segment counts once, at its lowest clearance.
        let lowest = ground_above_chord(ground, (a, z[i]), (b, z[i + 1])).map(|above| -above);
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

    /// Against brute force: on a rough 7 x 5 grid of 10 m cells, for chords across
    /// it (and off its edge, where the bilinear ground is clamped), the exact excess
    /// is at least every one of 20,001 samples' and above the largest by no more than
    /// the ground can rise between two samples.
    #[test]
    fn the_ground_above_a_chord_is_the_largest_of_dense_samples() {
        let heights: Vec<f64> = (0..35).map(|i| ((i * 37 % 11) as f64) * 7.0 - 20.0).collect();
        let g = Grid::new(7, 5, 10.0, 10.0, Point2::new(0.0, 0.0), heights).unwrap();
        let chords = [
            ((Point2::new(2.0, 3.0), 10.0), (Point2::new(68.0, 47.0), 40.0)),
            ((Point2::new(-5.0, 25.0), 0.0), (Point2::new(80.0, 21.0), 0.0)),
            ((Point2::new(33.0, 1.0), 50.0), (Point2::new(33.0, 49.0), -10.0)),
            ((Point2::new(14.0, 14.0), 5.0), (Point2::new(16.0, 15.0), 5.0)),
        ];
        for (a, b) in chords {
            let exact = ground_above_chord(&g, a, b).unwrap();
            let n = 20_000;
            let dense = (0..=n)
                .map(|k| {
                    let t = k as f64 / n as f64;
                    g.sample(a.0 + (b.0 - a.0) * t).unwrap() - (a.1 + (b.1 - a.1) * t)
                })
                .fold(f64::NEG_INFINITY, f64::max);
            // Between two samples the excess rises at most 10 m a metre (the ground's
            // steepest slope, 7, plus the chord's).
            let spacing = (b.0 - a.0).norm() / n as f64;
            assert!(exact >= dense - 1e-9 && exact - dense <= 10.0 * spacing, "{a:?} -> {b:?}: {exact} vs {dense}");
        }
    }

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
