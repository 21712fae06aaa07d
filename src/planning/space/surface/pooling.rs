//! The surface max-pooled over blocks of cells: the coarse grid of coarse to fine
//! and of the lattice on long turns.

use rayon::prelude::*;

use super::{MOVES, Surface};
use crate::planning::model::control::{Canceled, RunControl};
use crate::terrain::grid::{Grid, GridError};

impl Surface {
    /// This surface max-pooled over blocks of `factor` x `factor` cells (the last
    /// blocks of a row or column partial), on a grid of cells `factor` times larger
    /// from the same origin: each coarse height is the highest surface height of
    /// its block, each coarse cell passable only when its whole block is, and the
    /// fused terrain max-pooled likewise (no-data only where the whole block is).
    /// O(cells); polls `ctl` once per row.
    ///
    /// # Errors
    /// `Ok(Err(_))`: [`GridError`] for a factor of 0 (or a grid the coarse cell size
    /// makes invalid); `Err(Canceled)` when the flag is set.
    pub fn max_pooled(&self, factor: usize, ctl: &RunControl) -> Result<Result<Surface, GridError>, Canceled> {
        let g = &self.fused;
        if factor == 0 {
            return Ok(Err(GridError::Empty { cols: 0, rows: 0 }));
        }
        self.pooled(factor, (g.cols().div_ceil(factor), g.rows().div_ceil(factor)), ctl)
    }

    /// [`max_pooled`](Self::max_pooled) over the whole blocks only: the last
    /// columns and rows that do not fill a block (fewer than `factor`) are left
    /// out, so every coarse cell lies on this grid. O(cells); polls `ctl` once per row.
    ///
    /// # Errors
    /// `Ok(Err(_))`: [`GridError`] for a factor of 0 or larger than a side;
    /// `Err(Canceled)` when the flag is set.
    pub fn max_pooled_whole(&self, factor: usize, ctl: &RunControl) -> Result<Result<Surface, GridError>, Canceled> {
        let g = &self.fused;
        if factor == 0 {
            return Ok(Err(GridError::Empty { cols: 0, rows: 0 }));
        }
        self.pooled(factor, (g.cols() / factor, g.rows() / factor), ctl)
    }

    /// The pooling of both: `cols` x `rows` coarse cells of `factor` x `factor`
    /// fine ones from the origin (a block past the grid's edge partial).
    fn pooled(
        &self,
        factor: usize,
        (cols, rows): (usize, usize),
        ctl: &RunControl,
    ) -> Result<Result<Surface, GridError>, Canceled> {
        let g = &self.fused;
        if cols == 0 || rows == 0 {
            return Ok(Err(GridError::Empty { cols, rows }));
        }
        let mut heights = vec![f64::NAN; cols * rows];
        let mut values = vec![f64::NEG_INFINITY; cols * rows];
        let mut passable = vec![true; cols * rows];
        // Each coarse row from its block of fine rows, in the same order as one
        // thread would: the coarse rows go to rayon's threads.
        let coarse_rows =
            heights.par_chunks_mut(cols).zip(values.par_chunks_mut(cols)).zip(passable.par_chunks_mut(cols));
        coarse_rows.enumerate().try_for_each(|(coarse_row, ((heights, values), passable))| {
            for r in coarse_row * factor..((coarse_row + 1) * factor).min(g.rows()) {
                ctl.checkpoint()?;
                let row = r * g.cols();
                for c in 0..(cols * factor).min(g.cols()) {
                    let (i, o) = (row + c, c / factor);
                    heights[o] = heights[o].max(g.heights()[i]);
                    values[o] = values[o].max(self.values[i]);
                    passable[o] &= self.passable[i];
                }
            }
            Ok(())
        })?;
        let (dx, dy) = (g.dx() * factor as f64, g.dy() * factor as f64);
        let fused = match Grid::new(cols, rows, dx, dy, g.origin(), heights) {
            Ok(fused) => fused,
            Err(e) => return Ok(Err(e)),
        };
        let any_impassable = passable.iter().any(|p| !p);
        let move_lengths = MOVES.map(|(dc, dr)| {
            let (dx, dy) = (dx * dc as f64, dy * dr as f64);
            (dx * dx + dy * dy).sqrt()
        });
        Ok(Ok(Surface {
            fused,
            values,
            passable,
            any_impassable,
            move_lengths,
            slope: self.slope,
            zone_margin: self.zone_margin,
        }))
    }
}
