//! The curvature-aware search of docs/spec.md §8: a state lattice over (cell,
//! heading) whose moves are straight legs and arcs of radius `>= R`, priced by the
//! mission's `J` along them, so the track it finds can be flown as it is.
//!
//! # The lattice
//! - **Headings** ([`Headings`]): 8 or 16, the directions of the short lattice
//!   vectors `(1, 0)`, `(2, 1)`, `(1, 1)`, `(1, 2)`, ... (in metres on the grid's
//!   cells, so rectangular cells have their own angles), so that a straight leg
//!   along a heading ends on a cell centre.
//! - **Primitives** ([`MotionPrimitives`], built once per `R`, cell size and heading
//!   count): per heading, the straight leg of its lattice vector and an arc to each
//!   neighbouring heading. An arc ends on the cell centre with both tangent legs at
//!   least `R tan(turn / 2)` and the shortest legs; its radius is the largest that is
//!   tangent to both legs, which is `>= R` because both legs are that long (the
//!   rounding of the end onto a cell centre only ever adds a straight piece before
//!   or after the arc, never tightens it). With `R` many cells long the arcs are
//!   long too (about `R / 2` cells at 16 headings).
//! - **Samples**: each primitive is a polyline from its start centre to its end
//!   centre, samples at most a cell (of the smaller side) apart and, on arcs, at
//!   most 5 degrees of turn apart; or, built by [`MotionPrimitives::sampled_every`],
//!   at most a longer step apart (fewer segments to price), its shape resampled at
//!   any step by [`Primitive::samples_every`]. The circumradius of three consecutive samples is
//!   `>= R` on an arc, where a leg meets an arc, and where two primitives meet (they
//!   share the heading there).
//!
//! # The search ([`lattice_search`])
//! A* over (cell, heading) with the primitives as moves. A primitive's cost is `J`
//! (docs/spec.md §4: fuel, height, threat, the mission's `beta`) of its sampled
//! polyline, with [`PlanningSpace::segment`](crate::planning::space::PlanningSpace::segment)
//! per sample pair, so the track's cost is `J` of its points as
//! [`PlanningSpace::polyline_cost`](crate::planning::space::PlanningSpace::polyline_cost)
//! measures it. A primitive is not a successor when a cell it touches is off the
//! grid, impassable (no-data, no-fly, above `max_altitude`) or outside the caller's
//! `allowed` cells (a corridor), or when a sample of its height profile is
//! impassable. The surface carries the clearance and the climb limit between cells;
//! the flown profile's climb and dive are the flyable stage's to check, as for the
//! other planners.
//!
//! The heuristic is `(1 - beta)` times the straight-line distance to the goal centre.
//! The grid A*'s 8-neighbour lattice distance would not be admissible here: the
//! straight leg `(2, 1)` is shorter than the two grid moves that join its ends.
//! Open-list ties go by `(f bits, state index)`; the cancel flag is polled every
//! [`CANCEL_POLL_EXPANSIONS`](crate::planning::search::astar::CANCEL_POLL_EXPANSIONS)
//! expansions.
//!
//! The start heading is free (every heading at cost 0) unless given, and the
//! arrival heading too. The goal is reached at the goal cell's centre: the track
//! runs from the start cell's centre to the goal cell's centre. The exact start and
//! target points (less than half a cell diagonal from those centres) are the
//! caller's to join: moving the end samples onto them, as the grid tracks' polyline
//! (`flyable::track::polyline`) does today, would turn the end legs (a cell long) by
//! up to 35 degrees, tighter than `R`; the planners that use this search will either
//! fly from and to the centres or spread the offset along the first and last
//! primitives.

mod cells;
mod node;
mod open;
mod primitives;
mod search;
#[cfg(test)]
pub(crate) mod tests;

pub use crate::planning::search::lattice::primitives::{
    ARC_SAMPLE_MAX_TURN, Headings, MAX_TURN_RADIUS_CELLS, MotionPrimitives, Primitive, PrimitiveError,
};
pub use crate::planning::search::lattice::search::{
    LatticePath, LatticeQuery, LatticeSearch, LatticeState, lattice_search, lattice_search_within, placed_samples,
    primitive_cost, primitive_points,
};
