//! OpenAPI schemas of the service's own documents: a synthetic terrain's spec and
//! a job's server-sent events (the request bodies the core reads are documented in
//! [`crate::request::schemas`]). These types only document, and the test
//! `request_schemas_match_the_core` checks that every documented field exists.
#![allow(dead_code)]

use crate::request::schemas::{SpreadDoc, XyDoc};
use utoipa::ToSchema;

/// The base relief of a synthetic terrain.
#[derive(ToSchema, serde::Deserialize)]
#[schema(as = SyntheticBase)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SyntheticBaseDoc {
    /// Constant height.
    Flat {
        /// Metres, [-1e5, 1e5].
        #[schema(minimum = -100000.0, maximum = 100000.0)]
        height_m: f64,
    },
    /// Seeded fractal (value-noise fBm): heights in `[height_m, height_m + relief_m]`.
    Fractal {
        /// Lowest height, metres, [-1e5, 1e5].
        #[schema(minimum = -100000.0, maximum = 100000.0)]
        height_m: f64,
        /// Highest minus lowest point, metres, [0, 1e5].
        #[schema(minimum = 0.0, maximum = 100000.0)]
        relief_m: f64,
        /// Wavelength of the coarsest octave, metres, [1, 1e7].
        #[schema(minimum = 1.0, maximum = 10000000.0)]
        wavelength_m: f64,
        /// Octaves, 1 to 16 (each halves the wavelength).
        #[schema(minimum = 1, maximum = 16)]
        octaves: u32,
        /// Amplitude ratio between octaves, [0, 1].
        #[schema(minimum = 0.0, maximum = 1.0)]
        persistence: f64,
        /// Seed of the noise lattice, 0 to 2^53 - 1.
        #[schema(minimum = 0, maximum = 9007199254740991_u64)]
        seed: u64,
    },
}

/// A peak fused into a synthetic terrain.
#[derive(ToSchema)]
#[schema(as = SyntheticPeak)]
pub struct SyntheticPeakDoc {
    /// Centre.
    center: XyDoc,
    /// Peak height, metres, [-1e5, 1e5].
    #[schema(minimum = -100000.0, maximum = 100000.0)]
    height_m: f64,
    /// Spreads, metres.
    spread_m: SpreadDoc,
}

/// A synthetic terrain: `cols x rows` square cells (at most `--max-terrain-cells`).
#[derive(ToSchema)]
#[schema(as = SyntheticSpec)]
pub struct SyntheticSpecDoc {
    /// Columns, 1 to 2000.
    #[schema(minimum = 1, maximum = 2000)]
    cols: u64,
    /// Rows, 1 to 2000.
    #[schema(minimum = 1, maximum = 2000)]
    rows: u64,
    /// Cell size, metres, [0.1, 1e5].
    #[schema(minimum = 0.1, maximum = 100000.0)]
    cell_m: f64,
    /// Lower-left corner; default (0, 0).
    #[schema(required = false)]
    origin: XyDoc,
    /// The base relief.
    base: SyntheticBaseDoc,
    /// Extra peaks, at most 100.
    #[schema(required = false, max_items = 100)]
    peaks: Vec<SyntheticPeakDoc>,
}

/// Every documented field path of a schema (for the drift test).
pub fn documented_fields(schema: &serde_json::Value, defs: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    let resolved = match schema.get("$ref").and_then(|r| r.as_str()) {
        Some(r) => &defs[r.rsplit('/').next().unwrap_or("")],
        None => schema,
    };
    if let Some(one) = resolved.get("oneOf").and_then(|o| o.as_array()) {
        for s in one {
            documented_fields(s, defs, prefix, out);
        }
    }
    if let Some(items) = resolved.get("items") {
        documented_fields(items, defs, &format!("{prefix}[0]"), out);
    }
    if let Some(props) = resolved.get("properties").and_then(|p| p.as_object()) {
        for (k, v) in props {
            let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            out.push(path.clone());
            documented_fields(v, defs, &path, out);
        }
    }
}

/// One server-sent event of `GET /v1/jobs/{id}/events` (OpenAPI < 3.2: the schema
/// describes each event).
#[derive(ToSchema)]
#[schema(as = JobEvent)]
pub struct JobEventDoc {
    /// `progress` or `status`.
    #[schema(pattern = "^(progress|status)$")]
    event: String,
    /// JSON text: `{phase, fraction}` for `progress`; `{id, status, error}` for
    /// `status` (the last event, when the status is final). A stream closed by a
    /// server shutdown ends with `{id, status: "queued", error: null, note}`: the
    /// job resumes when a server runs again, so reconnect.
    data: String,
    /// Grows along the job's life, across reconnects and replicas: send the last
    /// one received as `Last-Event-ID` when reconnecting.
    #[schema(pattern = "^[0-9]{1,20}$")]
    id: String,
    /// On the first event of a stream: the reconnect delay in milliseconds.
    retry: Option<u64>,
}
