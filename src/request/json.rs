//! A JSON document read as a request type, with the failing field's path in its
//! errors, no data after the document, and the JSON shape of the type's schema.

use serde::de::DeserializeOwned;

use super::error::RequestError;
use super::shape::{self, Schema};
use super::unique_keys::first_duplicate_key;

/// Parses JSON with the failing field's path in the error, refusing data after the
/// document, objects that name a key twice (serde alone keeps the last) and values
/// whose JSON type the schema does not allow (an array for an object: serde alone
/// would read it as a struct).
///
/// # Errors
/// [`ErrorKind::Malformed`](super::ErrorKind::Malformed) for malformed JSON or
/// trailing data; [`ErrorKind::Invalid`](super::ErrorKind::Invalid) naming the field
/// for a well-formed document that does not fit (a key named twice in one object,
/// unknown field, wrong type or shape, missing field, NaN or Infinity).
pub fn parse_json<T: DeserializeOwned + Schema>(bytes: &[u8]) -> Result<T, RequestError> {
    if let Some(field) = first_duplicate_key(bytes) {
        return Err(RequestError::invalid("the key appears twice in its object; give each key once").field(field));
    }
    let de = &mut serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize::<_, T>(&mut *de).map_err(|e| serde_error(bytes, e))?;
    de.end().map_err(|e| RequestError::malformed(format!("data after the JSON document: {e}")))?;
    let doc: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| RequestError::malformed(e.to_string()))?;
    if let Some((field, reason)) = shape::mismatch::<T>(&doc) {
        let e = RequestError::invalid(reason);
        return Err(if field.is_empty() { e } else { e.field(field) });
    }
    Ok(value)
}

/// The error of a document serde could not read as the type: malformed, or invalid
/// naming the field (serde's path, completed with an unknown field's name).
pub fn serde_error(bytes: &[u8], err: serde_path_to_error::Error<serde_json::Error>) -> RequestError {
    let path = err.path().to_string();
    let inner = err.into_inner();
    let field = if path == "." { None } else { Some(path) };
    let with_field = |e: RequestError, field: Option<String>| match field {
        Some(f) => e.field(f),
        None => e,
    };
    match inner.classify() {
        serde_json::error::Category::Data => {
            let mut field = field;
            let msg = inner.to_string();
            if let Some(name) = msg.strip_prefix("unknown field `").and_then(|s| s.split('`').next()) {
                field = Some(match field {
                    Some(p) if !p.ends_with(name) => format!("{p}.{name}"),
                    Some(p) => p,
                    None => name.to_string(),
                });
            }
            with_field(RequestError::invalid(strip_position(&msg)), field)
        }
        // serde_json reports some type errors (e.g. `null` for an enum) as
        // syntax errors: a document that parses as a `Value` is well-formed.
        serde_json::error::Category::Syntax if serde_json::from_slice::<serde::de::IgnoredAny>(bytes).is_ok() => {
            let msg = format!("wrong type or value: {}", strip_position(&inner.to_string()));
            with_field(RequestError::invalid(msg), field)
        }
        serde_json::error::Category::Syntax if non_finite_at(bytes, &inner) => {
            with_field(RequestError::invalid("must be a finite number (NaN and Infinity are not)"), field)
        }
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof | serde_json::error::Category::Io => {
            RequestError::malformed(inner.to_string())
        }
    }
}

fn strip_position(msg: &str) -> String {
    msg.split(" at line ").next().unwrap_or(msg).to_string()
}

/// Whether the syntax error sits on a `NaN` / `Infinity` token.
fn non_finite_at(bytes: &[u8], e: &serde_json::Error) -> bool {
    let Some(line) = bytes.split(|b| *b == b'\n').nth(e.line().saturating_sub(1)) else { return false };
    let col = e.column().saturating_sub(1);
    let from = col.saturating_sub(9);
    let window = String::from_utf8_lossy(&line[from.min(line.len())..(col + 9).min(line.len())]).to_string();
    window.contains("NaN") || window.contains("Infinity")
}
