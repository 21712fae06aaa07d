//! The joins of the lattice track's ends and their densification, beyond
//! `joins.rs`'s own tests: the goal end over an arc, tracks just long (or too
//! short) for both joins, the join lengths `sqrt(6 |o| R) 1.25^k`, where and how
//! finely `densified` cuts.

use super::tests::{leg, tightest};
use super::*;

/// A point `(x, y)`.
fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// The lattice test track over an arc of `R' = 1.1 R` from `(0, 0)` and then
/// straight north, flown the other way: it arrives over the arc, so the goal's
/// join (offset 10 m) is the one that must be longer; it keeps `R`, the start is
/// unmoved and the goal exact.
#[test]
fn a_join_at_the_goal_over_an_arc_keeps_radius_r() {
    let (radius, step) = (300.0, 5.0);
    let mut arc = leg(0.0, step, Some(radius * (1.0 + JOIN_MARGIN)));
    arc.extend(leg(2000.0, step, None).iter().skip(1).map(|q| p(330.0, 330.0 + q.x)));
    arc.reverse();
    let (start, goal) = (arc[0], p(-6.0, 8.0));
    let j = join_ends(&arc, (start, goal), radius).unwrap().points;
    assert_eq!((j[0], *j.last().unwrap()), (start, goal));
    assert!(tightest(&j) >= radius * (1.0 - TOLERANCE), "{}", tightest(&j));
}

/// Straight, offsets 5 m at the start and 6 m at the goal, `R` 500 m: the joins
/// take `sqrt(6 |o| R)`, 122.5 and 134.2 m. A 400 m track holds both and is joined
/// at radius `R`; a 200 m one holds either but not both and is not joined.
#[test]
fn a_track_is_joined_when_it_holds_both_joins_and_not_when_it_holds_only_each() {
    let radius = 500.0;
    for (length, joined) in [(400.0, true), (200.0, false)] {
        let centres = leg(length, 10.0, None);
        let (start, goal) = (p(3.0, -4.0), p(length, 6.0));
        let j = join_ends(&centres, (start, goal), radius).map(|j| j.points);
        assert_eq!(j.is_some(), joined, "{length} m");
        if let Some(j) = j {
            assert_eq!((j[0], *j.last().unwrap()), (start, goal));
            assert!(tightest(&j) >= radius * (1.0 - TOLERANCE), "{}", tightest(&j));
        }
    }
}

/// Over the arc of `lattice.rs`'s test (`R` 300 m, the lattice's samples kept as
/// they are), for offsets of 10 to 15 m in four directions: each join ends, past
/// its last moved sample and within one sample spacing, at `sqrt(6 |o| R)` times a
/// power of 1.25 (the module doc's sequence of lengths).
#[test]
fn the_join_over_an_arc_is_the_first_length_times_a_power_of_one_and_a_quarter() {
    let (radius, step) = (300.0, 5.0);
    let mut arc = leg(0.0, step, Some(radius * (1.0 + JOIN_MARGIN)));
    arc.extend(leg(2000.0, step, None).iter().skip(1).map(|q| p(330.0, 330.0 + q.x)));
    let spacing = arc.windows(2).map(|w| (w[1] - w[0]).norm()).fold(0.0, f64::max);
    let along: Vec<f64> = std::iter::once(0.0)
        .chain(arc.windows(2).scan(0.0, |s, w| {
            *s += (w[1] - w[0]).norm();
            Some(*s)
        }))
        .collect();
    for o in [p(-6.0, 8.0), p(6.0, -8.0), p(0.0, 15.0), p(-12.0, -5.0)] {
        let j = join_ends(&arc, (o, *arc.last().unwrap()), radius).unwrap().points;
        assert_eq!(j.len(), arc.len(), "5 m samples are finer than a join needs: none added");
        let last_moved = (0..arc.len()).rev().find(|&i| j[i] != arc[i]).unwrap();
        let m = along[last_moved];
        let first = (6.0 * o.norm() * radius).sqrt();
        let k = (0..16).find(|&k| {
            let d = first * 1.25f64.powi(k);
            d > m && d <= m + spacing
        });
        assert!(
            k.is_some(),
            "offset {o:?}: last moved sample at {m} m: no {first} x 1.25^k within {spacing} m past it"
        );
    }
}

/// A single straight segment of 1000 m near both ends (offset 6 m, `R` 500 m) is
/// cut into the fewest equal pieces of at most `sqrt(6 o R) / 16 = 8.39` m: 120
/// of 8.33 m, evenly from its start to its end.
#[test]
fn a_straight_segment_is_cut_into_the_fewest_equal_pieces_short_enough_for_a_join() {
    let (a, b) = (p(1000.0, 2000.0), p(1600.0, 2800.0));
    let d = densified(&[a, b], 6.0, 500.0);
    assert_eq!(d.len(), 121);
    for (k, q) in d.iter().enumerate() {
        assert!((q - (a + (b - a) * (k as f64 / 120.0))).norm() < 1e-9, "piece end {k}: {q:?}");
    }
    assert_eq!(densified(&[a, b], 0.0, 500.0), vec![a, b], "no offset: nothing to cut");
}

/// 30 straight segments of 100 m (offset 6 m, `R` 500 m: the reach is
/// `2 sqrt(6 o / (1/R - 1/1.1R))` = 889.9 m): the 9 segments starting within it of
/// the start and the 9 ending within it of the end are cut into 12 pieces each, the
/// 12 in the middle are left whole.
#[test]
fn only_the_segments_within_reach_of_an_end_are_cut() {
    let centres: Vec<Point2> = (0..=30).map(|i| p(1000.0 + 60.0 * i as f64, 2000.0 + 80.0 * i as f64)).collect();
    let d = densified(&centres, 6.0, 500.0);
    let lengths: Vec<f64> = d.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let cut = |n: usize| std::iter::repeat_n(100.0 / 12.0, n);
    let want: Vec<f64> = cut(9 * 12).chain(std::iter::repeat_n(100.0, 12)).chain(cut(9 * 12)).collect();
    assert_eq!(lengths.len(), want.len());
    assert!(lengths.iter().zip(&want).all(|(l, w)| (l - w).abs() < 1e-9), "{lengths:?}");
}

/// A track of 20 m segments that turns by one degree at its second sample, then runs
/// straight: the two segments at the turn are an arc's and left whole, the straight
/// last one is cut into 3 pieces (`sqrt(6 o R) / 16 = 8.39` m).
#[test]
fn the_segments_at_a_turn_however_gentle_are_left_whole() {
    let dir = p(1f64.to_radians().cos(), 1f64.to_radians().sin());
    let c0 = p(1000.0, 2000.0);
    let c1 = c0 + p(20.0, 0.0);
    let (c2, c3) = (c1 + dir * 20.0, c1 + dir * 40.0);
    let d = densified(&[c0, c1, c2, c3], 6.0, 500.0);
    assert_eq!(d.len(), 6, "{d:?}");
    assert_eq!(&d[..3], &[c0, c1, c2]);
    assert!((d[3] - (c2 + (c3 - c2) / 3.0)).norm() < 1e-9 && (d[4] - (c2 + (c3 - c2) * (2.0 / 3.0))).norm() < 1e-9);
    assert_eq!(d[5], c3);
}
