//! `Idempotency-Key`: a client-chosen id that makes a repeated command or plan run once. The
//! first request with a key is sent to the vehicle and its answer kept in the store; a repeat of
//! the same request gets that answer again without reaching the vehicle, across restarts.

use axum::http::{HeaderMap, StatusCode};
use sha2::{Digest, Sha256};

use super::vehicle_id::shown;
use super::ApiError;

/// The request header carrying the key.
pub const IDEMPOTENCY_HEADER: &str = "idempotency-key";
/// Response header set on an answer repeated from the store.
pub const REPLAYED_HEADER: &str = "idempotent-replayed";
/// Longest accepted key.
pub const MAX_KEY_LEN: usize = 128;

/// The request's key, if it has one: 1-128 visible ASCII characters, else 400 naming the header.
pub fn key_of(headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    let Some(value) = headers.get(IDEMPOTENCY_HEADER) else {
        return Ok(None);
    };
    let bad = |why: String| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            format!("header Idempotency-Key {why}: 1-{MAX_KEY_LEN} visible ASCII characters"),
        )
    };
    let text = value
        .to_str()
        .map_err(|_| bad("is not ASCII".into()))?
        .trim();
    if text.is_empty() || text.len() > MAX_KEY_LEN || !text.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(bad(format!("{} is not valid", shown(text))));
    }
    Ok(Some(text.to_string()))
}

/// Digest of what a request asks: a key reused for a different request is refused.
pub fn fingerprint(action: &str, vehicle_id: &str, request: &serde_json::Value) -> String {
    let mut hasher = Sha256::new();
    for part in [action, vehicle_id, &request.to_string()] {
        hasher.update(part.as_bytes());
        hasher.update([0]);
    }
    hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn headers(value: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(IDEMPOTENCY_HEADER, value.parse().expect("header value"));
        h
    }

    #[test]
    fn keys_are_optional_and_checked() {
        assert_eq!(key_of(&HeaderMap::new()).ok(), Some(None));
        assert_eq!(key_of(&headers("op-42")).ok(), Some(Some("op-42".into())));
        for bad in ["", "a b", &"k".repeat(MAX_KEY_LEN + 1)] {
            let err = key_of(&headers(bad)).expect_err(bad);
            assert_eq!(err.status, StatusCode::BAD_REQUEST);
            assert!(err.message.contains("Idempotency-Key"), "{}", err.message);
        }
    }

    #[test]
    fn the_fingerprint_covers_action_vehicle_and_body() {
        let a = fingerprint("command:start", "v1", &json!({"command": "start"}));
        assert_eq!(
            a,
            fingerprint("command:start", "v1", &json!({"command": "start"}))
        );
        assert_ne!(
            a,
            fingerprint("command:start", "v2", &json!({"command": "start"}))
        );
        assert_ne!(
            a,
            fingerprint("command:stop", "v1", &json!({"command": "stop"}))
        );
    }
}
