//! Per-cell storage that takes memory in proportion to the cells a search touches,
//! not to the grid: the grid is cut into square tiles of [`TILE`] x [`TILE`] cells,
//! each allocated on its first write. A search over a 100 M-cell terrain that
//! explores a corridor a few hundred cells wide holds a few tens of MB instead of a
//! full-size array per search (13 bytes a cell for the A* state, 32 for the edge
//! cache), and does not pay for zeroing the pages it never reads.
//!
//! Square tiles, not runs of one row: a search region is two-dimensional, and a
//! tile of one row's worth of cells would be allocated whole for every row the
//! region crosses.

use std::sync::OnceLock;

/// Cells per tile side (64: a tile of the A* state is 64 KiB).
pub const TILE: usize = 64;
const SHIFT: u32 = TILE.trailing_zeros();
const MASK: usize = TILE - 1;
/// Cells per tile.
pub const TILE_CELLS: usize = TILE * TILE;

/// Where a cell's slot is: which tile, and where in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileLayout {
    tiles_per_row: usize,
    tiles: usize,
}

impl TileLayout {
    /// The tiles over a `cols` x `rows` grid (the last ones partly outside it).
    pub fn new(cols: usize, rows: usize) -> TileLayout {
        let tiles_per_row = cols.div_ceil(TILE);
        TileLayout { tiles_per_row, tiles: tiles_per_row * rows.div_ceil(TILE) }
    }

    /// Number of tiles.
    pub fn tiles(&self) -> usize {
        self.tiles
    }

    /// The tile of cell `(col, row)` and the cell's slot in it.
    #[inline]
    pub fn locate(&self, col: usize, row: usize) -> (usize, usize) {
        ((row >> SHIFT) * self.tiles_per_row + (col >> SHIFT), ((row & MASK) << SHIFT) | (col & MASK))
    }
}

/// A value per cell, `fill` until written; tiles allocated on first write. For one
/// thread (a search's own state).
#[derive(Debug, Clone)]
pub struct TiledCells<T: Copy> {
    layout: TileLayout,
    fill: T,
    tiles: Vec<Option<Box<[T]>>>,
}

impl<T: Copy> TiledCells<T> {
    /// Every cell of a `cols` x `rows` grid at `fill`; no tile allocated.
    pub fn new(cols: usize, rows: usize, fill: T) -> TiledCells<T> {
        let layout = TileLayout::new(cols, rows);
        TiledCells { layout, fill, tiles: vec![None; layout.tiles()] }
    }

    /// The value of a cell. O(1), allocates nothing.
    #[inline]
    pub fn get(&self, col: usize, row: usize) -> T {
        let (t, k) = self.layout.locate(col, row);
        self.tiles[t].as_ref().map_or(self.fill, |tile| tile[k])
    }

    /// The value of a cell by reference: [`get`](Self::get) without the copy of a
    /// large `T`. O(1), allocates nothing.
    #[inline]
    pub fn get_ref(&self, col: usize, row: usize) -> &T {
        let (t, k) = self.layout.locate(col, row);
        self.tiles[t].as_ref().map_or(&self.fill, |tile| &tile[k])
    }

    /// The value of a cell, to write; allocates its tile (at `fill`) when new.
    #[inline]
    pub fn get_mut(&mut self, col: usize, row: usize) -> &mut T {
        let (t, k) = self.layout.locate(col, row);
        let fill = self.fill;
        &mut self.tiles[t].get_or_insert_with(|| written_tile(fill))[k]
    }

    /// Tiles allocated so far.
    pub fn allocated_tiles(&self) -> usize {
        self.tiles.iter().filter(|t| t.is_some()).count()
    }
}

/// Bytes of the smallest memory page: a tile's pages are written this far apart.
const PAGE_BYTES: usize = 4096;

/// A tile at `fill`, each of its pages written once. A tile of zeros comes from the
/// allocator as fresh pages, and a page the search reads before it first writes it
/// (an end state's record, say) is mapped to the kernel's shared zero page: the
/// first write then copies the page and flushes the TLB of every thread of the
/// process (an interprocessor interrupt, costly in a virtual machine), where a first
/// write takes one plain fault. The writes are of `fill` through [`std::hint::black_box`],
/// so they are not optimised away as stores of what the memory already holds.
fn written_tile<T: Copy>(fill: T) -> Box<[T]> {
    let mut tile = vec![fill; TILE_CELLS].into_boxed_slice();
    for slot in tile.iter_mut().step_by((PAGE_BYTES / size_of::<T>().max(1)).max(1)) {
        *slot = std::hint::black_box(fill);
    }
    tile
}

/// `N` values per cell shared between threads, each tile allocated once by the
/// first thread to write into it ([`OnceLock`]); slots are `S` (an atomic).
#[derive(Debug)]
pub struct SharedTiles<S, const N: usize> {
    layout: TileLayout,
    tiles: Vec<OnceLock<Box<[S]>>>,
    new_slot: fn() -> S,
}

impl<S, const N: usize> SharedTiles<S, N> {
    /// No tile allocated; a new tile's slots are `new_slot()`.
    pub fn new(cols: usize, rows: usize, new_slot: fn() -> S) -> SharedTiles<S, N> {
        let layout = TileLayout::new(cols, rows);
        SharedTiles { layout, tiles: (0..layout.tiles()).map(|_| OnceLock::new()).collect(), new_slot }
    }

    /// Slot `k < N` of cell `(col, row)`, when its tile exists.
    #[inline]
    pub fn get(&self, col: usize, row: usize, k: usize) -> Option<&S> {
        let (t, i) = self.layout.locate(col, row);
        self.tiles[t].get().map(|tile| &tile[i * N + k])
    }

    /// Slot `k < N` of cell `(col, row)`, its tile allocated when new.
    #[inline]
    pub fn get_or_alloc(&self, col: usize, row: usize, k: usize) -> &S {
        let (t, i) = self.layout.locate(col, row);
        let tile = self.tiles[t].get_or_init(|| (0..TILE_CELLS * N).map(|_| (self.new_slot)()).collect());
        &tile[i * N + k]
    }

    /// Tiles allocated so far.
    pub fn allocated_tiles(&self) -> usize {
        self.tiles.iter().filter(|t| t.get().is_some()).count()
    }

    /// Asks the CPU to fetch slot `k` of cell `(col, row)` into its caches, when
    /// its tile exists (a hint: no effect on any value).
    #[inline]
    pub fn prefetch(&self, col: usize, row: usize, k: usize) {
        if let Some(slot) = self.get(col, row, k) {
            prefetch(slot);
        }
    }
}

/// Asks the CPU to fetch the cache line of `value` (a hint, for a read soon).
#[inline(always)]
pub fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault; SSE is in every x86-64.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>((value as *const T).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::sync::atomic::{AtomicU32, Ordering};

    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    use super::*;

    #[test]
    fn every_cell_has_its_own_slot() {
        for (cols, rows) in [(1, 1), (63, 65), (64, 64), (130, 7), (200, 129)] {
            let layout = TileLayout::new(cols, rows);
            let mut seen = HashMap::new();
            for r in 0..rows {
                for c in 0..cols {
                    let (t, k) = layout.locate(c, r);
                    assert!(t < layout.tiles() && k < TILE_CELLS, "({c}, {r}) on {cols} x {rows}: {t}, {k}");
                    assert_eq!(seen.insert((t, k), (c, r)), None, "({c}, {r}) shares a slot");
                    // Cells of one tile are within one tile side of each other.
                    assert_eq!((t % cols.div_ceil(TILE), t / cols.div_ceil(TILE)), (c / TILE, r / TILE));
                }
            }
        }
    }

    /// Against a plain full-size array: the same values after the same random
    /// writes, tiles allocated only where written.
    #[test]
    fn tiled_cells_read_back_what_a_dense_array_holds() {
        let (cols, rows) = (300, 170);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut dense = vec![-1.0f64; cols * rows];
        let mut tiled = TiledCells::new(cols, rows, -1.0f64);
        // Writes in the south-west 100 x 100 cells only.
        for _ in 0..5000 {
            let (c, r) = (rng.random_range(0..100), rng.random_range(0..100));
            let v: f64 = rng.random();
            dense[r * cols + c] = v;
            *tiled.get_mut(c, r) = v;
        }
        for r in 0..rows {
            for c in 0..cols {
                assert_eq!(tiled.get(c, r), dense[r * cols + c], "({c}, {r})");
                assert_eq!(*tiled.get_ref(c, r), dense[r * cols + c], "({c}, {r}) by reference");
            }
        }
        assert_eq!(tiled.allocated_tiles(), 4, "100 x 100 cells from the corner lie in 2 x 2 tiles");
    }

    #[test]
    fn shared_tiles_keep_n_slots_a_cell_and_allocate_on_write_only() {
        let tiles: SharedTiles<AtomicU32, 4> = SharedTiles::new(130, 70, || AtomicU32::new(7));
        assert!(tiles.get(129, 69, 3).is_none());
        for k in 0..4 {
            tiles.get_or_alloc(129, 69, k).store(k as u32, Ordering::Relaxed);
        }
        for k in 0..4 {
            assert_eq!(tiles.get(129, 69, k).map(|s| s.load(Ordering::Relaxed)), Some(k as u32));
            assert_eq!(tiles.get(128, 69, k).map(|s| s.load(Ordering::Relaxed)), Some(7));
        }
        assert_eq!(tiles.allocated_tiles(), 1);
    }
}
