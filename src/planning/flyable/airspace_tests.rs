//! The 3D zone test against dense samples of the segment, and the report's check.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::planning::model::mission::Xy;

fn square(lo: f64, hi: f64) -> Vec<Point2> {
    vec![Point2::new(lo, lo), Point2::new(hi, lo), Point2::new(hi, hi), Point2::new(lo, hi)]
}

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

#[test]
fn the_part_in_the_band_is_where_the_altitude_is_between_floor_and_ceiling() {
    assert_eq!(in_band((0.0, 100.0), (25.0, 50.0)), Some((0.25, 0.5)));
    assert_eq!(in_band((100.0, 0.0), (25.0, 50.0)), Some((0.5, 0.75)));
    assert_eq!(in_band((0.0, 10.0), (25.0, 50.0)), None);
    assert_eq!(in_band((30.0, 30.0), (25.0, 50.0)), Some((0.0, 1.0)));
    assert_eq!(in_band((60.0, 60.0), (25.0, 50.0)), None);
    assert_eq!(in_band((0.0, 100.0), (f64::NEG_INFINITY, 50.0)), Some((0.0, 0.5)));
    assert_eq!(in_band((0.0, 100.0), (100.0, f64::INFINITY)), Some((1.0, 1.0)), "touching the floor enters");
}

/// Random 3D segments against a square zone 40..60 with a band 100..200: a segment
/// enters exactly when one of its dense samples is inside (up to segments that
/// graze it within a sample step).
#[test]
fn a_segment_enters_where_its_samples_do() {
    let area = Polygon::new(square(40.0, 60.0), Vec::new());
    let band = (100.0, 200.0);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (mut entered, mut clear) = (0, 0);
    for _ in 0..4000 {
        let a = (Point2::new(rng.random_range(0.0..100.0), rng.random_range(0.0..100.0)), rng.random_range(0.0..300.0));
        let b = (Point2::new(rng.random_range(0.0..100.0), rng.random_range(0.0..100.0)), rng.random_range(0.0..300.0));
        let n = 2000;
        let samples = (0..=n).map(|k| {
            let t = k as f64 / n as f64;
            (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
        });
        let inside = |(p, z): (Point2, f64)| area.contains(p) && z >= band.0 && z <= band.1;
        let sampled = samples.clone().any(inside);
        let enters = segment_enters(&area, band, a, b);
        assert!(!sampled || enters, "{a:?} -> {b:?}");
        if enters && !sampled {
            // Then some sample is within a step of the zone, in the plane and in altitude.
            let step = ((b.0 - a.0).norm() + (b.1 - a.1).abs()) / n as f64;
            let near = |(p, z): (Point2, f64)| {
                let dx = (40.0 - p.x).max(p.x - 60.0).max(0.0);
                let dy = (40.0 - p.y).max(p.y - 60.0).max(0.0);
                let dz = (band.0 - z).max(z - band.1).max(0.0);
                dx.hypot(dy) + dz <= 2.0 * step
            };
            assert!(samples.clone().any(near), "{a:?} -> {b:?} enters but stays away");
        }
        if enters { entered += 1 } else { clear += 1 }
    }
    assert!(entered > 300 && clear > 300, "{entered} entered, {clear} clear");
}

/// Over the zone above its ceiling, under its floor and beside it: clear; through
/// it: the count of entering segments and the first of them.
#[test]
fn the_check_counts_the_segments_that_enter_a_polygon_zone() {
    let xy = |p: Point2| Xy { x: p.x, y: p.y };
    let zone = NoFlyZone {
        floor_m: Some(100.0),
        ceiling_m: Some(200.0),
        ..NoFlyZone::polygon(square(40.0, 60.0).into_iter().map(xy).collect(), Vec::new())
    };
    let line: Vec<Point2> = (0..=10).map(|k| Point2::new(10.0 * k as f64, 50.0)).collect();
    for (z, want) in [(250.0, 0.0), (50.0, 0.0), (150.0, 4.0)] {
        let mut r = report();
        check_zones(&mut r, &line, &[z; 11], std::slice::from_ref(&zone));
        assert_eq!(r.checks.len(), 1);
        assert_eq!(r.checks[0].value, Some(want), "at {z} m");
        assert_eq!(r.ok, want == 0.0);
        if want > 0.0 {
            // Segments 3 (30..40, touching at 40), 4, 5 and 6 (60..70, touching at 60).
            assert_eq!((r.violations[0].at_point, r.violations[0].count), (3, 4));
        }
    }
    let beside: Vec<Point2> = line.iter().map(|p| Point2::new(p.x, 80.0)).collect();
    let mut r = report();
    check_zones(&mut r, &beside, &[150.0; 11], std::slice::from_ref(&zone));
    assert!(r.ok && r.checks[0].holds);
    let mut circles_only = report();
    check_zones(&mut circles_only, &line, &[150.0; 11], &[NoFlyZone::circle(Xy { x: 50.0, y: 50.0 }, 10.0)]);
    assert!(circles_only.checks.is_empty() && circles_only.ok);
}
