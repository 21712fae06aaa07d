//! The lattice-flown track (docs/spec.md §8): the curvature-aware search of
//! [`crate::planning::search::lattice`] run around the planner's grid track (or on
//! the whole grid, for `optimal`), its ends joined to the exact start and target,
//! then profiled and routed as the fillet track is.
//!
//! - **Radius.** The search uses `R (1 + JOIN_MARGIN)`: the joins below may tighten
//!   its turns by that much and no more.
//! - **Corridor.** Around the grid track: [`Corridor::around`] with a margin of
//!   `R / cell + 4` cells, doubled (at most [`MAX_WIDENINGS`] times) while the track
//!   found comes within [`TOUCH_CELLS`](super::corridor::TOUCH_CELLS) of a side or
//!   no track is in it, as long as the corridor keeps within [`LATTICE_MAX_CELLS`].
//!   For the flyable reference (`optimal`) the whole grid when it fits the budget,
//!   else the widest corridor that does.
//! - **Joins.** The lattice runs from cell centre to cell centre. The offset `o`
//!   from a centre to the exact point is spread over the first (last) `D` metres
//!   of the track with the weight `1 - smoothstep(s / D)`, which keeps the heading at
//!   the end and adds a curvature of at most `6 |o| / D^2`. `D` is the shortest of
//!   `sqrt(6 |o| R)` (enough where the lattice track is straight: all of `1 / R` is
//!   left for the join), 1.25 times that, and so on, at which the circumradius of
//!   every three consecutive samples over the join is still `>= R` (on an arc of the
//!   lattice `1 / R - 1 / R'` is left: `D` near `sqrt(6 |o| / (1 / R - 1 / R'))`).
//!   A track shorter than its two joins, or whose joins cross an impassable cell, is
//!   not joined ([`LatticeOutcome::EndsNotJoined`]).
//! - **Route.** Runs of consecutive arc primitives turning the same way (up to 120
//!   degrees) are one turn: the corner of the heading lines in and out, the smallest
//!   radius of the run, the run's middle sample.

use crate::planning::flyable::constraints::{Limits, TOLERANCE, circumradius};
use crate::planning::flyable::corridor::Corridor;
use crate::planning::flyable::headings::{EndHeadings, heading_direction};
use crate::planning::flyable::profile::{ArcMark, Sampled};
use crate::planning::flyable::{FlownTrack, profile, route};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::report::{LatticeOutcome, LatticeRun, LatticeScope};
use crate::planning::search::lattice::{Headings, LatticePath, LatticeQuery, MotionPrimitives, lattice_search};
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::{Grid, Point2};

/// Most cells a lattice search may take (its corridor, or the whole grid): the
/// search keeps 256 bytes a cell it reaches, so at most 256 MiB a UAV.
pub const LATTICE_MAX_CELLS: usize = 1 << 20;
/// Share of `R` the searched radius exceeds it by, for the end joins.
pub const JOIN_MARGIN: f64 = 0.1;
/// Most times the corridor is doubled.
pub const MAX_WIDENINGS: usize = 4;
/// Largest turn of a run of arc primitives that the route flies as one corner.
const MERGE_MAX_TURN: f64 = 120.0 * std::f64::consts::PI / 180.0;

/// What the lattice stage gives one UAV: the flown track when one was found and
/// joined, and what the search did.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticeFlight {
    /// The joined, profiled and routed track.
    pub track: Option<FlownTrack>,
    /// The report of the search.
    pub run: LatticeRun,
}

/// Where to search: around the planner's grid track, or the flyable reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatticeReach {
    /// A corridor around the grid track, widened where the track touches its side.
    AroundTrack,
    /// The whole grid, or the widest corridor within [`LATTICE_MAX_CELLS`].
    Reference,
}

fn not_run(outcome: LatticeOutcome) -> LatticeFlight {
    LatticeFlight {
        track: None,
        run: LatticeRun { outcome, scope: None, margin_cells: None, widenings: 0, expanded: 0 },
    }
}

/// The lattice-flown track from `ends.0` to `ends.1` for the grid track `cells`
/// (linear cell indices, start first) at turn radius `radius` (see the module doc).
/// Polls `ctl` in the searches and the profile.
///
/// # Errors
/// [`Canceled`].
#[allow(clippy::too_many_arguments)]
pub fn fly_lattice(
    space: &PlanningSpace,
    cells: &[usize],
    (start, goal): (Point2, Point2),
    radius: f64,
    headings: &EndHeadings,
    reach: LatticeReach,
    limits: &Limits,
    ctl: &RunControl,
) -> Result<LatticeFlight, Canceled> {
    let g = &space.surface.fused;
    let searched = radius * (1.0 + JOIN_MARGIN);
    let Ok(primitives) = MotionPrimitives::new(searched, (g.dx(), g.dy()), Headings::Sixteen) else {
        return Ok(not_run(LatticeOutcome::NoPrimitives));
    };
    let Some(corridor) = first_corridor(g, cells, searched, reach) else {
        return Ok(not_run(LatticeOutcome::OverBudget));
    };
    let cell = |p: Point2| g.index(g.cell_of(p).0, g.cell_of(p).1);
    let heading = |d: Option<f64>| d.map(|d| primitives.nearest_heading(heading_direction(d)));
    let query = LatticeQuery {
        start: cell(start),
        start_heading: heading(headings.start_deg),
        goal: cell(goal),
        arrival_heading: heading(headings.arrival_deg),
    };
    let (path, run) = search_widening(space, &primitives, &query, cells, corridor, reach, ctl)?;
    let Some(path) = path else { return Ok(LatticeFlight { track: None, run }) };
    let ends_not_joined = LatticeRun { outcome: LatticeOutcome::EndsNotJoined, ..run };
    let Some(points) = join_ends(&path.points, (start, goal), radius) else {
        return Ok(LatticeFlight { track: None, run: ends_not_joined });
    };
    if space.polyline_cost(&points).1 > 0 {
        return Ok(LatticeFlight { track: None, run: ends_not_joined });
    }
    let arcs = arc_marks(&primitives, &path);
    let z = profile::altitudes(space, &points, limits, ctl)?;
    let sampled = Sampled { points, arcs };
    let route = route::route(&sampled, &z, radius, limits, ctl)?;
    Ok(LatticeFlight { track: Some(FlownTrack { points: sampled.points, z, route }), run })
}

/// The margin the corridor around the grid track starts with: the searched radius
/// in cells of the smaller side, plus 4.
pub fn initial_margin(g: &Grid, searched: f64) -> usize {
    (searched / g.dx().min(g.dy())).ceil() as usize + 4
}

/// The corridor the search starts in; `None` when even it is over the budget.
fn first_corridor(g: &Grid, cells: &[usize], searched: f64, reach: LatticeReach) -> Option<Corridor> {
    let first = Corridor::around(g, cells, initial_margin(g, searched));
    if reach == LatticeReach::Reference {
        if g.len() <= LATTICE_MAX_CELLS {
            return Some(Corridor::whole(g));
        }
        // The widest margin within the budget, by bisection (cells grow with the margin).
        let (mut fits, mut over) = (first.margin(), g.cols().max(g.rows()));
        if first.cells() > LATTICE_MAX_CELLS {
            return None;
        }
        while over - fits > 1 {
            let mid = fits + (over - fits) / 2;
            if Corridor::around(g, cells, mid).cells() <= LATTICE_MAX_CELLS { fits = mid } else { over = mid }
        }
        return Some(Corridor::around(g, cells, fits));
    }
    (first.cells() <= LATTICE_MAX_CELLS).then_some(first)
}

fn scope_of(c: &Corridor) -> (Option<LatticeScope>, Option<usize>) {
    if c.is_whole() { (Some(LatticeScope::WholeGrid), None) } else { (Some(LatticeScope::Corridor), Some(c.margin())) }
}

/// The searches in `corridor`, doubled while the track touches a side or none is
/// found (see the module doc): the last track found (a wider corridor's is never
/// costlier) and the report.
fn search_widening(
    space: &PlanningSpace,
    primitives: &MotionPrimitives,
    query: &LatticeQuery,
    cells: &[usize],
    mut corridor: Corridor,
    reach: LatticeReach,
    ctl: &RunControl,
) -> Result<(Option<LatticePath>, LatticeRun), Canceled> {
    let g = &space.surface.fused;
    let (scope, margin_cells) = scope_of(&corridor);
    let mut run = LatticeRun { outcome: LatticeOutcome::NoTrack, scope, margin_cells, widenings: 0, expanded: 0 };
    let mut best = None;
    loop {
        let found = lattice_search(space, primitives, query, |c, r| corridor.contains(c, r), ctl)?;
        let touched = found.as_ref().is_none_or(|p| {
            p.points.iter().any(|&q| {
                let (c, r) = g.cell_of(q);
                corridor.near_side(c, r)
            })
        });
        if let Some(p) = found {
            run.expanded += p.expanded;
            run.outcome = LatticeOutcome::Found;
            best = Some(p);
        }
        if !touched || corridor.is_whole() || reach == LatticeReach::Reference || run.widenings == MAX_WIDENINGS {
            break;
        }
        let wider = Corridor::around(g, cells, corridor.margin().saturating_mul(2));
        if wider.cells() > LATTICE_MAX_CELLS {
            break;
        }
        corridor = wider;
        run.widenings += 1;
        (run.scope, run.margin_cells) = scope_of(&corridor);
    }
    Ok((best, run))
}

/// `1 - smoothstep(t)` for `t` in `[0, 1]`: 1 at 0, 0 at 1, flat at both.
fn fade(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    1.0 - t * t * (3.0 - 2.0 * t)
}

/// The lattice polyline `centres` (cell centre to cell centre) moved onto the exact
/// ends (see the module doc); `None` when no join fits the track.
pub fn join_ends(centres: &[Point2], (start, goal): (Point2, Point2), radius: f64) -> Option<Vec<Point2>> {
    let (&first, &last) = (centres.first()?, centres.last()?);
    let (o_start, o_goal) = (start - first, goal - last);
    let centres = &densified(centres, o_start.norm().max(o_goal.norm()), radius);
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
    (d_start + d_goal <= s).then(|| joined(d_start, d_goal))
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

/// The turns of the lattice track for its route (see the module doc).
fn arc_marks(primitives: &MotionPrimitives, path: &LatticePath) -> Vec<ArcMark> {
    let all = primitives.all();
    let mut marks = Vec::new();
    let mut at = 0usize;
    // The open run: its first sample, first move's heading, turn sign, turn, radius.
    let mut run: Option<(usize, usize, f64, f64, f64)> = None;
    let mut close = |run: &mut Option<(usize, usize, f64, f64, f64)>, end: usize, to_heading: usize| {
        if let Some((from, h_in, _, turn, radius)) = run.take() {
            let corner = corner_of(
                path.points[from],
                primitives.direction(h_in),
                path.points[end],
                primitives.direction(to_heading),
            );
            marks.push(ArcMark { corner, radius, turn, mid_index: (from + end) / 2 });
        }
    };
    let mut last_heading = 0;
    for &m in &path.moves {
        let p = &all[m];
        let end = at + p.samples().len() - 1;
        if let Some(r) = p.radius() {
            let (d_in, d_out) = (primitives.direction(p.from_heading()), primitives.direction(p.to_heading()));
            let signed = d_in.perp(&d_out).atan2(d_in.dot(&d_out));
            let extends =
                run.is_some_and(|(_, _, sign, turn, _)| sign * signed > 0.0 && turn + signed.abs() <= MERGE_MAX_TURN);
            if !extends {
                close(&mut run, at, p.from_heading());
                run = Some((at, p.from_heading(), signed.signum(), 0.0, r));
            }
            if let Some(open) = &mut run {
                (open.3, open.4) = (open.3 + signed.abs(), open.4.min(r));
            }
        } else {
            close(&mut run, at, p.from_heading());
        }
        (at, last_heading) = (end, p.to_heading());
    }
    close(&mut run, at, last_heading);
    marks
}

/// The crossing of the line through `a` along `da` and the one through `b` along
/// `db`; the middle of `a` and `b` when they are parallel.
fn corner_of(a: Point2, da: Point2, b: Point2, db: Point2) -> Point2 {
    let den = da.perp(&db);
    if den.abs() < 1e-9 {
        return (a + b) / 2.0;
    }
    a + da * ((b - a).perp(&db) / den)
}

#[cfg(test)]
#[path = "lattice_joins_tests.rs"]
mod joins_tests;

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
        let p = join_ends(&centres, (start, goal), radius).unwrap();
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
        assert_eq!(join_ends(&centres, (centres[0], *centres.last().unwrap()), radius).unwrap(), centres);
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
        let p = join_ends(&arc, (start, goal), radius).unwrap();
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

    /// The crossing of two heading lines, and the middle for parallel ones.
    #[test]
    fn the_corner_of_two_heading_lines_is_their_crossing() {
        let c = corner_of(Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(10.0, 5.0), Point2::new(0.0, 1.0));
        assert!((c - Point2::new(10.0, 0.0)).norm() < 1e-12);
        let m = corner_of(Point2::new(0.0, 0.0), Point2::new(1.0, 0.0), Point2::new(4.0, 2.0), Point2::new(1.0, 0.0));
        assert_eq!(m, Point2::new(2.0, 1.0));
    }
}
