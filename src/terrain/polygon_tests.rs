//! The polygon tests against oracles of another kind: the winding number for
//! points, dense samples for segments and cells.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;

fn pts(v: &[(f64, f64)]) -> Vec<Point2> {
    v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
}

/// A square 0..10 with a square hole 4..6, and an L-shape.
fn square_with_hole() -> Polygon {
    Polygon::new(
        pts(&[(0., 0.), (10., 0.), (10., 10.), (0., 10.)]),
        vec![pts(&[(4., 4.), (4., 6.), (6., 6.), (6., 4.)])],
    )
}

/// The winding number of `ring` around `p` (not on it), by summed angles.
fn winding(ring: &[Point2], p: Point2) -> i32 {
    let total: f64 = (0..ring.len())
        .map(|i| {
            let (a, b) = (ring[i] - p, ring[(i + 1) % ring.len()] - p);
            (a.x * b.y - a.y * b.x).atan2(a.dot(&b))
        })
        .sum();
    (total / std::f64::consts::TAU).round() as i32
}

/// A random star-shaped (so simple) ring of `n` vertices around `c`, at radii in
/// `r`: vertex `k` at an angle in the `k`-th of `n` equal sectors, so no two
/// consecutive ones are more than two sectors apart.
fn star(rng: &mut ChaCha8Rng, c: Point2, n: usize, r: (f64, f64)) -> Vec<Point2> {
    let sector = std::f64::consts::TAU / n as f64;
    let angles: Vec<f64> = (0..n).map(|k| (k as f64 + rng.random_range(0.0..1.0)) * sector).collect();
    angles.iter().map(|t| c + Point2::new(t.cos(), t.sin()) * rng.random_range(r.0..r.1)).collect()
}

#[test]
fn points_are_inside_exactly_where_the_winding_numbers_say() {
    let mut rng = ChaCha8Rng::seed_from_u64(27);
    for _ in 0..200 {
        // Sectors of at most 45 degrees: the outer ring keeps 40 cos 45 > 20 m from
        // the centre, so the hole (within 20 m) lies inside it.
        let (n_outer, n_hole) = (rng.random_range(8..14), rng.random_range(3..8));
        let outer = star(&mut rng, Point2::new(0.0, 0.0), n_outer, (40.0, 100.0));
        let hole = star(&mut rng, Point2::new(0.0, 0.0), n_hole, (3.0, 20.0));
        assert_eq!(holes_defect(&outer, std::slice::from_ref(&hole)), None);
        assert_eq!(ring_defect(&outer), None);
        let polygon = Polygon::new(outer.clone(), vec![hole.clone()]);
        for _ in 0..200 {
            let p = Point2::new(rng.random_range(-120.0..120.0), rng.random_range(-120.0..120.0));
            let oracle = winding(&outer, p) != 0 && winding(&hole, p) == 0;
            assert_eq!(polygon.contains(p), oracle, "{p:?}");
        }
    }
}

#[test]
fn the_boundary_is_inside_and_the_hole_is_not() {
    let p = square_with_hole();
    for q in [(0., 0.), (10., 5.), (5., 10.), (4., 5.), (6., 6.), (1., 1.)] {
        assert!(p.contains(Point2::new(q.0, q.1)), "{q:?}");
    }
    for q in [(5., 5.), (-0.001, 5.), (10.001, 10.), (4.5, 5.5)] {
        assert!(!p.contains(Point2::new(q.0, q.1)), "{q:?}");
    }
    assert_eq!(p.bounds(), (Point2::new(0.0, 0.0), Point2::new(10.0, 10.0)));
}

/// Segments: any dense sample inside means the segment meets the polygon; a segment
/// that meets it with no sample inside passes within a sample step of its boundary.
#[test]
fn segments_meet_the_polygon_where_their_samples_do() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (mut met, mut missed) = (0, 0);
    for _ in 0..100 {
        let polygon = Polygon::new(star(&mut rng, Point2::new(0.0, 0.0), 9, (30.0, 60.0)), Vec::new());
        for _ in 0..100 {
            let a = Point2::new(rng.random_range(-90.0..90.0), rng.random_range(-90.0..90.0));
            let b = a + Point2::new(rng.random_range(-40.0..40.0), rng.random_range(-40.0..40.0));
            let samples = (0..=400).map(|k| a + (b - a) * (k as f64 / 400.0));
            let sampled = samples.clone().any(|q| polygon.contains(q));
            let meets = polygon.meets_segment(a, b);
            assert!(!sampled || meets, "{a:?} -> {b:?}");
            if meets && !sampled {
                let near = samples.map(|q| boundary_distance(&polygon, q)).fold(f64::INFINITY, f64::min);
                assert!(near <= (b - a).norm() / 400.0, "{a:?} -> {b:?} meets but stays {near} away");
            }
            if meets { met += 1 } else { missed += 1 }
        }
    }
    assert!(met > 1000 && missed > 1000, "{met} met, {missed} missed");
}

fn boundary_distance(polygon: &Polygon, q: Point2) -> f64 {
    let to_edge = |(a, b): (Point2, Point2)| {
        let d = b - a;
        let t = ((q - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
        (a + d * t - q).norm()
    };
    polygon.edges().map(to_edge).fold(f64::INFINITY, f64::min)
}

/// Cells: a rectangle meets the polygon when one of its dense samples is inside,
/// and one that meets it with none inside has the boundary within a sample step.
#[test]
fn rectangles_meet_the_polygon_where_their_samples_do() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let polygon = Polygon::new(
        star(&mut rng, Point2::new(0.0, 0.0), 12, (20.0, 60.0)),
        vec![star(&mut rng, Point2::new(0.0, 0.0), 5, (4.0, 14.0))],
    );
    let (mut met, mut missed) = (0, 0);
    for _ in 0..3000 {
        let lo = Point2::new(rng.random_range(-80.0..80.0), rng.random_range(-80.0..80.0));
        let hi = lo + Point2::new(rng.random_range(0.5..12.0), rng.random_range(0.5..12.0));
        let n = 40;
        let samples: Vec<Point2> = (0..=n)
            .flat_map(|i| (0..=n).map(move |j| (i, j)))
            .map(|(i, j)| lo + (hi - lo).component_mul(&Point2::new(i as f64 / n as f64, j as f64 / n as f64)))
            .collect();
        let sampled = samples.iter().any(|q| polygon.contains(*q));
        let meets = polygon.meets_rectangle(lo, hi);
        assert!(!sampled || meets, "{lo:?} {hi:?}");
        if meets && !sampled {
            let step = (hi - lo).norm() / n as f64;
            let near = samples.iter().map(|q| boundary_distance(&polygon, *q)).fold(f64::INFINITY, f64::min);
            assert!(near <= step, "{lo:?} {hi:?} meets but stays {near} away");
        }
        if meets { met += 1 } else { missed += 1 }
    }
    assert!(met > 300 && missed > 300, "{met} met, {missed} missed");
    // A cell wholly inside the hole does not meet it; one around the whole polygon does.
    let square = square_with_hole();
    assert!(!square.meets_rectangle(Point2::new(4.5, 4.5), Point2::new(5.5, 5.5)));
    assert!(square.meets_rectangle(Point2::new(-5.0, -5.0), Point2::new(20.0, 20.0)));
    assert!(square.meets_rectangle(Point2::new(10.0, 2.0), Point2::new(11.0, 3.0)), "a shared side");
}

#[test]
fn ring_defects_name_the_vertex() {
    assert_eq!(ring_defect(&pts(&[(0., 0.), (1., 0.)])), Some(RingDefect::TooFewVertices(2)));
    assert_eq!(ring_defect(&pts(&[(0., 0.), (1., 0.), (1., 0.), (0., 1.)])), Some(RingDefect::RepeatedVertex(2)));
    assert_eq!(ring_defect(&pts(&[(0., 0.), (1., 0.), (0., 1.), (0., 0.)])), Some(RingDefect::RepeatedVertex(0)));
    assert_eq!(ring_defect(&pts(&[(0., 0.), (1., 1.), (2., 2.)])), Some(RingDefect::NoArea));
    // A bow tie: edge 0 ((0,0)-(3,3)) crosses edge 2 ((3,0)-(0,2)); a symmetric one has no area.
    assert_eq!(ring_defect(&pts(&[(0., 0.), (3., 3.), (3., 0.), (0., 2.)])), Some(RingDefect::SelfIntersection(0, 2)));
    assert_eq!(ring_defect(&pts(&[(0., 0.), (2., 2.), (2., 0.), (0., 2.)])), Some(RingDefect::NoArea));
    // A spike folding back along its edge.
    assert_eq!(ring_defect(&pts(&[(0., 0.), (4., 0.), (2., 0.), (2., 3.)])), Some(RingDefect::SelfIntersection(0, 1)));
    // A vertex touching a non-adjacent edge.
    assert_eq!(
        ring_defect(&pts(&[(0., 0.), (4., 0.), (4., 4.), (2., 0.), (0., 4.)]))
            .map(|d| matches!(d, RingDefect::SelfIntersection(..))),
        Some(true)
    );
    assert_eq!(ring_defect(&pts(&[(0., 0.), (4., 0.), (4., 4.), (2., 1.), (0., 4.)])), None);
}

#[test]
fn holes_must_lie_apart_inside_the_outer_ring() {
    let outer = pts(&[(0., 0.), (10., 0.), (10., 10.), (0., 10.)]);
    let hole = |x: f64, y: f64, s: f64| pts(&[(x, y), (x + s, y), (x + s, y + s), (x, y + s)]);
    assert_eq!(holes_defect(&outer, &[hole(1., 1., 2.), hole(5., 5., 2.)]), None);
    assert_eq!(holes_defect(&outer, &[hole(9., 9., 2.)]), Some(HoleDefect::Outside(0, 1)));
    assert_eq!(holes_defect(&outer, &[hole(1., 1., 2.), hole(2., 2., 2.)]), Some(HoleDefect::Crosses(1, 1)));
    assert_eq!(holes_defect(&outer, &[hole(0., 1., 2.)]), Some(HoleDefect::Crosses(0, 0)));
    assert_eq!(holes_defect(&outer, &[hole(1., 1., 6.), hole(2., 2., 2.)]), Some(HoleDefect::Nested(1, 0)));
    assert_eq!(holes_defect(&outer, &[hole(2., 2., 2.), hole(1., 1., 6.)]), Some(HoleDefect::Nested(1, 0)));
}

#[test]
fn the_signed_area_is_positive_counter_clockwise() {
    let ccw = pts(&[(0., 0.), (3., 0.), (3., 2.), (0., 2.)]);
    assert_eq!(signed_area2(&ccw), 12.0);
    assert_eq!(signed_area2(&ccw.iter().rev().copied().collect::<Vec<_>>()), -12.0);
}
