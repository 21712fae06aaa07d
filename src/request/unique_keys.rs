//! Strict JSON: no object may name a key twice.
//!
//! serde_json keeps the last of two equal keys (`{"a": 1, "a": 2}` reads as `a = 2`),
//! so a proxy or a log reading the first would see another request than the planner.
//! [`first_duplicate_key`] walks a document once with a [`serde::de::Visitor`] that
//! keeps the keys of each object in a set (keys compared after their escapes are
//! read: `"a"` and `"\u0061"` are the same key) and names the first key seen twice
//! by its path, in the notation of the other field errors (`uavs[1].start.x`).

use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

use serde::de::{DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};

/// Where a value sits in the document, as a chain up to the root: the path is built
/// only when a duplicate is found.
#[derive(Clone, Copy)]
enum Place<'a> {
    Root,
    Key(&'a Place<'a>, &'a str),
    Index(&'a Place<'a>, usize),
}

impl Place<'_> {
    /// `a.b[2].c`; empty for the root.
    fn path(&self) -> String {
        match self {
            Place::Root => String::new(),
            Place::Key(parent, key) => match parent.path() {
                p if p.is_empty() => (*key).to_string(),
                p => format!("{p}.{key}"),
            },
            Place::Index(parent, i) => format!("{}[{i}]", parent.path()),
        }
    }
}

/// One value of the document being walked; records the first duplicate in `found`.
struct Node<'a> {
    place: Place<'a>,
    found: &'a RefCell<Option<String>>,
}

impl<'de> DeserializeSeed<'de> for Node<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, de: D) -> Result<(), D::Error> {
        de.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Node<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }

    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }

    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }

    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }

    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }

    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut index = 0;
        while seq.next_element_seed(Node { place: Place::Index(&self.place, index), found: self.found })?.is_some() {
            index += 1;
        }
        Ok(())
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let place = Place::Key(&self.place, &key);
            if seen.contains(&key) {
                let mut found = self.found.borrow_mut();
                if found.is_none() {
                    *found = Some(place.path());
                }
                // Only the first duplicate is named; the rest is read for well-formedness.
                map.next_value::<IgnoredAny>()?;
                continue;
            }
            map.next_value_seed(Node { place, found: self.found })?;
            seen.insert(key);
        }
        Ok(())
    }
}

/// The path of the first key that an object of the document names twice (the
/// document's own top-level key as `key`, nested ones as `a.b`, in arrays `a[1].b`).
///
/// `None` when every object's keys differ, and also when the bytes are not one
/// well-formed JSON document: the parser reports that.
///
/// Complexity: one pass over the document; memory of its keys along one path.
pub fn first_duplicate_key(bytes: &[u8]) -> Option<String> {
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_slice(bytes);
    Node { place: Place::Root, found: &found }.deserialize(&mut de).ok()?;
    de.end().ok()?;
    found.into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dup(doc: &str) -> Option<String> {
        first_duplicate_key(doc.as_bytes())
    }

    #[test]
    fn a_key_named_twice_in_the_same_object_is_named_by_its_path() {
        assert_eq!(dup(r#"{"a": 1, "a": 2}"#).as_deref(), Some("a"));
        assert_eq!(dup(r#"{"a": {"b": 1, "c": {"d": 1, "d": 2}}}"#).as_deref(), Some("a.c.d"));
        let fleet = r#"{"uavs": [{"start": {"x": 1}}, {"start": {"x": 1, "y": 2, "x": 3}}]}"#;
        assert_eq!(dup(fleet).as_deref(), Some("uavs[1].start.x"));
        assert_eq!(dup(r#"[[{"k": 1}], [{"k": 1, "k": 1}]]"#).as_deref(), Some("[1][0].k"));
    }

    #[test]
    fn the_same_key_in_sibling_or_nested_objects_is_allowed() {
        assert_eq!(dup(r#"{"a": {"x": 1}, "b": {"x": 2}, "x": 3}"#), None);
        assert_eq!(dup(r#"{"uavs": [{"id": "a", "start": {"x": 0}}, {"id": "b", "start": {"x": 0}}]}"#), None);
        assert_eq!(dup(r#"{"a": {"a": {"a": 1}}}"#), None);
        assert_eq!(dup(r#"[1, "a", null, true, -2.5, {}, []]"#), None);
    }

    #[test]
    fn keys_are_compared_after_their_escapes_are_read() {
        assert_eq!(dup(r#"{"a": 1, "\u0061": 2}"#).as_deref(), Some("a"));
        assert_eq!(dup(r#"{"t\"x": 1, "t\u0022x": 2}"#).as_deref(), Some("t\"x"));
        assert_eq!(dup(r#"{"a": 1, "A": 2, "a ": 3}"#), None);
    }

    #[test]
    fn the_first_duplicate_is_named_and_the_rest_still_read() {
        assert_eq!(dup(r#"{"b": {"x": 1, "x": 2}, "a": 1, "a": 2}"#).as_deref(), Some("b.x"));
        assert_eq!(dup(r#"{"a": 1, "a": {"b": 1, "b": 2}, "a": 3}"#).as_deref(), Some("a"));
    }

    #[test]
    fn documents_that_are_not_well_formed_are_left_to_the_parser() {
        assert_eq!(dup(r#"{"a": 1, "a": 2"#), None);
        assert_eq!(dup(r#"{"a": 1, "a": 2} trailing"#), None);
        assert_eq!(dup(""), None);
    }
}
