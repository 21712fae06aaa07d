//! The full `J` of every grid edge a search priced, per cell and move, on grids of
//! up to [`J_TABLE_MAX_CELLS`] cells: the eight moves out of a cell in one cache
//! line, so an expansion reads one line for its edge costs instead of the threat
//! cache's slots of four cells and the heights of eight.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::planning::space::PlanningSpace;
use crate::planning::space::tiles::SharedTiles;

/// Grids of up to this many cells cache `J` per cell and move (64 bytes a cell,
/// in 256 KiB tiles allocated where a search prices an edge). Larger ones (the
/// corridor searches on 100 M-cell terrains) price from the threat cache alone.
pub const J_TABLE_MAX_CELLS: usize = 1 << 20;

const UNSET: u64 = u64::MAX;

/// `J` of the eight moves out of one cell (bits; [`UNSET`] until priced), one
/// cache line.
#[repr(align(64))]
#[derive(Debug)]
pub struct CellCosts([AtomicU64; 8]);

impl CellCosts {
    fn unset() -> CellCosts {
        CellCosts(std::array::from_fn(|_| AtomicU64::new(UNSET)))
    }
}

/// The tiles of [`CellCosts`] of a grid of `cells` cells, `None` above the bound.
pub(super) fn j_table(cols: usize, rows: usize) -> Option<SharedTiles<CellCosts, 1>> {
    (cols * rows <= J_TABLE_MAX_CELLS).then(|| SharedTiles::new(cols, rows, CellCosts::unset))
}

impl PlanningSpace {
    /// [`PlanningSpace::edge_cost_at`] (the same bits), cached per cell and move
    /// where the grid has a table of `J` (computed once per edge and direction).
    #[inline]
    pub fn edge_cost_cached(&self, from: usize, at: (usize, usize), d: usize, to: usize) -> f64 {
        let Some(table) = &self.edge_j else { return self.edge_cost_at(from, at, d, to) };
        let slot = &table.get_or_alloc(at.0, at.1, 0).0[d];
        let bits = slot.load(Ordering::Relaxed);
        if bits != UNSET {
            return f64::from_bits(bits);
        }
        let v = self.edge_cost_at(from, at, d, to);
        slot.store(v.to_bits(), Ordering::Relaxed);
        v
    }

    /// Asks the CPU to fetch the `J` of the moves out of `(col, row)` (a search
    /// about to expand the cell).
    #[inline]
    pub fn prefetch_edge_costs(&self, (col, row): (usize, usize)) {
        if let Some(table) = &self.edge_j {
            table.prefetch(col, row, 0);
        }
    }

    /// Tiles of the `J` table allocated so far (each 256 KiB).
    pub fn j_table_tiles(&self) -> usize {
        self.edge_j.as_ref().map_or(0, SharedTiles::allocated_tiles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::space::surface::{Surface, SurfaceParams};
    use crate::planning::space::threat::{Threat, ThreatField};
    use crate::terrain::grid::{Grid, Point2};

    /// Every cached `J` has the bits of `edge_cost`, the first time and the
    /// second; a grid above the bound has no table and prices the same.
    #[test]
    fn cached_j_is_edge_cost_bit_for_bit() {
        let (cols, rows) = (90, 70);
        let heights = (0..cols * rows).map(|i| ((i % 41) as f64).cos() * 35.0 + 200.0).collect();
        let grid = Grid::new(cols, rows, 30.0, 20.0, Point2::new(500.0, -300.0), heights).unwrap();
        let params = SurfaceParams { clearance: 50.0, max_climb: 0.6, smoothing_cells: 1, max_altitude: None };
        let radar =
            Threat { id: "r".into(), center: Point2::new(1500.0, 400.0), radius: 700.0, weight: 1.0, peak: None };
        let space = PlanningSpace::new(Surface::build(grid, &params, &[]), ThreatField::new(&[radar], 25.0), 0.4);
        assert_eq!(space.j_table_tiles(), 0);
        for pass in 0..2 {
            for from in 0..cols * rows {
                let at = space.surface.fused.col_row(from);
                for d in 0..8 {
                    let Some(to) = space.surface.step(from, d) else { continue };
                    let cached = space.edge_cost_cached(from, at, d, to);
                    assert_eq!(cached.to_bits(), space.edge_cost(from, d, to).to_bits(), "pass {pass}, {from}, {d}");
                }
            }
        }
        assert_eq!(space.j_table_tiles(), 4, "90 x 70 cells in 2 x 2 tiles");
        assert!(j_table(1025, 1024).is_none() && j_table(1024, 1024).is_some());
    }
}
