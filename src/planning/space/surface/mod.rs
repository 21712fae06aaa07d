//! The minimum threat surface (docs/spec.md §3) and the 8-neighbour lattice planners search.

mod in_window;
mod pooling;
mod shaping;
mod smoothing;
mod zones;

use rayon::prelude::*;

use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::NoFlyZone;
use crate::planning::space::surface::pooling::PooledSurfaces;
use crate::planning::space::surface::zones::{mark_zone, mark_zone_in};
use crate::terrain::grid::window::Window;
use crate::terrain::grid::{Grid, GridError, Point2, bilinear};

pub use in_window::FusedRows;
pub use pooling::Blocks;
pub use shaping::{base_surface, limit_slope};
pub use smoothing::smooth_terrain;

/// The eight moves, counter-clockwise from east: `(dcol, drow)`. Move `d + 4` is the
/// reverse of move `d`.
pub const MOVES: [(isize, isize); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// What shapes the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    /// Height above the smoothed terrain, metres.
    pub clearance: f64,
    /// Climb/dive limit, radians.
    pub max_climb: f64,
    /// Box-filter half-width in cells (0 = no smoothing).
    pub smoothing_cells: usize,
    /// Cells above this altitude are impassable.
    pub max_altitude: Option<f64>,
}

/// The lowest surface a UAV may fly on, over the fused terrain, with its
/// impassable mask. Values are at cell centres (same lattice as the terrain) and
/// finite everywhere, also under no-data cells.
#[derive(Debug, Clone)]
pub struct Surface {
    /// The fused terrain (DEM with threat mountains).
    pub fused: Grid,
    values: Vec<f64>,
    passable: Vec<bool>,
    any_impassable: bool,
    move_lengths: [f64; 8],
    slope: f64,
    /// How far below a zone's floor and above its ceiling the zone still holds: the
    /// clearance, metres.
    zone_margin: f64,
    /// The max-pooled surfaces computed from this one so far ([`Surface::pooled_once`]).
    pooled: PooledSurfaces,
}

impl Surface {
    /// Builds the surface (docs/spec.md §3): `S0 = max(smooth(z), z) + clearance`, then the
    /// smallest `S >= S0` whose slope between any two 8-neighbours is at most
    /// `tan(max_climb)`, by forward/backward relaxation passes repeated until nothing
    /// changes (each pass O(cells); two or three passes on real terrain).
    /// Impassable: no-data, above `max_altitude`, a cell of a no-fly zone (its
    /// centre in a circle, its square touching a polygon) where the surface lies in
    /// the zone's band widened by `clearance`.
    ///
    /// Complexity: O(cells * passes + cells * zones).
    pub fn build(fused: Grid, params: &SurfaceParams, no_fly: &[NoFlyZone]) -> Surface {
        match Surface::build_with(fused, params, no_fly, &RunControl::unattended()) {
            Ok(s) => s,
            Err(Canceled) => unreachable!("an unattended build is never canceled"),
        }
    }

    /// [`Surface::build`], polling the cancel flag of `ctl` once per row of every
    /// slope pass and of every no-fly zone.
    ///
    /// # Errors
    /// [`Canceled`] when the flag is set.
    pub fn build_with(
        fused: Grid,
        params: &SurfaceParams,
        no_fly: &[NoFlyZone],
        ctl: &RunControl,
    ) -> Result<Surface, Canceled> {
        let mut values = base_surface(&fused, params);
        ctl.checkpoint()?;
        let slope = params.max_climb.tan();
        limit_slope(&mut values, (fused.cols(), fused.rows()), (fused.dx(), fused.dy()), slope, ctl)?;
        let lattice = Window::whole(&fused);
        let passable = passable_mask((&fused, lattice), (fused.heights(), &values), params, no_fly, ctl)?;
        Ok(Surface::from_parts(fused, values, passable, params))
    }

    /// The surface of `values` over `fused`, with its mask `passable`.
    fn from_parts(fused: Grid, values: Vec<f64>, passable: Vec<bool>, params: &SurfaceParams) -> Surface {
        let any_impassable = passable.par_iter().any(|p| !p);
        let (move_lengths, slope) = (move_lengths(fused.dx(), fused.dy()), params.max_climb.tan());
        let (zone_margin, pooled) = (params.clearance, PooledSurfaces::default());
        Surface { fused, values, passable, any_impassable, move_lengths, slope, zone_margin, pooled }
    }

    /// This surface with the cells whose centres lie in `zones` also impassable:
    /// what [`Surface::build_with`] gives with `zones` added to its no-fly zones
    /// (the zones change no height), without rebuilding it. O(cells) for the copy
    /// plus the zones' bounding boxes; polls `ctl` once per row of every zone.
    ///
    /// # Errors
    /// [`Canceled`] when the flag is set.
    pub fn with_no_fly(&self, zones: &[NoFlyZone], ctl: &RunControl) -> Result<Surface, Canceled> {
        let mut s = self.clone();
        // The copy keeps the zones: nothing to give back.
        let _ = s.block(zones, ctl)?;
        Ok(s)
    }

    /// Makes the cells whose centres lie in `zones` impassable in place, as
    /// [`Surface::with_no_fly`] does on its copy; [`Surface::unblock`] with what it
    /// returns makes the surface what it was. O(the zones' bounding boxes); polls
    /// `ctl` once per row of every zone (a canceled call leaves the surface as it
    /// was).
    ///
    /// # Errors
    /// [`Canceled`] when the flag is set.
    pub fn block(&mut self, zones: &[NoFlyZone], ctl: &RunControl) -> Result<Blocked, Canceled> {
        let mut blocked = Blocked { cells: Vec::new(), any_impassable: self.any_impassable };
        let passable = &mut self.passable;
        for zone in zones {
            let marked = mark_zone(&self.fused, (&self.values, self.zone_margin), zone, ctl, |i| {
                if passable[i] {
                    passable[i] = false;
                    blocked.cells.push(i);
                }
            });
            if marked.is_err() {
                self.unblock(blocked);
                return Err(Canceled);
            }
        }
        self.any_impassable |= !blocked.cells.is_empty();
        self.pooled.forget();
        Ok(blocked)
    }

    /// Undoes a [`Surface::block`]: its cells passable again, and the surface's
    /// "any impassable" as it was. O(cells it blocked).
    pub fn unblock(&mut self, blocked: Blocked) {
        for i in blocked.cells {
            self.passable[i] = true;
        }
        self.any_impassable = blocked.any_impassable;
        self.pooled.forget();
    }

    /// The part of this surface over `cols` x `rows` cells from cell (`col`, `row`)
    /// (the fused terrain, heights and mask of those cells; the caller keeps the
    /// window on the grid). O(window cells).
    pub fn window(&self, (col, row): (usize, usize), (cols, rows): (usize, usize)) -> Result<Surface, GridError> {
        let g = &self.fused;
        let pick = |r: usize| (row + r) * g.cols() + col..(row + r) * g.cols() + col + cols;
        let values: Vec<f64> = (0..rows).flat_map(|r| self.values[pick(r)].iter().copied()).collect();
        let passable: Vec<bool> = (0..rows).flat_map(|r| self.passable[pick(r)].iter().copied()).collect();
        let fused =
            crate::terrain::grid::window::cells_of(g, crate::terrain::grid::window::Window { col, row, cols, rows })?;
        let any_impassable = passable.iter().any(|p| !p);
        let (move_lengths, slope, zone_margin) = (self.move_lengths, self.slope, self.zone_margin);
        let pooled = PooledSurfaces::default();
        Ok(Surface { fused, values, passable, any_impassable, move_lengths, slope, zone_margin, pooled })
    }

    /// Surface height at every cell centre, row-major (row 0 south).
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// Whether a cell may be flown over.
    #[inline]
    pub fn is_passable(&self, index: usize) -> bool {
        self.passable[index]
    }
    /// Passable mask, row-major.
    pub fn passable(&self) -> &[bool] {
        &self.passable
    }
    /// Whether any cell is impassable (kept when the mask is built: O(1)).
    #[inline]
    pub fn any_impassable(&self) -> bool {
        self.any_impassable
    }
    /// `tan(max_climb)`.
    pub fn slope_limit(&self) -> f64 {
        self.slope
    }
    /// Columns.
    pub fn cols(&self) -> usize {
        self.fused.cols()
    }
    /// Rows.
    pub fn rows(&self) -> usize {
        self.fused.rows()
    }
    /// Surface height at a point (bilinear). O(1).
    #[inline]
    pub fn height_at(&self, p: Point2) -> f64 {
        let g = &self.fused;
        bilinear(&self.values, g.cols(), g.rows(), g.dx(), g.dy(), g.origin(), p).unwrap_or(f64::NAN)
    }
    /// Climb plus descent of the surface along the straight segment `a -> b`,
    /// sampled at `steps + 1` evenly spaced points with `steps` the segment's length in
    /// cells along its longer axis (rounded up, at least 1), so samples are at most
    /// one cell apart and a grid edge is read at its ends only; also the number of
    /// samples on impassable cells. The hot loop of every ABC evaluation.
    ///
    /// Complexity: O(steps).
    pub fn profile(&self, a: Point2, b: Point2) -> (f64, usize) {
        let g = &self.fused;
        let (umax, vmax) = ((g.cols() - 1) as f64, (g.rows() - 1) as f64);
        let lattice = |p: Point2| ((p.x - g.origin().x) / g.dx() - 0.5, (p.y - g.origin().y) / g.dy() - 0.5);
        let ((ua, va), (ub, vb)) = (lattice(a), lattice(b));
        // Strictly inside the lattice of cell centres (with a margin far above the
        // rounding and drift of the sample positions), no sample needs clamping. The
        // drift is below steps * (umax + vmax) * 2^-51; the bound on that product
        // keeps it under a tenth of the margin (every segment on grids up to 7,000
        // cells a side; the longest ones on larger grids take the clamped path).
        const MARGIN: f64 = 1e-6;
        let inside = |u: f64, v: f64| u > MARGIN && u < umax - MARGIN && v > MARGIN && v < vmax - MARGIN;
        let steps = (ub - ua).abs().max((vb - va).abs()) + 1.0;
        let drift_bounded = steps * (umax + vmax) < 2.0e8;
        match (inside(ua, va) && inside(ub, vb) && drift_bounded, self.any_impassable) {
            (true, false) => self.profile_with::<false, false>(a, b),
            (true, true) => self.profile_with::<true, false>(a, b),
            (false, false) => self.profile_with::<false, true>(a, b),
            (false, true) => self.profile_with::<true, true>(a, b),
        }
    }

    /// [`profile`](Self::profile), with the impassable count and the clamping of
    /// sample positions to the lattice compiled in or out (a segment whose ends are
    /// strictly inside needs no clamp: every sample lies between them). Both paths
    /// step the positions the same way, so they agree bit for bit where both apply.
    #[inline(always)]
    fn profile_with<const COUNT_BLOCKED: bool, const CLAMP: bool>(&self, a: Point2, b: Point2) -> (f64, usize) {
        let g = &self.fused;
        let (cols, rows) = (g.cols(), g.rows());
        let (dx, dy, o) = (g.dx(), g.dy(), g.origin());
        let d = b - a;
        let steps = ((d.x.abs() / dx).max(d.y.abs() / dy) - 1e-9).ceil().max(1.0) as usize;
        let (u0, v0) = ((a.x - o.x) / dx - 0.5, (a.y - o.y) / dy - 0.5);
        let (du, dv) = (d.x / dx / steps as f64, d.y / dy / steps as f64);
        let (umax, vmax) = ((cols - 1) as f64, (rows - 1) as f64);
        let (last_i, last_j) = (cols.saturating_sub(2), rows.saturating_sub(2));
        // The four corners of a sample's cell are at base, base + right, base + up,
        // base + up + right; on a one-cell-wide grid the neighbour is the cell itself.
        let (right, up) = (usize::from(cols > 1), if rows > 1 { cols } else { 0 });
        let s = &self.values[..];
        let (mut prev, mut climb, mut blocked) = (0.0, 0.0, 0usize);
        // Positions are stepped by addition: over any segment the drift (steps ulps of
        // the position) is far below MARGIN, so unclamped samples stay inside.
        let (mut uk, mut vk) = (u0, v0);
        for k in 0..=steps {
            let (u, v) = (uk, vk);
            uk += du;
            vk += dv;
            let (u, v) = if CLAMP { (u.max(0.0).min(umax), v.max(0.0).min(vmax)) } else { (u, v) };
            // In [0, umax] x [0, vmax]: the signed conversion floors, exactly and cheaply.
            let (i0, j0) = (u as i64 as usize, v as i64 as usize);
            let (i0, j0) = if CLAMP { (i0.min(last_i), j0.min(last_j)) } else { (i0, j0) };
            let (fu, fv) = (u - i0 as f64, v - j0 as f64);
            let base = j0 * cols + i0;
            let corners = &s[base..=base + up + right];
            let (s00, s10) = (corners[0], corners[right]);
            let (s01, s11) = (corners[up], corners[up + right]);
            let lower = s00 + (s10 - s00) * fu;
            let upper = s01 + (s11 - s01) * fu;
            let z = lower + (upper - lower) * fv;
            if k > 0 {
                climb += (z - prev).abs();
            }
            prev = z;
            if COUNT_BLOCKED {
                let (ci, cj) = (((u + 0.5) as i64 as usize).min(cols - 1), ((v + 0.5) as i64 as usize).min(rows - 1));
                blocked += usize::from(!self.passable[cj * cols + ci]);
            }
        }
        (climb, blocked)
    }

    /// Whether the cell under a point is passable.
    #[inline]
    pub fn passable_at(&self, p: Point2) -> bool {
        let (c, r) = self.fused.cell_of(p);
        self.passable[self.fused.index(c, r)]
    }
    /// Centre of a cell by linear index.
    #[inline]
    pub fn center(&self, index: usize) -> Point2 {
        let (c, r) = self.fused.col_row(index);
        self.fused.cell_center(c, r)
    }
    /// Horizontal length of move `d`.
    #[inline]
    pub fn move_length(&self, d: usize) -> f64 {
        self.move_lengths[d]
    }
    /// The cell reached from `index` by move `d`, if it is on the grid and passable,
    /// and (for a diagonal move) neither orthogonal cell it cuts past is impassable.
    #[inline]
    pub fn step(&self, index: usize, d: usize) -> Option<usize> {
        let (c, r) = self.fused.col_row(index);
        self.step_from(index, c, r, d)
    }

    /// [`Surface::step`] for a cell whose column and row the caller already has (the
    /// search's inner loop: no division).
    #[inline]
    pub fn step_from(&self, index: usize, c: usize, r: usize, d: usize) -> Option<usize> {
        let (cols, rows) = (self.cols(), self.rows());
        let (dc, dr) = MOVES[d];
        let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
        if nc >= cols || nr >= rows {
            return None;
        }
        let n = nr * cols + nc;
        if !self.any_impassable {
            return Some(n);
        }
        if !self.passable[n] {
            return None;
        }
        if dc != 0 && dr != 0 && !(self.passable[r * cols + nc] && self.passable[nr * cols + c]) {
            return None;
        }
        debug_assert_eq!(n as isize, index as isize + dr * cols as isize + dc);
        Some(n)
    }
}
/// The passable mask over `window` of the lattice `g`, from the window's fused
/// `heights` and surface `values` (row-major in it): no-data, above the ceiling, or
/// a cell of a no-fly zone (found on `g`'s lattice, [`mark_zone_in`]) where the
/// surface lies in its band widened by the clearance are impassable.
fn passable_mask(
    (g, window): (&Grid, Window),
    (heights, values): (&[f64], &[f64]),
    params: &SurfaceParams,
    no_fly: &[NoFlyZone],
    ctl: &RunControl,
) -> Result<Vec<bool>, Canceled> {
    let mut passable: Vec<bool> = heights.par_iter().map(|z| !z.is_nan()).collect();
    if let Some(top) = params.max_altitude {
        passable.par_iter_mut().zip(values.par_iter()).for_each(|(p, v)| *p &= *v <= top);
    }
    for zone in no_fly {
        mark_zone_in(g, window, (values, params.clearance), zone, ctl, |i| passable[i] = false)?;
    }
    Ok(passable)
}

/// The horizontal length of each of the [`MOVES`] on cells of `dx` by `dy`.
fn move_lengths(dx: f64, dy: f64) -> [f64; 8] {
    MOVES.map(|(dc, dr)| {
        let (x, y) = (dx * dc as f64, dy * dr as f64);
        (x * x + y * y).sqrt()
    })
}

/// The cells [`Surface::block`] made impassable, and whether any cell was before.
#[derive(Debug, Default)]
#[must_use = "a blocked surface stays blocked until it is given back to Surface::unblock"]
pub struct Blocked {
    cells: Vec<usize>,
    any_impassable: bool,
}
