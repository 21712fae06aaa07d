//! Floor 3: the searches the planners are made of. The grid A* ([`astar`]), the
//! exact optimum of `J` between two cells ([`optimal`]), the artificial bee
//! colony ([`abc`]) and the curvature-aware search over cells and headings
//! ([`lattice`]).

pub mod abc;
pub mod astar;
pub mod lattice;
pub mod optimal;

pub use astar::{astar_grid, lattice_distance};
