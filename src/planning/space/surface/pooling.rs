//! The surface max-pooled over blocks of cells: the coarse grid of coarse to fine
//! and of the lattice on long turns.

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use rayon::prelude::*;

use super::{MOVES, Surface};
use crate::planning::model::control::{Canceled, RunControl};
use crate::terrain::grid::{Grid, GridError};

/// Which blocks a pooled surface covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blocks {
    /// Every cell, the last blocks of a row or column partial ([`Surface::max_pooled`]).
    All,
    /// The whole blocks only ([`Surface::max_pooled_whole`]).
    Whole,
}

/// The max-pooled surfaces of one surface, each kept once computed (by factor and
/// [`Blocks`]). A copy of the surface starts without them (a surface is copied to be
/// changed), and a change to its mask forgets them ([`Surface::block`],
/// [`Surface::unblock`]).
#[derive(Debug, Default)]
pub(super) struct PooledSurfaces(Mutex<Vec<KeptPooled>>);

/// A pooled surface kept, under its factor and blocks.
type KeptPooled = ((usize, Blocks), Arc<Surface>);

impl Clone for PooledSurfaces {
    fn clone(&self) -> PooledSurfaces {
        PooledSurfaces::default()
    }
}

impl PooledSurfaces {
    /// Forgets every pooled surface (the mask they were pooled from changed).
    pub(super) fn forget(&mut self) {
        self.0.get_mut().unwrap_or_else(PoisonError::into_inner).clear();
    }

    fn kept(&self) -> MutexGuard<'_, Vec<KeptPooled>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The surface kept under `key`.
    fn get(&self, key: (usize, Blocks)) -> Option<Arc<Surface>> {
        self.kept().iter().find(|(k, _)| *k == key).map(|(_, s)| s.clone())
    }

    /// Keeps `surface` under `key` unless one is kept there already (computed by
    /// another caller meanwhile, the same bits); returns the one kept.
    fn keep_first(&self, key: (usize, Blocks), surface: Arc<Surface>) -> Arc<Surface> {
        let mut kept = self.kept();
        if let Some((_, first)) = kept.iter().find(|(k, _)| *k == key) {
            return first.clone();
        }
        kept.push((key, surface.clone()));
        surface
    }
}

impl Surface {
    /// [`max_pooled`](Self::max_pooled) (`Blocks::All`) or
    /// [`max_pooled_whole`](Self::max_pooled_whole) (`Blocks::Whole`), kept with this
    /// surface once computed: a later call, by another UAV's plan or another mission
    /// on a kept surface, shares it (bit for bit what the pooling gives). No lock is
    /// held while it pools (the pooling runs on rayon's threads, and a thread
    /// waiting for a lock could be the one that has to finish it): callers at the
    /// same time may each pool, and all get the first one kept. Nothing is kept from
    /// a canceled call or for an invalid factor. O(cells) the first time, O(1)
    /// after; polls `ctl` once per row while it pools.
    ///
    /// # Errors
    /// As [`max_pooled`](Self::max_pooled).
    pub fn pooled_once(
        &self,
        factor: usize,
        blocks: Blocks,
        ctl: &RunControl,
    ) -> Result<Result<Arc<Surface>, GridError>, Canceled> {
        if let Some(kept) = self.pooled.get((factor, blocks)) {
            return Ok(Ok(kept));
        }
        let pooled = match blocks {
            Blocks::All => self.max_pooled(factor, ctl)?,
            Blocks::Whole => self.max_pooled_whole(factor, ctl)?,
        };
        Ok(pooled.map(|surface| self.pooled.keep_first((factor, blocks), Arc::new(surface))))
    }

    /// Bytes of the pooled surfaces kept so far (their fused terrain, heights and
    /// masks). O(pooled surfaces).
    pub fn pooled_bytes(&self) -> usize {
        self.pooled.kept().iter().map(|(_, s)| s.bytes()).sum()
    }

    /// The memory this surface holds: its fused terrain, heights and mask (17 bytes a
    /// cell), and the pooled surfaces kept with it so far ([`Surface::pooled_bytes`]).
    pub fn bytes(&self) -> usize {
        size_of_val(self.fused.heights())
            + size_of_val(&self.values[..])
            + size_of_val(&self.passable[..])
            + self.pooled_bytes()
    }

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
            pooled: PooledSurfaces::default(),
        }))
    }
}

#[cfg(test)]
#[path = "pooling_tests.rs"]
mod tests;
