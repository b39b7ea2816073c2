//! JSON endpoints of the shore API. Every command and plan goes to the vehicle's queryable and
//! comes back as its answer; every attempt, refused or not, is written to the audit trail.

use std::time::{Duration, SystemTime, UNIX_EPOCH};

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::Json;
use protocol::keys::{validate_vehicle_id, Topic};
use protocol::mission::{validate, VehicleLimits};
use protocol::{
    decode, encode, Command, CommandAck, CommandKind, FarmMap, Message, MissionPlan, MissionPut,
    MissionReply,
};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use serde_json::{json, Value};

use super::{ApiError, AppState};
use crate::fleet::VehicleView;
use crate::store::{AuditEntry, MissionRecord, NewAudit};
use crate::vehicle_query::{ask_vehicle, AskError};

/// How long a vehicle has to answer a command or a plan.
pub const VEHICLE_ANSWER_TIMEOUT: Duration = Duration::from_secs(3);
/// Header naming the operator behind a request, for the audit trail.
pub const OPERATOR_HEADER: &str = "x-kelpie-operator";
/// Most audit entries one `GET /api/events` returns.
pub const MAX_EVENTS_PAGE: usize = 5000;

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

#[derive(Debug, Deserialize)]
pub struct FarmQuery {
    pub format: Option<String>,
}

pub async fn get_farm(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<FarmQuery>,
) -> Result<Json<Value>, ApiError> {
    if !state.fleet.knows(&id) {
        return Err(unknown_vehicle(&id));
    }
    let map = state.fleet.map(&id).unwrap_or_else(|| FarmMap {
        vehicle_id: id.clone(),
        ..Default::default()
    });
    match query.format.as_deref() {
        None | Some("json") => Ok(Json(serde_json::to_value(map).unwrap_or(Value::Null))),
        Some("geojson") => Ok(Json(farm_geojson(&map))),
        Some(other) => Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            format!("format {other:?} is not known (json, geojson)"),
        )),
    }
}

/// The farm map as a GeoJSON FeatureCollection: buoys as Points, lines as LineStrings.
pub fn farm_geojson(map: &FarmMap) -> Value {
    let buoys = map.buoys.iter().map(|b| {
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [b.lon, b.lat]},
            "properties": {"kind": "buoy", "id": b.id, "count": b.count, "cov_ne_m2": b.cov_ne_m2},
        })
    });
    let lines = map.lines.iter().map(|l| {
        json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": [[l.start.lon, l.start.lat], [l.end.lon, l.end.lat]]},
            "properties": {"kind": "line", "id": l.id, "heading_deg": l.heading_deg,
                "lateral_std_m": l.lateral_std_m, "buoy_ids": l.buoy_ids},
        })
    });
    let rope = map.rope_fit.iter().map(|r| {
        json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": [[r.start.lon, r.start.lat], [r.end.lon, r.end.lat]]},
            "properties": {"kind": "rope_fit", "inlier_ratio": r.inlier_ratio, "detections": r.detections},
        })
    });
    json!({
        "type": "FeatureCollection",
        "properties": {"vehicle_id": map.vehicle_id, "time_unix_s": map.time_unix_s},
        "features": buoys.chain(lines).chain(rope).collect::<Vec<_>>(),
    })
}

pub async fn get_tracks(State(state): State<AppState>) -> Json<Value> {
    Json(serde_json::to_value(state.fleet.tracks()).unwrap_or(Value::Null))
}

#[derive(Debug, Deserialize)]
pub struct TrackQuery {
    pub since: Option<f64>,
}

/// The durable, downsampled track: `[[time_unix_s, lat, lon, depth_m], ...]`.
pub async fn get_stored_track(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Query(query): Query<TrackQuery>,
) -> Result<Json<Vec<[f64; 4]>>, ApiError> {
    if !state.fleet.knows(&id) {
        return Err(unknown_vehicle(&id));
    }
    state
        .store
        .track(&id, query.since.unwrap_or(0.0))
        .map(Json)
        .map_err(store_error)
}

pub async fn get_missions(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Vec<MissionRecord>>, ApiError> {
    if !state.fleet.knows(&id) {
        return Err(unknown_vehicle(&id));
    }
    state
        .store
        .missions(Some(&id))
        .map(Json)
        .map_err(store_error)
}

#[derive(Debug, Deserialize)]
pub struct EventsQuery {
    pub vehicle: Option<String>,
    pub after: Option<i64>,
    pub limit: Option<usize>,
}

pub async fn get_events(
    State(state): State<AppState>,
    Query(query): Query<EventsQuery>,
) -> Result<Json<Vec<AuditEntry>>, ApiError> {
    let limit = query.limit.unwrap_or(500).min(MAX_EVENTS_PAGE);
    state
        .store
        .audit_trail(query.vehicle.as_deref(), query.after.unwrap_or(0), limit)
        .map(Json)
        .map_err(store_error)
}

fn store_error(e: crate::store::StoreError) -> ApiError {
    tracing::error!("store: {e}");
    ApiError::new(
        StatusCode::INTERNAL_SERVER_ERROR,
        format!("the gateway's store failed: {e}"),
    )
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
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// What one request did, for the audit trail.
pub struct Audit<'a> {
    pub state: &'a AppState,
    pub who: &'a str,
    pub vehicle_id: &'a str,
    pub action: &'a str,
    pub request: &'a Value,
}

impl Audit<'_> {
    /// Write the entry; a failing store is logged, never hidden from the caller's answer.
    pub fn write(&self, outcome: &str, answer: Option<&Value>, effect: Option<&str>) {
        let entry = NewAudit {
            time_unix_s: unix_now_s(),
            gateway: &self.state.gateway_name,
            who: self.who,
            vehicle_id: self.vehicle_id,
            action: self.action,
            request: self.request,
            outcome,
            answer,
            effect,
        };
        if let Err(e) = self.state.store.audit(&entry) {
            tracing::error!("could not write the audit trail: {e}");
        }
    }

    /// Parse the request body as `T`; malformed JSON (400, 413, 415) or a body of the wrong
    /// shape (422, with `field` when given) is audited and refused.
    fn parse<T: DeserializeOwned>(
        &self,
        body: Result<Json<Value>, JsonRejection>,
        field: Option<&str>,
    ) -> Result<T, ApiError> {
        let Json(body) = body.map_err(|r| self.refuse("invalid", json_error(r)))?;
        serde_json::from_value(body).map_err(|e| {
            let mut err = ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("request body: {e}"),
            );
            err.field = field.map(str::to_string);
            self.refuse("invalid", err)
        })
    }

    fn refuse(&self, outcome: &str, error: ApiError) -> ApiError {
        self.write(outcome, None, Some(&error.message));
        error
    }
}

/// The request body as received, for the audit trail (null when it was not JSON).
fn raw_body(body: &Result<Json<Value>, JsonRejection>) -> Value {
    body.as_ref()
        .map(|Json(v)| v.clone())
        .unwrap_or(Value::Null)
}

#[derive(Debug, Deserialize)]
pub struct CommandRequest {
    pub command: String,
}

fn request_id() -> String {
    format!("{:016x}", rand::random::<u64>())
}

fn check_online(state: &AppState, id: &str) -> Result<(), (&'static str, ApiError)> {
    validate_vehicle_id(id).map_err(|e| {
        (
            "unknown_vehicle",
            ApiError::new(StatusCode::NOT_FOUND, e.to_string()),
        )
    })?;
    if !state.fleet.knows(id) {
        return Err(("unknown_vehicle", unknown_vehicle(id)));
    }
    if !state.fleet.is_online(id) {
        return Err((
            "offline",
            ApiError::new(StatusCode::CONFLICT, format!("vehicle {id:?} is offline")),
        ));
    }
    Ok(())
}

/// Ask the vehicle through the shared query and decode its answer as `M`; a missing or bad
/// answer is audited and returned as the HTTP error.
async fn ask<M: Message>(audit: &Audit<'_>, topic: Topic, payload: Vec<u8>) -> Result<M, ApiError> {
    let bytes = ask_vehicle(
        &audit.state.session,
        audit.vehicle_id,
        topic,
        payload,
        VEHICLE_ANSWER_TIMEOUT,
    )
    .await
    .map_err(|e| {
        let (outcome, error) = match e {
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
        };
        audit.refuse(outcome, error)
    })?;
    decode(&bytes).map_err(|e| {
        let error = ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad {}: {e}", M::KIND),
        );
        audit.refuse("bad_answer", error)
    })
}

pub async fn post_command(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Json<CommandAck>, ApiError> {
    let who = operator_of(&headers);
    let raw = raw_body(&body);
    let audit = Audit {
        state: &state,
        who: &who,
        vehicle_id: &id,
        action: "command",
        request: &raw,
    };
    let request: CommandRequest = audit.parse(body, Some("command"))?;
    let Some(command) = CommandKind::from_name(&request.command) else {
        let mut err = ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!(
                "unknown command {:?} (start, stop, pause, resume, abort, clear_emergency)",
                request.command
            ),
        );
        err.field = Some("command".into());
        return Err(audit.refuse("invalid", err));
    };
    let action = format!("command:{}", command.name());
    let audit = Audit {
        action: &action,
        ..audit
    };
    check_online(&state, &id).map_err(|(outcome, e)| audit.refuse(outcome, e))?;
    let query = Command {
        command,
        issued_by: format!("{who}@{}", state.gateway_name),
        request_id: request_id(),
    };
    let ack: CommandAck = ask(&audit, Topic::Cmd, encode(&query)).await?;
    let answer = serde_json::to_value(&ack).unwrap_or(Value::Null);
    let effect = format!(
        "{} (mode {})",
        ack.reason.as_deref().unwrap_or(""),
        serde_json::to_value(ack.mode)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    );
    let outcome = if ack.accepted { "accepted" } else { "rejected" };
    audit.write(outcome, Some(&answer), Some(&effect));
    Ok(Json(ack))
}

pub async fn put_mission(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Json<MissionReply>, ApiError> {
    let who = operator_of(&headers);
    let raw = raw_body(&body);
    let audit = Audit {
        state: &state,
        who: &who,
        vehicle_id: &id,
        action: "mission:put",
        request: &raw,
    };
    let plan: MissionPlan = audit.parse(body, None)?;
    if let Err(e) = validate(&plan, &VehicleLimits::sam(), None) {
        let mut err = ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, e.to_string());
        err.field = Some(e.field.clone());
        return Err(audit.refuse("invalid", err));
    }
    check_online(&state, &id).map_err(|(outcome, e)| audit.refuse(outcome, e))?;
    let issued_by = format!("{who}@{}", state.gateway_name);
    let query = MissionPut {
        plan: plan.clone(),
        issued_by: issued_by.clone(),
        request_id: request_id(),
    };
    let reply: MissionReply = ask(&audit, Topic::Mission, encode(&query)).await?;
    let answer = serde_json::to_value(&reply).unwrap_or(Value::Null);
    if reply.accepted {
        let record = MissionRecord {
            vehicle_id: id.clone(),
            plan_id: reply.plan_id.clone(),
            revision: reply.revision as i64,
            hash: reply.hash.clone().unwrap_or_default(),
            plan: serde_json::to_value(&plan).unwrap_or(Value::Null),
            accepted_unix_s: unix_now_s(),
            issued_by,
        };
        if let Err(e) = state.store.record_mission(&record) {
            tracing::error!("could not store mission revision: {e}");
        }
        let effect = format!("plan {} is revision {}", reply.plan_id, reply.revision);
        audit.write("accepted", Some(&answer), Some(&effect));
    } else {
        let effect = format!(
            "rejected ({}); the vehicle keeps revision {}",
            reply.reason.as_deref().unwrap_or("no reason given"),
            reply.revision
        );
        audit.write("rejected", Some(&answer), Some(&effect));
    }
    Ok(Json(reply))
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{BuoyEstimate, LineEstimate, MapPoint};

    #[test]
    fn farm_geojson_has_buoy_points_and_line_strings_in_lon_lat_order() {
        let point = |lat: f64, lon: f64| MapPoint {
            lat,
            lon,
            north_m: 0.0,
            east_m: 0.0,
        };
        let map = FarmMap {
            vehicle_id: "a".into(),
            time_unix_s: 1.0,
            buoys: vec![BuoyEstimate {
                id: 3,
                lat: 58.1,
                lon: 11.2,
                north_m: 1.0,
                east_m: 2.0,
                cov_ne_m2: [[0.04, 0.0], [0.0, 0.09]],
                count: 17,
                last_seen_unix_s: None,
            }],
            lines: vec![LineEstimate {
                id: 0,
                start: point(58.1, 11.2),
                end: point(58.2, 11.3),
                heading_deg: 6.0,
                lateral_std_m: 0.2,
                buoy_ids: vec![3],
            }],
            rope_fit: None,
        };
        let geo = farm_geojson(&map);
        assert_eq!(geo["type"], "FeatureCollection");
        let features = geo["features"].as_array().expect("features");
        assert_eq!(features.len(), 2);
        assert_eq!(features[0]["geometry"]["type"], "Point");
        assert_eq!(features[0]["geometry"]["coordinates"], json!([11.2, 58.1]));
        assert_eq!(
            features[0]["properties"]["cov_ne_m2"],
            json!([[0.04, 0.0], [0.0, 0.09]])
        );
        assert_eq!(features[1]["geometry"]["type"], "LineString");
        assert_eq!(
            features[1]["geometry"]["coordinates"],
            json!([[11.2, 58.1], [11.3, 58.2]])
        );
    }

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
