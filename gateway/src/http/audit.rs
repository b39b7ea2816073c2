//! The audit trail's side of a request: who asked what of which vehicle, written once per
//! attempt, refused or not. [`Audit::of`] is the one preamble of every handler that commands.

use axum::extract::rejection::JsonRejection;
use axum::http::{HeaderMap, StatusCode};
use axum::Json;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::vehicle_id::VehicleId;
use super::{ApiError, AppState};
use crate::store::NewAudit;

/// Header naming the operator behind a request, for the audit trail.
pub const OPERATOR_HEADER: &str = "x-kelpie-operator";

/// What one request asks, for the audit trail.
pub struct Audit<'a> {
    pub state: &'a AppState,
    pub who: String,
    /// A valid vehicle id, or empty while none is known.
    pub vehicle_id: String,
    pub action: String,
    pub request: Value,
}

impl<'a> Audit<'a> {
    /// The audit of a request with `headers` and `body`, about the vehicle of path id `id`
    /// (refused, audited without an id, when it breaks the id grammar).
    pub fn of(
        state: &'a AppState,
        headers: &HeaderMap,
        id: Result<VehicleId, ApiError>,
        action: &str,
        body: &Result<Json<Value>, JsonRejection>,
    ) -> Result<Self, ApiError> {
        let mut audit = Self {
            state,
            who: operator_of(headers),
            vehicle_id: String::new(),
            action: action.to_string(),
            request: body
                .as_ref()
                .map(|Json(v)| v.clone())
                .unwrap_or(Value::Null),
        };
        audit.vehicle_id = id.map_err(|e| audit.refuse("invalid", e))?.0;
        Ok(audit)
    }

    /// The entry as it stands, with `outcome`, `answer` and `effect`.
    pub fn entry<'e>(
        &'e self,
        outcome: &'e str,
        answer: Option<&'e Value>,
        effect: Option<&'e str>,
    ) -> NewAudit<'e> {
        NewAudit {
            time_unix_s: unix_now_s(),
            gateway: &self.state.gateway_name,
            who: &self.who,
            vehicle_id: &self.vehicle_id,
            action: &self.action,
            request: &self.request,
            outcome,
            answer,
            effect,
        }
    }

    /// Write a refusal (nothing was sent to the vehicle) and return the error to answer with.
    /// The refusal stands even when the store fails; the failure is logged.
    pub fn refuse(&self, outcome: &str, error: ApiError) -> ApiError {
        let entry = self.entry(outcome, None, Some(&error.message));
        if let Err(e) = self.state.store.audit(&entry) {
            tracing::error!("could not write the audit trail: {e}");
        }
        error
    }

    /// Parse the request body as `T`; malformed JSON (400, 413, 415) or a body of the wrong
    /// shape (422, with `field` when given) is audited and refused.
    pub fn parse<T: DeserializeOwned>(
        &self,
        body: Result<Json<Value>, JsonRejection>,
        field: Option<&str>,
    ) -> Result<T, ApiError> {
        let Json(body) = body.map_err(|r| self.refuse("invalid", json_error(r)))?;
        if !body.is_object() {
            // serde would take `["start"]` for `{"command": "start"}`: only objects are asked for.
            let err = ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!(
                    "request body: expected a JSON object, found {}",
                    json_kind(&body)
                ),
            );
            return Err(self.refuse("invalid", err));
        }
        serde_json::from_value(body).map_err(|e| {
            let mut err = ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("request body: {e}"),
            );
            err.field = field.map(str::to_string);
            self.refuse("invalid", err)
        })
    }
}

fn json_kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// The HTTP error for a body that is not JSON, too large or not declared JSON.
pub fn json_error(rejection: JsonRejection) -> ApiError {
    let status = match &rejection {
        JsonRejection::JsonDataError(_) => StatusCode::UNPROCESSABLE_ENTITY,
        JsonRejection::MissingJsonContentType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
        JsonRejection::BytesRejection(_) => StatusCode::PAYLOAD_TOO_LARGE,
        _ => StatusCode::BAD_REQUEST,
    };
    ApiError::new(status, format!("request body: {}", rejection.body_text()))
}

/// The operator named by the request's `X-Kelpie-Operator` header (letters, digits, `.-_@`,
/// at most 64), else `operator`.
pub fn operator_of(headers: &HeaderMap) -> String {
    headers
        .get(OPERATOR_HEADER)
        .and_then(|v| v.to_str().ok())
        .map(str::trim)
        .filter(|name| {
            !name.is_empty()
                && name.len() <= 64
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || ".-_@".contains(c))
        })
        .unwrap_or("operator")
        .to_string()
}

/// Now, seconds since the Unix epoch.
pub fn unix_now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operator_names_are_sanitised() {
        let mut headers = HeaderMap::new();
        assert_eq!(operator_of(&headers), "operator");
        headers.insert(OPERATOR_HEADER, "alice@boat".parse().expect("header"));
        assert_eq!(operator_of(&headers), "alice@boat");
        headers.insert(OPERATOR_HEADER, "bob; DROP TABLE".parse().expect("header"));
        assert_eq!(operator_of(&headers), "operator");
    }
}
