//! Sending a command or a plan to a vehicle so that the audit trail is never short of it.
//!
//! The audit entry (outcome `sent`) and the request's idempotency key are written in one
//! transaction before anything goes out: when the store cannot write, the request is refused
//! with 503 and the vehicle never sees it. After the answer, the entry's outcome, the mission
//! revision the vehicle accepted and the answer kept for the key go in a second transaction,
//! all or nothing. A repeat of a keyed request is answered from the store.

use std::time::Duration;

use axum::http::{HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use protocol::keys::Topic;
use protocol::{decode, Message};
use serde_json::Value;

use super::audit::Audit;
use super::idempotency::{fingerprint, REPLAYED_HEADER};
use super::lookup::{known, offline_vehicle};
use super::{ApiError, AppState};
use crate::store::{Finish, KeyState, KeyUse, MissionRecord, StoreError};
use crate::vehicle_query::{ask_vehicle, AskError};

/// How long a vehicle has to answer a command or a plan.
pub const VEHICLE_ANSWER_TIMEOUT: Duration = Duration::from_secs(3);

/// What a vehicle's answer means for the audit trail.
pub struct Verdict {
    /// `accepted` or `rejected`.
    pub outcome: &'static str,
    /// What changed, in words.
    pub effect: String,
    /// The mission revision to record with the entry, when a plan was accepted.
    pub mission: Option<MissionRecord>,
}

/// Send `payload` to the vehicle's `topic` queryable as the request `audit` describes, with the
/// client's idempotency `key`; `judge` reads the vehicle's answer `M`. Answers 200 with the
/// vehicle's answer, or the error, or the first answer given to `key`.
pub async fn send_recorded<M: Message>(
    audit: &Audit<'_>,
    key: Option<&str>,
    topic: Topic,
    payload: Vec<u8>,
    judge: impl FnOnce(&M) -> Verdict,
) -> Result<Response, ApiError> {
    let state = audit.state;
    let print = fingerprint(&audit.action, &audit.vehicle_id, &audit.request);
    let key_use = key.map(|key| KeyUse {
        key,
        fingerprint: &print,
    });
    if let Some(k) = key_use {
        match state.store.key_state(k) {
            Ok(KeyState::Unused) => {}
            Ok(known) => return repeat(audit, k.key, known),
            Err(e) => return Err(audit.refuse("store_error", not_sent(&e))),
        }
    }
    check_online(state, &audit.vehicle_id).map_err(|(outcome, e)| audit.refuse(outcome, e))?;
    let audit_id = match state
        .store
        .begin_command(&audit.entry("sent", None, None), key_use)
    {
        Ok(Ok(id)) => id,
        Ok(Err(known)) => return repeat(audit, key.unwrap_or_default(), known),
        Err(e) => return Err(audit.refuse("store_error", not_sent(&e))),
    };

    let asked = ask_vehicle(
        &state.session,
        &audit.vehicle_id,
        topic,
        payload,
        VEHICLE_ANSWER_TIMEOUT,
    )
    .await;
    let (outcome, status, body, answer, effect, mission) = match asked
        .map_err(ask_error)
        .and_then(|bytes| decode::<M>(&bytes).map_err(bad_answer::<M>))
    {
        Ok(message) => {
            let verdict = judge(&message);
            let answer = serde_json::to_value(&message).unwrap_or(Value::Null);
            let body = answer.clone();
            let effect = verdict.effect;
            (
                verdict.outcome,
                StatusCode::OK,
                body,
                Some(answer),
                effect,
                verdict.mission,
            )
        }
        Err((outcome, error)) => (
            outcome,
            error.status,
            error.body(),
            None,
            error.message,
            None,
        ),
    };
    let finish = Finish {
        audit_id,
        outcome,
        answer: answer.as_ref(),
        effect: Some(&effect),
        mission: mission.as_ref(),
        keep_answer: key.map(|k| (k, status.as_u16(), &body)),
    };
    if let Err(e) = state.store.finish_command(&finish) {
        tracing::error!("could not record the vehicle's answer (audit entry {audit_id}): {e}");
        let mut error = ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!(
                "the request reached the vehicle ({outcome}) but the gateway could not record \
                 its answer: {e}; audit entry {audit_id} stays \"sent\""
            ),
        );
        error.answer = answer;
        return Err(error);
    }
    Ok((status, Json(body)).into_response())
}

/// The 503 of a request refused because its audit entry could not be written.
fn not_sent(e: &StoreError) -> ApiError {
    tracing::error!("could not write the audit trail: {e}");
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        format!(
            "the gateway could not write its audit trail ({e}); nothing was sent to the vehicle"
        ),
    )
}

/// The answer to a request whose idempotency key was used before.
fn repeat(audit: &Audit<'_>, key: &str, known: KeyState) -> Result<Response, ApiError> {
    match known {
        KeyState::Answered(first) => {
            let effect = format!(
                "repeat of audit entry {}: answered with its answer, not sent again",
                first.audit_id
            );
            let entry = audit.entry("repeat", Some(&first.body), Some(&effect));
            if let Err(e) = audit.state.store.audit(&entry) {
                tracing::error!("could not write the audit trail: {e}");
            }
            let status = StatusCode::from_u16(first.status).unwrap_or(StatusCode::OK);
            let mut response = (status, Json(first.body)).into_response();
            response
                .headers_mut()
                .insert(REPLAYED_HEADER, HeaderValue::from_static("true"));
            Ok(response)
        }
        KeyState::InFlight { audit_id } => Err(audit.refuse(
            "repeat",
            ApiError::new(
                StatusCode::CONFLICT,
                format!(
                    "Idempotency-Key {key:?} was sent to the vehicle (audit entry {audit_id}) and \
                     has no recorded answer; check the vehicle's state before sending again with \
                     a new key"
                ),
            ),
        )),
        KeyState::OtherRequest { audit_id } => Err(audit.refuse(
            "invalid",
            ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!(
                    "Idempotency-Key {key:?} was first used for a different request (audit \
                     entry {audit_id}); use a new key for a new request"
                ),
            ),
        )),
        KeyState::Unused => Err(ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            "idempotency key state changed under the request",
        )),
    }
}

fn check_online(state: &AppState, id: &str) -> Result<(), (&'static str, ApiError)> {
    known(state, id).map_err(|e| ("unknown_vehicle", e))?;
    if !state.fleet.is_online(id) {
        return Err(("offline", offline_vehicle(id)));
    }
    Ok(())
}

fn ask_error(e: AskError) -> (&'static str, ApiError) {
    match e {
        AskError::BadId(_) => (
            "unknown_vehicle",
            ApiError::new(StatusCode::NOT_FOUND, e.to_string()),
        ),
        AskError::Link(_) => (
            "link_error",
            ApiError::new(StatusCode::BAD_GATEWAY, e.to_string()),
        ),
        AskError::Timeout { .. } => (
            "timeout",
            ApiError::new(StatusCode::GATEWAY_TIMEOUT, e.to_string()),
        ),
    }
}

fn bad_answer<M: Message>(e: protocol::DecodeError) -> (&'static str, ApiError) {
    (
        "bad_answer",
        ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad {}: {e}", M::KIND),
        ),
    )
}

/// The vehicle's answer `M` in a response of [`send_recorded`], for the gateway's own requests
/// (a fleet inspection's): a 200 whose body does not decode as `M` is a bad answer (502).
pub async fn answer_of<M: Message>(response: Response) -> Result<M, ApiError> {
    let bytes = axum::body::to_bytes(response.into_body(), super::BODY_LIMIT_BYTES)
        .await
        .map_err(|e| {
            ApiError::new(
                StatusCode::BAD_GATEWAY,
                format!("reading the vehicle's {} answer: {e}", M::KIND),
            )
        })?;
    serde_json::from_slice(&bytes).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad {}: {e}", M::KIND),
        )
    })
}
