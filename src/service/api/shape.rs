//! The JSON shape of a request body checked against its OpenAPI schema.
//!
//! serde reads a JSON array as a struct (`"target": [1, 2]` as `{x: 1, y: 2}`); the
//! schema says `object`. After a body has deserialised, [`mismatch`] walks it next
//! to the schema (following `$ref`, `oneOf`, `properties` and `items`) and names the
//! first value whose JSON type the schema does not allow. Ranges, patterns and
//! unknown fields are checked by the types themselves, not here.

use std::sync::OnceLock;

use serde_json::Value;
use utoipa::OpenApi;

use crate::planning::Mission;
use crate::planning::coordination::CoordinationRequest;

/// A request body type and the name of its schema in `components.schemas`.
pub trait Schema {
    /// The schema's name.
    const NAME: &'static str;
}

impl Schema for Mission {
    const NAME: &'static str = "Mission";
}

impl Schema for CoordinationRequest {
    const NAME: &'static str = "CoordinationRequest";
}

impl Schema for super::terrains::SyntheticRequest {
    const NAME: &'static str = "SyntheticRequest";
}

fn schemas() -> &'static Value {
    static DOC: OnceLock<Value> = OnceLock::new();
    &DOC.get_or_init(|| serde_json::to_value(super::ApiDoc::openapi()).unwrap_or_default())["components"]["schemas"]
}

fn resolve(schema: &Value) -> &Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => &schemas()[r.rsplit('/').next().unwrap_or("")],
        None => schema,
    }
}

/// Where `value` has a JSON type schema `name` does not allow: `(field path, reason)`;
/// the path is empty for the document itself.
pub fn mismatch(value: &Value, name: &str) -> Option<(String, String)> {
    walk(value, &schemas()[name], "")
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(n) if n.is_f64() => "number",
        Value::Number(_) => "integer",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

fn allows(ty: &str, v: &Value) -> bool {
    match (ty, v) {
        ("number", Value::Number(_)) => true,
        ("integer", Value::Number(n)) => !n.is_f64(),
        _ => ty == kind(v),
    }
}

fn walk(v: &Value, schema: &Value, path: &str) -> Option<(String, String)> {
    let s = resolve(schema);
    for key in ["oneOf", "anyOf"] {
        if let Some(alternatives) = s.get(key).and_then(Value::as_array) {
            let misses: Vec<_> = alternatives.iter().map(|a| walk(v, a, path)).collect::<Option<_>>()?;
            // None fits: report the miss that got deepest into the value.
            return misses.into_iter().max_by_key(|(p, _)| p.len());
        }
    }
    if let Some(all) = s.get("allOf").and_then(Value::as_array)
        && let Some(miss) = all.iter().find_map(|a| walk(v, a, path))
    {
        return Some(miss);
    }
    let types: Vec<&str> = match s.get("type") {
        Some(Value::String(t)) => vec![t.as_str()],
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect(),
        _ => Vec::new(),
    };
    if !types.is_empty() && !types.iter().any(|t| allows(t, v)) {
        return Some((path.to_string(), format!("must be {}, not {}", types.join(" or "), kind(v))));
    }
    match v {
        Value::Object(map) => {
            let props = s.get("properties").and_then(Value::as_object)?;
            map.iter().find_map(|(k, sub)| {
                let field = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                walk(sub, props.get(k)?, &field)
            })
        }
        Value::Array(items) => {
            let item = s.get("items")?;
            items.iter().enumerate().find_map(|(i, x)| walk(x, item, &format!("{path}[{i}]")))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    #[test]
    fn arrays_where_the_schema_has_objects_are_named() {
        let ok = json!({"target": {"x": 1, "y": 2}, "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}]});
        assert_eq!(mismatch(&ok, "Mission"), None);
        let bad = json!({"target": [1, 2], "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}]});
        assert_eq!(mismatch(&bad, "Mission").unwrap().0, "target");
        let bad = json!({"target": {"x": 1, "y": 2}, "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}, ["b", [0, 0]]]});
        assert_eq!(mismatch(&bad, "Mission").unwrap().0, "uavs[1]");
        let bad = json!({"target": {"x": 1, "y": 2}, "uavs": [], "threats": [{"center": {"x": 0, "y": 0}, "peak": [1, [2, 3]]}]});
        assert_eq!(mismatch(&bad, "Mission").unwrap().0, "threats[0].peak");
        assert_eq!(mismatch(&json!([]), "Mission").unwrap().0, "");
    }
}
