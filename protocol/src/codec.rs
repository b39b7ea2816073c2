//! Encoding and decoding of protocol messages with their schema version and kind.

use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;

/// Version of the message contract. Bumped when a change is not backward compatible.
pub const SCHEMA_VERSION: u32 = 1;

/// A message of the protocol: a serde type with a fixed `kind` name.
pub trait Message: Serialize + DeserializeOwned {
    /// The value of the `"kind"` field that identifies this message on the wire.
    const KIND: &'static str;
}

/// Why bytes could not be decoded as the expected message.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DecodeError {
    #[error("not valid JSON: {0}")]
    Json(String),
    #[error("expected a JSON object, found {0}")]
    NotAnObject(&'static str),
    #[error("missing field \"schema\" (is this a Kelpie message?)")]
    MissingSchema,
    #[error("unsupported schema version {found} (this build speaks {expected})")]
    SchemaVersion { expected: u32, found: u64 },
    #[error("missing field \"kind\"")]
    MissingKind,
    #[error("wrong message kind: expected \"{expected}\", found \"{found}\"")]
    WrongKind {
        expected: &'static str,
        found: String,
    },
    #[error("invalid {kind} message: {reason}")]
    Invalid { kind: &'static str, reason: String },
}

/// Serialize a message to JSON bytes with its `schema` and `kind` fields.
pub fn encode<M: Message>(message: &M) -> Vec<u8> {
    let mut value = serde_json::to_value(message).unwrap_or(Value::Null);
    if let Value::Object(map) = &mut value {
        map.insert("schema".into(), Value::from(SCHEMA_VERSION));
        map.insert("kind".into(), Value::from(M::KIND));
    }
    // Serializing a `Value` to a Vec cannot fail.
    serde_json::to_vec(&value).unwrap_or_default()
}

/// Decode JSON bytes as message `M`, checking its schema version and kind.
pub fn decode<M: Message>(bytes: &[u8]) -> Result<M, DecodeError> {
    let value: Value =
        serde_json::from_slice(bytes).map_err(|e| DecodeError::Json(e.to_string()))?;
    decode_value(value)
}

/// Decode an already-parsed JSON value as message `M`.
pub fn decode_value<M: Message>(value: Value) -> Result<M, DecodeError> {
    let Value::Object(map) = &value else {
        return Err(DecodeError::NotAnObject(json_type(&value)));
    };
    let schema = map.get("schema").ok_or(DecodeError::MissingSchema)?;
    let found = schema.as_u64().ok_or(DecodeError::MissingSchema)?;
    if found != u64::from(SCHEMA_VERSION) {
        return Err(DecodeError::SchemaVersion {
            expected: SCHEMA_VERSION,
            found,
        });
    }
    let kind = map
        .get("kind")
        .and_then(Value::as_str)
        .ok_or(DecodeError::MissingKind)?;
    if kind != M::KIND {
        return Err(DecodeError::WrongKind {
            expected: M::KIND,
            found: kind.to_string(),
        });
    }
    serde_json::from_value(value).map_err(|e| DecodeError::Invalid {
        kind: M::KIND,
        reason: e.to_string(),
    })
}

fn json_type(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}
