//! The `{id}` of `/api/vehicles/{id}/...`, checked against the one vehicle id grammar
//! (`protocol::keys::validate_vehicle_id`: 1-64 of `[A-Za-z0-9_-]`) before anything uses it, so
//! a hostile id is never stored, never becomes a vehicle and never reaches a key expression.

use axum::extract::{FromRequestParts, Path};
use axum::http::request::Parts;
use axum::http::StatusCode;
use protocol::keys::{validate_vehicle_id, MAX_VEHICLE_ID_LEN};

use super::ApiError;

/// Most characters of a refused id quoted back in an error message.
pub const SHOWN_ID_CHARS: usize = 64;

/// A vehicle id from the request path that passed the grammar.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VehicleId(pub String);

impl VehicleId {
    /// Check `id` against the grammar; the error names the id (shortened) and the rule.
    pub fn parse(id: &str) -> Result<Self, ApiError> {
        validate_vehicle_id(id).map(|()| Self(id.to_string())).map_err(|_| {
            ApiError::new(
                StatusCode::BAD_REQUEST,
                format!(
                    "vehicle id {} is not valid: 1-{MAX_VEHICLE_ID_LEN} characters of letters, digits, '-' and '_'",
                    shown(id)
                ),
            )
        })
    }

    /// The id.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// `text` quoted for an error message or the audit trail: escaped, at most [`SHOWN_ID_CHARS`]
/// characters, with the full length when it was cut.
pub fn shown(text: &str) -> String {
    let count = text.chars().count();
    if count <= SHOWN_ID_CHARS {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(SHOWN_ID_CHARS).collect();
        format!("{head:?}... ({count} characters)")
    }
}

impl<S: Send + Sync> FromRequestParts<S> for VehicleId {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &S) -> Result<Self, Self::Rejection> {
        let Path(id) = Path::<String>::from_request_parts(parts, state)
            .await
            .map_err(|e| {
                ApiError::new(
                    StatusCode::BAD_REQUEST,
                    format!("vehicle id in the path: {}", e.body_text()),
                )
            })?;
        Self::parse(&id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn good_ids_pass_and_bad_ones_are_named_shortened() {
        assert_eq!(
            VehicleId::parse("sam-1").map(|v| v.0).ok(),
            Some("sam-1".into())
        );
        let err = VehicleId::parse("a/b").expect_err("slash");
        assert_eq!(err.status, StatusCode::BAD_REQUEST);
        assert!(err.message.contains("\"a/b\""), "{}", err.message);
        let long = "x".repeat(10_000);
        let err = VehicleId::parse(&long).expect_err("long");
        assert!(err.message.len() < 300, "{}", err.message);
        assert!(err.message.contains("10000 characters"), "{}", err.message);
        let err = VehicleId::parse("\u{0}\n\"").expect_err("control");
        assert!(err.message.contains("\\0\\n\\\""), "{}", err.message);
    }
}
