//! The lattice-flown track (docs/spec.md §8): the curvature-aware search of
//! [`crate::planning::search::lattice`] run around the planner's grid track (or on
//! the whole grid, for `optimal`), its ends joined to the exact start and target,
//! then profiled and routed as the fillet track is.
//!
//! - **Radius.** The search uses `R (1 + JOIN_MARGIN)`: the joins below may tighten
//!   its turns by that much and no more.
//! - **Grid and budget** ([`super::lattice_grid`]): the terrain's cells, or
//!   coarser ones where the search would be over its budget there.
//! - **Corridor.** Around the grid track: [`Corridor::around`] with a margin of
//!   `R / cell + 4` lattice cells, doubled (at most [`MAX_WIDENINGS`] times) while
//!   the track found comes within [`TOUCH_CELLS`](super::corridor::TOUCH_CELLS) of a
//!   side or no track is in it, as long as the corridor keeps within the budget and
//!   the last widening saved at least [`WIDENING_GAIN`] of `J`.
//!   For the flyable reference (`optimal`) the whole grid when it fits the budget,
//!   else the widest corridor that does.
//! - **Pricing.** The primitives are priced on samples `R` times 5 degrees apart
//!   (a lattice cell apart where that is less): on arcs that is the 5 degrees a
//!   sample turns anyway, and straight pieces are priced in chords as long. With `R`
//!   146 cells that is 13 times fewer segments than a cell apart, and on the paper's
//!   missions that changed the flown `J` by under 0.01 % (docs/journal). The
//!   track is flown on the primitives sampled a terrain cell apart
//!   ([`flown_points`]), and that is what is measured and checked.
//! - **Joins** ([`super::joins`]): the lattice runs from cell centre to cell
//!   centre; its ends are moved onto the exact points.
//! - **Route.** Runs of consecutive arc primitives turning the same way (up to 120
//!   degrees) are one turn: the corner of the heading lines in and out, the smallest
//!   radius of the run, the run's middle sample.

use crate::planning::flyable::constraints::Limits;
use crate::planning::flyable::corridor::Corridor;
use crate::planning::flyable::headings::{EndHeadings, heading_direction};
use crate::planning::flyable::joins::{JOIN_MARGIN, Joined, join_ends};
use crate::planning::flyable::lattice_grid::{LatticeArea, LatticeBudget, LatticeGrid, LatticeReach, flown_points};
use crate::planning::flyable::profile::{ArcMark, Sampled};
use crate::planning::flyable::{FlownTrack, profile, route};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::report::{LatticeOutcome, LatticeRun, LatticeScope};
use crate::planning::search::lattice::{
    ARC_SAMPLE_MAX_TURN, Headings, LatticePath, LatticeQuery, LatticeSearch, MotionPrimitives, PrimitiveError,
    lattice_search_within,
};
use crate::planning::space::PlanningSpace;
use crate::terrain::grid::Point2;

/// Most times the corridor is doubled.
pub const MAX_WIDENINGS: usize = 4;
/// The share of `J` a widening must save for the corridor to be widened again.
pub const WIDENING_GAIN: f64 = 1e-3;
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

fn not_run(outcome: LatticeOutcome, coarsening: usize) -> LatticeFlight {
    LatticeFlight {
        track: None,
        run: LatticeRun { outcome, scope: None, margin_cells: None, widenings: 0, expanded: 0, coarsening },
    }
}

/// The lattice-flown track from `ends.0` to `ends.1` for the grid track `cells`
/// (linear cell indices, start first) at turn radius `radius`, where `reach` says
/// within `budget` (see the module doc).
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
    (reach, budget): (LatticeReach, LatticeBudget),
    limits: &Limits,
    ctl: &RunControl,
) -> Result<LatticeFlight, Canceled> {
    let searched = radius * (1.0 + JOIN_MARGIN);
    let Some(LatticeArea { grid, track, corridor }) = LatticeGrid::choose(space, cells, searched, reach, budget, ctl)?
    else {
        return Ok(not_run(LatticeOutcome::OverBudget, 1));
    };
    let (lattice, coarsening) = (grid.space(), grid.factor());
    let g = &lattice.surface.fused;
    let Ok(primitives) = priced_primitives(searched, (g.dx(), g.dy())) else {
        return Ok(not_run(LatticeOutcome::NoPrimitives, coarsening));
    };
    let cell = |p: Point2| g.index(g.cell_of(p).0, g.cell_of(p).1);
    let heading = |d: Option<f64>| d.map(|d| primitives.nearest_heading(heading_direction(d)));
    let query = LatticeQuery {
        start: cell(start),
        start_heading: heading(headings.start_deg),
        goal: cell(goal),
        arrival_heading: heading(headings.arrival_deg),
    };
    let (path, run) = search_widening(&grid, &primitives, &query, &track, corridor, reach, ctl)?;
    let Some(path) = path else { return Ok(LatticeFlight { track: None, run }) };
    let fine = &space.surface.fused;
    let (flown, move_ends) = flown_points(g, &primitives, &path, fine.dx().min(fine.dy()));
    let Some(Joined { points, index_of }) = join_passable(space, &flown, (start, goal), radius) else {
        let run = LatticeRun { outcome: LatticeOutcome::EndsNotJoined, ..run };
        return Ok(LatticeFlight { track: None, run });
    };
    let mut arcs = arc_marks(&primitives, &path, &flown, &move_ends);
    for a in &mut arcs {
        a.mid_index = index_of[a.mid_index];
    }
    let z = profile::altitudes(space, &points, limits, ctl)?;
    let sampled = Sampled { points, arcs };
    let route = route::route(&sampled, &z, radius, limits, ctl)?;
    Ok(LatticeFlight { track: Some(FlownTrack { points: sampled.points, z, route }), run })
}

/// The primitives the search prices, at the searched radius `searched` on cells
/// `cell`: sampled `searched` x [`ARC_SAMPLE_MAX_TURN`] apart, or a cell apart where
/// that is farther (see the module doc).
fn priced_primitives(searched: f64, cell: (f64, f64)) -> Result<MotionPrimitives, PrimitiveError> {
    MotionPrimitives::sampled_every(searched, cell, Headings::Sixteen, searched * ARC_SAMPLE_MAX_TURN)
}

/// The flown lattice points `flown` joined to the exact ends at turn radius
/// `radius`; `None` when no join fits or the joined track crosses an impassable
/// cell (the joins leave the cells the search checked).
fn join_passable(space: &PlanningSpace, flown: &[Point2], ends: (Point2, Point2), radius: f64) -> Option<Joined> {
    join_ends(flown, ends, radius).filter(|j| space.polyline_cost(&j.points).1 == 0)
}

fn scope_of(c: &Corridor) -> (Option<LatticeScope>, Option<usize>) {
    if c.is_whole() { (Some(LatticeScope::WholeGrid), None) } else { (Some(LatticeScope::Corridor), Some(c.margin())) }
}

/// The searches in `corridor`, doubled while the track touches a side or none is
/// found (see the module doc), all together within the grid's expansion budget: the
/// last track found (a wider corridor's is never costlier) and the report (a search
/// stopped at the budget ends the widening; with no track before it, `over_budget`).
fn search_widening(
    grid: &LatticeGrid,
    primitives: &MotionPrimitives,
    query: &LatticeQuery,
    cells: &[usize],
    mut corridor: Corridor,
    reach: LatticeReach,
    ctl: &RunControl,
) -> Result<(Option<LatticePath>, LatticeRun), Canceled> {
    let space = grid.space();
    let g = &space.surface.fused;
    let (scope, margin_cells) = scope_of(&corridor);
    let coarsening = grid.factor();
    let mut run =
        LatticeRun { outcome: LatticeOutcome::NoTrack, scope, margin_cells, widenings: 0, expanded: 0, coarsening };
    let mut best = None;
    loop {
        let left = grid.expansion_budget().saturating_sub(run.expanded);
        let found = match lattice_search_within(space, primitives, query, |c, r| corridor.contains(c, r), left, ctl)? {
            LatticeSearch::Found(p) => Some(p),
            LatticeSearch::NoTrack { expanded } => {
                run.expanded += expanded;
                None
            }
            LatticeSearch::OverLimit => {
                run.expanded += left;
                if best.is_none() {
                    run.outcome = LatticeOutcome::OverBudget;
                }
                break;
            }
        };
        let touched = found.as_ref().is_none_or(|p| {
            p.points.iter().any(|&q| {
                let (c, r) = g.cell_of(q);
                corridor.near_side(c, r)
            })
        });
        let before = best.as_ref().map(|b: &LatticePath| b.cost);
        if let Some(p) = found {
            run.expanded += p.expanded;
            run.outcome = LatticeOutcome::Found;
            best = Some(p);
        }
        let costs = (before, best.as_ref().map(|b| b.cost));
        if !widens_again(touched, costs, corridor.is_whole(), reach, run.widenings) {
            break;
        }
        let wider = Corridor::around(g, cells, corridor.margin().saturating_mul(2));
        if wider.cells() > grid.cell_budget() {
            break;
        }
        corridor = wider;
        run.widenings += 1;
        (run.scope, run.margin_cells) = scope_of(&corridor);
    }
    Ok((best, run))
}

/// Whether the search widens its corridor again (see the module doc): `touched`
/// (the track found came near a side of the corridor, or none was found), and
/// - the last widening saved at least [`WIDENING_GAIN`] of `J` (`costs`: the best
///   `J` before and after it; a first track, or none, counts as a gain);
/// - the corridor is not the whole grid, the search is around the grid track (the
///   reference's corridor is already the widest that fits), and it has widened
///   fewer than [`MAX_WIDENINGS`] times.
fn widens_again(
    touched: bool,
    costs: (Option<f64>, Option<f64>),
    whole: bool,
    reach: LatticeReach,
    widenings: usize,
) -> bool {
    let gained = match costs {
        (Some(before), Some(after)) => after < before * (1.0 - WIDENING_GAIN),
        _ => true,
    };
    touched && gained && !whole && reach == LatticeReach::AroundTrack && widenings < MAX_WIDENINGS
}

/// The turns of the lattice track for its route (see the module doc), on its flown
/// points `points`, `move_ends` the index of each move's last point.
fn arc_marks(
    primitives: &MotionPrimitives,
    path: &LatticePath,
    points: &[Point2],
    move_ends: &[usize],
) -> Vec<ArcMark> {
    let all = primitives.all();
    let mut marks = Vec::new();
    let mut at = 0usize;
    // The open run: its first sample, first move's heading, turn sign, turn, radius.
    let mut run: Option<(usize, usize, f64, f64, f64)> = None;
    let mut close = |run: &mut Option<(usize, usize, f64, f64, f64)>, end: usize, to_heading: usize| {
        if let Some((from, h_in, _, turn, radius)) = run.take() {
            let corner =
                corner_of(points[from], primitives.direction(h_in), points[end], primitives.direction(to_heading));
            marks.push(ArcMark { corner, radius, turn, mid_index: (from + end) / 2 });
        }
    };
    let mut last_heading = 0;
    for (&m, &end) in path.moves.iter().zip(move_ends) {
        let p = &all[m];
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
#[path = "lattice_tests.rs"]
mod tests;
