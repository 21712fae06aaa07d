//! The request layer: a request read and checked once, below HTTP and above the
//! core. The service's handlers and the command line read their JSON through it;
//! it knows neither of them (no web framework, no runtime, no store).
//!
//! - [`json`]: a document parsed as a request type, errors naming the field.
//! - [`shape`]: the document's JSON shape checked against its OpenAPI schema.
//! - [`schemas`]: the OpenAPI schemas of the core's request bodies.
//! - [`mission`]: a mission request, its envelope, its validation and its check on
//!   the terrain.
//!
//! Its errors are [`RequestError`]s: neutral, the service answers them as problems
//! and the command line prints them.

pub mod error;
pub mod json;
pub mod mission;
pub mod schemas;
pub mod shape;

pub use error::{ErrorKind, RequestError};
pub use mission::{MissionBody, MissionRequest, OnTerrainError, on_terrain};

#[cfg(test)]
mod tests {
    /// Words no file of this layer may contain in code (outside comments and
    /// strings): it sits below the service and the command line.
    const ABOVE: &[&str] = &["axum", "tokio", "tower", "hyper", "rusqlite", "postgres", "crate::service", "crate::cli"];

    #[test]
    fn the_request_layer_names_nothing_above_it() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/request");
        let mut found = Vec::new();
        let mut dirs = vec![root];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                for (n, line) in text.lines().enumerate() {
                    let code = line.split("//").next().unwrap_or("");
                    let code: String = code.split('"').step_by(2).collect();
                    for word in ABOVE.iter().filter(|w| code.contains(**w)) {
                        found.push(format!("{}:{}: {word}", path.display(), n + 1));
                    }
                }
            }
        }
        assert!(found.is_empty(), "the request layer must not name a layer above it:\n{}", found.join("\n"));
    }
}
