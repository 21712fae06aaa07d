//! # uav-planner
//!
//! Plans threat-avoiding 3D tracks for teams of UAVs over real terrain and
//! coordinates when they arrive.
//!
//! The crate has two halves and the dependencies point one way:
//! `main -> service -> planning`.
//! - [`planning`] is the pure core: terrain grids and their file formats, threats
//!   and the fused terrain, the minimum threat surface, the track cost model, the
//!   `astar`, `hybrid` (ABC + A*) and `optimal` planners, the flight-constraint
//!   report and multi-UAV arrival coordination. It is synchronous and deterministic
//!   and does no I/O: callers hand it bytes, a seed, a cancel flag and a progress
//!   callback, and get plain owned data back.
//! - `service` (the HTTP shell) stores terrains and jobs, runs the core on a worker
//!   pool, and serves the REST API.

pub mod cli;
pub mod planning;
pub mod report;
pub mod service;
