//! The grid A*'s per-cell state, in one of two stores: a flat array over the whole
//! grid when the grid is small (one index, no tile lookup), or [`TiledCells`],
//! allocated around the cells a search reaches, on large terrains (a corridor
//! search over 100 M cells keeps state for the corridor only).

use crate::planning::space::tiles::{TiledCells, prefetch};

/// Grids of up to this many cells keep the search state in one flat array
/// (16 bytes a cell: 16 MiB at the bound); larger ones in tiles.
pub const FLAT_STATE_MAX_CELLS: usize = 1 << 20;

/// A cell's search state: best cost so far, the cell it came from, whether it was
/// expanded.
#[derive(Debug, Clone, Copy)]
pub struct Node {
    /// The cheapest cost found from the start.
    pub g: f64,
    /// The cell `g` came from (`u32::MAX`: none).
    pub parent: u32,
    /// Taken off the open list.
    pub closed: bool,
}

impl Node {
    /// Not reached yet.
    pub const UNREACHED: Node = Node { g: f64::INFINITY, parent: u32::MAX, closed: false };
}

/// Where a search keeps its [`Node`]s.
pub trait NodeStore {
    /// The state of cell `cell` at (`col`, `row`), to read or write.
    fn at(&mut self, cell: usize, col: usize, row: usize) -> &mut Node;
    /// The parent of cell `cell` (`u32::MAX` when none).
    fn parent(&self, cell: usize) -> u32;
    /// A hint: the search reads the states of `cell` and its neighbours soon
    /// (`cols` the grid's width).
    #[inline]
    fn prefetch_around(&self, _cell: usize, _cols: usize) {}
}

/// One [`Node`] per cell of the grid.
#[derive(Debug)]
pub struct FlatNodes(Vec<Node>);

impl FlatNodes {
    /// Every cell of a grid of `cells` cells unreached.
    pub fn new(cells: usize) -> FlatNodes {
        FlatNodes(vec![Node::UNREACHED; cells])
    }
}

impl NodeStore for FlatNodes {
    #[inline]
    fn at(&mut self, cell: usize, _: usize, _: usize) -> &mut Node {
        &mut self.0[cell]
    }
    fn parent(&self, cell: usize) -> u32 {
        self.0[cell].parent
    }
    #[inline]
    fn prefetch_around(&self, cell: usize, cols: usize) {
        // The first and last neighbour of each of the three rows (a row's three
        // states span at most two cache lines).
        // Wrapping: off the grid (above the last row, below the first) the index
        // is past the end, and `get` skips it.
        for row_mid in [cell.wrapping_sub(cols), cell, cell.wrapping_add(cols)] {
            for k in [row_mid.wrapping_sub(1), row_mid.wrapping_add(1)] {
                if let Some(node) = self.0.get(k) {
                    prefetch(node);
                }
            }
        }
    }
}

/// Tiles around the cells reached, of a grid `cols` wide.
#[derive(Debug)]
pub struct TiledNodes {
    cells: TiledCells<Node>,
    cols: usize,
}

impl TiledNodes {
    /// Every cell of a `cols` x `rows` grid unreached; no tile allocated.
    pub fn new(cols: usize, rows: usize) -> TiledNodes {
        TiledNodes { cells: TiledCells::new(cols, rows, Node::UNREACHED), cols }
    }
}

impl NodeStore for TiledNodes {
    #[inline]
    fn at(&mut self, _: usize, col: usize, row: usize) -> &mut Node {
        self.cells.get_mut(col, row)
    }
    fn parent(&self, cell: usize) -> u32 {
        self.cells.get(cell % self.cols, cell / self.cols).parent
    }
}

/// The cells from the start to `goal`, following the parents.
pub fn walk_back(nodes: &impl NodeStore, goal: usize) -> Vec<usize> {
    let mut cells = vec![goal];
    let mut at = goal;
    loop {
        let parent = nodes.parent(at);
        if parent == u32::MAX {
            break;
        }
        at = parent as usize;
        cells.push(at);
    }
    cells.reverse();
    cells
}
