//! The OpenAPI document: the committed file is what the code generates, and the
//! request schemas document exactly the core's serde fields.

use crate::support;

use serde_json::{Value, json};
use support::root;

#[test]
fn openapi_file_matches_the_code() {
    let generated = uav_planner::service::api::openapi_yaml();
    let path = root().join("openapi/openapi.yaml");
    if std::env::var_os("UPDATE_OPENAPI").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "openapi/openapi.yaml is stale: run `UPDATE_OPENAPI=1 cargo test --test http openapi` \
         or `cargo run -- openapi > openapi/openapi.yaml`"
    );
}

/// Every field of the core's request types is documented in the OpenAPI schemas, and
/// nothing else is.
#[test]
fn request_schemas_match_the_core() {
    use uav_planner::planning::coordination::CoordinationRequest;
    use uav_planner::service::api::schemas::documented_fields;
    use utoipa::OpenApi;
    fn paths(v: &Value, prefix: &str, out: &mut Vec<String>) {
        match v {
            Value::Object(map) => {
                for (k, x) in map {
                    let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    out.push(p.clone());
                    paths(x, &p, out);
                }
            }
            Value::Array(items) => {
                if let Some(first) = items.first() {
                    paths(first, &format!("{prefix}[0]"), out);
                }
            }
            _ => {}
        }
    }
    let spec = serde_json::to_value(uav_planner::service::api::ApiDoc::openapi()).unwrap();
    let defs = &spec["components"]["schemas"];
    let full = json!({
        "terrain_id": "demo", "time_budget_s": 10.0, "target": {"x": 1, "y": 1}, "approach_heading_deg": 90,
        "uavs": [{"id": "a", "start": {"x": 0, "y": 0}, "start_heading_deg": 45}],
        "threats": [{"id": "T", "center": {"x": 1, "y": 1}, "radius_m": 1, "peak": {"height_m": 1, "spread_m": {"x": 1, "y": 1}}}],
        // One zone with every field (a circle and a polygon at once parses; validation refuses it).
        "no_fly_zones": [{"id": "Z", "center": {"x": 1, "y": 1}, "radius_m": 1, "floor_m": 1, "ceiling_m": 2,
            "polygon": [{"x": 0, "y": 0}], "holes": [[{"x": 0, "y": 0}]]}],
        "planner": {"abc_limit": 3, "coarsening": 2, "crop_to_mission": true}, "constraints": {"max_altitude_m": 1, "min_turn_radius_m": 1},
        "coordination": {"interval_s": {"min": 0, "max": 1}},
        "wind": {"layers": [{"altitude_m": 1, "speed_mps": 1, "from_deg": 1}]}
    });
    // The request: the envelope's fields around the core mission's, every point given
    // once in each shape (fields as a set: the shapes share their parent's path).
    let request = uav_planner::request::MissionRequest::from_document(full.clone()).unwrap();
    let mut want = std::collections::BTreeSet::new();
    for shape in [json!({"x": 1, "y": 1}), json!({"lat": 1, "lon": 2})] {
        let mut doc = serde_json::to_value(&request.mission).unwrap();
        doc["terrain_id"] = full["terrain_id"].clone();
        doc["time_budget_s"] = full["time_budget_s"].clone();
        let points = ["/target", "/uavs/0/start", "/threats/0/center", "/no_fly_zones/0/center"];
        for p in points.into_iter().chain(["/no_fly_zones/0/polygon/0", "/no_fly_zones/0/holes/0/0"]) {
            *doc.pointer_mut(p).unwrap() = shape.clone();
        }
        let mut found = Vec::new();
        paths(&doc, "", &mut found);
        want.extend(found);
    }
    let mut got = Vec::new();
    documented_fields(&defs["Mission"], defs, "", &mut got);
    let mut got: std::collections::BTreeSet<String> = got.into_iter().collect();
    // The other form of `no_fly_zones`, a GeoJSON FeatureCollection, is read by the
    // request layer (`request::zone_import`) into zones before serde sees them.
    let geojson: Vec<String> = ["type", "features", "features[0].type", "features[0].id", "features[0].geometry"]
        .into_iter()
        .chain(["features[0].properties"])
        .map(|f| format!("no_fly_zones.{f}"))
        .collect();
    for f in &geojson {
        assert!(got.remove(f), "{f} is documented");
    }
    assert_eq!(got, want, "documented fields differ from the mission request's serde fields");
    let coordination = serde_json::to_value(
        serde_json::from_value::<CoordinationRequest>(json!({"uavs": [{"id": "a", "track_length_m": 1}]})).unwrap(),
    )
    .unwrap();
    let mut want = Vec::new();
    paths(&coordination, "", &mut want);
    let mut got = Vec::new();
    documented_fields(&defs["CoordinationRequest"], defs, "", &mut got);
    want.sort();
    got.sort();
    assert_eq!(got, want, "documented fields differ from the core's serde fields");
    // A synthetic terrain: both base kinds, one peak (fields as a set: the kinds share some).
    let mut want = std::collections::BTreeSet::new();
    for base in [
        uav_planner::terrain::synthetic::paper_preset().base,
        uav_planner::terrain::synthetic::Base::Flat { height_m: 1.0 },
    ] {
        let mut spec = uav_planner::terrain::synthetic::paper_preset();
        spec.base = base;
        spec.peaks = vec![uav_planner::terrain::synthetic::SyntheticPeak {
            center: uav_planner::planning::mission::Xy { x: 1.0, y: 1.0 },
            height_m: 1.0,
            spread_m: uav_planner::planning::mission::Xy { x: 1.0, y: 1.0 },
        }];
        let mut found = Vec::new();
        paths(&json!({"name": "n", "synthetic": spec}), "", &mut found);
        want.extend(found);
    }
    let mut got = Vec::new();
    documented_fields(&defs["SyntheticRequest"], defs, "", &mut got);
    assert_eq!(got.into_iter().collect::<std::collections::BTreeSet<_>>(), want, "synthetic fields differ");
}
