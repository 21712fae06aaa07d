//! Floor 3: the searches the planners are made of. The grid A* ([`astar`], its
//! open list and state in [`open_list`] and [`grid_state`]), the exact optimum of
//! `J` between two cells ([`optimal`]), the artificial bee colony ([`abc`]) and the
//! curvature-aware search over cells and headings ([`lattice`]).

pub mod abc;
pub mod astar;
pub mod grid_state;
pub mod lattice;
pub mod open_list;
pub mod optimal;

pub use astar::{astar_grid, lattice_distance};
