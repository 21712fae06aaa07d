//! The primitives against their definition: ends on cell centres at the right
//! headings, radius `>= R` (also measured from every sample triple), samples a cell
//! apart, the cells they touch, and the end search against brute force.

use super::*;
use crate::planning::model::mission::turn_radius_m;
use crate::planning::search::lattice::cells::touched_cells;
use crate::planning::search::lattice::primitives::{arc_end, push_leg};
use crate::terrain::grid::Point2;
use std::f64::consts::TAU;

/// (R, cell sides, headings) covering square and rectangular cells, R under a cell,
/// a few cells and the paper's UAV (150 m/s, 30 degrees: 3.97 km on 50 m cells).
fn configurations() -> Vec<(f64, (f64, f64), Headings)> {
    vec![
        (45.0, (30.0, 30.0), Headings::Eight),
        (110.0, (30.0, 30.0), Headings::Sixteen),
        (9.0, (30.0, 30.0), Headings::Sixteen),
        (150.0, (30.0, 40.0), Headings::Sixteen),
        (333.0, (50.0, 20.0), Headings::Eight),
        (turn_radius_m(150.0, 30.0, None), (50.0, 50.0), Headings::Sixteen),
    ]
}

/// The angle from `u` to `v`, radians counter-clockwise.
pub(crate) fn angle(u: Point2, v: Point2) -> f64 {
    (u.x * v.y - u.y * v.x).atan2(u.dot(&v))
}

/// The radius of the circle through three points (infinite when collinear).
pub(crate) fn circumradius(a: Point2, b: Point2, c: Point2) -> f64 {
    let area2 = ((b - a).x * (c - a).y - (b - a).y * (c - a).x).abs();
    (b - a).norm() * (c - b).norm() * (c - a).norm() / (2.0 * area2)
}

#[test]
fn every_primitive_ends_on_a_cell_centre_at_its_heading_with_a_radius_of_at_least_r() {
    for (r, cell, headings) in configurations() {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        let (n, step) = (headings.count(), cell.0.min(cell.1));
        let max_turn = ARC_SAMPLE_MAX_TURN.min(step / r) * (1.0 + 1e-9);
        assert_eq!(set.all().len(), 3 * n);
        for (i, p) in set.all().iter().enumerate() {
            let h = i / 3;
            let to = [h, (h + 1) % n, (h + n - 1) % n][i % 3];
            assert_eq!((p.from_heading(), p.to_heading()), (h, to), "R {r}: primitive {i}");
            let s = p.samples();
            let end = Point2::new(p.offset().0 as f64 * cell.0, p.offset().1 as f64 * cell.1);
            assert_eq!((s[0], s[s.len() - 1]), (Point2::zeros(), end), "R {r}: primitive {i} ends");
            assert_eq!(p.radius().is_some(), i % 3 != 0);
            assert!(p.radius().is_none_or(|radius| radius >= r), "R {r}: primitive {i} radius {:?}", p.radius());
            let length: f64 = s.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            assert!((length - p.length()).abs() < 1e-9 * length);
            assert!(s.windows(2).all(|w| (w[1] - w[0]).norm() <= step * (1.0 + 1e-12)), "R {r}: spacing");
            // Tangent to its headings at both ends, turning smoothly, by exactly the
            // heading change, with every sample triple's circle at least R.
            let first = s[1] - s[0];
            let last = s[s.len() - 1] - s[s.len() - 2];
            assert!(angle(set.direction(h), first).abs() <= max_turn, "R {r}: primitive {i} leaves off heading");
            assert!(angle(last, set.direction(to)).abs() <= max_turn, "R {r}: primitive {i} arrives off heading");
            let mut turned = angle(set.direction(h), first) + angle(last, set.direction(to));
            for w in s.windows(3) {
                let t = angle(w[1] - w[0], w[2] - w[1]);
                assert!(t.abs() <= max_turn, "R {r}: primitive {i} turns {t} between samples");
                turned += t;
                let radius = circumradius(w[0], w[1], w[2]);
                assert!(radius >= r * (1.0 - 1e-9), "R {r}: primitive {i}: circumradius {radius}");
            }
            let change = angle(set.direction(h), set.direction(to));
            assert!((turned - change).abs() < 1e-9, "R {r}: primitive {i} turns {turned}, not {change}");
        }
    }
}

#[test]
fn straight_legs_are_the_lattice_vectors_of_their_headings() {
    let set = MotionPrimitives::new(100.0, (30.0, 40.0), Headings::Sixteen).unwrap();
    let steps: Vec<(isize, isize)> = (0..16).map(|h| set.all()[3 * h].offset()).collect();
    assert_eq!(&steps[..5], &[(1, 0), (2, 1), (1, 1), (1, 2), (0, 1)]);
    for h in 0..16 {
        assert_eq!(steps[h], Headings::Sixteen.cell_step(h));
        assert_eq!(steps[(h + 8) % 16], (-steps[h].0, -steps[h].1), "opposite headings");
        let (i, j) = steps[h];
        let along = Point2::new(i as f64 * 30.0, j as f64 * 40.0);
        assert!((set.direction(h) - along / along.norm()).norm() < 1e-15);
        assert_eq!(set.nearest_heading(along * 3.0), h);
    }
    let eight: Vec<(isize, isize)> = (0..8).map(|h| Headings::Eight.cell_step(h)).collect();
    assert_eq!(eight, [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]);
}

/// The primitives from a heading are its straight leg and its two arcs, left then
/// right, at their indices in `all`.
#[test]
fn the_primitives_from_a_heading_are_its_three() {
    let set = MotionPrimitives::new(100.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    for h in 0..16 {
        let from: Vec<(usize, &Primitive)> = set.from_heading(h).collect();
        let indices: Vec<usize> = from.iter().map(|(i, _)| *i).collect();
        assert_eq!(indices, [3 * h, 3 * h + 1, 3 * h + 2]);
        let to: Vec<usize> = from.iter().map(|(_, p)| p.to_heading()).collect();
        assert_eq!(to, [h, (h + 1) % 16, (h + 15) % 16]);
        assert!(from.iter().all(|(i, p)| p.from_heading() == h && *p == &set.all()[*i]));
    }
}

/// A direction exactly between two headings goes to the lower one: on cells of 30 x
/// 60 m the bisectors of headings 2 and 3 (and 3 and 4, ...) are bit-exact ties.
#[test]
fn a_direction_between_two_headings_goes_to_the_lower() {
    let set = MotionPrimitives::new(100.0, (30.0, 60.0), Headings::Sixteen).unwrap();
    for h in [2, 3, 4, 5, 10, 11, 12, 13] {
        let between = set.direction(h) + set.direction(h + 1);
        let d = between / between.norm();
        assert_eq!(set.direction(h).dot(&d), set.direction(h + 1).dot(&d), "a tie at {h}");
        assert_eq!(set.nearest_heading(between), h);
        assert_eq!(set.nearest_heading(set.direction(h) * 2.0 + set.direction(h + 1)), h);
        assert_eq!(set.nearest_heading(set.direction(h) + set.direction(h + 1) * 2.0), h + 1);
    }
}

/// The first end in the documented order among the cells of the box `reach` cells
/// around `centre`: both legs at least `tangent`, the least leg sum, then the least
/// leg difference, then the lowest row and column (legs computed as the search
/// computes them, so ties are ties bit for bit). `None` when no cell of the box has
/// both legs.
fn brute_force_end(
    (u0, u1): (Point2, Point2),
    tangent: f64,
    cell: (f64, f64),
    (centre, reach): ((isize, isize), isize),
) -> Option<(f64, (isize, isize))> {
    let det = u0.x * u1.y - u0.y * u1.x;
    let key = |i: isize, j: isize| {
        let q = Point2::new(i as f64 * cell.0, j as f64 * cell.1);
        let (a, b) = ((q.x * u1.y - q.y * u1.x) / det, (u0.x * q.y - u0.y * q.x) / det);
        (a >= tangent && b >= tangent).then_some((a + b, (a - b).abs(), (j, i)))
    };
    let rows = centre.1 - reach..=centre.1 + reach;
    rows.flat_map(|j| (centre.0 - reach..=centre.0 + reach).filter_map(move |i| key(i, j)))
        .min_by(|k, o| k.0.total_cmp(&o.0).then(k.1.total_cmp(&o.1)).then(k.2.cmp(&o.2)))
        .map(|(sum, _, (j, i))| (sum, (i, j)))
}

/// Each arc's end is the first of a brute-force box far larger than the search's
/// rings, in the documented order.
#[test]
fn every_arc_end_is_the_first_of_a_brute_force_box_in_the_documented_order() {
    let long = [(700.0, (30.0, 30.0), Headings::Sixteen), (2700.0, (30.0, 30.0), Headings::Sixteen)];
    let wide = [(400.0, (30.0, 12.0), Headings::Sixteen), (250.0, (7.0, 30.0), Headings::Eight)];
    for (r, cell, headings) in configurations().into_iter().chain(long).chain(wide) {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        for p in set.all().iter().filter(|p| p.radius().is_some()) {
            let (u0, u1) = (set.direction(p.from_heading()), set.direction(p.to_heading()));
            let tangent = r * (angle(u0, u1).abs() / 2.0).tan();
            let reach = (6.0 * r / cell.0.min(cell.1)).ceil() as isize + 6;
            let (_, first) = brute_force_end((u0, u1), tangent, cell, ((0, 0), reach)).unwrap();
            assert_eq!(first, p.offset(), "R {r}: arc {} -> {}", p.from_heading(), p.to_heading());
        }
    }
}

/// The end search for any two directions of norm at most 1, not only two
/// neighbouring headings: turns up to 170 degrees, where a ring's far corner holds
/// larger leg sums than the next ring's near side (so where the search stops
/// matters), and directions whose components are quarters on cells of whole metres,
/// where leg sums tie bit for bit (so the tie-breaks decide). Against a brute-force
/// box around the apex holding every cell whose leg sum is at most the one found
/// (such a cell is within that sum minus `2 tangent` of the apex). The first two
/// cases were found by a search for ends that a ring stop one ring too early, or
/// at `(ring - 1) + cell` instead of `(ring - 1) cell`, would miss.
#[test]
fn the_end_search_for_any_two_directions_is_the_first_of_a_brute_force_box() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(26);
    let quarters = |rng: &mut rand_chacha::ChaCha8Rng| loop {
        let v = Point2::new(rng.random_range(-4..=4) as f64 / 4.0, rng.random_range(-4..=4) as f64 / 4.0);
        if (0.25..=1.0).contains(&v.norm()) {
            return v;
        }
    };
    let turn = |t0: f64, t1: f64| (Point2::new(t0.cos(), t0.sin()), Point2::new((t0 + t1).cos(), (t0 + t1).sin()));
    let found_by_search = [
        (turn(5.054842590254653, 1.356844046619663), (3.0, 5.0), 0.5),
        (turn(4.292360154025861, 2.1892395199077637), (1.0, 1.0), 6.0),
    ];
    let (mut ties, mut cases) = (0, 0);
    while cases < 12_000 {
        let ((u0, u1), cell, tangent) = match found_by_search.get(cases) {
            Some(&case) => case,
            None => {
                let directions = if cases % 4 == 0 {
                    (quarters(&mut rng), quarters(&mut rng))
                } else {
                    turn(rng.random_range(0.0..TAU), rng.random_range(0.1..3.0))
                };
                let cell = (rng.random_range(1..=6) as f64, rng.random_range(1..=6) as f64);
                (directions, cell, rng.random_range(0..=40) as f64 / 4.0)
            }
        };
        if angle(u0, u1).abs() < 0.1 || angle(u0, u1).abs() > 3.0 {
            continue;
        }
        let apex = (u0 + u1) * tangent;
        let centre = ((apex.x / cell.0).round() as isize, (apex.y / cell.1).round() as isize);
        let found = arc_end((u0, u1), tangent, cell).expect("an end within the rings");
        let det = u0.x * u1.y - u0.y * u1.x;
        let legs = |(i, j): (isize, isize)| {
            let q = Point2::new(i as f64 * cell.0, j as f64 * cell.1);
            ((q.x * u1.y - q.y * u1.x) / det, (u0.x * q.y - u0.y * q.x) / det)
        };
        let (a, b) = legs(found.offset);
        let reach = ((a + b - 2.0 * tangent) / cell.0.min(cell.1)).ceil() as isize + 2;
        let (sum, first) = brute_force_end((u0, u1), tangent, cell, (centre, reach)).unwrap();
        assert_eq!(found.offset, first, "{u0:?} -> {u1:?}, tangent {tangent}, cells {cell:?}");
        let box_cells = (-reach..=reach).flat_map(|j| (-reach..=reach).map(move |i| (centre.0 + i, centre.1 + j)));
        let tied = box_cells.filter(|&c| {
            let (a, b) = legs(c);
            a >= tangent && b >= tangent && a + b == sum
        });
        ties += usize::from(tied.count() > 1);
        cases += 1;
    }
    assert!(ties > 100, "only {ties} cases with a tie in the least leg sum");
}

/// Every point of every segment (sampled densely) lies in a touched cell.
#[test]
fn the_touched_cells_hold_every_point_of_the_polyline() {
    for (r, cell, headings) in configurations() {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        for p in set.all() {
            for w in p.samples().windows(2) {
                for k in 0..=64 {
                    let q = w[0] + (w[1] - w[0]) * (k as f64 / 64.0);
                    let at = ((q.x / cell.0).round() as isize, (q.y / cell.1).round() as isize);
                    assert!(p.cells().binary_search_by_key(&(at.1, at.0), |&(i, j)| (j, i)).is_ok(), "{at:?}");
                }
            }
            let (lo, hi) = (p.cells()[0], p.cells()[p.cells().len() - 1]);
            assert!(lo.1 <= hi.1 && p.cells().contains(&(0, 0)) && p.cells().contains(&p.offset()));
        }
    }
}

/// The distance from `q` to the polyline `p`.
pub(crate) fn distance_to(p: &[Point2], q: Point2) -> f64 {
    p.windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let t = ((q - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (w[0] + d * t - q).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Sampled farther apart, each primitive keeps its shape: the same headings, end
/// and radius as sampled a cell apart; samples at most the step (and on arcs 5
/// degrees) apart, each on the cell-spaced polyline to within its chords' sagitta;
/// resampled a cell apart, the cell-spaced primitive bit for bit; and its cells hold
/// every point of both polylines. A step under a cell is a cell.
#[test]
fn primitives_sampled_farther_apart_keep_their_shape_and_cells() {
    let paper = turn_radius_m(150.0, 30.0, None);
    for (r, cell, step) in [(paper, (30.0, 30.0), paper * ARC_SAMPLE_MAX_TURN), (900.0, (30.0, 40.0), 100.0)] {
        let fine = MotionPrimitives::new(r, cell, Headings::Sixteen).unwrap();
        let priced = MotionPrimitives::sampled_every(r, cell, Headings::Sixteen, step).unwrap();
        let small = cell.0.min(cell.1);
        let sagitta = small * small / (8.0 * r) + 1e-9;
        for (f, p) in fine.all().iter().zip(priced.all()) {
            let shape = |q: &Primitive| (q.from_heading(), q.to_heading(), q.offset(), q.radius());
            assert_eq!(shape(f), shape(p));
            assert_eq!(p.samples_every(small), f.samples(), "resampled a cell apart");
            assert_eq!((p.samples()[0], p.samples().last()), (Point2::zeros(), f.samples().last()));
            assert!(p.samples().len() < f.samples().len() || p.radius().is_none());
            for w in p.samples().windows(3) {
                assert!((w[1] - w[0]).norm() <= step * (1.0 + 1e-12));
                assert!(angle(w[1] - w[0], w[2] - w[1]).abs() <= ARC_SAMPLE_MAX_TURN + 1e-12);
            }
            for &q in p.samples() {
                assert!(distance_to(f.samples(), q) <= sagitta, "a sample off the shape");
            }
            for q in f.samples().iter().chain(p.samples()) {
                let at = ((q.x / cell.0).round() as isize, (q.y / cell.1).round() as isize);
                assert!(p.cells().contains(&at), "{at:?} not among the cells");
            }
            assert!(f.cells().iter().all(|c| p.cells().contains(c)), "the flown samples' cells");
        }
    }
    let fine = MotionPrimitives::new(200.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    for step in [10.0, 30.0, f64::NAN, f64::INFINITY, -5.0] {
        assert_eq!(MotionPrimitives::sampled_every(200.0, (30.0, 30.0), Headings::Sixteen, step).unwrap(), fine);
    }
}

#[test]
fn a_radius_or_cell_that_cannot_be_used_is_refused() {
    let ok = (30.0, 30.0);
    assert_eq!(MotionPrimitives::new(0.0, ok, Headings::Eight), Err(PrimitiveError::TurnRadius(0.0)));
    assert!(matches!(MotionPrimitives::new(f64::NAN, ok, Headings::Eight), Err(PrimitiveError::TurnRadius(_))));
    assert_eq!(MotionPrimitives::new(10.0, (0.0, 30.0), Headings::Eight), Err(PrimitiveError::CellSize(0.0, 30.0)));
    for bad in [(30.0, 0.0), (-30.0, 30.0), (30.0, -1.0), (f64::INFINITY, 30.0), (30.0, f64::NAN)] {
        let refused = MotionPrimitives::new(10.0, bad, Headings::Eight);
        assert!(matches!(refused, Err(PrimitiveError::CellSize(..))), "{bad:?}: {refused:?}");
    }
    let huge = 30.0 * (MAX_TURN_RADIUS_CELLS + 1.0);
    assert!(matches!(MotionPrimitives::new(huge, ok, Headings::Sixteen), Err(PrimitiveError::RadiusTooLarge(_))));
    assert!(MotionPrimitives::new(30.0 * MAX_TURN_RADIUS_CELLS, ok, Headings::Sixteen).is_ok());
}

/// At the paper's 150 m/s on 50 m cells the arcs are tens of cells long, sampled a
/// cell apart, and built at once.
#[test]
fn the_paper_uavs_arcs_are_long_and_sampled_a_cell_apart() {
    let r = turn_radius_m(150.0, 30.0, None);
    assert!((r - 3973.0).abs() < 1.0, "R = {r}");
    let start = std::time::Instant::now();
    let set = MotionPrimitives::new(r, (50.0, 50.0), Headings::Sixteen).unwrap();
    assert!(start.elapsed().as_secs_f64() < 1.0, "built in {:?}", start.elapsed());
    for p in set.all().iter().filter(|p| p.radius().is_some()) {
        let turn = angle(set.direction(p.from_heading()), set.direction(p.to_heading())).abs();
        let cells = p.length() / 50.0;
        assert!(p.length() >= r * turn && cells < 2.0 * r * (turn / 2.0).tan() / 50.0 + 12.0, "{cells} cells");
        assert!(p.samples().len() as f64 >= cells, "{} samples over {cells} cells", p.samples().len());
    }
}

/// The legs `(a, b)` of the end of arc `p`: its offset (metres) as `a u0 + b u1`.
fn legs(set: &MotionPrimitives, p: &Primitive) -> (f64, f64) {
    let (u0, u1) = (set.direction(p.from_heading()), set.direction(p.to_heading()));
    let (dx, dy) = set.cell_size();
    let q = Point2::new(p.offset().0 as f64 * dx, p.offset().1 as f64 * dy);
    let det = u0.x * u1.y - u0.y * u1.x;
    ((q.x * u1.y - q.y * u1.x) / det, (u0.x * q.y - u0.y * q.x) / det)
}

/// The arc is the largest tangent to both legs: radius `min(a, b) / tan(d / 2)` (floored
/// at `R`), so it takes the whole of the shorter leg and the rest of the longer one is
/// flown straight.
#[test]
fn an_arcs_radius_is_the_largest_tangent_to_both_its_legs() {
    for (r, cell, headings) in configurations() {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        for p in set.all().iter().filter(|p| p.radius().is_some()) {
            let (a, b) = legs(&set, p);
            let half_tan = (angle(set.direction(p.from_heading()), set.direction(p.to_heading())).abs() / 2.0).tan();
            let largest = (a.min(b) / half_tan).max(r);
            let radius = p.radius().unwrap();
            assert!((radius - largest).abs() <= 1e-9 * largest, "R {r}: radius {radius}, not {largest}");
        }
    }
}

/// Samples are at most a cell and 5 degrees of turn apart, and no denser: a leg of
/// length `L` in `ceil(L / cell)` pieces, an arc of radius `r` turning by `d` in
/// `max(ceil(r d / cell), ceil(d / 5 deg))`.
#[test]
fn every_primitive_has_the_fewest_samples_a_cell_and_five_degrees_apart() {
    let five = 5f64.to_radians() * (1.0 + 1e-9);
    let pieces = |length: f64, step: f64| if length <= 1e-9 * step { 0.0 } else { (length / step - 1e-9).ceil() };
    for (r, cell, headings) in configurations() {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        let step = cell.0.min(cell.1);
        for (i, p) in set.all().iter().enumerate() {
            let s = p.samples();
            assert!(s.windows(3).all(|w| angle(w[1] - w[0], w[2] - w[1]).abs() <= five), "R {r}: primitive {i}");
            let most = match p.radius() {
                None => 1.0 + pieces(p.length(), step),
                Some(radius) => {
                    let turn = angle(set.direction(p.from_heading()), set.direction(p.to_heading())).abs();
                    let (a, b) = legs(&set, p);
                    let tangent = radius * (turn / 2.0).tan();
                    let arc = (radius * turn / step - 1e-9).ceil().max((turn / 5f64.to_radians() - 1e-9).ceil());
                    1.0 + pieces(a - tangent, step) + pieces(b - tangent, step) + arc
                }
            };
            assert!(s.len() as f64 <= most, "R {r}: primitive {i} has {} samples, more than {most}", s.len());
        }
    }
}

/// Whether a primitive stays on the grid from a cell is whether every cell it
/// touches does, over every cell of a small grid and a band around it.
#[test]
fn a_primitive_stays_on_the_grid_when_every_cell_it_touches_does() {
    let (cols, rows) = (9usize, 7usize);
    for (r, cell, headings) in [(45.0, (30.0, 30.0), Headings::Sixteen), (70.0, (30.0, 40.0), Headings::Eight)] {
        let set = MotionPrimitives::new(r, cell, headings).unwrap();
        let (mut inside, mut outside) = (0, 0);
        for p in set.all() {
            for row in 0..rows + 3 {
                for col in 0..cols + 3 {
                    let on = |&(dc, dr): &(isize, isize)| {
                        let (c, r) = (col as isize + dc, row as isize + dr);
                        c >= 0 && r >= 0 && c < cols as isize && r < rows as isize
                    };
                    let expected = p.cells().iter().all(on);
                    assert_eq!(
                        p.stays_on_grid((col, row), (cols, rows)),
                        expected,
                        "{:?} from ({col}, {row})",
                        p.offset()
                    );
                    (inside, outside) = (inside + usize::from(expected), outside + usize::from(!expected));
                }
            }
        }
        assert!(inside > 0 && outside > 0);
    }
}

/// A segment along a cell side or through a corner touches the cells on both sides
/// (as a diagonal grid move does); one that passes near a corner of its bounding box
/// does not touch the cell there.
#[test]
fn a_segment_touches_the_cells_it_meets_and_only_those() {
    let cell = (30.0, 40.0);
    let at = |x: f64, y: f64| Point2::new(x * cell.0, y * cell.1);
    // Along the side x = 0.5 between columns 0 and 1, and along y = -0.5.
    assert_eq!(touched_cells(&[at(0.5, -0.3), at(0.5, 0.3)], cell), [(0, 0), (1, 0)]);
    assert_eq!(touched_cells(&[at(-0.3, -0.5), at(0.3, -0.5)], cell), [(0, -1), (0, 0)]);
    // Through the corner (0.5, 0.5): all four cells around it.
    assert_eq!(touched_cells(&[at(0.0, 0.0), at(1.0, 1.0)], cell), [(0, 0), (1, 0), (0, 1), (1, 1)]);
    // From (0.3, -0.2) to (0.9, 0.6): into column 1 at y = 0.07, into row 1 at x = 0.83;
    // the box's cell (0, 1) is not met.
    assert_eq!(touched_cells(&[at(0.3, -0.2), at(0.9, 0.6)], cell), [(0, 0), (1, 0), (1, 1)]);
    // The same backwards, and a polyline of two of them.
    assert_eq!(touched_cells(&[at(0.9, 0.6), at(0.3, -0.2)], cell), [(0, 0), (1, 0), (1, 1)]);
    assert_eq!(touched_cells(&[at(-0.9, -0.6), at(-0.3, 0.2), at(0.3, 0.2)], cell), [(-1, -1), (-1, 0), (0, 0)]);
}

#[test]
fn a_leg_of_rounding_length_is_not_sampled_and_a_real_one_is_cut_in_equal_pieces() {
    let o = Point2::new(0.0, 0.0);
    let legs = |to: Point2, step: f64| {
        let mut samples = vec![o];
        push_leg(&mut samples, to, step);
        samples
    };
    assert_eq!(legs(Point2::new(5e-9, 0.0), 10.0), [o], "under a billionth of a 10 m step: rounding");
    assert_eq!(legs(Point2::new(5e-10, 0.0), 0.1), [o, Point2::new(5e-10, 0.0)], "over it for a 0.1 m step");
    let three = legs(Point2::new(0.0, 25.0), 10.0);
    assert_eq!(three.len(), 4, "25 m in pieces of at most 10 m: 3 pieces");
    assert!((three[1].y - 25.0 / 3.0).abs() < 1e-12 && three[3] == Point2::new(0.0, 25.0), "{three:?}");
}
