//! The service over HTTP: against the real server on a loopback port (support's
//! `TestServer`) where the server itself is under test (streams, connections,
//! limits, restarts, shutdown), and on the router without a socket (`TestApp`,
//! `tower::ServiceExt::oneshot`) where only the handlers are (validation, refusals,
//! keys); and the API's schemas. One test binary, each file a module.

#[path = "../support/mod.rs"]
mod support;

mod coordination;
mod errors;
mod http_airspace;
mod http_basemap;
mod http_budget;
mod http_compression;
mod http_crs;
mod http_drawing;
mod http_export_bytes;
mod http_export_positions;
mod http_exports;
mod http_faults;
mod http_feedback;
mod http_flyable_fleet;
mod http_hostile;
mod http_input;
mod http_origin;
mod http_proj_exports;
mod http_ridge;
mod http_uploads;
mod http_viewer;
mod http_wind;
mod jobs;
mod missions;
mod openapi;
mod positions;
mod schema_ranges;
mod server;
mod terrains;
