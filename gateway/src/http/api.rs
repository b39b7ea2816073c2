//! JSON endpoints of the shore API.

use std::time::Duration;

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::StatusCode;
use axum::Json;
use protocol::keys::{validate_vehicle_id, vehicle_key, Topic};
use protocol::{
    decode, encode, Command, CommandAck, CommandKind, MissionPlan, MissionPut, MissionReply,
};
use serde::Deserialize;
use serde_json::Value;

use super::{ApiError, AppState};
use crate::fleet::VehicleView;

/// How long a vehicle has to answer a command or a plan.
pub const VEHICLE_ANSWER_TIMEOUT: Duration = Duration::from_secs(3);

pub async fn list_vehicles(State(state): State<AppState>) -> Json<Vec<VehicleView>> {
    Json(state.fleet.views())
}

pub async fn get_vehicle(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<VehicleView>, ApiError> {
    state
        .fleet
        .view(&id)
        .map(Json)
        .ok_or_else(|| unknown_vehicle(&id))
}

pub async fn get_farm(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    if !state.fleet.knows(&id) {
        return Err(unknown_vehicle(&id));
    }
    let map = state.fleet.map(&id).unwrap_or_else(|| protocol::FarmMap {
        vehicle_id: id.clone(),
        ..Default::default()
    });
    Ok(Json(serde_json::to_value(map).unwrap_or(Value::Null)))
}

pub async fn get_tracks(State(state): State<AppState>) -> Json<Value> {
    Json(serde_json::to_value(state.fleet.tracks()).unwrap_or(Value::Null))
}

fn unknown_vehicle(id: &str) -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, format!("unknown vehicle {id:?}"))
}

fn json_error(rejection: JsonRejection) -> ApiError {
    let status = match &rejection {
        JsonRejection::JsonDataError(_) => StatusCode::UNPROCESSABLE_ENTITY,
        JsonRejection::MissingJsonContentType(_) => StatusCode::UNSUPPORTED_MEDIA_TYPE,
        JsonRejection::BytesRejection(_) => StatusCode::PAYLOAD_TOO_LARGE,
        _ => StatusCode::BAD_REQUEST,
    };
    ApiError::new(status, format!("request body: {}", rejection.body_text()))
}

#[derive(Debug, Deserialize)]
pub struct CommandRequest {
    pub command: String,
}

fn request_id() -> String {
    format!("{:016x}", rand::random::<u64>())
}

fn check_online(state: &AppState, id: &str) -> Result<(), ApiError> {
    validate_vehicle_id(id).map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.to_string()))?;
    if !state.fleet.knows(id) {
        return Err(unknown_vehicle(id));
    }
    if !state.fleet.is_online(id) {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!("vehicle {id:?} is offline"),
        ));
    }
    Ok(())
}

/// Send `payload` to the vehicle's queryable `topic` and return its first reply's bytes.
async fn ask_vehicle(
    state: &AppState,
    id: &str,
    topic: Topic,
    payload: Vec<u8>,
) -> Result<Vec<u8>, ApiError> {
    let key =
        vehicle_key(id, topic).map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.to_string()))?;
    let replies = state
        .session
        .get(key)
        .payload(payload)
        .timeout(VEHICLE_ANSWER_TIMEOUT)
        .await
        .map_err(|e| ApiError::new(StatusCode::BAD_GATEWAY, format!("asking the vehicle: {e}")))?;
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            return Ok(sample.payload().to_bytes().to_vec());
        }
    }
    Err(ApiError::new(
        StatusCode::GATEWAY_TIMEOUT,
        format!(
            "vehicle {id:?} did not answer within {} s",
            VEHICLE_ANSWER_TIMEOUT.as_secs()
        ),
    ))
}

pub async fn post_command(
    State(state): State<AppState>,
    Path(id): Path<String>,
    body: Result<Json<CommandRequest>, JsonRejection>,
) -> Result<Json<CommandAck>, ApiError> {
    let Json(body) = body.map_err(json_error)?;
    let Some(command) = CommandKind::from_name(&body.command) else {
        let mut err = ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!(
                "unknown command {:?} (start, stop, pause, resume, abort, clear_emergency)",
                body.command
            ),
        );
        err.field = Some("command".into());
        return Err(err);
    };
    check_online(&state, &id)?;
    let query = Command {
        command,
        issued_by: format!("operator@{}", state.gateway_name),
        request_id: request_id(),
    };
    let bytes = ask_vehicle(&state, &id, Topic::Cmd, encode(&query)).await?;
    let ack: CommandAck = decode(&bytes).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad ack: {e}"),
        )
    })?;
    Ok(Json(ack))
}

pub async fn put_mission(
    State(state): State<AppState>,
    Path(id): Path<String>,
    body: Result<Json<MissionPlan>, JsonRejection>,
) -> Result<Json<MissionReply>, ApiError> {
    let Json(plan) = body.map_err(json_error)?;
    check_online(&state, &id)?;
    let query = MissionPut {
        plan,
        issued_by: format!("operator@{}", state.gateway_name),
        request_id: request_id(),
    };
    let bytes = ask_vehicle(&state, &id, Topic::Mission, encode(&query)).await?;
    let reply: MissionReply = decode(&bytes).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad reply: {e}"),
        )
    })?;
    Ok(Json(reply))
}
