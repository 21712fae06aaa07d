//! A* over the states (cell, heading) of the curvature-aware lattice, with the
//! primitives of [`MotionPrimitives`] as its moves and the mission's `J` along each
//! primitive as its cost (docs/spec.md §4, §8).

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::search::astar::CANCEL_POLL_EXPANSIONS;
use crate::planning::search::lattice::node::Node;
use crate::planning::search::lattice::open::{OpenList, key_state, open_key};
use crate::planning::search::lattice::primitives::{MotionPrimitives, Primitive};
use crate::planning::space::PlanningSpace;
use crate::planning::space::tiles::TiledCells;
use crate::terrain::grid::{Grid, Point2};

/// The most headings a lattice has (the search keeps this many states a cell).
const MAX_HEADINGS: usize = 16;

/// What to search for: from cell `start` to cell `goal` (linear indices), with the
/// start and arrival headings (indices of the primitives' heading set) fixed or, when
/// `None`, free.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LatticeQuery {
    /// The start cell.
    pub start: usize,
    /// The heading at the start; `None`: any, at no cost.
    pub start_heading: Option<usize>,
    /// The goal cell.
    pub goal: usize,
    /// The heading on arrival at the goal cell; `None`: any.
    pub arrival_heading: Option<usize>,
}

/// A state of the lattice: a cell centre and a heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LatticeState {
    /// Linear cell index.
    pub cell: usize,
    /// Heading index.
    pub heading: usize,
}

/// A found lattice track.
#[derive(Debug, Clone, PartialEq)]
pub struct LatticePath {
    /// The states from start to goal.
    pub states: Vec<LatticeState>,
    /// The primitive (index in [`MotionPrimitives::all`]) from each state to the next.
    pub moves: Vec<usize>,
    /// The flyable polyline: the primitives' samples placed at their cells, start
    /// centre first, goal centre last (each primitive's end is its end cell's centre).
    pub points: Vec<Point2>,
    /// `J` of the track: the sum of the primitives' `J`.
    pub cost: f64,
    /// States taken off the open list.
    pub expanded: usize,
}

/// The least-`J` lattice track for `query` over the cells `allowed(col, row)` names,
/// A* over (cell, heading) states (see the [module doc](super)).
///
/// - A primitive is a successor when every cell it touches is on the grid, passable
///   and allowed, and no sample of its height profile is impassable; its cost is `J`
///   of its sampled polyline ([`PlanningSpace::segment`] per sample pair, combined
///   with the mission's weights).
/// - `h = (1 - beta) * |centre - goal centre|`: the track is at least that long and
///   each primitive costs at least `(1 - beta)` times its length, so `h` is
///   admissible and consistent.
/// - Ties are broken by the state index `cell * headings + heading`, so the result is
///   a function of the inputs only.
///
/// Returns `Ok(None)` when no track exists (also when the start or goal cell is
/// impassable or not allowed). Polls `ctl` every [`CANCEL_POLL_EXPANSIONS`]
/// expansions.
///
/// # Errors
/// [`Canceled`] when the cancel flag is set.
///
/// # Panics
/// When `primitives` were built for another cell size than the space's grid, or a
/// heading of `query` is not one of theirs, or a cell index is off the grid.
///
/// Complexity: O(n log n) time for the `n` states reached, each expansion pricing
/// three primitives of O(R / cell) samples each; memory 256 bytes per cell in the
/// 64 x 64-cell tiles the search reaches.
pub fn lattice_search(
    space: &PlanningSpace,
    primitives: &MotionPrimitives,
    query: &LatticeQuery,
    allowed: impl Fn(usize, usize) -> bool,
    ctl: &RunControl,
) -> Result<Option<LatticePath>, Canceled> {
    Ok(match lattice_search_within(space, primitives, query, allowed, usize::MAX, ctl)? {
        LatticeSearch::Found(path) => Some(path),
        LatticeSearch::NoTrack { .. } | LatticeSearch::OverLimit => None,
    })
}

/// How a [`lattice_search_within`] ended.
#[derive(Debug, Clone, PartialEq)]
pub enum LatticeSearch {
    /// The least-`J` track (its `expanded` counts the states taken off the open list).
    Found(LatticePath),
    /// No track exists in the cells allowed; `expanded` states were taken off the
    /// open list to know it.
    NoTrack {
        /// States taken off the open list.
        expanded: usize,
    },
    /// The goal was not reached within the limit of expanded states.
    OverLimit,
}

/// [`lattice_search`] that gives up after `max_expanded` states taken off the open
/// list ([`LatticeSearch::OverLimit`]): a bound on its work that does not depend on
/// the machine. Where it finds a track, it is the one [`lattice_search`] finds.
///
/// # Errors
/// [`Canceled`] when the cancel flag is set.
///
/// # Panics
/// As [`lattice_search`].
pub fn lattice_search_within(
    space: &PlanningSpace,
    primitives: &MotionPrimitives,
    query: &LatticeQuery,
    allowed: impl Fn(usize, usize) -> bool,
    max_expanded: usize,
    ctl: &RunControl,
) -> Result<LatticeSearch, Canceled> {
    let g = &space.surface.fused;
    check_query(g, primitives, query);
    let (gc, gr) = g.col_row(query.goal);
    let (sc, sr) = g.col_row(query.start);
    let usable = |cell: usize, c, r| space.surface.is_passable(cell) && allowed(c, r);
    if !usable(query.start, sc, sr) || !usable(query.goal, gc, gr) {
        return Ok(LatticeSearch::NoTrack { expanded: 0 });
    }
    let n = primitives.headings().count();
    let goal_centre = g.cell_center(gc, gr);
    let weight = 1.0 - space.beta;
    let heuristic = |c: usize, r: usize| weight * (g.cell_center(c, r) - goal_centre).norm();
    let mut search = Search::new(g, n);
    let starts: Vec<usize> = query.start_heading.map_or_else(|| (0..n).collect(), |h| vec![h]);
    for h in starts {
        search.improve((sc, sr), h, 0.0, Node::START, heuristic(sc, sr));
    }
    let mut expanded = 0usize;
    while let Some(key) = search.open.pop() {
        let state = key_state(key);
        let (cell, heading) = ((state / n as u64) as usize, (state % n as u64) as usize);
        let (c, r) = g.col_row(cell);
        let slot = &mut search.nodes.get_mut(c, r)[heading];
        let mut node = Node::unpack(*slot);
        if node.closed {
            continue;
        }
        node.closed = true;
        *slot = node.pack();
        let g_here = node.g;
        if expanded == max_expanded {
            return Ok(LatticeSearch::OverLimit);
        }
        expanded += 1;
        if expanded.is_multiple_of(CANCEL_POLL_EXPANSIONS) {
            ctl.checkpoint()?;
        }
        if cell == query.goal && query.arrival_heading.is_none_or(|a| a == heading) {
            return Ok(LatticeSearch::Found(search.path(space, primitives, (cell, heading), g_here, expanded)));
        }
        let from = Expanded { cell: (c, r), heading, g: g_here };
        search.expand(space, primitives, from, &allowed, &heuristic);
    }
    Ok(LatticeSearch::NoTrack { expanded })
}

/// A state taken off the open list: its cell `(col, row)`, heading and cost.
#[derive(Debug, Clone, Copy)]
struct Expanded {
    cell: (usize, usize),
    heading: usize,
    g: f64,
}

/// The points of `primitive` flown from the centre of cell (`col`, `row`): its
/// samples placed there, the last one the end cell's centre exactly (so consecutive
/// primitives share their joining point bit for bit). O(samples).
pub fn primitive_points<'p>(
    grid: &Grid,
    primitive: &'p Primitive,
    from: (usize, usize),
) -> impl Iterator<Item = Point2> + 'p {
    placed_samples(grid, primitive, primitive.samples(), from)
}

/// `samples` of `primitive` (its own, or [`Primitive::samples_every`] another
/// step) placed at the centre of cell (`col`, `row`) as [`primitive_points`] places
/// its own: the last one the end cell's centre exactly. O(samples).
pub fn placed_samples<'s>(
    grid: &Grid,
    primitive: &Primitive,
    samples: &'s [Point2],
    (col, row): (usize, usize),
) -> impl Iterator<Item = Point2> + 's {
    let centre = grid.cell_center(col, row);
    let (dc, dr) = primitive.offset();
    let end = grid.cell_center(col.wrapping_add_signed(dc), row.wrapping_add_signed(dr));
    let last = samples.len().saturating_sub(1);
    samples.iter().enumerate().map(move |(k, &s)| if k == last { end } else { centre + s })
}

/// `J` of `primitive` flown from cell (`col`, `row`), its segments summed in order as
/// [`PlanningSpace::sum_segments`] does; `None` when a profile sample is impassable.
/// O(samples * threats + length / cell).
pub fn primitive_cost(space: &PlanningSpace, primitive: &Primitive, from: (usize, usize)) -> Option<f64> {
    let (mut fuel, mut height, mut threat) = (0.0, 0.0, 0.0);
    let mut points = primitive_points(&space.surface.fused, primitive, from);
    let mut prev = points.next()?;
    for p in points {
        let s = space.segment(prev, p);
        if s.blocked > 0 {
            return None;
        }
        (fuel, height, threat) = (fuel + s.fuel, height + s.height, threat + s.threat);
        prev = p;
    }
    Some(space.combine(fuel, height, threat))
}

/// The end cell of `primitive` from cell `(c, r)`, when every cell it touches is
/// on the grid. O(1).
fn end_cell(space: &PlanningSpace, primitive: &Primitive, (c, r): (usize, usize)) -> Option<(usize, usize)> {
    let s = &space.surface;
    let (dc, dr) = primitive.offset();
    primitive
        .stays_on_grid((c, r), (s.cols(), s.rows()))
        .then(|| (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr)))
}

/// Whether every cell `primitive` touches from cell `(c, r)` (all on the grid) is
/// passable and allowed. O(cells touched).
fn cells_clear(
    space: &PlanningSpace,
    primitive: &Primitive,
    (c, r): (usize, usize),
    allowed: &impl Fn(usize, usize) -> bool,
) -> bool {
    let s = &space.surface;
    primitive.cells().iter().all(|&(dc, dr)| {
        let (cc, rr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
        (!s.any_impassable() || s.is_passable(s.fused.index(cc, rr))) && allowed(cc, rr)
    })
}

fn check_query(g: &Grid, primitives: &MotionPrimitives, query: &LatticeQuery) {
    assert_eq!(primitives.cell_size(), (g.dx(), g.dy()), "primitives built for another cell size");
    let n = primitives.headings().count();
    for h in [query.start_heading, query.arrival_heading].into_iter().flatten() {
        assert!(h < n, "heading {h} of a lattice of {n}");
    }
    assert!(query.start < g.len() && query.goal < g.len(), "a cell off the grid");
}

/// The records of the states reached (per cell, one per heading, [`Node::pack`]ed)
/// and the open list.
struct Search<'g> {
    grid: &'g Grid,
    headings: usize,
    nodes: TiledCells<[u128; MAX_HEADINGS]>,
    open: OpenList,
}

impl<'g> Search<'g> {
    fn new(grid: &'g Grid, headings: usize) -> Search<'g> {
        let nodes = TiledCells::new(grid.cols(), grid.rows(), [0; MAX_HEADINGS]);
        Search { grid, headings, nodes, open: OpenList::default() }
    }

    /// Prices and opens the successors of `from` (see [`lattice_search`]): a
    /// primitive whose cells are on the grid, passable and allowed, whose end state
    /// is not closed and could be improved by it: its cost is at least `(1 - beta)`
    /// times its length, and when even that does not improve the end state it is
    /// not priced. The three end states' records are read first, together (they are
    /// far apart in memory, so the reads miss the cache and overlap), and the cells
    /// are checked only for a successor that could improve its end state: the same
    /// successors as checking the cells first (the checks are pure, and the three
    /// end states differ in heading, so opening one changes no other's record).
    fn expand(
        &mut self,
        space: &PlanningSpace,
        primitives: &MotionPrimitives,
        from: Expanded,
        allowed: &impl Fn(usize, usize) -> bool,
        heuristic: &impl Fn(usize, usize) -> f64,
    ) {
        let weight = 1.0 - space.beta;
        let mut ends = [None; 3];
        for (end, (_, primitive)) in ends.iter_mut().zip(primitives.from_heading(from.heading)) {
            *end = end_cell(space, primitive, from.cell)
                .map(|(nc, nr)| ((nc, nr), Node::unpack(self.nodes.get_ref(nc, nr)[primitive.to_heading()])));
        }
        for ((index, primitive), end) in primitives.from_heading(from.heading).zip(ends) {
            let Some(((nc, nr), target)) = end else { continue };
            if target.closed || from.g + weight * primitive.length() >= target.g {
                continue;
            }
            if !cells_clear(space, primitive, from.cell, allowed) {
                continue;
            }
            let Some(cost) = primitive_cost(space, primitive, from.cell) else { continue };
            self.improve((nc, nr), primitive.to_heading(), from.g + cost, index as u8, heuristic(nc, nr));
        }
    }

    /// Records `g` for the state when it is lower than its best so far, and opens it.
    fn improve(&mut self, (c, r): (usize, usize), heading: usize, g: f64, via: u8, h: f64) {
        let slot = &mut self.nodes.get_mut(c, r)[heading];
        let mut node = Node::unpack(*slot);
        if g < node.g {
            (node.g, node.via) = (g, via);
            *slot = node.pack();
            let f = g + h + 0.0;
            debug_assert!(f >= 0.0 && f.is_finite(), "f = {f}");
            let state = (self.grid.index(c, r) * self.headings + heading) as u64;
            self.open.push(open_key(f, state));
        }
    }

    /// The track that ends at state `(cell, heading)`, walked back by the primitives.
    fn path(
        &self,
        space: &PlanningSpace,
        primitives: &MotionPrimitives,
        end: (usize, usize),
        cost: f64,
        expanded: usize,
    ) -> LatticePath {
        let (mut cell, mut heading) = end;
        let (mut states, mut moves) = (vec![LatticeState { cell, heading }], Vec::new());
        loop {
            let (c, r) = self.grid.col_row(cell);
            let via = Node::unpack(self.nodes.get_ref(c, r)[heading]).via;
            if via == Node::START {
                break;
            }
            let p = &primitives.all()[via as usize];
            let (dc, dr) = p.offset();
            (cell, heading) =
                (self.grid.index(c.wrapping_add_signed(-dc), r.wrapping_add_signed(-dr)), p.from_heading());
            states.push(LatticeState { cell, heading });
            moves.push(via as usize);
        }
        states.reverse();
        moves.reverse();
        let mut points = vec![space.surface.center(states[0].cell)];
        for (state, &m) in states.iter().zip(&moves) {
            let from = self.grid.col_row(state.cell);
            points.extend(primitive_points(self.grid, &primitives.all()[m], from).skip(1));
        }
        LatticePath { states, moves, points, cost, expanded }
    }
}
