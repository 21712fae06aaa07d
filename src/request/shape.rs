//! The JSON shape of a request body checked against its OpenAPI schema.
//!
//! serde reads a JSON array as a struct (`"target": [1, 2]` as `{x: 1, y: 2}`); the
//! schema says `object`. After a body has deserialised, [`mismatch`] walks it next
//! to the schema (following `$ref`, `oneOf`, `properties` and `items`) and names the
//! first value whose JSON type the schema does not allow. Ranges, patterns and
//! unknown fields are checked by the types themselves, not here.
//!
//! Each body type brings its schemas ([`Schema::components`], built from the
//! documenting type by [`components_of`]): the check needs no router and no whole
//! OpenAPI document, and the service's document is built from the same types.

use serde_json::Value;
use utoipa::ToSchema;

/// A request body type, the name of its schema and the schemas that describe it.
pub trait Schema {
    /// The schema's name in `components.schemas`.
    const NAME: &'static str;

    /// The schema named [`Schema::NAME`] and every schema it refers to, by name, as
    /// the OpenAPI document's `components.schemas` holds them (built once, by
    /// [`components_of`] of the type that documents the body).
    fn components() -> &'static Value;
}

/// The schema of `D` and every schema it refers to, by name.
pub fn components_of<D: ToSchema>() -> Value {
    let mut all = Vec::new();
    D::schemas(&mut all);
    all.push((D::name().into_owned(), D::schema()));
    Value::Object(all.into_iter().map(|(name, s)| (name, serde_json::to_value(s).unwrap_or_default())).collect())
}

/// Where `value` has a JSON type the schema of `T` does not allow: `(field path,
/// reason)`; the path is empty for the document itself.
pub fn mismatch<T: Schema>(value: &Value) -> Option<(String, String)> {
    let defs = T::components();
    walk(value, &defs[T::NAME], "", defs)
}

fn resolve<'a>(schema: &'a Value, defs: &'a Value) -> &'a Value {
    match schema.get("$ref").and_then(Value::as_str) {
        Some(r) => &defs[r.rsplit('/').next().unwrap_or("")],
        None => schema,
    }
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

fn walk(v: &Value, schema: &Value, path: &str, defs: &Value) -> Option<(String, String)> {
    let s = resolve(schema, defs);
    for key in ["oneOf", "anyOf"] {
        if let Some(alternatives) = s.get(key).and_then(Value::as_array) {
            let misses: Vec<_> = alternatives.iter().map(|a| walk(v, a, path, defs)).collect::<Option<_>>()?;
            // None fits: report the miss that got deepest into the value.
            return misses.into_iter().max_by_key(|(p, _)| p.len());
        }
    }
    if let Some(all) = s.get("allOf").and_then(Value::as_array)
        && let Some(miss) = all.iter().find_map(|a| walk(v, a, path, defs))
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
                walk(sub, props.get(k)?, &field, defs)
            })
        }
        Value::Array(items) => {
            let item = s.get("items")?;
            items.iter().enumerate().find_map(|(i, x)| walk(x, item, &format!("{path}[{i}]"), defs))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;
    use crate::planning::Mission;

    #[test]
    fn arrays_where_the_schema_has_objects_are_named() {
        let ok = json!({"target": {"x": 1, "y": 2}, "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}]});
        assert_eq!(mismatch::<Mission>(&ok), None);
        let bad = json!({"target": [1, 2], "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}]});
        assert_eq!(mismatch::<Mission>(&bad).unwrap().0, "target");
        let bad = json!({"target": {"x": 1, "y": 2}, "uavs": [{"id": "a", "start": {"x": 0, "y": 0}}, ["b", [0, 0]]]});
        assert_eq!(mismatch::<Mission>(&bad).unwrap().0, "uavs[1]");
        let bad = json!({"target": {"x": 1, "y": 2}, "uavs": [], "threats": [{"center": {"x": 0, "y": 0}, "peak": [1, [2, 3]]}]});
        assert_eq!(mismatch::<Mission>(&bad).unwrap().0, "threats[0].peak");
        assert_eq!(mismatch::<Mission>(&json!([])).unwrap().0, "");
    }
}
