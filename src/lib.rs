//! # uav-planner
//!
//! Plans threat-avoiding 3D tracks for teams of UAVs over real terrain and
//! coordinates when they arrive.
//!
//! The dependencies point one way:
//! `terrain -> planning -> {export, request} -> {service, report, cli} -> main`.
//! - [`terrain`] is the ground floor: the checked height grid, its file formats, its
//!   CRS and geodesy, synthetic terrains.
//! - [`planning`] is the pure core, the method: threats
//!   and the fused terrain, the minimum threat surface, the track cost model, the
//!   `astar`, `hybrid` (ABC + A*) and `optimal` planners, the flight-constraint
//!   report and multi-UAV arrival coordination. It is synchronous and deterministic
//!   and does no I/O: callers hand it bytes, a seed, a cancel flag and a progress
//!   callback, and get plain owned data back.
//! - [`export`] makes files from a plan: GeoJSON, KML, QGroundControl plans, layers
//!   and the rendered map; pure as well.
//! - [`request`] reads a request once, below HTTP: the JSON parser whose errors
//!   name the field, the shape check against the OpenAPI schemas, the mission
//!   request and its validation (the service and the command line share it).
//! - `service` (the HTTP shell) stores terrains and jobs, runs the core on a worker
//!   pool, and serves the REST API.
//!
//! The code cites the specification it implements as `docs/spec.md §n`: section `n`
//! of `docs/spec.md` in the repository, which restates the method of Bai et al.
//! (hybrid ABC + A* multi-UAV 3D track planning, CCC 2019) and what this project
//! adds to it.

pub mod cli;
pub mod export;
pub mod planning;
pub mod report;
pub mod request;
pub mod service;
pub mod terrain;
