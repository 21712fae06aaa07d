//! The motion primitives of the curvature-aware lattice (docs/spec.md §8): for each
//! heading of the set, a straight leg and two arcs of radius `>= R` to the
//! neighbouring headings, each from one cell centre to another, sampled as a
//! polyline and with the cells it passes through. Built once per (`R`, cell size,
//! heading count) by [`MotionPrimitives::new`] (samples a cell apart) or
//! [`MotionPrimitives::sampled_every`] (farther apart).

use std::f64::consts::PI;

use crate::planning::search::lattice::cells::{ring_cells, touched_cells};
use crate::terrain::grid::Point2;

/// Largest turn of an arc between two of its samples (5 degrees, as the flyable stage
/// samples its fillets). Binds only when `R` is under about 11 cells; then it keeps
/// the polyline a fair copy of the arc, at the price of more samples.
pub const ARC_SAMPLE_MAX_TURN: f64 = 5.0 * PI / 180.0;

/// Largest turn radius the lattice takes, in cells (of the smaller side). An arc is
/// about `R / 2` cells long, so this bounds a primitive's samples and cells (a few
/// thousand); a radius larger than this against the cell is better searched on a
/// coarser grid.
pub const MAX_TURN_RADIUS_CELLS: f64 = 10_000.0;

/// How far (in rings of cells around the corner region) an arc's end cell is looked
/// for before giving up. Ends are found within a few rings on square cells; only
/// extreme cell aspect ratios need more.
const MAX_END_SEARCH_RINGS: isize = 4096;

/// Tangent legs shorter than this fraction of the sample spacing are rounding (in
/// exact arithmetic one leg of each arc is 0) and are not sampled.
const NEGLIGIBLE_LEG: f64 = 1e-9;

/// The lattice vectors of the 16 headings, counter-clockwise from east, in cells
/// `(dcol, drow)`. Eight headings are every other one.
#[rustfmt::skip]
const STEPS_16: [(isize, isize); 16] = [
    (1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
    (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1),
];

/// How many headings the lattice has. A heading is the direction of a short lattice
/// vector (so a straight leg ends on a cell centre): with 16 they are not evenly
/// spaced (on square cells 26.6 and 18.4 degrees apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Headings {
    /// The 8 grid moves, 45 degrees apart.
    Eight,
    /// The 8 grid moves and the knight's moves between them.
    Sixteen,
}

impl Headings {
    /// The number of headings.
    pub fn count(self) -> usize {
        match self {
            Headings::Eight => 8,
            Headings::Sixteen => 16,
        }
    }

    /// The lattice vector of heading `h` (`h < count`), in cells.
    pub fn cell_step(self, h: usize) -> (isize, isize) {
        STEPS_16[h * (16 / self.count())]
    }
}

/// Why a set of primitives cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum PrimitiveError {
    /// The turn radius is not positive and finite.
    #[error("the turn radius must be positive and finite, not {0} m")]
    TurnRadius(f64),
    /// A cell side is not positive and finite.
    #[error("the cells must have positive finite sides, not {0} x {1} m")]
    CellSize(f64, f64),
    /// The radius is more than [`MAX_TURN_RADIUS_CELLS`] cells.
    #[error("a turn radius of {0:.0} cells is above the {MAX_TURN_RADIUS_CELLS} cells the lattice takes")]
    RadiusTooLarge(f64),
    /// No cell centre ends an arc between two headings (extreme cell aspect ratio).
    #[error("no cell ends an arc from heading {0} to heading {1}")]
    NoArcEnd(usize, usize),
}

/// The shape of a primitive, in metres from its start cell's centre: what its
/// samples are made of at any spacing ([`Primitive::samples_every`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// A straight leg to the end centre.
    Straight { end: Point2 },
    /// A straight leg along `u0` to `arc_start`, the arc of `radius` turning `turn`
    /// towards `normal`, then a straight leg to the end centre.
    Arc { arc_start: Point2, u0: Point2, normal: Point2, radius: f64, turn: f64, end: Point2 },
}

impl Shape {
    /// Its polyline: `(0, 0)` first, the end exactly last, samples at most `step`
    /// apart and on the arc at most [`ARC_SAMPLE_MAX_TURN`] of turn apart.
    fn samples(self, step: f64) -> Vec<Point2> {
        let mut samples = vec![Point2::zeros()];
        match self {
            Shape::Straight { end } => push_leg(&mut samples, end, step),
            Shape::Arc { arc_start, u0, normal, radius, turn, end } => {
                push_leg(&mut samples, arc_start, step);
                let pieces = ((radius * turn / step).ceil()).max((turn / ARC_SAMPLE_MAX_TURN).ceil()) as usize;
                for k in 1..=pieces {
                    let phi = turn * k as f64 / pieces as f64;
                    samples.push(arc_start + u0 * (radius * phi.sin()) + normal * (radius * (1.0 - phi.cos())));
                }
                push_leg(&mut samples, end, step);
                // The end exactly (when the last leg was rounding, the arc's end moves onto it).
                *samples.last_mut().expect("at least the start") = end;
            }
        }
        samples
    }
}

/// One move of the lattice: from a cell centre at heading `from_heading` to the
/// centre `offset` cells away at heading `to_heading`.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    from_heading: usize,
    to_heading: usize,
    offset: (isize, isize),
    radius: Option<f64>,
    shape: Shape,
    length: f64,
    samples: Vec<Point2>,
    cells: Vec<(isize, isize)>,
    reach: [isize; 4],
}

impl Primitive {
    /// The heading it starts with.
    pub fn from_heading(&self) -> usize {
        self.from_heading
    }
    /// The heading it ends with.
    pub fn to_heading(&self) -> usize {
        self.to_heading
    }
    /// End cell minus start cell, `(dcol, drow)`.
    pub fn offset(&self) -> (isize, isize) {
        self.offset
    }
    /// The arc's radius (`>= R`), `None` for a straight leg.
    pub fn radius(&self) -> Option<f64> {
        self.radius
    }
    /// Horizontal length of the sampled polyline, metres.
    pub fn length(&self) -> f64 {
        self.length
    }
    /// The polyline, metres from the start cell's centre: first `(0, 0)`, last the end
    /// centre exactly (`offset` times the cell sides), at most a cell (of the smaller
    /// side; or the step of [`MotionPrimitives::sampled_every`]) apart, and on arcs at
    /// most [`ARC_SAMPLE_MAX_TURN`] of turn apart.
    pub fn samples(&self) -> &[Point2] {
        &self.samples
    }
    /// The same shape sampled at most `step` metres apart (and on arcs at most
    /// [`ARC_SAMPLE_MAX_TURN`] of turn apart), first `(0, 0)`, last the end centre
    /// exactly: [`samples`](Self::samples) is this at the step it was built with. For
    /// a track priced on long chords or coarse cells and flown on fine ones.
    /// O(length / step).
    pub fn samples_every(&self, step: f64) -> Vec<Point2> {
        self.shape.samples(step)
    }
    /// Every cell the polyline touches (its closed square meets a segment), relative
    /// to the start cell, sorted; sampled farther apart than a cell
    /// ([`MotionPrimitives::sampled_every`]), also every cell its samples a cell
    /// apart touch.
    pub fn cells(&self) -> &[(isize, isize)] {
        &self.cells
    }
    /// Whether every cell it touches from cell (`col`, `row`) is on a `cols` x `rows`
    /// grid. O(1).
    pub fn stays_on_grid(&self, (col, row): (usize, usize), (cols, rows): (usize, usize)) -> bool {
        let [c0, c1, r0, r1] = self.reach;
        let (c, r) = (col as isize, row as isize);
        c + c0 >= 0 && r + r0 >= 0 && c + c1 < cols as isize && r + r1 < rows as isize
    }
}

/// The primitives of one (`R`, cell size, heading count): three per heading, a
/// straight leg and an arc to each neighbouring heading, at indices `3 h`, `3 h + 1`
/// (left, counter-clockwise) and `3 h + 2` (right).
///
/// Every arc ends on a cell centre: the end is the cell centre `P = a u0 + b u1`
/// (`u0`, `u1` the unit vectors of the two headings) with both tangent legs `a, b >=
/// T = R tan(d / 2)` (`d` the turn) and the smallest `a + b` (then the smallest `|a -
/// b|`, then the lowest row and column offset). The arc is the largest tangent to both
/// legs: radius `r = min(a, b) / tan(d / 2)`, so `r >= T / tan(d / 2) = R` (the radius
/// is also floored at `R` against rounding); the rest of the longer leg is flown
/// straight, before or after the arc. So each primitive is straight-arc or
/// arc-straight, tangent to its headings at both ends.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionPrimitives {
    headings: Headings,
    turn_radius: f64,
    cell: (f64, f64),
    primitives: Vec<Primitive>,
}

impl MotionPrimitives {
    /// Builds the primitives for turn radius `turn_radius` (metres, e.g.
    /// [`turn_radius_m`](crate::planning::model::mission::turn_radius_m) at the UAV's
    /// maximum speed) on cells of `dx` x `dy` metres.
    ///
    /// # Errors
    /// [`PrimitiveError`]: a radius or cell side not positive and finite, a radius above
    /// [`MAX_TURN_RADIUS_CELLS`], or (extreme aspect ratios) an arc without an end cell.
    ///
    /// Complexity: O(headings * (R / cell)^2) for the end search (a few rings of
    /// cells in practice) and O(headings * R / cell) for the samples.
    pub fn new(turn_radius: f64, (dx, dy): (f64, f64), headings: Headings) -> Result<Self, PrimitiveError> {
        MotionPrimitives::sampled_every(turn_radius, (dx, dy), headings, dx.min(dy))
    }

    /// [`MotionPrimitives::new`] with the samples at most `step` metres apart (at
    /// least the smaller cell side; on arcs also at most [`ARC_SAMPLE_MAX_TURN`] of
    /// turn apart): fewer, longer segments to price where `R` is many cells long.
    /// The cells touched are found on these samples as on any.
    ///
    /// # Errors
    /// As [`MotionPrimitives::new`].
    pub fn sampled_every(
        turn_radius: f64,
        (dx, dy): (f64, f64),
        headings: Headings,
        step: f64,
    ) -> Result<Self, PrimitiveError> {
        if !(turn_radius.is_finite() && turn_radius > 0.0) {
            return Err(PrimitiveError::TurnRadius(turn_radius));
        }
        if !(dx.is_finite() && dx > 0.0 && dy.is_finite() && dy > 0.0) {
            return Err(PrimitiveError::CellSize(dx, dy));
        }
        let cells = turn_radius / dx.min(dy);
        if cells > MAX_TURN_RADIUS_CELLS {
            return Err(PrimitiveError::RadiusTooLarge(cells));
        }
        let n = headings.count();
        let step = if step.is_finite() { step.max(dx.min(dy)) } else { dx.min(dy) };
        let mut primitives = Vec::with_capacity(3 * n);
        for h in 0..n {
            primitives.push(straight(headings, h, (dx, dy), step));
            for to in [(h + 1) % n, (h + n - 1) % n] {
                primitives.push(arc(headings, (h, to), turn_radius, (dx, dy), step)?);
            }
        }
        Ok(MotionPrimitives { headings, turn_radius, cell: (dx, dy), primitives })
    }

    /// The heading set.
    pub fn headings(&self) -> Headings {
        self.headings
    }
    /// The turn radius `R` they were built for, metres.
    pub fn turn_radius(&self) -> f64 {
        self.turn_radius
    }
    /// The cell sides they were built for, metres.
    pub fn cell_size(&self) -> (f64, f64) {
        self.cell
    }
    /// Every primitive, three per heading (see the type's doc).
    pub fn all(&self) -> &[Primitive] {
        &self.primitives
    }
    /// The primitives that start at heading `h`, with their indices in [`all`](Self::all).
    pub fn from_heading(&self, h: usize) -> impl Iterator<Item = (usize, &Primitive)> {
        (3 * h..3 * h + 3).map(|i| (i, &self.primitives[i]))
    }
    /// The unit vector (metres) of heading `h`.
    pub fn direction(&self, h: usize) -> Point2 {
        unit(self.headings, h, self.cell)
    }
    /// The heading closest in angle to the direction `dir` (not zero): for a given
    /// start or arrival heading. Ties go to the lower heading. O(headings).
    pub fn nearest_heading(&self, dir: Point2) -> usize {
        let d = dir / dir.norm();
        let cos = |h: usize| self.direction(h).dot(&d);
        (0..self.headings.count()).fold(0, |best, h| if cos(h) > cos(best) { h } else { best })
    }
}

fn unit(headings: Headings, h: usize, (dx, dy): (f64, f64)) -> Point2 {
    let (i, j) = headings.cell_step(h);
    let v = Point2::new(i as f64 * dx, j as f64 * dy);
    v / v.norm()
}

fn cross(a: Point2, b: Point2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The straight leg of heading `h`: its lattice vector.
fn straight(headings: Headings, h: usize, cell: (f64, f64), step: f64) -> Primitive {
    let (i, j) = headings.cell_step(h);
    let end = Point2::new(i as f64 * cell.0, j as f64 * cell.1);
    finish(Shape::Straight { end }, (h, h), (i, j), None, (cell, step))
}

/// The arc from heading `from` to its neighbour `to` (see [`MotionPrimitives`]).
fn arc(
    headings: Headings,
    (from, to): (usize, usize),
    r_min: f64,
    cell: (f64, f64),
    step: f64,
) -> Result<Primitive, PrimitiveError> {
    let (u0, u1) = (unit(headings, from, cell), unit(headings, to, cell));
    let sin = cross(u0, u1);
    let turn = sin.atan2(u0.dot(&u1)).abs();
    let half_tan = (turn / 2.0).tan();
    let ArcEnd { offset, a, b } =
        arc_end((u0, u1), r_min * half_tan, cell).ok_or(PrimitiveError::NoArcEnd(from, to))?;
    let radius = (a.min(b) / half_tan).max(r_min);
    let arc_start = u0 * (a - radius * half_tan).max(0.0);
    let normal = Point2::new(-u0.y, u0.x) * sin.signum();
    let end = Point2::new(offset.0 as f64 * cell.0, offset.1 as f64 * cell.1);
    let shape = Shape::Arc { arc_start, u0, normal, radius, turn, end };
    Ok(finish(shape, (from, to), offset, Some(radius), (cell, step)))
}

/// Where an arc ends: the end cell's offset and the two tangent legs, `offset = a u0 +
/// b u1` (in metres).
#[derive(Debug, Clone, Copy)]
pub(super) struct ArcEnd {
    pub(super) offset: (isize, isize),
    a: f64,
    b: f64,
}

impl ArcEnd {
    /// The order of preference: the smaller leg sum, then the smaller leg difference,
    /// then the lower row and column.
    fn precedes(&self, other: &ArcEnd) -> bool {
        let key = |e: &ArcEnd| (e.a + e.b, (e.a - e.b).abs(), (e.offset.1, e.offset.0));
        let (k, o) = (key(self), key(other));
        k.0.total_cmp(&o.0).then(k.1.total_cmp(&o.1)).then(k.2.cmp(&o.2)).is_lt()
    }
}

/// The end of an arc from direction `u0` to `u1` with both tangent legs at least
/// `tangent` and the least leg sum: the candidates lie in the cone `a u0 + b u1` (`a,
/// b >= tangent`) with apex `tangent (u0 + u1)`; rings of cells around the apex are
/// searched outward until no farther ring can hold a smaller `a + b` (a point with `a
/// + b <= s` is within `s - 2 tangent` of the apex, and a point of ring `k` at least
/// `(k - 1/2)` cells from it).
pub(super) fn arc_end((u0, u1): (Point2, Point2), tangent: f64, (dx, dy): (f64, f64)) -> Option<ArcEnd> {
    let det = cross(u0, u1);
    let apex = (u0 + u1) * tangent;
    let (ci, cj) = ((apex.x / dx).round() as isize, (apex.y / dy).round() as isize);
    let mut best: Option<ArcEnd> = None;
    for ring in 0..=MAX_END_SEARCH_RINGS {
        if best.is_some_and(|b| (ring - 1) as f64 * dx.min(dy) > b.a + b.b - 2.0 * tangent) {
            break;
        }
        for (i, j) in ring_cells((ci, cj), ring) {
            let p = Point2::new(i as f64 * dx, j as f64 * dy);
            let end = ArcEnd { offset: (i, j), a: cross(p, u1) / det, b: cross(u0, p) / det };
            if end.a >= tangent && end.b >= tangent && best.is_none_or(|b| end.precedes(&b)) {
                best = Some(end);
            }
        }
    }
    best
}

/// Appends the straight leg from the last sample to `to`, in equal pieces at most
/// `step` long (nothing for a leg of rounding length).
pub(super) fn push_leg(samples: &mut Vec<Point2>, to: Point2, step: f64) {
    let from = *samples.last().expect("at least the start");
    let length = (to - from).norm();
    if length <= NEGLIGIBLE_LEG * step {
        return;
    }
    let pieces = (length / step).ceil().max(1.0) as usize;
    for k in 1..=pieces {
        samples.push(from + (to - from) * (k as f64 / pieces as f64));
    }
}

fn finish(
    shape: Shape,
    (from_heading, to_heading): (usize, usize),
    offset: (isize, isize),
    radius: Option<f64>,
    (cell, step): ((f64, f64), f64),
) -> Primitive {
    let samples = shape.samples(step);
    let length = samples.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mut cells = touched_cells(&samples, cell);
    let flown_step = cell.0.min(cell.1);
    if step > flown_step {
        // The track is flown on the samples a cell apart, whose chords bulge out
        // past these: their cells too.
        cells.extend(touched_cells(&shape.samples(flown_step), cell));
        cells.sort_unstable_by_key(|&(i, j)| (j, i));
        cells.dedup();
    }
    let reach = cells.iter().fold([isize::MAX, isize::MIN, isize::MAX, isize::MIN], |[c0, c1, r0, r1], &(c, r)| {
        [c0.min(c), c1.max(c), r0.min(r), r1.max(r)]
    });
    Primitive { from_heading, to_heading, offset, radius, shape, length, samples, cells, reach }
}
