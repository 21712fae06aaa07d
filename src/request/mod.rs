//! The request layer: a request read and checked once, below HTTP and above the
//! core. The service's handlers and the command line read their JSON through it;
//! it knows neither of them (no web framework, no runtime, no store).
//!
//! - [`json`]: a document parsed as a request type, errors naming the field.
//! - [`shape`]: the document's JSON shape checked against its OpenAPI schema.
//! - [`schemas`]: the OpenAPI schemas of the core's request bodies.
//! - [`mission`]: a mission request, its envelope, its validation and its check on
//!   the terrain.
//! - [`unique_keys`]: strict JSON, no object naming a key twice.
//! - [`zone_import`]: no-fly zones given as a GeoJSON FeatureCollection.
//!
//! Its errors are [`RequestError`]s: neutral, the service answers them as problems
//! and the command line prints them.

pub mod error;
pub mod json;
pub mod mission;
pub mod schemas;
pub mod shape;
pub mod unique_keys;
pub mod zone_import;

pub use error::{ErrorKind, RequestError};
pub use mission::{MissionBody, MissionRequest, OnTerrainError, on_terrain};
