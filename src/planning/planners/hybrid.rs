//! The method: ABC places waypoints, A* on the full cost joins them (docs/spec.md §5).
//!
//! Waypoint encoding (Duan/Xu's ABC path planning frame): the start-target line is
//! cut into `waypoints + 1` equal parts; waypoint `k` sits on the perpendicular
//! through the `k`-th cut, and ABC optimises its signed cross-track offset, bounded
//! so the waypoint stays on the terrain. The objective is `J` of the straight
//! start - waypoints - target track, plus a penalty per impassable sample.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::abc::{AbcError, AbcParams, AbcRun, Objective, run_abc};
use crate::planning::search::optimal::optimal_search;
use crate::planning::space::{PlanningSpace, SegmentCost};
use crate::terrain::grid::Point2;

pub use crate::planning::model::report::RunStats;

/// Added to `J` per impassable sample of a straight track, so any passable
/// candidate beats any blocked one while blocked ones still rank by how much.
pub const BLOCKED_SAMPLE_PENALTY: f64 = 1.0e6;

/// Hybrid settings (see `PlannerParams` for defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridParams {
    /// Colony size; food sources = population / 2.
    pub population: usize,
    /// ABC iterations per run.
    pub iterations: usize,
    /// Waypoints between start and target.
    pub waypoints: usize,
    /// Independent runs.
    pub runs: usize,
    /// Scout limit; `None` = food sources * waypoints.
    pub limit: Option<usize>,
    /// The job's seed.
    pub seed: u64,
    /// Which stream of the seed (the UAV's position in the mission).
    pub stream: u64,
}

/// The straight-line frame waypoints live in.
#[derive(Debug, Clone)]
pub struct WaypointFrame {
    start: Point2,
    goal: Point2,
    bases: Vec<Point2>,
    normal: Point2,
    /// Offset bounds per waypoint, metres.
    pub bounds: Vec<(f64, f64)>,
}

impl WaypointFrame {
    /// Cuts start-goal into `count + 1` parts; offsets are bounded so that waypoints
    /// stay within `[lo, hi]` (the extent of the cell centres).
    pub fn new(start: Point2, goal: Point2, count: usize, lo: Point2, hi: Point2) -> WaypointFrame {
        let axis = goal - start;
        let len = axis.norm();
        let normal = if len > 0.0 { Point2::new(-axis.y / len, axis.x / len) } else { Point2::new(0.0, 1.0) };
        let bases: Vec<Point2> = (1..=count).map(|k| start + axis * (k as f64 / (count + 1) as f64)).collect();
        let bounds = bases.iter().map(|b| slab(*b, normal, lo, hi)).collect();
        WaypointFrame { start, goal, bases, normal, bounds }
    }

    /// The waypoints for a set of offsets.
    pub fn waypoints(&self, offsets: &[f64]) -> Vec<Point2> {
        self.bases.iter().zip(offsets).map(|(b, t)| b + self.normal * *t).collect()
    }

    /// Start, waypoints, goal.
    pub fn track(&self, offsets: &[f64]) -> Vec<Point2> {
        let mut pts = Vec::with_capacity(self.bases.len() + 2);
        pts.push(self.start);
        pts.extend(self.waypoints(offsets));
        pts.push(self.goal);
        pts
    }
}

/// The range of `t` keeping `b + t n` inside the box `[lo, hi]`.
fn slab(b: Point2, n: Point2, lo: Point2, hi: Point2) -> (f64, f64) {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for (p, d, l, h) in [(b.x, n.x, lo.x, hi.x), (b.y, n.y, lo.y, hi.y)] {
        if d.abs() < 1e-12 {
            continue;
        }
        let (a, c) = ((l - p) / d, (h - p) / d);
        t0 = t0.max(a.min(c));
        t1 = t1.min(a.max(c));
    }
    if t0 > t1 { (0.0, 0.0) } else { (t0.min(0.0), t1.max(0.0)) }
}

/// The ABC objective: `J` of the straight start - waypoints - target track plus
/// [`BLOCKED_SAMPLE_PENALTY`] per impassable sample. It keeps the cost of each
/// segment, so a move of waypoint `k` re-evaluates only segments `k` and `k + 1`;
/// the sum is taken in the same order as [`PlanningSpace::polyline_cost`], so the
/// value is bit-identical to a full evaluation.
#[derive(Debug, Clone, Copy)]
pub struct StraightTrackObjective<'a> {
    /// The mission's space.
    pub space: &'a PlanningSpace,
    /// The waypoint frame.
    pub frame: &'a WaypointFrame,
}

impl StraightTrackObjective<'_> {
    fn score(&self, segments: &[SegmentCost]) -> f64 {
        let (cost, blocked) = self.space.sum_segments(segments);
        cost.total + BLOCKED_SAMPLE_PENALTY * blocked as f64
    }
}

impl Objective for StraightTrackObjective<'_> {
    type State = Vec<SegmentCost>;

    fn evaluate(&self, x: &[f64]) -> (f64, Vec<SegmentCost>) {
        let pts = self.frame.track(x);
        let segments: Vec<SegmentCost> = pts.windows(2).map(|w| self.space.segment(w[0], w[1])).collect();
        (self.score(&segments), segments)
    }

    fn update(&self, x: &[f64], previous: &Vec<SegmentCost>, changed: usize) -> (f64, Vec<SegmentCost>) {
        let pts = self.frame.track(x);
        let mut segments = previous.clone();
        for k in [changed, changed + 1] {
            segments[k] = self.space.segment(pts[k], pts[k + 1]);
        }
        (self.score(&segments), segments)
    }
}

/// Seed of run `run` of stream `stream` (SplitMix64 finaliser over the three), so
/// runs are independent of each other and of how many threads execute them.
pub fn run_seed(seed: u64, stream: u64, run: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ run.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The ABC stage: `runs` independent colonies (in parallel on rayon); the run with
/// the lowest cost is kept (ties: the lowest run number).
///
/// # Errors
/// [`AbcError`].
pub fn abc_waypoints(
    space: &PlanningSpace,
    frame: &WaypointFrame,
    params: &HybridParams,
    ctl: &RunControl,
    on_iteration: &(dyn Fn() + Sync),
) -> Result<(AbcRun, RunStats), AbcError> {
    let objective = StraightTrackObjective { space, frame };
    let food_sources = (params.population / 2).max(2);
    let abc = AbcParams {
        food_sources,
        iterations: params.iterations,
        limit: params.limit.unwrap_or(food_sources * params.waypoints),
    };
    let runs: Vec<AbcRun> = (0..params.runs as u64)
        .into_par_iter()
        .map(|r| {
            let mut rng = ChaCha8Rng::seed_from_u64(run_seed(params.seed, params.stream, r));
            run_abc(&frame.bounds, &objective, &abc, &mut rng, ctl, |_| on_iteration())
        })
        .collect::<Result<_, _>>()?;
    let costs: Vec<f64> = runs.iter().map(|r| r.cost).collect();
    let stats = RunStats {
        runs: runs.len(),
        best: costs.iter().copied().fold(f64::INFINITY, f64::min),
        mean: costs.iter().sum::<f64>() / costs.len() as f64,
        worst: costs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    };
    let kept = (0..runs.len()).min_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b))).unwrap_or(0);
    Ok((runs.into_iter().nth(kept).expect("at least one run"), stats))
}

/// The refinement stage: A* with the full edge cost `J` from anchor to anchor
/// (start cell, each passable waypoint cell, goal cell). The legs are searched in
/// parallel; only if one fails does it fall back to walking them in order, skipping
/// a waypoint that cannot be reached. Returns the joined cell path, or `None` when
/// the goal cannot be reached at all. The result does not depend on the thread count.
///
/// # Errors
/// [`Canceled`].
pub fn refine(space: &PlanningSpace, anchors: &[usize], ctl: &RunControl) -> Result<Option<Vec<usize>>, Canceled> {
    let Some((&first, _)) = anchors.split_first() else { return Ok(None) };
    let last = anchors.len() - 1;
    let mut kept: Vec<usize> = anchors
        .iter()
        .enumerate()
        .filter(|&(k, &a)| k == 0 || k == last || space.surface.is_passable(a))
        .map(|(_, &a)| a)
        .collect();
    kept.dedup();
    let legs: Vec<Option<Vec<usize>>> =
        kept.par_windows(2).map(|w| optimal_search(space, w[0], w[1], ctl)).collect::<Result<_, _>>()?;
    if legs.iter().all(Option::is_some) {
        let mut cells = vec![first];
        for leg in legs.into_iter().flatten() {
            cells.extend_from_slice(&leg[1..]);
        }
        return Ok(Some(cells));
    }
    refine_in_order(space, &kept, ctl)
}

fn refine_in_order(space: &PlanningSpace, anchors: &[usize], ctl: &RunControl) -> Result<Option<Vec<usize>>, Canceled> {
    let Some((&first, rest)) = anchors.split_first() else { return Ok(None) };
    let mut cells = vec![first];
    let mut at = first;
    for (k, &next) in rest.iter().enumerate() {
        let is_goal = k + 1 == rest.len();
        if next == at {
            continue;
        }
        match optimal_search(space, at, next, ctl)? {
            Some(path) => {
                cells.extend_from_slice(&path[1..]);
                at = next;
            }
            None if is_goal => return Ok(None),
            None => {}
        }
    }
    Ok(Some(cells))
}
