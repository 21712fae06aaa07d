//! Peaks fused into a terrain by `max` (docs/spec.md §2): the threat mountains of a mission
//! and the peaks of a synthetic terrain.

use rayon::prelude::*;

use super::grid::{Grid, GridError, Point2};

/// A peak: `h * exp(-((x-x0)/sx)^2 - ((y-y0)/sy)^2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Peak height, metres (same datum as the DEM).
    pub height: f64,
    /// Spread east, metres.
    pub sx: f64,
    /// Spread north, metres.
    pub sy: f64,
}

/// A peak and its centre, planar metres.
pub type PlacedPeak = (Point2, Peak);

/// `z(x,y) = max(z_dem(x,y), sum_i peak_i(x,y))` at every cell centre (docs/spec.md §2);
/// no-data cells stay no-data.
///
/// Complexity: O(cells * peaks + (cols + rows) * peaks), rows in parallel.
///
/// # Errors
/// Only if the DEM itself was invalid (never for a checked grid).
pub fn fuse_peaks(dem: &Grid, peaks: &[PlacedPeak]) -> Result<Grid, GridError> {
    let never = || Ok::<(), std::convert::Infallible>(());
    match fused_heights(dem, peaks, usize::MAX, never) {
        Ok(values) => dem.with_values(values),
        Err(infallible) => match infallible {},
    }
}

/// The heights of [`fuse_peaks`], row-major, calling `checkpoint` once per peak and
/// every `poll_samples / peaks` cells (the work per cell is one term per peak); an
/// error from it stops the fusion. Each peak's factors are computed once per column
/// and once per row ([`PeakFactors`]).
///
/// # Errors
/// The first error `checkpoint` returns.
pub fn fused_heights<E: Send>(
    dem: &Grid,
    peaks: &[PlacedPeak],
    poll_samples: usize,
    checkpoint: impl Fn() -> Result<(), E> + Sync,
) -> Result<Vec<f64>, E> {
    // The copies are made on rayon's threads, which also first touch their pages.
    if peaks.is_empty() {
        return Ok(dem.heights().par_iter().copied().collect());
    }
    let cols = dem.cols();
    let factors = PeakFactors::new(dem, peaks, &checkpoint)?;
    let cells_per_poll = (poll_samples / peaks.len()).max(1);
    let mut values = vec![0.0; dem.len()];
    let lines = values.par_chunks_mut(cols).zip(dem.heights().par_chunks(cols));
    lines.enumerate().try_for_each(|(row, (line, dem_line))| {
        let parts = line.chunks_mut(cells_per_poll).zip(dem_line.chunks(cells_per_poll));
        for (chunk, (part, dem_part)) in parts.enumerate() {
            checkpoint()?;
            factors.fuse(dem_part, (chunk * cells_per_poll, row), part);
        }
        Ok(())
    })?;
    Ok(values)
}

/// Each peak's factors over the columns and the rows of a grid (a peak is
/// separable, `h exp(-u^2 - v^2) = h exp(-u^2) exp(-v^2)`): from them any cell's
/// fused height is what [`fuse_peaks`] gives it, bit for bit.
#[derive(Debug, Clone)]
pub struct PeakFactors {
    /// Per peak, `h exp(-u^2)` per column.
    across: Vec<Vec<f64>>,
    /// Per peak, `exp(-v^2)` per row.
    along: Vec<Vec<f64>>,
}

impl PeakFactors {
    /// The factors of `peaks` over `dem`'s columns and rows, calling `checkpoint`
    /// once per peak. O((cols + rows) * peaks).
    ///
    /// # Errors
    /// The first error `checkpoint` returns.
    pub fn new<E>(dem: &Grid, peaks: &[PlacedPeak], checkpoint: impl Fn() -> Result<(), E>) -> Result<Self, E> {
        let (mut across, mut along) = (Vec::with_capacity(peaks.len()), Vec::with_capacity(peaks.len()));
        for (p0, pk) in peaks {
            checkpoint()?;
            let cols = 0..dem.cols();
            across.push(cols.map(|c| pk.height * peak_factor(dem.cell_center(c, 0).x - p0.x, pk.sx)).collect());
            along.push((0..dem.rows()).map(|r| peak_factor(dem.cell_center(0, r).y - p0.y, pk.sy)).collect());
        }
        Ok(PeakFactors { across, along })
    }

    /// The fused heights of the cells from (`col`, `row`) along the row, into `out`:
    /// `max(z_dem, sum of the peaks)` with `dem_line` their DEM heights (no-data
    /// stays no-data; with no peak, the DEM heights). O(cells * peaks).
    pub fn fuse(&self, dem_line: &[f64], (col, row): (usize, usize), out: &mut [f64]) {
        if self.across.is_empty() {
            out.copy_from_slice(dem_line);
            return;
        }
        for (k, (z, &z_dem)) in out.iter_mut().zip(dem_line).enumerate() {
            *z = if z_dem.is_nan() {
                z_dem
            } else {
                let z_peaks: f64 = self.across.iter().zip(&self.along).map(|(a, b)| a[col + k] * b[row]).sum();
                z_dem.max(z_peaks)
            };
        }
    }
}

/// `exp(-(d / spread)^2)`.
fn peak_factor(d: f64, spread: f64) -> f64 {
    let u = d / spread;
    (-(u * u)).exp()
}

/// The fused height of one cell, as [`fuse_peaks`] computes it (`NaN` on no-data).
///
/// Complexity: O(peaks).
pub fn fused_height(dem: &Grid, peaks: impl Iterator<Item = PlacedPeak>, col: usize, row: usize) -> f64 {
    let z = dem.heights()[dem.index(col, row)];
    let c = dem.cell_center(col, row);
    let z_peaks: f64 =
        peaks.map(|(p0, pk)| pk.height * peak_factor(c.x - p0.x, pk.sx) * peak_factor(c.y - p0.y, pk.sy)).sum();
    if z.is_nan() { z } else { z.max(z_peaks) }
}
