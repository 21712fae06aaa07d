//! The built binary and whole processes: the command line, the reproduction report,
//! what clients see during a shutdown, and replicas on one PostgreSQL database
//! (`#[ignore]`d without `UAV_TEST_DATABASE_URL`: `cargo test --test process --
//! --ignored` runs them, `.ci/run` does). One test binary, each file a module.

/// Replicas as child processes on a scratch database (shared by `replicas` and `faults`).
#[path = "../replicas/cluster.rs"]
mod cluster;
#[path = "../support/mod.rs"]
mod support;

mod basemap_start;
mod cli;
mod cli_feedback;
mod faults;
mod http_shutdown;
mod replicas;
mod reproduce;
