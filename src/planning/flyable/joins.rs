//! The end joins of a lattice track (docs/spec.md §8): the lattice runs from the
//! start cell's centre to the goal cell's; these move its ends onto the exact points.
//!
//! The offset `o` from a centre to the exact point is spread over the first (last) `D` metres
//! of the track with the weight `1 - smoothstep(s / D)`, which keeps the heading at
//! the end and adds a curvature of at most `6 |o| / D^2`. `D` is the shortest of
//! `sqrt(6 |o| R)` (enough where the lattice track is straight: all of `1 / R` is
//! left for the join), 1.25 times that, and so on, at which the circumradius of
//! every three consecutive samples over the join is still `>= R` (on an arc of the
//! lattice `1 / R - 1 / R'` is left: `D` near `sqrt(6 |o| / (1 / R - 1 / R'))`).
//! A track shorter than its two joins, or whose joins cross an impassable cell, is
//! not joined
//! ([`LatticeOutcome::EndsNotJoined`](crate::planning::model::report::LatticeOutcome::EndsNotJoined)).

use crate::planning::flyable::constraints::{TOLERANCE, circumradius};
use crate::terrain::grid::Point2;

/// Share of `R` the lattice's radius exceeds it by, for the joins: on an arc they may
/// tighten its turn by that much.
pub const JOIN_MARGIN: f64 = 0.1;

/// `1 - smoothstep(t)` for `t` in `[0, 1]`: 1 at 0, 0 at 1, flat at both.
fn fade(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// A joined track: its points, and where each point of the lattice track went.
#[derive(Debug, Clone, PartialEq)]
pub struct Joined {
    /// The points, exact start first, exact goal last.
    pub points: Vec<Point2>,
    /// `index_of[i]`: the index in `points` of the lattice track's point `i` (the
    /// joins add points between them).
    pub index_of: Vec<usize>,
}

/// The lattice polyline `lattice` (cell centre to cell centre) moved onto the exact
/// ends (see the module doc); `None` when no join fits the track.
pub fn join_ends(lattice: &[Point2], (start, goal): (Point2, Point2), radius: f64) -> Option<Joined> {
    let (&first, &last) = (lattice.first()?, lattice.last()?);
    let (o_start, o_goal) = (start - first, goal - last);
    let centres = &densified(lattice, o_start.norm().max(o_goal.norm()), radius);
    // `densified` keeps every input point bit for bit, in order, and adds points
    // strictly between them.
    let mut index_of = Vec::with_capacity(lattice.len());
    for (k, p) in centres.iter().enumerate() {
        if lattice.get(index_of.len()) == Some(p) {
            index_of.push(k);
        }
    }
    let mut along = Vec::with_capacity(centres.len());
    let mut s = 0.0;
    for (i, p) in centres.iter().enumerate() {
        if i > 0 {
            s += (p - centres[i - 1]).norm();
        }
        along.push(s);
    }
    let step = centres.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
    let joined = |d_start: f64, d_goal: f64| -> Vec<Point2> {
        let weight = |d: f64, at: f64| if d > 0.0 { fade(at / d) } else { 0.0 };
        let mut points: Vec<Point2> = (centres.iter().zip(&along))
            .map(|(p, &a)| p + o_start * weight(d_start, a) + o_goal * weight(d_goal, s - a))
            .collect();
        // Exact ends, bit for bit.
        let n = points.len();
        (points[0], points[n - 1]) = (start, goal);
        points
    };
    // The shortest join of each end (its own join only: the other end unmoved) whose
    // turns keep radius `R`, from `sqrt(6 |o| R)` up by a quarter at a time.
    let shortest = |o: Point2, at_goal: bool| -> Option<f64> {
        if o.norm() == 0.0 {
            return Some(0.0);
        }
        let mut d = (6.0 * o.norm() * radius).sqrt().max(step);
        while d <= s {
            let points = if at_goal { joined(0.0, d) } else { joined(d, 0.0) };
            let near = |i: usize| if at_goal { s - along[i] <= d + step } else { along[i] <= d + step };
            if (1..points.len() - 1).filter(|&i| near(i)).all(|i| {
                circumradius(points[i - 1], points[i], points[i + 1]).is_none_or(|r| r >= radius * (1.0 - TOLERANCE))
            }) {
                return Some(d);
            }
            d *= 1.25;
        }
        None
    };
    let (d_start, d_goal) = (shortest(o_start, false)?, shortest(o_goal, true)?);
    (d_start + d_goal <= s).then(|| Joined { points: joined(d_start, d_goal), index_of })
}

/// Samples of a join, at least, over its shortest length `sqrt(6 |o| R)`: so that its
/// heading changes by a few degrees a sample, as an arc's does.
const JOIN_SAMPLES: f64 = 16.0;

/// `centres` with every straight segment (no turn at either end) within the longest
/// join of an offset `o` from either end cut into pieces of at most
/// `sqrt(6 o R) / JOIN_SAMPLES`. Segments of arcs are left whole: a sample between
/// two of an arc's would tighten its circumradius. O(points).
fn densified(centres: &[Point2], o: f64, radius: f64) -> Vec<Point2> {
    if o == 0.0 || centres.len() < 2 {
        return centres.to_vec();
    }
    let piece = (6.0 * o * radius).sqrt() / JOIN_SAMPLES;
    let reach = (6.0 * o / (1.0 / radius - 1.0 / (radius * (1.0 + JOIN_MARGIN)))).sqrt() * 2.0;
    let total: f64 = centres.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let straight_at = |i: usize| {
        i == 0 || i + 1 == centres.len() || {
            let (u, v) = (centres[i] - centres[i - 1], centres[i + 1] - centres[i]);
            u.perp(&v).abs() <= 1e-9 * u.norm() * v.norm()
        }
    };
    let mut out = vec![centres[0]];
    let mut s = 0.0;
    for i in 0..centres.len() - 1 {
        let (a, b) = (centres[i], centres[i + 1]);
        let len = (b - a).norm();
        let near_end = s <= reach || total - (s + len) <= reach;
        let pieces = if near_end && straight_at(i) && straight_at(i + 1) { (len / piece).ceil().max(1.0) } else { 1.0 };
        for k in 1..pieces as usize {
            out.push(a + (b - a) * (k as f64 / pieces));
        }
        out.push(b);
        s += len;
    }
    out
}

#[cfg(test)]
#[path = "joins_edge_tests.rs"]
mod edge_tests;

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples every `step` metres along `(0, 0) -> (length, 0)`, then a quarter
    /// circle of radius `r` to the left when `turn`.
    pub(super) fn leg(length: f64, step: f64, turn: Option<f64>) -> Vec<Point2> {
        let mut p: Vec<Point2> = (0..=(length / step) as usize).map(|i| Point2::new(i as f64 * step, 0.0)).collect();
        if let Some(r) = turn {
            let n = (r * std::f64::consts::FRAC_PI_2 / step).ceil() as usize;
            let x0 = p.last().unwrap().x;
            p.extend((1..=n).map(|k| {
                let a = std::f64::consts::FRAC_PI_2 * k as f64 / n as f64;
                Point2::new(x0 + r * a.sin(), r * (1.0 - a.cos()))
            }));
        }
        p
    }

    pub(super) fn tightest(p: &[Point2]) -> f64 {
        p.windows(3).filter_map(|w| circumradius(w[0], w[1], w[2])).fold(f64::INFINITY, f64::min)
    }

    /// On a straight lattice track the joins move the ends exactly onto the given
    /// points, keep the radius `>= R` and take `sqrt(6 |o| R)` (the first point past
    /// it is unmoved); the heading at each end is the lattice's.
    #[test]
    fn a_join_on_a_straight_track_reaches_the_exact_ends_at_radius_r() {
        let (radius, step) = (500.0, 10.0);
        let centres = leg(4000.0, step, None);
        let (start, goal) = (Point2::new(3.0, -4.0), Point2::new(4000.0, 6.0));
        let p = join_ends(&centres, (start, goal), radius).unwrap().points;
        assert_eq!((p[0], *p.last().unwrap()), (start, goal));
        assert!(tightest(&p) >= radius * (1.0 - TOLERANCE), "{}", tightest(&p));
        let d = (6.0 * 5.0 * radius).sqrt();
        assert!(
            p.iter().filter(|q| q.x > d + step && q.x < 3000.0).all(|q| q.y == 0.0),
            "beyond the join: the lattice's"
        );
        assert!(p.iter().any(|q| q.x < d - step && q.y != 0.0), "inside the join it is moved");
        let joined = p.iter().filter(|q| q.x < d).count();
        assert!(joined as f64 >= JOIN_SAMPLES, "{joined} samples over the join");
        let first = p[1] - p[0];
        assert!(first.y.abs() / first.x < 0.01, "leaves within half a degree of the lattice heading");
        let same = join_ends(&centres, (centres[0], *centres.last().unwrap()), radius).unwrap();
        assert_eq!(same.points, centres);
        assert_eq!(same.index_of, (0..centres.len()).collect::<Vec<_>>());
    }

    /// Where the lattice track turns at once (an arc of `R' = 1.1 R` from the
    /// start), the join is longer and still keeps `R`; a track too short for its
    /// joins is not joined.
    #[test]
    fn a_join_over_an_arc_is_longer_and_a_track_too_short_is_not_joined() {
        let (radius, step) = (300.0, 5.0);
        let arc = {
            let mut p = leg(0.0, step, Some(radius * (1.0 + JOIN_MARGIN)));
            p.extend(leg(2000.0, step, None).iter().skip(1).map(|q| Point2::new(330.0, 330.0 + q.x)));
            p
        };
        let (start, goal) = (Point2::new(-6.0, 8.0), *arc.last().unwrap());
        let joined = join_ends(&arc, (start, goal), radius).unwrap();
        assert_eq!(joined.index_of.len(), arc.len());
        // Every lattice point beyond the join is where it was, at its mapped index.
        assert_eq!(joined.points[joined.index_of[arc.len() - 2]], arc[arc.len() - 2]);
        let p = joined.points;
        assert_eq!(p[0], start);
        assert!(tightest(&p) >= radius * (1.0 - TOLERANCE), "{}", tightest(&p));
        let short = leg(100.0, step, None);
        assert_eq!(join_ends(&short, (Point2::new(0.0, 20.0), Point2::new(100.0, -20.0)), radius), None);
    }

    /// `fade` is 1 at 0, 0 at 1 and from 1 on, a half at a half, and flat at the ends.
    #[test]
    fn fade_runs_from_one_to_zero_flat_at_both_ends() {
        assert_eq!((fade(0.0), fade(0.5), fade(1.0), fade(2.0), fade(-1.0)), (1.0, 0.5, 0.0, 0.0, 1.0));
        assert!((1.0 - fade(1e-3)) < 1e-5 && fade(1.0 - 1e-3) < 1e-5);
    }
}
