//! Floor 3: the searches the planners are made of. The grid A* ([`astar`]), the
//! exact optimum of `J` between two cells ([`optimal`]) and the artificial bee
//! colony ([`abc`]).

pub mod abc;
pub mod astar;
pub mod optimal;

pub use astar::{astar_grid, lattice_distance};
