//! Floor 4: the planners.
//!
//! One UAV, one planner: start and goal in, a cell path (and its ABC story) out.

pub mod coarse;
pub mod hybrid;

use std::collections::BTreeMap;
use std::time::Instant;

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::{Algorithm, PlannerParams};
use crate::planning::model::report::{CoarseToFine, RunStats};
use crate::planning::planners::hybrid::{HybridParams, WaypointFrame, abc_waypoints, refine};
use crate::planning::search::abc::AbcError;
use crate::planning::search::astar::{astar_grid, lattice_distance};
use crate::planning::search::optimal::optimal_search;
use crate::planning::space::PlanningSpace;
use crate::planning::space::surface::Blocks;
use crate::terrain::grid::Point2;

/// What a planner found for one UAV.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UavPlan {
    /// Cell path, start cell first.
    pub cells: Vec<usize>,
    /// ABC waypoints (hybrid).
    pub waypoints: Vec<Point2>,
    /// Convergence of the kept ABC run (hybrid).
    pub convergence: Vec<f64>,
    /// Spread over runs (hybrid).
    pub stats: Option<RunStats>,
    /// Grid nodes expanded (single searches; 0 when not counted).
    pub expanded: usize,
    /// Stage timings, ms.
    pub timings_ms: BTreeMap<&'static str, f64>,
    /// What coarse to fine did (hybrid on large grids).
    pub coarse: Option<CoarseToFine>,
}

/// Why a UAV has no track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PlannerFailure {
    /// No passable path joins start and goal.
    #[error("the target cannot be reached from the start over passable terrain")]
    Unreachable,
    /// The caller canceled.
    #[error("canceled")]
    Canceled,
    /// The terrain's extent gives waypoint offsets no finite range (never for a
    /// terrain within the bounds of `grid::check_cell_geometry`).
    #[error("the terrain's extent gives waypoint {dimension} no finite range of offsets")]
    BadWaypointBounds {
        /// The waypoint, 0-based.
        dimension: usize,
    },
}

impl From<Canceled> for PlannerFailure {
    fn from(_: Canceled) -> Self {
        PlannerFailure::Canceled
    }
}

impl From<AbcError> for PlannerFailure {
    fn from(e: AbcError) -> Self {
        match e {
            AbcError::Canceled => PlannerFailure::Canceled,
            AbcError::BadBounds { dimension, .. } => PlannerFailure::BadWaypointBounds { dimension },
        }
    }
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// What the plans of a mission's UAVs share, done once before they run in parallel
/// (where each would otherwise do it at the same time): the coarse search's pooled
/// surface of `hybrid` on a large terrain, kept with the surface
/// ([`Surface::pooled_once`](crate::planning::space::surface::Surface::pooled_once)).
/// A factor the pooling refuses is left to each plan, which then plans at full
/// resolution as before. O(cells) when it pools, polling `ctl` once per row.
///
/// # Errors
/// [`Canceled`].
pub fn prepare_shared(space: &PlanningSpace, params: &PlannerParams, ctl: &RunControl) -> Result<(), Canceled> {
    if params.algorithm == Algorithm::Hybrid {
        let factor = coarse::factor_for(params.coarsening, space.surface.cols() * space.surface.rows());
        if factor > 1 {
            let _refused_or_kept = space.surface.pooled_once(factor, Blocks::All, ctl)?;
        }
    }
    Ok(())
}

/// Plans one UAV from cell `start` (exact point `start_p`) to cell `goal`
/// (`goal_p`) with the mission's planner. `stream` is the UAV's position, so that
/// every UAV draws its own random numbers from the job's seed; `tick` is called
/// once per ABC iteration (hybrid) for progress.
///
/// # Errors
/// [`PlannerFailure`].
#[allow(clippy::too_many_arguments)]
pub fn plan_uav(
    space: &PlanningSpace,
    (start, start_p): (usize, Point2),
    (goal, goal_p): (usize, Point2),
    params: &PlannerParams,
    stream: u64,
    ctl: &RunControl,
    tick: &(dyn Fn() + Sync),
) -> Result<UavPlan, PlannerFailure> {
    let t0 = Instant::now();
    let mut plan = UavPlan::default();
    match params.algorithm {
        Algorithm::Astar => {
            let goal_c = space.surface.center(goal);
            let found = astar_grid(
                &space.surface,
                start,
                goal,
                |a, d, b| space.edge_distance_cost(a, d, b),
                |c| lattice_distance(&space.surface, c, goal_c),
                ctl,
            )?
            .ok_or(PlannerFailure::Unreachable)?;
            plan.expanded = found.expanded;
            plan.cells = found.cells;
            plan.timings_ms.insert("search", ms(t0));
        }
        Algorithm::Optimal => {
            plan.cells = optimal_search(space, start, goal, ctl)?.ok_or(PlannerFailure::Unreachable)?;
            plan.timings_ms.insert("search", ms(t0));
        }
        Algorithm::Hybrid => {
            let factor = coarse::factor_for(params.coarsening, space.surface.cols() * space.surface.rows());
            match coarse_to_fine(space, (start, start_p), (goal, goal_p), params, factor, stream, ctl, tick)? {
                Some(p) => plan = p,
                None => hybrid(space, (start, start_p), (goal, goal_p), params, stream, ctl, tick, &mut plan)?,
            }
        }
    }
    Ok(plan)
}

/// The method (docs/spec.md §5): ABC waypoints, then A* legs on the full cost, into `plan`.
#[allow(clippy::too_many_arguments)]
fn hybrid(
    space: &PlanningSpace,
    (start, start_p): (usize, Point2),
    (goal, goal_p): (usize, Point2),
    params: &PlannerParams,
    stream: u64,
    ctl: &RunControl,
    tick: &(dyn Fn() + Sync),
    plan: &mut UavPlan,
) -> Result<(), PlannerFailure> {
    let t0 = Instant::now();
    let g = &space.surface.fused;
    let lo = g.cell_center(0, 0);
    let hi = g.cell_center(g.cols() - 1, g.rows() - 1);
    let frame = WaypointFrame::new(start_p, goal_p, params.waypoints, lo, hi);
    let hp = HybridParams {
        population: params.population,
        iterations: params.iterations,
        waypoints: params.waypoints,
        runs: params.runs,
        limit: params.abc_limit,
        seed: params.seed,
        stream,
    };
    let (run, stats) = abc_waypoints(space, &frame, &hp, ctl, tick)?;
    plan.timings_ms.insert("abc", ms(t0));
    let t1 = Instant::now();
    plan.waypoints = frame.waypoints(&run.best);
    let mut anchors = vec![start];
    anchors.extend(plan.waypoints.iter().map(|w| {
        let (c, r) = g.cell_of(*w);
        g.index(c, r)
    }));
    anchors.push(goal);
    plan.cells = refine(space, &anchors, ctl)?.ok_or(PlannerFailure::Unreachable)?;
    plan.timings_ms.insert("refine", ms(t1));
    plan.convergence = run.convergence;
    plan.stats = Some(stats);
    Ok(())
}

/// The method on the surface max-pooled by `factor`, then the fine track in a
/// corridor around it ([`coarse`]). `None` when `factor` is 1, or when the coarse
/// grid has no track (its blocks are more often impassable than the fine cells):
/// then the method runs at full resolution.
#[allow(clippy::too_many_arguments)]
fn coarse_to_fine(
    space: &PlanningSpace,
    (start, start_p): (usize, Point2),
    (goal, goal_p): (usize, Point2),
    params: &PlannerParams,
    factor: usize,
    stream: u64,
    ctl: &RunControl,
    tick: &(dyn Fn() + Sync),
) -> Result<Option<UavPlan>, PlannerFailure> {
    if factor <= 1 {
        return Ok(None);
    }
    let t0 = Instant::now();
    let Some(coarse) = coarse::coarse_space(space, factor, ctl)? else { return Ok(None) };
    let cg = &coarse.surface.fused;
    let cell = |p: Point2| {
        let (c, r) = cg.cell_of(p);
        cg.index(c, r)
    };
    let mut plan = UavPlan::default();
    plan.timings_ms.insert("coarsen", ms(t0));
    match hybrid(&coarse, (cell(start_p), start_p), (cell(goal_p), goal_p), params, stream, ctl, tick, &mut plan) {
        Ok(()) => {}
        Err(PlannerFailure::Unreachable) => return Ok(None),
        Err(e) => return Err(e),
    }
    let t1 = Instant::now();
    let found = coarse::refine_in_corridor(space, (start, goal), (&plan.cells, cg.cols()), factor, ctl)?;
    let (cells, report) = found.ok_or(PlannerFailure::Unreachable)?;
    plan.timings_ms.insert("corridor", ms(t1));
    plan.cells = cells;
    plan.coarse = Some(report);
    Ok(Some(plan))
}
