//! The constraint report (docs/spec.md §6, `planning::constraints`) against a brute-force
//! oracle, both ways: on random tracks over random terrains every reported extreme,
//! count and worst point equals an independent computation; tracks built to break
//! each limit by a small margin are reported as breaking it, and the same tracks
//! within the limit by that margin as holding.
//!
//! Tolerances: the oracle recomputes every value with its own bilinear lookup and its
//! own angle formulas (`atan(dz / run)` for climb, wrapped heading differences for
//! turns), so it differs from the report by rounding only: a few ulps of values of
//! at most ~1e3 (metres or degrees), i.e. ~1e-12. `1e-9` relative (floored at 1)
//! covers that with room to spare, and is far below the report's own allowance
//! `1e-6 * max(|limit|, 1)` and the 1e-3 margins of the built tracks.

use proptest::prelude::*;
use uav_planner::planning::RunControl;
use uav_planner::planning::constraints::{Check, ConstraintReport, Limits, TOLERANCE, check_track};
use uav_planner::terrain::grid::{Grid, Point2};

const TOL: f64 = 1e-9;
/// The relative margin of the built tracks: 1000 times the report's allowance.
const MARGIN: f64 = 1e-3;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL * a.abs().max(b.abs()).max(1.0)
}

/// Bilinear height over cell centres, edges held (grids without no-data).
fn height(g: &Grid, p: Point2) -> f64 {
    let (cols, rows) = (g.cols(), g.rows());
    let u = ((p.x - g.origin().x) / g.dx() - 0.5).clamp(0.0, (cols - 1) as f64);
    let v = ((p.y - g.origin().y) / g.dy() - 0.5).clamp(0.0, (rows - 1) as f64);
    let (c0, r0) = ((u.floor() as usize).min(cols - 1), (v.floor() as usize).min(rows - 1));
    let (c1, r1) = ((c0 + 1).min(cols - 1), (r0 + 1).min(rows - 1));
    let (fu, fv) = (u - c0 as f64, v - r0 as f64);
    let h = |c, r| g.get(c, r).unwrap();
    (h(c0, r0) * (1.0 - fu) + h(c1, r0) * fu) * (1.0 - fv) + (h(c0, r1) * (1.0 - fu) + h(c1, r1) * fu) * fv
}

/// Lowest clearance of the 3D chord `i -> i + 1` over `per_cell` samples per cell.
fn chord_clearance(g: &Grid, pts: &[Point2], z: &[f64], i: usize, per_cell: usize) -> f64 {
    let (a, b) = (pts[i], pts[i + 1]);
    let n = ((b - a).norm() / g.dx().min(g.dy())).ceil().max(1.0) as usize * per_cell;
    (0..=n).map(|k| clearance_at(g, pts, z, i, k as f64 / n as f64)).fold(f64::INFINITY, f64::min)
}

fn clearance_at(g: &Grid, pts: &[Point2], z: &[f64], i: usize, t: f64) -> f64 {
    let (a, b) = (pts[i], pts[i + 1]);
    z[i] + (z[i + 1] - z[i]) * t - height(g, a + (b - a) * t)
}

/// The lowest clearance of the chord `i -> i + 1`, found independently of the
/// module's crossings and quadratics: 64 samples a cell, then a golden-section
/// search around each of the three lowest (the clearance is continuous and, between
/// samples that close, has one minimum), to rounding.
fn chord_clearance_exact(g: &Grid, pts: &[Point2], z: &[f64], i: usize) -> f64 {
    let (a, b) = (pts[i], pts[i + 1]);
    let n = ((b - a).norm() / g.dx().min(g.dy())).ceil().max(1.0) as usize * 64;
    let f = |t: f64| clearance_at(g, pts, z, i, t);
    let mut samples: Vec<(f64, usize)> = (0..=n).map(|k| (f(k as f64 / n as f64), k)).collect();
    samples.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut lowest = samples[0].0;
    for &(_, k) in samples.iter().take(3) {
        let (mut lo, mut hi) = (k.saturating_sub(1) as f64 / n as f64, ((k + 1).min(n)) as f64 / n as f64);
        let r = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..80 {
            let (m1, m2) = (hi - r * (hi - lo), lo + r * (hi - lo));
            if f(m1) <= f(m2) { hi = m2 } else { lo = m1 }
        }
        lowest = lowest.min(f(0.5 * (lo + hi)));
    }
    lowest
}

fn climb_deg(pts: &[Point2], z: &[f64], i: usize) -> f64 {
    let (run, dz) = ((pts[i + 1] - pts[i]).norm(), z[i + 1] - z[i]);
    if run > 0.0 { (dz / run).atan().to_degrees() } else { 90.0 * dz.signum() * f64::from(dz != 0.0) }
}

/// Heading change at interior point `i` (radians, in [0, pi]) and the turn radius
/// there: the radius of the circle through the point and its neighbours, found as
/// the distance to the crossing of two perpendicular bisectors (`None` when the
/// three are collinear in order, 0 at a reversal); `None` for a zero-length leg.
fn turn_at(pts: &[Point2], i: usize) -> Option<(f64, Option<f64>)> {
    let (u, v) = (pts[i] - pts[i - 1], pts[i + 1] - pts[i]);
    if u.norm() == 0.0 || v.norm() == 0.0 {
        return None;
    }
    let mut d = v.y.atan2(v.x) - u.y.atan2(u.x);
    while d > std::f64::consts::PI {
        d -= 2.0 * std::f64::consts::PI;
    }
    while d < -std::f64::consts::PI {
        d += 2.0 * std::f64::consts::PI;
    }
    let theta = d.abs();
    // Centre O (relative to the first point) solves 2 b.O = |b|^2 and 2 c.O = |c|^2.
    let (b, c) = (pts[i] - pts[i - 1], pts[i + 1] - pts[i - 1]);
    let det = 2.0 * (b.x * c.y - b.y * c.x);
    let radius = if det.abs() < 1e-9 * b.norm() * c.norm() {
        (theta > 1.0).then_some(0.0)
    } else {
        let (rb, rc) = (b.norm_squared(), c.norm_squared());
        let o = Point2::new((rb * c.y - rc * b.y) / det, (rc * b.x - rb * c.x) / det);
        Some(o.norm())
    };
    Some((theta, radius))
}

/// Per constraint: `(point index, measured value)` for every measured item.
struct Measured {
    clearance: Vec<(usize, f64)>,
    clearance_fine: f64,
    climb: Vec<(usize, f64)>,
    dive: Vec<(usize, f64)>,
    turn: Vec<(usize, f64)>,
    radius: Vec<(usize, f64)>,
}

fn measure(g: &Grid, pts: &[Point2], z: &[f64]) -> Measured {
    let segments = 0..pts.len().saturating_sub(1);
    let mut clearance: Vec<_> = segments.clone().map(|i| (i, chord_clearance_exact(g, pts, z, i))).collect();
    if pts.len() == 1 {
        clearance.push((0, z[0] - height(g, pts[0])));
    }
    let fine = segments.clone().map(|i| chord_clearance(g, pts, z, i, 7)).fold(f64::INFINITY, f64::min);
    let angles: Vec<_> = segments.map(|i| (i, climb_deg(pts, z, i))).collect();
    let turns: Vec<_> = (1..pts.len().saturating_sub(1)).filter_map(|i| turn_at(pts, i).map(|t| (i, t))).collect();
    Measured {
        clearance_fine: if pts.len() == 1 { clearance[0].1 } else { fine },
        clearance,
        climb: angles.iter().map(|&(i, a)| (i, a.max(0.0))).collect(),
        dive: angles.iter().map(|&(i, a)| (i, (-a).max(0.0))).collect(),
        turn: turns.iter().map(|&(i, (t, _))| (i, t.to_degrees())).collect(),
        radius: turns.iter().filter_map(|&(i, (_, r))| r.map(|r| (i, r))).collect(),
    }
}

/// The documented rule: a limit holds within `1e-6 * max(|limit|, 1)`.
fn breaks(v: f64, limit: f64, larger_is_worse: bool) -> bool {
    let slack = TOLERANCE * limit.abs().max(1.0);
    if larger_is_worse { v > limit + slack } else { v < limit - slack }
}

/// Checks one constraint of `report` against the oracle's items and returns the extreme.
fn agree(
    report: &ConstraintReport,
    name: &str,
    items: &[(usize, f64)],
    limit: Option<f64>,
    larger_is_worse: bool,
) -> Result<Option<f64>, TestCaseError> {
    let pick = if larger_is_worse { f64::max } else { f64::min };
    let extreme = items.iter().map(|&(_, v)| v).reduce(pick);
    let check: &Check = report.checks.iter().find(|c| c.constraint == name).unwrap();
    match (check.value, extreme) {
        (Some(got), Some(want)) => prop_assert!(close(got, want), "{name}: reported {got}, oracle {want}"),
        (got, want) => prop_assert_eq!(got, want, "{}", name),
    }
    prop_assert_eq!(check.limit, limit, "{}", name);
    let count = limit.map_or(0, |l| items.iter().filter(|&&(_, v)| breaks(v, l, larger_is_worse)).count());
    prop_assert_eq!(check.holds, count == 0, "{}: holds", name);
    let violation = report.violations.iter().find(|v| v.constraint == name);
    prop_assert_eq!(violation.is_some(), count > 0, "{}: violation listed", name);
    if let (Some(v), Some(want)) = (violation, extreme) {
        prop_assert_eq!(v.count, count, "{}: count", name);
        prop_assert!(close(v.worst, want), "{}: worst {} vs {}", name, v.worst, want);
        let at = items.iter().filter(|&&(i, _)| i == v.at_point).map(|&(_, x)| x).reduce(pick);
        prop_assert!(at.is_some_and(|x| close(x, want)), "{}: at_point {} is not worst", name, v.at_point);
    }
    Ok(extreme)
}

fn grid_strategy() -> impl Strategy<Value = Grid> {
    (2usize..10, 2usize..10, 5.0f64..50.0, 5.0f64..50.0).prop_flat_map(|(cols, rows, dx, dy)| {
        proptest::collection::vec(-50.0f64..400.0, cols * rows)
            .prop_map(move |h| Grid::new(cols, rows, dx, dy, Point2::new(-300.0, 120.0), h).unwrap())
    })
}

/// 1 to 8 points in and around the grid (fractions of its extent), a few repeated.
fn track_strategy(g: &Grid) -> impl Strategy<Value = (Vec<Point2>, Vec<f64>)> + use<> {
    let (o, span) = (g.origin(), g.far_corner() - g.origin());
    let point = (-0.2f64..1.2, -0.2f64..1.2, 0.0f64..700.0, prop::bool::weighted(0.1));
    proptest::collection::vec(point, 1..9).prop_map(move |raw| {
        let mut pts: Vec<Point2> = Vec::new();
        let mut z = Vec::new();
        for (fx, fy, h, repeat) in raw {
            let p = match pts.last() {
                Some(&last) if repeat => last,
                _ => o + Point2::new(fx * span.x, fy * span.y),
            };
            pts.push(p);
            z.push(h);
        }
        (pts, z)
    })
}

fn limits_strategy() -> impl Strategy<Value = Limits> {
    (0.0f64..150.0, 1.0f64..89.0, 0.0f64..180.0, prop::option::of(0.0f64..400.0)).prop_map(|(c, climb, turn, r)| {
        Limits { clearance_m: c, max_climb_deg: climb, max_turn_deg: turn, min_turn_radius_m: r, max_altitude_m: None }
    })
}

fn report(pts: &[Point2], z: &[f64], g: &Grid, limits: &Limits) -> ConstraintReport {
    check_track(pts, z, g, limits, &RunControl::unattended()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, rng_seed: proptest::test_runner::RngSeed::Fixed(10), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_reported_extreme_equals_the_oracle(
        (g, (pts, z)) in grid_strategy().prop_flat_map(|g| { let t = track_strategy(&g); (Just(g), t) }),
        limits in limits_strategy(),
    ) {
        let r = report(&pts, &z, &g, &limits);
        let m = measure(&g, &pts, &z);
        let clearance = agree(&r, "clearance", &m.clearance, Some(limits.clearance_m), false)?.unwrap();
        prop_assert!(close(r.min_clearance_m, clearance));
        // No sample of the chord is lower than the exact minimum.
        prop_assert!(r.min_clearance_m <= m.clearance_fine + TOL * r.min_clearance_m.abs().max(1.0));
        let climb = agree(&r, "climb", &m.climb, Some(limits.max_climb_deg), true)?;
        prop_assert!(close(r.max_climb_deg, climb.unwrap_or(0.0)));
        let dive = agree(&r, "dive", &m.dive, Some(limits.max_climb_deg), true)?;
        prop_assert!(close(r.max_dive_deg, dive.unwrap_or(0.0)));
        let turn = agree(&r, "turn", &m.turn, Some(limits.max_turn_deg), true)?;
        prop_assert!(close(r.max_turn_deg, turn.unwrap_or(0.0)));
        let radius = agree(&r, "turn_radius", &m.radius, limits.min_turn_radius_m, false)?;
        match (r.min_turn_radius_m, radius) {
            (Some(got), Some(want)) => prop_assert!(close(got, want)),
            (got, want) => prop_assert_eq!(got, want),
        }
        prop_assert_eq!(r.ok, r.violations.is_empty());
        prop_assert_eq!(r.ok, r.checks.iter().all(|c| c.holds));
    }
}

// ---- Tracks built to break each limit by a small margin (and to hold by it) ----

/// Limits that only the constraint under test can break on the built tracks.
const LOOSE: Limits = Limits {
    clearance_m: 0.0,
    max_climb_deg: 89.0,
    max_turn_deg: 180.0,
    min_turn_radius_m: None,
    max_altitude_m: None,
};

/// A flat grid at height 0: `n x n` cells of 100 m.
fn flat(n: usize) -> Grid {
    Grid::new(n, n, 100.0, 100.0, Point2::new(0.0, 0.0), vec![0.0; n * n]).unwrap()
}

/// Points from a start, a first heading and per-leg lengths; `turns_deg[k]` is the
/// signed heading change at interior point `k + 1`.
fn polyline(start: Point2, legs: &[f64], turns_deg: &[f64]) -> Vec<Point2> {
    let mut pts = vec![start];
    let mut heading = 0.3f64;
    for (k, len) in legs.iter().enumerate() {
        if k > 0 {
            heading += turns_deg[k - 1].to_radians();
        }
        pts.push(pts[k] + Point2::new(heading.cos(), heading.sin()) * *len);
    }
    pts
}

/// The report's verdict on one constraint: `None` when it holds, else `(count, at_point)`,
/// and asserts it is the only broken one with its worst value `worst`.
fn verdict(r: &ConstraintReport, name: &str, worst: f64) -> Option<(usize, usize)> {
    let check = r.checks.iter().find(|c| c.constraint == name).unwrap();
    assert!(close(check.value.unwrap(), worst), "{name}: {:?} vs {worst}", check.value);
    assert!(r.violations.iter().all(|v| v.constraint == name), "{:?}", r.violations);
    assert_eq!(r.ok, check.holds);
    let v = r.violations.first()?;
    assert!(close(v.worst, worst));
    Some((v.count, v.at_point))
}

/// Signs: `+1` breaks the limit by `MARGIN`, `-1` holds it by `MARGIN`.
const BREAK: f64 = 1.0;
const HOLD: f64 = -1.0;

/// Two bumps (80 m and 60 m) under segments 2 and 4 of a level track whose samples
/// pass over their cell centres; the track clears the higher by `50 (1 -/+ MARGIN)`.
fn clearance_track(sign: f64) -> ConstraintReport {
    let mut h = vec![0.0; 30 * 11];
    h[5 * 30 + 10] = 80.0;
    h[5 * 30 + 18] = 60.0;
    let g = Grid::new(30, 11, 10.0, 10.0, Point2::new(0.0, 0.0), h).unwrap();
    let pts: Vec<_> = (0..6).map(|k| Point2::new(5.0 + 40.0 * k as f64, 55.0)).collect();
    let z = vec![80.0 + 50.0 * (1.0 - sign * MARGIN); 6];
    report(&pts, &z, &g, &Limits { clearance_m: 50.0, ..LOOSE })
}

#[test]
fn clearance_below_the_limit_by_a_small_margin_breaks_it_and_above_holds() {
    let worst = |s: f64| 50.0 * (1.0 - s * MARGIN);
    assert_eq!(verdict(&clearance_track(BREAK), "clearance", worst(BREAK)), Some((1, 2)));
    assert_eq!(verdict(&clearance_track(HOLD), "clearance", worst(HOLD)), None);
}

/// Level legs of 500 m with per-segment climb angles (degrees, negative: dive).
fn climbing(angles: &[f64], limit: f64) -> ConstraintReport {
    let pts: Vec<_> = (0..=angles.len()).map(|k| Point2::new(50.0 + 500.0 * k as f64, 150.0)).collect();
    let mut z = vec![3000.0];
    for a in angles {
        z.push(z.last().unwrap() + 500.0 * a.to_radians().tan());
    }
    report(&pts, &z, &flat(40), &Limits { max_climb_deg: limit, ..LOOSE })
}

#[test]
fn climb_and_dive_beyond_the_limit_by_a_small_margin_break_it_and_within_hold() {
    let l = 30.0;
    for (name, dir) in [("climb", 1.0), ("dive", -1.0)] {
        let angles = |s: f64| [5.0, l * (1.0 + s * MARGIN / 2.0), l * (1.0 + s * MARGIN), -10.0 * dir, 0.0];
        let broken = climbing(&angles(BREAK).map(|a| a * dir), l);
        assert_eq!(verdict(&broken, name, l * (1.0 + MARGIN)), Some((2, 2)), "{name}");
        let held = climbing(&angles(HOLD).map(|a| a * dir), l);
        assert_eq!(verdict(&held, name, l * (1.0 - MARGIN / 2.0)), None, "{name}");
    }
}

#[test]
fn a_turn_beyond_the_limit_by_a_small_margin_breaks_it_and_within_holds() {
    let l = 60.0;
    for s in [BREAK, HOLD] {
        let turns = [20.0, l * (1.0 + s * MARGIN / 2.0), -l * (1.0 + s * MARGIN), 10.0];
        let pts = polyline(Point2::new(5000.0, 5000.0), &[500.0; 5], &turns);
        let r = report(&pts, &[1000.0; 6], &flat(100), &Limits { max_turn_deg: l, ..LOOSE });
        let worst = if s == BREAK { l * (1.0 + MARGIN) } else { l * (1.0 - MARGIN / 2.0) };
        assert_eq!(verdict(&r, "turn", worst), (s == BREAK).then_some((2, 3)));
    }
}

#[test]
fn a_turn_radius_below_the_limit_by_a_small_margin_breaks_it_and_above_holds() {
    let big = 300.0;
    for s in [BREAK, HOLD] {
        // Legs of 100 m: the circle through a turn of theta has radius 50 / sin(theta / 2).
        let radii = [3.0 * big, big * (1.0 - s * MARGIN / 2.0), big * (1.0 - s * MARGIN), 2.0 * big];
        let turns: Vec<_> = radii
            .iter()
            .enumerate()
            .map(|(k, r)| (2.0 * (50.0 / r).asin()).to_degrees() * [1.0, -1.0][k % 2])
            .collect();
        let pts = polyline(Point2::new(5000.0, 5000.0), &[100.0; 5], &turns);
        let r = report(&pts, &[1000.0; 6], &flat(100), &Limits { min_turn_radius_m: Some(big), ..LOOSE });
        let worst = if s == BREAK { big * (1.0 - MARGIN) } else { big * (1.0 + MARGIN / 2.0) };
        assert_eq!(verdict(&r, "turn_radius", worst), (s == BREAK).then_some((2, 3)));
    }
}

#[test]
fn ties_name_the_first_worst_point() {
    let g = flat(40);
    // Clearance: a level track, every sample alike.
    let line: Vec<_> = (0..4).map(|k| Point2::new(50.0 + 300.0 * k as f64, 150.0)).collect();
    let r = report(&line, &[20.0; 4], &g, &Limits { clearance_m: 30.0, ..LOOSE });
    assert_eq!(verdict(&r, "clearance", 20.0), Some((3, 0)));
    // Climb and dive: two equal steps of 45 degrees after a level leg.
    for (name, dir) in [("climb", 1.0), ("dive", -1.0)] {
        let z = [3000.0, 3000.0, 3000.0 + dir * 300.0, 3000.0 + dir * 600.0];
        let r = report(&line, &z, &g, &Limits { max_climb_deg: 30.0, ..LOOSE });
        assert_eq!(verdict(&r, name, 45.0), Some((2, 1)), "{name}");
    }
    // Turn and radius: a closed square, left turns of 90 degrees at points 1 to 3.
    let square: Vec<_> = [(500.0, 500.0), (900.0, 500.0), (900.0, 900.0), (500.0, 900.0), (500.0, 500.0)]
        .map(|(x, y)| Point2::new(x, y))
        .to_vec();
    let r = report(&square, &[100.0; 5], &g, &Limits { max_turn_deg: 45.0, ..LOOSE });
    assert_eq!(verdict(&r, "turn", 90.0), Some((3, 1)));
    // The circle through three corners of the 400 m square has radius 200 sqrt(2).
    let r = report(&square, &[100.0; 5], &g, &Limits { min_turn_radius_m: Some(300.0), ..LOOSE });
    assert_eq!(verdict(&r, "turn_radius", 200.0 * 2f64.sqrt()), Some((3, 1)));
}

/// The smallest limit `l` whose allowance ends exactly at `v` (`l + slack(l) == v`),
/// and the next one below, whose allowance ends below `v`.
fn limits_ending_at(v: f64) -> (f64, f64) {
    let ends = |l: f64| l + TOLERANCE * l.abs().max(1.0);
    let mut l = v / (1.0 + TOLERANCE);
    for _ in 0..64 {
        match ends(l).partial_cmp(&v).unwrap() {
            std::cmp::Ordering::Less => l = l.next_up(),
            std::cmp::Ordering::Greater => l = l.next_down(),
            std::cmp::Ordering::Equal if ends(l.next_down()) == v => l = l.next_down(),
            std::cmp::Ordering::Equal => return (l, l.next_down()),
        }
    }
    panic!("no limit ends at {v}");
}

#[test]
fn a_limit_holds_up_to_its_rounding_allowance_and_breaks_just_past_it() {
    let g = flat(40);
    let line: Vec<_> = (0..3).map(|k| Point2::new(50.0 + 300.0 * k as f64, 150.0)).collect();
    // Smaller is worse: clearance exactly at `limit - slack` holds, one ulp lower breaks.
    let edge = 50.0 - TOLERANCE * 50.0;
    for (z, holds) in [(edge, true), (edge.next_down(), false), (50.0 - TOLERANCE * 25.0, true)] {
        let r = report(&line, &[z; 3], &g, &Limits { clearance_m: 50.0, ..LOOSE });
        assert_eq!(r.ok, holds, "clearance {z}");
    }
    // Larger is worse: a turn exactly at `limit + slack` holds, a limit one ulp lower breaks.
    let corner = polyline(Point2::new(500.0, 500.0), &[400.0; 2], &[70.0]);
    let v = report(&corner, &[100.0; 3], &g, &LOOSE).max_turn_deg;
    let (at_edge, below) = limits_ending_at(v);
    for (limit, holds) in [(at_edge, true), (below, false), (v - TOLERANCE * v / 2.0, true)] {
        let r = report(&corner, &[100.0; 3], &g, &Limits { max_turn_deg: limit, ..LOOSE });
        assert_eq!(r.ok, holds, "turn {v} against {limit}");
    }
}
