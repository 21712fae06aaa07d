//! The surface over a window of a terrain, built on the window and a halo only,
//! bit for bit the whole terrain's surface there (docs/large-terrains.md, "The
//! surface of a window"). Two facts make it exact:
//!
//! - **The box mean.** A mean is a difference of summed-area table entries, and an
//!   entry sums every cell between it and the grid's corner. So the table is
//!   streamed from the grid's corner, as the whole build computes it, over the
//!   rectangle from that corner to the window grown by the smoothing reach; the
//!   fused heights there are computed row by row and dropped, never kept.
//! - **The slope limit.** The passes stop at the least fixpoint of
//!   `v(p) = max(S0(p), v(q) - drop(p, q))`, which floating-point subtraction
//!   keeps monotone, so on the window grown by a halo they reach the same values
//!   wherever no chain of drops from beyond the halo can beat them. A chain from
//!   there arrives at most `top - (halo + 1) * step` high (`top` bounds every `S0`,
//!   `step` is the least drop of a move), so the halo is enough when
//!   `halo * step >= top - lowest` with `lowest` the least value on the window
//!   (one drop kept spare for rounding); when it is not, the halo grows to that
//!   and the build is redone, which only raises `lowest`.

use rayon::prelude::*;

use super::shaping::{base_value, limit_slope};
use super::smoothing::{BAND, SummedRows, guarded, mean_at};
use super::{Surface, SurfaceParams, passable_mask};
use crate::planning::model::control::{Canceled, RunControl};
use crate::planning::model::mission::NoFlyZone;
use crate::terrain::grid::window::Window;
use crate::terrain::grid::{Grid, GridError};

/// A fused terrain read a stretch of a row at a time: what a window's surface reads.
pub trait FusedRows: Sync {
    /// The terrain's lattice (its size, cell size, origin and georeference; its
    /// heights are not read).
    fn lattice(&self) -> &Grid;
    /// An upper bound of every fused height.
    fn highest(&self) -> f64;
    /// The fused heights of the cells from (`col`, `row`) along the row, into `out`.
    fn fuse_row(&self, at: (usize, usize), out: &mut [f64]);
}

/// A grid already fused: its own heights.
impl FusedRows for Grid {
    fn lattice(&self) -> &Grid {
        self
    }
    fn highest(&self) -> f64 {
        self.z_range().1
    }
    fn fuse_row(&self, (col, row): (usize, usize), out: &mut [f64]) {
        out.copy_from_slice(&self.heights()[self.index(col, row)..][..out.len()]);
    }
}

impl Surface {
    /// The surface over `window` of `terrain`: what [`Surface::build_with`] on the
    /// whole fused terrain gives cut to `window` ([`Surface::window`]), bit for bit,
    /// built on `window` grown by `halo` cells (more when the module doc's bound
    /// asks for more) and on one pass of the summed-area table over the rectangle
    /// from the grid's corner. Polls `ctl` once per band of rows and per pass.
    ///
    /// Complexity: O(corner rectangle + grown window * passes). `window` must lie on
    /// the terrain (a caller's bug otherwise, which panics as [`Surface::window`] does).
    ///
    /// # Errors
    /// [`Canceled`] when the flag is set; [`GridError::AllNoData`] inside when every
    /// cell of the window is no-data.
    pub fn build_in_window(
        terrain: &dyn FusedRows,
        params: &SurfaceParams,
        no_fly: &[NoFlyZone],
        (window, halo): (Window, usize),
        ctl: &RunControl,
    ) -> Result<Result<Surface, GridError>, Canceled> {
        let g = terrain.lattice();
        let slope = params.max_climb.tan();
        let step = slope * g.dx().min(g.dy());
        let top = terrain.highest() + params.clearance;
        let mut halo = halo;
        let (values, fused) = loop {
            let built = window.grown(halo, g);
            let (mut values, fused) = base_in(terrain, params, built, ctl)?;
            limit_slope(&mut values, (built.cols, built.rows), (g.dx(), g.dy()), slope, ctl)?;
            let inner = window.within(&built);
            let (values, fused) = (cells_in(&values, built.cols, inner), cells_in(&fused, built.cols, inner));
            let lowest = values.iter().copied().fold(f64::INFINITY, f64::min);
            match halo_needed(top - lowest, step) {
                _ if built.is_whole(g) => break (values, fused),
                Some(needed) if needed <= halo => break (values, fused),
                Some(needed) => halo = needed,
                None => halo = g.cols().max(g.rows()),
            }
        };
        surface_of(g, params, no_fly, window, (values, fused), ctl)
    }
}

/// The halo (cells) that keeps every chain of drops from beyond it below a window
/// whose lowest value is `gap` under the bound of every `S0`, with `step` the least
/// drop of a move (module doc); `None` when no halo is enough (no slope, or an
/// infinite gap).
fn halo_needed(gap: f64, step: f64) -> Option<usize> {
    if gap <= 0.0 {
        return Some(0);
    }
    // `as` saturates: a halo too large for `usize` is the whole grid.
    (gap.is_finite() && step > 0.0).then(|| (gap / step).ceil() as usize)
}

/// `S0` over `w` of the whole terrain and the fused heights there, each row-major
/// in `w`: the box means streamed from the grid's corner ([`means_in`]), the chord
/// guards over the fused heights of `w` grown by one cell.
fn base_in(
    terrain: &dyn FusedRows,
    params: &SurfaceParams,
    w: Window,
    ctl: &RunControl,
) -> Result<(Vec<f64>, Vec<f64>), Canceled> {
    let g = terrain.lattice();
    let ring = w.grown(1, g);
    let ring_heights = fused_in(terrain, ring, ctl)?;
    let heights = cells_in(&ring_heights, ring.cols, w.within(&ring));
    let k = params.smoothing_cells;
    let means = if k == 0 { heights.clone() } else { means_in(terrain, k, w, ctl)? };
    let height = |c: usize, r: usize| ring_heights[(r - ring.row) * ring.cols + (c - ring.col)];
    let at = |c: usize, r: usize, (dc, dr): (isize, isize)| {
        let (nc, nr) = (c as isize + dc, r as isize + dr);
        let off = nc < 0 || nr < 0 || nc as usize >= g.cols() || nr as usize >= g.rows();
        if off { f64::NAN } else { height(nc as usize, nr as usize) }
    };
    let mut values = means;
    values.par_chunks_mut(w.cols).enumerate().for_each(|(i, line)| {
        let r = w.row + i;
        for (j, v) in line.iter_mut().enumerate() {
            let c = w.col + j;
            *v = base_value(height(c, r), guarded(*v, |step| at(c, r, step)), params.clearance);
        }
    });
    Ok((values, heights))
}

/// The box means (half-width `k`) over `w` of the whole terrain, row-major in `w`:
/// the summed-area table streamed down from the grid's corner over the columns the
/// window's boxes reach, as the whole build computes it, so each mean is the whole
/// build's bit for bit. Polls `ctl` once per stretch of rows streamed.
fn means_in(terrain: &dyn FusedRows, k: usize, w: Window, ctl: &RunControl) -> Result<Vec<f64>, Canceled> {
    let g = terrain.lattice();
    let (cols, rows) = (g.cols(), g.rows());
    let width = (w.col + w.cols + k).min(cols);
    let mut table = SummedRows::new(width, BAND + 2 * k + 2);
    let mut heights = Vec::new();
    let mut stream_to = |table: &mut SummedRows, t: usize| {
        while table.done <= t {
            let first = table.done - 1;
            let last = (t - 1).min(first + table.span - 2);
            heights.resize((last - first + 1) * width, 0.0);
            let lines = heights.par_chunks_mut(width).enumerate();
            lines.for_each(|(i, line)| terrain.fuse_row((0, first + i), line));
            table.extend(&heights);
            ctl.checkpoint()?;
        }
        Ok(())
    };
    let mut out = vec![0.0; w.cells()];
    for (band, lines) in out.chunks_mut(BAND * w.cols).enumerate() {
        let first = w.row + band * BAND;
        let last = first + lines.len() / w.cols - 1;
        stream_to(&mut table, (last + k + 1).min(rows))?;
        let table = &table;
        lines.par_chunks_mut(w.cols).enumerate().for_each(|(i, line)| {
            let r = first + i;
            let table_rows = [table.row(r.saturating_sub(k)), table.row((r + k + 1).min(rows))];
            for (j, mean) in line.iter_mut().enumerate() {
                *mean = mean_at(table_rows, w.col + j, k, cols);
            }
        });
    }
    Ok(out)
}

/// The fused heights over `w`, row-major in it, rows on rayon's threads.
fn fused_in(terrain: &dyn FusedRows, w: Window, ctl: &RunControl) -> Result<Vec<f64>, Canceled> {
    let mut heights = vec![0.0; w.cells()];
    heights.par_chunks_mut(w.cols).enumerate().for_each(|(i, line)| terrain.fuse_row((w.col, w.row + i), line));
    ctl.checkpoint()?;
    Ok(heights)
}

/// The values of the cells of `inner` among `values`, row-major over `cols` columns.
fn cells_in(values: &[f64], cols: usize, inner: Window) -> Vec<f64> {
    let rows = values.chunks(cols).skip(inner.row).take(inner.rows);
    rows.flat_map(|line| line[inner.col..inner.col + inner.cols].iter().copied()).collect()
}

/// The surface over `window` of the lattice `g` from its values and fused heights
/// (row-major in the window), its mask as [`Surface::build_with`] makes it.
fn surface_of(
    g: &Grid,
    params: &SurfaceParams,
    no_fly: &[NoFlyZone],
    window: Window,
    (values, fused): (Vec<f64>, Vec<f64>),
    ctl: &RunControl,
) -> Result<Result<Surface, GridError>, Canceled> {
    let passable = passable_mask((g, window), (&fused, &values), params, no_fly, ctl)?;
    let fused = match Grid::new(window.cols, window.rows, g.dx(), g.dy(), window.corner(g), fused) {
        Ok(mut fused) => {
            fused.georef = g.georef.clone();
            fused
        }
        Err(e) => return Ok(Err(e)),
    };
    Ok(Ok(Surface::from_parts(fused, values, passable, params)))
}

#[cfg(test)]
#[path = "in_window_tests.rs"]
mod tests;
