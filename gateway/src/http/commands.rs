//! The endpoints that command a vehicle: operator commands and mission plans. Each is checked
//! here first (vehicle id, body, plan limits), then sent through [`send_recorded`].

use axum::extract::rejection::JsonRejection;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use axum::response::Response;
use axum::Json;
use protocol::keys::Topic;
use protocol::{encode, Command, CommandAck, CommandKind, MissionPlan, MissionPut, MissionReply};
use serde::Deserialize;
use serde_json::Value;

use super::api::check_plan;
use super::audit::{unix_now_s, Audit};
use super::dispatch::{send_recorded, Verdict};
use super::error::ErrorBody;
use super::idempotency::key_of;
use super::vehicle_id::VehicleId;
use super::{ApiError, AppState};
use crate::store::MissionRecord;

/// `POST /api/vehicles/{id}/commands`.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
pub struct CommandRequest {
    /// `start`, `stop`, `pause`, `resume`, `abort` or `clear_emergency`.
    #[schema(value_type = CommandKind)]
    pub command: String,
}

fn request_id() -> String {
    format!("{:016x}", rand::random::<u64>())
}

/// The key of the request, or 400 (audited) naming the header.
fn key(audit: &Audit<'_>, headers: &HeaderMap) -> Result<Option<String>, ApiError> {
    key_of(headers).map_err(|e| audit.refuse("invalid", e))
}

/// Send an operator command; the answer is the vehicle's ack.
#[utoipa::path(
    post,
    path = "/vehicles/{id}/commands",
    tag = "commands",
    params(
        ("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]"),
        ("Idempotency-Key" = Option<String>, Header, description = "Client-chosen id of this command (1-128 visible ASCII): a repeat is answered with the first answer and not sent again"),
        ("X-Kelpie-Operator" = Option<String>, Header, description = "The operator, for the audit trail"),
    ),
    request_body = CommandRequest,
    responses(
        (status = 200, description = "The vehicle's ack (accepted or not)", body = CommandAck),
        (status = 400, description = "Malformed JSON, a bad vehicle id or Idempotency-Key", body = ErrorBody),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 409, description = "Vehicle offline, or the key's first request has no recorded answer", body = ErrorBody),
        (status = 413, description = "Body over 256 KiB", body = ErrorBody),
        (status = 415, description = "Body not declared JSON", body = ErrorBody),
        (status = 422, description = "Unknown command, or the key was used for another request", body = ErrorBody),
        (status = 502, description = "Link failure or a bad answer from the vehicle", body = ErrorBody),
        (status = 503, description = "The audit trail could not be written", body = ErrorBody),
        (status = 504, description = "The vehicle did not answer in 3 s", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn post_command(
    State(state): State<AppState>,
    id: Result<VehicleId, ApiError>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Response, ApiError> {
    let mut audit = Audit::of(&state, &headers, id, "command", &body)?;
    let key = key(&audit, &headers)?;
    let request: CommandRequest = audit.parse(body, Some("command"))?;
    let Some(command) = CommandKind::from_name(&request.command) else {
        let err = ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!(
                "unknown command {} (start, stop, pause, resume, abort, clear_emergency)",
                super::vehicle_id::shown(&request.command)
            ),
        )
        .with_field("command");
        return Err(audit.refuse("invalid", err));
    };
    audit.action = format!("command:{}", command.name());
    send_command(&audit, key.as_deref(), command).await
}

/// Send `command` as `audit` describes; the answer is the vehicle's ack.
pub(crate) async fn send_command(
    audit: &Audit<'_>,
    key: Option<&str>,
    command: CommandKind,
) -> Result<Response, ApiError> {
    let query = Command {
        command,
        issued_by: format!("{}@{}", audit.who, audit.state.gateway_name),
        request_id: request_id(),
    };
    send_recorded(audit, key, Topic::Cmd, encode(&query), ack_verdict).await
}

/// What a command's ack means for the audit trail.
fn ack_verdict(ack: &CommandAck) -> Verdict {
    let mode = serde_json::to_value(ack.mode)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    Verdict {
        outcome: if ack.accepted { "accepted" } else { "rejected" },
        effect: format!("{} (mode {mode})", ack.reason.as_deref().unwrap_or("")),
        mission: None,
    }
}

/// Upload or replace the vehicle's plan; validated first, then the vehicle's acceptance.
#[utoipa::path(
    put,
    path = "/vehicles/{id}/mission",
    tag = "commands",
    params(
        ("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]"),
        ("Idempotency-Key" = Option<String>, Header, description = "Client-chosen id of this upload (1-128 visible ASCII): a repeat is answered with the first answer and not sent again"),
        ("X-Kelpie-Operator" = Option<String>, Header, description = "The operator, for the audit trail"),
    ),
    request_body = MissionPlan,
    responses(
        (status = 200, description = "The vehicle's answer: accepted (revision, hash) or rejected (reason)", body = MissionReply),
        (status = 400, description = "Malformed JSON, a bad vehicle id or Idempotency-Key", body = ErrorBody),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 409, description = "Vehicle offline, or the key's first request has no recorded answer", body = ErrorBody),
        (status = 413, description = "Body over 256 KiB", body = ErrorBody),
        (status = 415, description = "Body not declared JSON", body = ErrorBody),
        (status = 422, description = "The plan breaks a limit (field names it), or the key was used for another request", body = ErrorBody),
        (status = 502, description = "Link failure or a bad answer from the vehicle", body = ErrorBody),
        (status = 503, description = "The audit trail or the mission record could not be written", body = ErrorBody),
        (status = 504, description = "The vehicle did not answer in 3 s", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn put_mission(
    State(state): State<AppState>,
    id: Result<VehicleId, ApiError>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Response, ApiError> {
    let audit = Audit::of(&state, &headers, id, "mission:put", &body)?;
    let key = key(&audit, &headers)?;
    let plan: MissionPlan = audit.parse(body, None)?;
    check_plan(&plan).map_err(|e| audit.refuse("invalid", e))?;
    send_plan(&audit, key.as_deref(), plan).await
}

/// Send `plan` (already checked) as `audit` describes; the answer is the vehicle's.
pub(crate) async fn send_plan(
    audit: &Audit<'_>,
    key: Option<&str>,
    plan: MissionPlan,
) -> Result<Response, ApiError> {
    let issued_by = format!("{}@{}", audit.who, audit.state.gateway_name);
    let plan_json = serde_json::to_value(&plan).unwrap_or(Value::Null);
    let query = MissionPut {
        plan,
        issued_by: issued_by.clone(),
        request_id: request_id(),
    };
    let vehicle_id = audit.vehicle_id.clone();
    send_recorded(
        audit,
        key,
        Topic::Mission,
        encode(&query),
        |reply: &MissionReply| {
            if reply.accepted {
                Verdict {
                    outcome: "accepted",
                    effect: format!("plan {} is revision {}", reply.plan_id, reply.revision),
                    mission: Some(MissionRecord {
                        vehicle_id,
                        plan_id: reply.plan_id.clone(),
                        revision: reply.revision as i64,
                        hash: reply.hash.clone().unwrap_or_default(),
                        plan: plan_json,
                        accepted_unix_s: unix_now_s(),
                        issued_by,
                    }),
                }
            } else {
                Verdict {
                    outcome: "rejected",
                    effect: format!(
                        "rejected ({}); the vehicle keeps revision {}",
                        reply.reason.as_deref().unwrap_or("no reason given"),
                        reply.revision
                    ),
                    mission: None,
                }
            }
        },
    )
    .await
}
