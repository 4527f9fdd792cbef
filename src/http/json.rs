//! Strict JSON request bodies. `serde_json` alone lets a repeated key take
//! the last value silently (in maps such as a sweep's `base`) and lets a
//! struct be written as a positional array (`["name", {...}]`). Bodies are
//! therefore read in two steps: into a [`Value`] that refuses a repeated
//! key anywhere, then, only if it is an object (and every object-shaped
//! entry the caller names is one), into the request type.

use super::{ApiError, ErrorCode};
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_json::{Map, Value};
use std::fmt;

/// A JSON value whose objects had no repeated key.
struct Unique(Value);

impl<'de> Deserialize<'de> for Unique {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(UniqueVisitor).map(Unique)
    }
}

struct UniqueVisitor;

impl<'de> Visitor<'de> for UniqueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom("a number that is not finite"))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Unique(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate key `{key}`: each key may appear once"
                )));
            }
            let Unique(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

fn invalid(what: &str, e: impl fmt::Display) -> ApiError {
    ApiError::unprocessable(
        ErrorCode::InvalidBody,
        format!("the {what} is not valid: {e}"),
    )
}

/// Parses `body` as a JSON object without repeated keys; `what` names it
/// in errors ("sweep spec").
pub fn object(body: &[u8], what: &str) -> Result<Map<String, Value>, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(body);
    let Unique(value) = Unique::deserialize(&mut de).map_err(|e| invalid(what, e))?;
    de.end().map_err(|e| invalid(what, e))?;
    match value {
        Value::Object(m) => Ok(m),
        other => Err(invalid(
            what,
            format!("expected a JSON object, found {}", kind(&other)),
        )),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array (the positional form is not accepted)",
        Value::Object(_) => "an object",
    }
}

/// Every entry of array `key` (if present) must be an object: the entries
/// are structs, which serde would also read from positional arrays.
pub fn entries_are_objects(m: &Map<String, Value>, key: &str, what: &str) -> Result<(), ApiError> {
    if let Some(Value::Array(items)) = m.get(key) {
        if let Some(i) = items.iter().position(|v| !v.is_object()) {
            return Err(invalid(
                what,
                format!(
                    "{key}[{i}] must be a JSON object, found {}",
                    kind(&items[i])
                ),
            )
            .with_field(format!("{key}[{i}]")));
        }
    }
    Ok(())
}

/// The typed request from a checked object; `serde_json`'s message on
/// failure.
pub fn typed<T: DeserializeOwned>(m: Map<String, Value>) -> Result<T, serde_json::Error> {
    serde_json::from_value(Value::Object(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_keys_are_refused_at_any_depth() {
        let e = object(br#"{"name": "a", "base": {"mu": 0.4, "mu": 0.6}}"#, "spec").unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidBody);
        assert!(e.message.contains("duplicate key `mu`"), "{}", e.message);
        assert!(e.message.contains("line 1"), "{}", e.message);
        assert!(object(br#"{"a": 1, "b": {"a": 2}}"#, "spec").is_ok());
    }

    #[test]
    fn only_objects_are_bodies() {
        let e = object(br#"["name", {}]"#, "spec").unwrap_err();
        assert!(e.message.contains("positional"), "{}", e.message);
        assert!(object(b"{} x", "spec").is_err(), "trailing characters");
        let m = object(br#"{"files": [{"name": "a"}, ["b", "c"]]}"#, "request").unwrap();
        let e = entries_are_objects(&m, "files", "request").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("files[1]"));
    }

    #[test]
    fn numbers_keep_their_values() {
        let m = object(br#"{"a": -0.0, "b": 12, "c": 1e-3}"#, "x").unwrap();
        assert!(m["a"].as_f64().unwrap().is_sign_negative());
        assert_eq!(m["b"].as_i64(), Some(12));
        assert_eq!(m["c"].as_f64(), Some(1e-3));
    }
}
