//! No-fly zones given as a GeoJSON FeatureCollection (RFC 7946) instead of an array:
//! each `Polygon` feature becomes one polygon zone, each polygon of a `MultiPolygon`
//! one zone, its vertices `{lat, lon}` (WGS 84, the closing position dropped), its
//! holes kept, its band from the feature's properties (docs/model.md, "No-fly zones
//! from GeoJSON"):
//!
//! - `floor_m` / `ceiling_m`: metres AMSL; or
//! - ED-269 style `lowerLimit` / `upperLimit` with `uomDimensions` `"M"` or `"FT"`
//!   and `lowerVerticalReference` / `upperVerticalReference` `"AMSL"` (given for each
//!   limit given).
//!
//! The zone's id is the feature's `id` (a string or a number), else `properties.id`,
//! else the default `Z<n>`; the polygons of a `MultiPolygon` add `-1`, `-2`, ...
//! Other properties are ignored. Refused, naming the field: another geometry type,
//! a ring not closed or under four positions, a position not two or three numbers
//! (a third, an altitude, is ignored), both kinds of limits on one feature, an
//! unknown unit, and any vertical reference but AMSL (an AGL limit depends on the
//! ground under each point, a WGS 84 one on the geoid: neither is a band of fixed
//! altitudes). The zones are then validated as any others.

use serde_json::{Map, Value, json};

use super::error::RequestError;

/// Feet in a metre's terms.
const FOOT_M: f64 = 0.3048;

/// The zones of the FeatureCollection `doc` (found at `no_fly_zones`) as the JSON
/// array of zones a mission takes.
///
/// # Errors
/// An invalid field named (see the module doc).
pub fn zones_from_geojson(doc: &Value) -> Result<Value, RequestError> {
    let at = |field: String, why: &str| RequestError::invalid(why.to_string()).field(field);
    if doc.get("type").and_then(Value::as_str) != Some("FeatureCollection") {
        return Err(at(
            "no_fly_zones.type".into(),
            "must be \"FeatureCollection\" (or no_fly_zones an array of zones)",
        ));
    }
    let Some(features) = doc.get("features").and_then(Value::as_array) else {
        return Err(at("no_fly_zones.features".into(), "must be an array of GeoJSON features"));
    };
    let mut zones = Vec::new();
    for (i, feature) in features.iter().enumerate() {
        let f = format!("no_fly_zones.features[{i}]");
        if feature.get("type").and_then(Value::as_str) != Some("Feature") {
            return Err(at(format!("{f}.type"), "must be \"Feature\""));
        }
        let empty = Map::new();
        let properties = feature.get("properties").and_then(Value::as_object).unwrap_or(&empty);
        let band = band_of(&f, properties)?;
        let id = id_of(feature, properties);
        let geometry = feature.get("geometry").unwrap_or(&Value::Null);
        let g = format!("{f}.geometry");
        let coordinates = geometry.get("coordinates").unwrap_or(&Value::Null);
        let polygons: Vec<(String, &Value)> = match geometry.get("type").and_then(Value::as_str) {
            Some("Polygon") => vec![(format!("{g}.coordinates"), coordinates)],
            Some("MultiPolygon") => {
                let Some(parts) = coordinates.as_array() else {
                    return Err(at(format!("{g}.coordinates"), "must be an array of polygons"));
                };
                parts.iter().enumerate().map(|(k, p)| (format!("{g}.coordinates[{k}]"), p)).collect()
            }
            Some(other) => {
                return Err(at(
                    format!("{g}.type"),
                    &format!("{other} is not supported: only Polygon and MultiPolygon"),
                ));
            }
            None => return Err(at(format!("{g}.type"), "is required: Polygon or MultiPolygon")),
        };
        let several = polygons.len() > 1;
        for (k, (field, polygon)) in polygons.into_iter().enumerate() {
            let mut zone = rings_of(&field, polygon)?;
            if let Some(id) = &id {
                zone.insert("id".into(), json!(if several { format!("{id}-{}", k + 1) } else { id.clone() }));
            }
            for (key, v) in [("floor_m", band.0), ("ceiling_m", band.1)] {
                if let Some(v) = v {
                    zone.insert(key.into(), json!(v));
                }
            }
            zones.push(Value::Object(zone));
        }
    }
    Ok(Value::Array(zones))
}

/// The feature's id: its `id` (string or number), else `properties.id`.
fn id_of(feature: &Value, properties: &Map<String, Value>) -> Option<String> {
    let text = |v: &Value| match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    };
    feature.get("id").and_then(text).or_else(|| properties.get("id").and_then(text))
}

/// `polygon` and `holes` of one GeoJSON polygon (an array of linear rings).
fn rings_of(field: &str, polygon: &Value) -> Result<Map<String, Value>, RequestError> {
    let Some(rings) = polygon.as_array().filter(|r| !r.is_empty()) else {
        return Err(RequestError::invalid("must be an array of linear rings, the outer one first").field(field));
    };
    let mut out = Vec::with_capacity(rings.len());
    for (r, ring) in rings.iter().enumerate() {
        out.push(ring_of(&format!("{field}[{r}]"), ring)?);
    }
    let mut zone = Map::new();
    zone.insert("polygon".into(), out.remove(0));
    if !out.is_empty() {
        zone.insert("holes".into(), Value::Array(out));
    }
    Ok(zone)
}

/// A linear ring's vertices as `{lat, lon}`, its closing position dropped.
fn ring_of(field: &str, ring: &Value) -> Result<Value, RequestError> {
    let positions = ring.as_array().map(Vec::as_slice).unwrap_or_default();
    if positions.len() < 4 {
        return Err(RequestError::invalid("a linear ring needs at least 4 positions (the last repeating the first)")
            .field(field));
    }
    let mut vertices = Vec::with_capacity(positions.len());
    for (k, p) in positions.iter().enumerate() {
        let numbers: Option<Vec<f64>> = p.as_array().and_then(|c| c.iter().map(Value::as_f64).collect());
        match numbers.as_deref() {
            Some([lon, lat] | [lon, lat, _]) => vertices.push((*lon, *lat)),
            _ => {
                let why = "must be a position [longitude, latitude] (an altitude after them is ignored)";
                return Err(RequestError::invalid(why).field(format!("{field}[{k}]")));
            }
        }
    }
    if vertices.first() != vertices.last() {
        let why = "a linear ring must be closed: its last position equal to its first (RFC 7946)";
        return Err(RequestError::invalid(why).field(field));
    }
    vertices.pop();
    Ok(Value::Array(vertices.into_iter().map(|(lon, lat)| json!({"lat": lat, "lon": lon})).collect()))
}

/// The band `(floor_m, ceiling_m)` of a feature's properties, in metres AMSL.
fn band_of(f: &str, p: &Map<String, Value>) -> Result<(Option<f64>, Option<f64>), RequestError> {
    let number = |key: &str| -> Result<Option<f64>, RequestError> {
        match p.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => v
                .as_f64()
                .map(Some)
                .ok_or_else(|| RequestError::invalid("must be a number").field(format!("{f}.properties.{key}"))),
        }
    };
    let metres = (number("floor_m")?, number("ceiling_m")?);
    let limits = (number("lowerLimit")?, number("upperLimit")?);
    if limits == (None, None) {
        return Ok(metres);
    }
    if metres != (None, None) {
        let why = "give floor_m/ceiling_m or ED-269 lowerLimit/upperLimit, not both";
        return Err(RequestError::invalid(why).field(format!("{f}.properties")));
    }
    let scale = match p.get("uomDimensions").and_then(Value::as_str) {
        Some("M") => 1.0,
        Some("FT") => FOOT_M,
        _ => {
            let why = "must be \"M\" or \"FT\" with lowerLimit/upperLimit";
            return Err(RequestError::invalid(why).field(format!("{f}.properties.uomDimensions")));
        }
    };
    for (limit, reference) in [(limits.0, "lowerVerticalReference"), (limits.1, "upperVerticalReference")] {
        let given = p.get(reference).and_then(Value::as_str);
        if limit.is_some() && given != Some("AMSL") {
            let why = format!(
                "must be \"AMSL\", not {}: a band of fixed altitudes is supported, not one above the ground \
                 (AGL) or the ellipsoid (WGS84)",
                given.map_or("missing".to_string(), |g| format!("{g:?}"))
            );
            return Err(RequestError::invalid(why).field(format!("{f}.properties.{reference}")));
        }
    }
    Ok((limits.0.map(|v| v * scale), limits.1.map(|v| v * scale)))
}

#[cfg(test)]
#[path = "zone_import_tests.rs"]
mod tests;
