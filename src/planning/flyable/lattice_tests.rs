//! The lattice stage against its definition on small flat terrains: its turns one
//! corner per run of arcs the same way (up to 120 degrees), the primitives at the
//! searched radius, where it searched and why it stopped.

use super::*;
use crate::planning::flyable::lattice_grid::initial_margin;
use crate::planning::flyable::shortcut::tests::flat_space;
use crate::planning::search::lattice::LatticeState;
use crate::planning::search::lattice::tests::angle as angle_between;
use crate::terrain::grid::Grid;

fn p(x: f64, y: f64) -> Point2 {
    Point2::new(x, y)
}

/// The crossing of two heading lines, and the middle for parallel ones.
#[test]
fn the_corner_of_two_heading_lines_is_their_crossing() {
    let c = corner_of(p(0.0, 0.0), p(1.0, 0.0), p(10.0, 5.0), p(0.0, 1.0));
    assert!((c - p(10.0, 0.0)).norm() < 1e-12);
    let m = corner_of(p(0.0, 0.0), p(1.0, 0.0), p(4.0, 2.0), p(1.0, 0.0));
    assert_eq!(m, p(2.0, 1.0));
}

/// Heading lines off the origin with directions not of unit length: through
/// `(2, 1)` along `(2, 0)` and through `(10, 5)` along `(0, 3)` they cross at
/// `(10, 1)`; lines parallel to within `1e-12` meet at the middle of the points,
/// those `1e-9` off parallel at their crossing.
#[test]
fn the_corner_of_heading_lines_off_the_origin_is_their_crossing_and_near_parallel_ones_the_middle() {
    let c = corner_of(p(2.0, 1.0), p(2.0, 0.0), p(10.0, 5.0), p(0.0, 3.0));
    assert!((c - p(10.0, 1.0)).norm() < 1e-12, "{c:?}");
    let m = corner_of(p(0.0, 0.0), p(1.0, 0.0), p(4.0, 2.0), p(1.0, 1e-12));
    assert_eq!(m, p(2.0, 1.0));
    // At exactly 1e-9 they are crossed, far out along the first.
    let far = corner_of(p(0.0, 0.0), p(1.0, 0.0), p(4.0, 2.0), p(1.0, 1e-9));
    assert!(far.x < -1e9 && far.y == 0.0, "{far:?}");
}

/// A move of a path: straight on, a left turn, a right turn (the primitives' order
/// per heading).
#[derive(Clone, Copy)]
enum Move {
    Straight = 0,
    Left = 1,
    Right = 2,
}

/// The lattice path of `moves` from cell (`col`, `row`) at heading 0 (east).
fn path_of(g: &Grid, primitives: &MotionPrimitives, (col, row): (usize, usize), moves: &[Move]) -> LatticePath {
    let (mut c, mut r, mut h) = (col, row, 0);
    let mut path = LatticePath {
        states: vec![LatticeState { cell: g.index(c, r), heading: h }],
        moves: vec![],
        points: vec![],
        cost: 0.0,
        expanded: 0,
    };
    for &m in moves {
        let index = 3 * h + m as usize;
        let (dc, dr) = primitives.all()[index].offset();
        (c, r, h) = (
            c.checked_add_signed(dc).unwrap(),
            r.checked_add_signed(dr).unwrap(),
            primitives.all()[index].to_heading(),
        );
        path.states.push(LatticeState { cell: g.index(c, r), heading: h });
        path.moves.push(index);
    }
    path
}

/// The marks of `moves` flown from the middle of a 200 x 200 grid of 30 m cells
/// at `R` = 150 m, with the flown points and each move's last point.
fn marks_of(moves: &[Move]) -> (MotionPrimitives, Vec<ArcMark>, Vec<Point2>, Vec<usize>) {
    let g = Grid::new(200, 200, 30.0, 30.0, p(0.0, 0.0), vec![0.0; 40_000]).unwrap();
    let primitives = MotionPrimitives::new(150.0, (30.0, 30.0), Headings::Sixteen).unwrap();
    let path = path_of(&g, &primitives, (100, 100), moves);
    let (points, ends) = flown_points(&g, &primitives, &path, 30.0);
    let marks = arc_marks(&primitives, &path, &points, &ends);
    (primitives, marks, points, ends)
}

/// The angle from heading `a` to heading `b`, radians counter-clockwise.
fn angle(primitives: &MotionPrimitives, a: usize, b: usize) -> f64 {
    angle_between(primitives.direction(a), primitives.direction(b))
}

/// `c` on the line through `a` along `d`, to within a millimetre.
fn on_line(c: Point2, a: Point2, d: Point2) -> bool {
    (c - a).perp(&d).abs() < 1e-3
}

/// Eight left arcs from heading 0 turn 180 degrees: the first five (116.6 degrees)
/// are one corner, since a sixth would make it 135; the last three (63.4) another.
/// Each corner is the crossing of its heading lines in and out, at the smallest
/// radius of its arcs, its middle sample halfway between its first and last.
#[test]
fn a_run_of_arcs_turning_one_way_is_one_corner_up_to_120_degrees() {
    let (primitives, marks, points, ends) = marks_of(&[Move::Left; 8]);
    assert_eq!(marks.len(), 2, "{marks:?}");
    let radius = |moves: std::ops::Range<usize>| {
        moves.map(|k| primitives.all()[3 * k + 1].radius().unwrap()).fold(f64::INFINITY, f64::min)
    };
    let (first, second) = (&marks[0], &marks[1]);
    assert!((first.turn - angle(&primitives, 0, 5)).abs() < 1e-9, "{}", first.turn.to_degrees());
    assert!((second.turn - angle(&primitives, 5, 8)).abs() < 1e-9, "{}", second.turn.to_degrees());
    assert_eq!((first.radius, second.radius), (radius(0..5), radius(5..8)));
    assert_eq!((first.mid_index, second.mid_index), (ends[4] / 2, (ends[4] + ends[7]) / 2));
    assert!(on_line(first.corner, points[0], primitives.direction(0)));
    assert!(on_line(first.corner, points[ends[4]], primitives.direction(5)));
    assert!(on_line(second.corner, points[ends[4]], primitives.direction(5)));
    assert!(on_line(second.corner, points[ends[7]], primitives.direction(8)));
}

/// Two left arcs, a straight leg, then right, left, right: the straight leg closes
/// the first corner and each turn the other way the one before, so four corners
/// of the turns between their headings, each at the smallest radius of its arcs.
#[test]
fn a_straight_leg_or_a_turn_the_other_way_closes_a_corner() {
    use Move::{Left, Right, Straight};
    let (primitives, marks, points, ends) = marks_of(&[Left, Left, Straight, Right, Left, Right]);
    let turns: Vec<f64> = marks.iter().map(|m| m.turn).collect();
    let (left, right) = (angle(&primitives, 1, 2), -angle(&primitives, 2, 1));
    let want = [angle(&primitives, 0, 2), right, left, right];
    assert_eq!(turns.len(), 4, "{turns:?}");
    assert!(turns.iter().zip(want).all(|(t, w)| (t - w).abs() < 1e-9), "{turns:?} against {want:?}");
    assert_eq!(
        marks.iter().map(|m| m.mid_index).collect::<Vec<_>>(),
        [ends[1] / 2, (ends[2] + ends[3]) / 2, (ends[3] + ends[4]) / 2, (ends[4] + ends[5]) / 2]
    );
    assert!(on_line(marks[2].corner, points[ends[4]], primitives.direction(2)));
    assert!(on_line(marks[3].corner, points[ends[5]], primitives.direction(1)));
    let r = |index: usize| primitives.all()[index].radius().unwrap();
    let radii: Vec<f64> = marks.iter().map(|m| m.radius).collect();
    assert_eq!(radii, [r(1).min(r(3 + 1)), r(3 * 2 + 2), r(3 + 1), r(3 * 2 + 2)]);
}

/// No arc: no corner.
#[test]
fn straight_legs_make_no_corner() {
    let (_, marks, points, ends) = marks_of(&[Move::Straight; 3]);
    assert!(marks.is_empty(), "{marks:?}");
    assert_eq!(ends.last(), Some(&(points.len() - 1)));
}

const LIMITS: Limits = Limits {
    clearance_m: 50.0,
    max_climb_deg: 30.0,
    max_turn_deg: 180.0,
    min_turn_radius_m: None,
    max_altitude_m: None,
};

/// The grid cells of the diagonal from (12, 12) to (37, 37) on a 40 x 40 grid.
fn diagonal(g: &Grid) -> Vec<usize> {
    (12..38).map(|k| g.index(k, k)).collect()
}

/// [`fly_lattice`] on [`flat_space`] from (375, 375) to (1125, 1125) around the
/// diagonal, leaving on heading 315 (square to the target).
fn fly(radius: f64, (reach, budget): (LatticeReach, LatticeBudget)) -> LatticeFlight {
    let space = flat_space(&[]);
    let cells = diagonal(&space.surface.fused);
    let headings = EndHeadings { start_deg: Some(315.0), arrival_deg: None };
    let ends = (p(375.0, 375.0), p(1125.0, 1125.0));
    fly_lattice(&space, &cells, ends, radius, &headings, (reach, budget), &LIMITS, &RunControl::unattended()).unwrap()
}

/// Leaving square to the target, the track turns at the searched radius
/// `R (1 + JOIN_MARGIN)`: every corner of its route is at least that wide. It runs
/// from the exact start to the exact target, in a corridor of the initial margin
/// around the grid track, on the terrain's cells.
#[test]
fn the_lattice_track_turns_at_the_searched_radius_in_the_first_corridor() {
    let LatticeFlight { track, run } = fly(150.0, (LatticeReach::AroundTrack, LatticeBudget::DEFAULT));
    let track = track.expect("a track");
    let searched = 150.0 * (1.0 + JOIN_MARGIN);
    let turns: Vec<f64> = track.route.iter().filter_map(|c| c.turn_radius_m).collect();
    assert!(!turns.is_empty() && turns.iter().all(|&r| r >= searched * (1.0 - 1e-9)), "{turns:?}");
    assert_eq!((track.points[0], *track.points.last().unwrap()), (p(375.0, 375.0), p(1125.0, 1125.0)));
    assert_eq!(track.z.len(), track.points.len());
    let first_corridor = initial_margin(searched / 30.0);
    assert_eq!(run.outcome, LatticeOutcome::Found);
    assert_eq!((run.scope, run.margin_cells), (Some(LatticeScope::Corridor), Some(first_corridor)));
    assert_eq!((run.widenings, run.coarsening), (0, 1));
    assert!(run.expanded > 0);
}

/// The flyable reference searches the whole grid when it fits the budget.
#[test]
fn the_reference_searches_the_whole_grid() {
    let LatticeFlight { track, run } = fly(150.0, (LatticeReach::Reference, LatticeBudget::DEFAULT));
    assert!(track.is_some());
    assert_eq!(
        (run.outcome, run.scope, run.margin_cells),
        (LatticeOutcome::Found, Some(LatticeScope::WholeGrid), None)
    );
}

/// Where no grid fits the cell budget the search does not run; where the
/// expansions run out before a track it stops at exactly its budget; a radius
/// of 0 has no primitives.
#[test]
fn over_its_budgets_or_without_primitives_the_lattice_names_why() {
    let tiny = LatticeBudget { cells: 10, ..LatticeBudget::DEFAULT };
    let over = fly(150.0, (LatticeReach::AroundTrack, tiny));
    let not_run = LatticeRun {
        outcome: LatticeOutcome::OverBudget,
        scope: None,
        margin_cells: None,
        widenings: 0,
        expanded: 0,
        coarsening: 1,
    };
    assert_eq!(over, LatticeFlight { track: None, run: not_run });
    let few = LatticeBudget { expansions: 7, ..LatticeBudget::DEFAULT };
    let stopped = fly(150.0, (LatticeReach::AroundTrack, few));
    assert_eq!(stopped.track, None);
    assert_eq!((stopped.run.outcome, stopped.run.expanded), (LatticeOutcome::OverBudget, 7));
    assert_eq!(stopped.run.scope, Some(LatticeScope::Corridor));
    let none = fly(0.0, (LatticeReach::AroundTrack, LatticeBudget::DEFAULT));
    assert_eq!((none.track, none.run.outcome), (None, LatticeOutcome::NoPrimitives));
}

/// The search prices its primitives on chords `R` x 5 degrees long, or a cell where
/// that is more: on large radii far fewer than a cell apart, never farther.
#[test]
fn the_primitives_are_priced_on_chords_of_five_degrees_or_a_cell() {
    for (radius, cell) in [(200.0, 30.0), (1650.0, 30.0), (4400.0, 90.0), (900.0, 12.5)] {
        let step = f64::max(radius * ARC_SAMPLE_MAX_TURN, cell);
        let primitives = priced_primitives(radius, (cell, cell)).unwrap();
        assert_eq!(primitives.turn_radius(), radius);
        let chords: Vec<f64> =
            primitives.all().iter().flat_map(|p| p.samples().windows(2).map(|w| (w[1] - w[0]).norm())).collect();
        let longest = chords.iter().copied().fold(0.0, f64::max);
        assert!(longest <= step * (1.0 + 1e-9), "R {radius}: a chord of {longest} over {step}");
        assert!(longest > step * 0.5, "R {radius}: chords of at most {longest}, against {step}");
    }
}

/// A join is kept only when the joined track is passable: through a no-fly
/// zone on its way it is refused, while the same points without the zone join.
#[test]
fn a_join_through_an_impassable_cell_is_refused() {
    use crate::planning::flyable::shortcut::tests::zoned_space;
    use crate::planning::model::mission::NoFlyZone;
    let flown: Vec<Point2> = (12..30).map(|k| p(30.0 * k as f64 + 15.0, 375.0)).collect();
    let ends = (p(370.0, 380.0), p(885.0, 372.0));
    let clear = join_passable(&flat_space(&[]), &flown, ends, 150.0).expect("joined");
    assert_eq!((clear.points[0], *clear.points.last().unwrap()), ends);
    let zone = NoFlyZone::circle(p(615.0, 375.0).into(), 20.0);
    assert_eq!(join_passable(&zoned_space(&[], &[zone]), &flown, ends, 150.0), None);
}

/// The widening rule: on while the track touches a side (or there is none) and
/// the last widening saved at least 0.1 % of `J`; never for the whole grid, for
/// the reference, or after [`MAX_WIDENINGS`].
#[test]
fn the_corridor_widens_while_it_constrains_the_track_and_the_last_widening_paid() {
    let around = LatticeReach::AroundTrack;
    let widens = |touched, costs| widens_again(touched, costs, false, around, 0);
    assert!(widens(true, (None, None)));
    assert!(widens(true, (None, Some(100.0))));
    assert!(widens(true, (Some(100.0), Some(99.8))));
    assert!(!widens(true, (Some(100.0), Some(99.95))));
    assert!(!widens(true, (Some(100.0), Some(99.9))), "a gain of exactly 0.1 % is the last");
    assert!(!widens(true, (Some(100.0), Some(100.0))));
    assert!(!widens(false, (None, Some(100.0))));
    assert!(!widens(false, (Some(100.0), Some(50.0))));
    assert!(!widens_again(true, (None, None), true, around, 0));
    assert!(!widens_again(true, (None, None), false, LatticeReach::Reference, 0));
    assert!(widens_again(true, (None, None), false, around, MAX_WIDENINGS - 1));
    assert!(!widens_again(true, (None, None), false, around, MAX_WIDENINGS));
}

/// Leaving straight at a no-fly zone too close to turn away from, no corridor has
/// a track: the corridor is widened until it is the whole grid (100 x 100 cells),
/// and every state the searches expanded is counted. With a cell budget of exactly
/// the once-widened corridor it is widened once, not twice.
#[test]
fn without_a_track_the_corridor_is_widened_to_the_whole_grid_and_every_expansion_counted() {
    use crate::planning::flyable::shortcut::tests::zoned_space_of;
    use crate::planning::model::mission::NoFlyZone;
    let zone = NoFlyZone::circle(p(315.0, 435.0).into(), 60.0);
    let space = zoned_space_of(100, &[], &[zone]);
    let g = &space.surface.fused;
    let cells: Vec<usize> = (12..88).map(|k| g.index(k, k)).collect();
    let headings = EndHeadings { start_deg: Some(315.0), arrival_deg: None };
    let ends = (p(375.0, 375.0), p(2625.0, 2625.0));
    let ctl = RunControl::unattended();
    let fly_within = |budget| {
        let reach = (LatticeReach::AroundTrack, budget);
        fly_lattice(&space, &cells, ends, 150.0, &headings, reach, &LIMITS, &ctl).unwrap()
    };
    let LatticeFlight { track, run } = fly_within(LatticeBudget::DEFAULT);
    assert_eq!(track, None);
    let whole = (LatticeOutcome::NoTrack, Some(LatticeScope::WholeGrid), None);
    assert_eq!((run.outcome, run.scope, run.margin_cells), whole);
    assert!(run.widenings >= 2 && run.expanded > 0, "{run:?}");
    let first = initial_margin(150.0 * (1.0 + JOIN_MARGIN) / 30.0);
    let once = Corridor::around(g, &cells, 2 * first).cells();
    let run = fly_within(LatticeBudget { cells: once, ..LatticeBudget::DEFAULT }).run;
    assert_eq!((run.outcome, run.widenings, run.margin_cells), (LatticeOutcome::NoTrack, 1, Some(2 * first)));
}
