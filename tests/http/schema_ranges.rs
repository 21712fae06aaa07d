//! The OpenAPI schema's ranges are the ones the code enforces: every numeric field of
//! a full mission, coordination request and synthetic terrain has a `minimum` and a
//! `maximum`; the value at each bound is accepted, a value just beyond it is refused
//! naming that field.

use serde_json::{Value, json};
use uav_planner::planning::coordination::{CoordinationRequest, coordinate};
use uav_planner::request::MissionRequest;
use uav_planner::service::api::missions::check_limits;
use uav_planner::service::api::terrains::SyntheticRequest;
use uav_planner::service::config::Limits;
use uav_planner::terrain::synthetic::validate_spec;
use utoipa::OpenApi;

/// A numeric field: JSON pointer, dotted name, bounds, integer or not.
struct Leaf {
    pointer: String,
    field: String,
    min: f64,
    max: f64,
    integer: bool,
}

fn resolve<'a>(schema: &'a Value, defs: &'a Value) -> &'a Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => &defs[r.rsplit('/').next().unwrap()],
        None => schema,
    }
}

/// The alternative of a `oneOf` that describes `v` (not `null`; for a tagged enum,
/// the one whose properties hold every key of `v`).
fn pick<'a>(v: &Value, schema: &'a Value, defs: &'a Value) -> &'a Value {
    let s = resolve(schema, defs);
    let Some(alternatives) = s.get("oneOf").and_then(Value::as_array) else { return s };
    alternatives
        .iter()
        .map(|a| pick(v, a, defs))
        .find(|a| {
            a["type"] != "null" && v.as_object().is_none_or(|o| o.keys().all(|k| a["properties"].get(k).is_some()))
        })
        .expect("an alternative fits the sample")
}

fn leaves(v: &Value, schema: &Value, defs: &Value, pointer: &str, field: &str, out: &mut Vec<Leaf>) {
    let s = pick(v, schema, defs);
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let f = if field.is_empty() { k.clone() } else { format!("{field}.{k}") };
                let sub = s["properties"].get(k).unwrap_or_else(|| panic!("{f} is not in the schema"));
                leaves(x, sub, defs, &format!("{pointer}/{k}"), &f, out);
            }
        }
        Value::Array(items) => {
            for (i, x) in items.iter().enumerate() {
                leaves(x, &s["items"], defs, &format!("{pointer}/{i}"), &format!("{field}[{i}]"), out);
            }
        }
        Value::Number(_) => {
            let bound = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{field} has no {k} in the schema"));
            let integer = s["type"] == "integer" || s["type"].as_array().is_some_and(|t| t.contains(&json!("integer")));
            out.push(Leaf {
                pointer: pointer.to_string(),
                field: field.to_string(),
                min: bound("minimum"),
                max: bound("maximum"),
                integer,
            });
        }
        _ => {}
    }
}

/// Checks every leaf of `sample` against `check` (None: accepted; Some(field): refused).
fn check_ranges(sample: Value, schema: &str, check: impl Fn(&Value) -> Option<String>) {
    let spec = serde_json::to_value(uav_planner::service::api::ApiDoc::openapi()).unwrap();
    let defs = &spec["components"]["schemas"];
    assert_eq!(check(&sample), None, "the sample itself is valid");
    let mut found = Vec::new();
    leaves(&sample, &defs[schema], defs, "", "", &mut found);
    assert!(found.len() >= 5, "{schema}: numeric fields found");
    for leaf in found {
        let set = |v: f64, sibling_too: bool| {
            let mut doc = sample.clone();
            let value = if leaf.integer { json!(v as i64) } else { json!(v) };
            *doc.pointer_mut(&leaf.pointer).unwrap() = value.clone();
            // An interval end at a bound: the other end too, so min <= max holds.
            for (end, other) in [("/min", "/max"), ("/max", "/min")] {
                if let Some(base) = leaf.pointer.strip_suffix(end).filter(|_| sibling_too) {
                    *doc.pointer_mut(&format!("{base}{other}")).unwrap() = value.clone();
                }
            }
            doc
        };
        let step = if leaf.integer { 1.0 } else { (leaf.min.abs().max(leaf.max.abs()) * 1e-9).max(1e-9) };
        for at in [leaf.min, leaf.max] {
            assert_eq!(check(&set(at, true)), None, "{} = {at} is accepted", leaf.field);
        }
        for beyond in [leaf.min - step, leaf.max + step] {
            if leaf.integer && beyond < 0.0 {
                continue; // an unsigned type refuses it while parsing
            }
            assert_eq!(check(&set(beyond, false)), Some(leaf.field.clone()), "{} = {beyond} is refused", leaf.field);
        }
    }
}

#[test]
fn mission_ranges_match_the_schema() {
    let sample = json!({
        "time_budget_s": 10.0, "target": {"x": 1, "y": 1}, "approach_heading_deg": 90,
        "uavs": [{"id": "a", "start": {"x": 0, "y": 0}, "speed_mps": {"min": 100, "max": 150}, "start_heading_deg": 45}],
        "threats": [{"id": "T", "center": {"x": 1, "y": 1}, "radius_m": 10, "weight": 1,
            "peak": {"height_m": 1, "spread_m": {"x": 10, "y": 10}}}],
        "no_fly_zones": [{"id": "Z", "center": {"x": 1, "y": 1}, "radius_m": 10}],
        "planner": {"population": 50, "iterations": 60, "waypoints": 5, "runs": 10, "seed": 1, "abc_limit": 3},
        "cost": {"threat_weight": 0.5},
        "constraints": {"clearance_m": 50, "max_climb_deg": 60, "max_turn_deg": 60, "max_altitude_m": 1,
            "min_turn_radius_m": 1, "smoothing_cells": 1},
        "coordination": {"interval_s": {"min": 0, "max": 600}}
    });
    check_ranges(sample.clone(), "Mission", check_mission);
    // Every point given as lat/lon instead.
    let mut geodetic = sample;
    for p in ["/target", "/uavs/0/start", "/threats/0/center", "/no_fly_zones/0/center"] {
        *geodetic.pointer_mut(p).unwrap() = json!({"lat": 47.4, "lon": 8.5});
    }
    check_ranges(geodetic, "Mission", check_mission);
}

/// A mission request as the service checks it before it needs the terrain.
fn check_mission(doc: &Value) -> Option<String> {
    let request = match MissionRequest::from_document(doc.clone()) {
        Ok(r) => r,
        Err(e) => return Some(e.field.unwrap_or_else(|| "(parse)".into())),
    };
    if let Err(e) = request.validate() {
        return e.field;
    }
    check_limits(&request.mission, &Limits::default()).err().map(|e| e.field.unwrap())
}

#[test]
fn coordination_ranges_match_the_schema() {
    let sample = json!({"uavs": [{"id": "a", "track_length_m": 1000, "speed_mps": {"min": 100, "max": 150}}],
        "interval_s": {"min": 0, "max": 600}});
    check_ranges(sample, "CoordinationRequest", |doc| {
        let Ok(r) = serde_json::from_value::<CoordinationRequest>(doc.clone()) else { return Some("(parse)".into()) };
        coordinate(&r).err().map(|e| e.field)
    });
}

#[test]
fn synthetic_ranges_match_the_schema() {
    let sample = json!({"synthetic": {"cols": 10, "rows": 10, "cell_m": 30, "origin": {"x": 0, "y": 0},
        "base": {"kind": "fractal", "height_m": 0, "relief_m": 100, "wavelength_m": 1000, "octaves": 4,
            "persistence": 0.5, "seed": 1},
        "peaks": [{"center": {"x": 1, "y": 1}, "height_m": 5, "spread_m": {"x": 10, "y": 10}}]}});
    check_ranges(sample.clone(), "SyntheticRequest", |doc| {
        let Ok(r) = serde_json::from_value::<SyntheticRequest>(doc.clone()) else { return Some("(parse)".into()) };
        validate_spec(&r.synthetic, "synthetic").err().map(|e| e.field)
    });
    let mut flat = sample;
    flat["synthetic"]["base"] = json!({"kind": "flat", "height_m": 5});
    check_ranges(flat, "SyntheticRequest", |doc| {
        let Ok(r) = serde_json::from_value::<SyntheticRequest>(doc.clone()) else { return Some("(parse)".into()) };
        validate_spec(&r.synthetic, "synthetic").err().map(|e| e.field)
    });
}
