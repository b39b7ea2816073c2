//! `/api/fleet-inspections`: one farm inspected by several vehicles. The operator describes the
//! farm once and names the vehicles; the gateway allocates the lines (`farm::allocate`), and,
//! once started, gives each vehicle its share as an ordinary inspection plan, starts the held
//! ones when their hold has passed, follows what each flies, and proposes a given-up vehicle's
//! lines to the others for the operator to confirm. Every plan and command goes through the
//! same audited path as an operator's own, in the name of the operator who created the run.

use std::time::Duration;

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use protocol::keys::validate_vehicle_id;
use protocol::{CommandAck, FarmMap, InspectionPlan, MissionPlan, MissionReply, PlanBody};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::api::check_plan;
use super::audit::{operator_of, unix_now_s, Audit};
use super::commands::{send_command, send_plan};
use super::dispatch::answer_of;
use super::error::ErrorBody;
use super::{ApiError, AppState};
use crate::farm::{allocate, fuse, Allocation, FusedFarmMap, LineModel};
use crate::fleet_inspection::offer::ready_s;
use crate::fleet_inspection::run::{FleetRun, RunState};
use crate::fleet_inspection::{
    farm_frame, farm_lines, offer, Action, Entry, Observation, OfferError, MAX_ID_CHARS,
};

/// How often a started fleet inspection looks at its vehicles.
pub const DRIVE_PERIOD: Duration = Duration::from_secs(1);

/// `POST /api/fleet-inspections` and `.../preview`.
#[derive(Debug, Clone, Deserialize, utoipa::ToSchema)]
pub struct FleetInspectionRequest {
    /// The fleet inspection's id, 1-60 of `[A-Za-z0-9_-]`; each vehicle's plan is `ID/N`.
    pub plan_id: String,
    /// The whole farm, as a single vehicle's inspection plan describes it (without `lines`).
    pub inspection: InspectionPlan,
    /// The vehicles to share it among (online, with a position).
    pub vehicles: Vec<String>,
}

/// `POST /api/fleet-inspections/{id}/commands`.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
pub struct FleetCommandRequest {
    /// `start`, `pause`, `resume`, `stop`, or `reallocate` (confirm the proposed re-allocation).
    pub command: String,
}

/// The answer to a fleet command: the run as it stands and what each vehicle answered.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct FleetCommandReply {
    pub run: FleetRun,
    /// Each vehicle's answer to the command sent it, in words (none for start and reallocate,
    /// whose plans go out from the run's own task).
    pub vehicles: Vec<VehicleAnswer>,
}

/// One vehicle's answer to a fleet command.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct VehicleAnswer {
    pub vehicle_id: String,
    pub accepted: bool,
    pub detail: String,
}

fn unprocessable(field: &str, message: String) -> ApiError {
    ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, message).with_field(field)
}

/// 400 unless `id` is a usable fleet inspection id.
fn check_id(id: &str) -> Result<(), ApiError> {
    if validate_vehicle_id(id).is_err() || id.chars().count() > MAX_ID_CHARS {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            format!(
                "fleet inspection id {} is not valid: 1-{MAX_ID_CHARS} characters of letters, \
                 digits, '-' and '_'",
                super::vehicle_id::shown(id)
            ),
        ));
    }
    Ok(())
}

/// Check `request` and allocate its farm among its vehicles as they are now.
fn plan_run(state: &AppState, request: &FleetInspectionRequest) -> Result<FleetRun, ApiError> {
    check_id(&request.plan_id).map_err(|e| {
        let mut e = e;
        e.status = StatusCode::UNPROCESSABLE_ENTITY;
        e.with_field("plan_id")
    })?;
    if request.inspection.lines.is_some() {
        return Err(unprocessable(
            "inspection.lines",
            "inspection.lines: a fleet inspection shares the whole farm; leave lines out".into(),
        ));
    }
    check_plan(&MissionPlan {
        plan_id: request.plan_id.clone(),
        body: PlanBody::Inspection(request.inspection.clone()),
    })?;
    if request.vehicles.is_empty() {
        return Err(unprocessable(
            "vehicles",
            "vehicles: name at least one vehicle".into(),
        ));
    }
    let lines = farm_lines(&request.inspection);
    let mut offers = Vec::with_capacity(request.vehicles.len());
    for (k, id) in request.vehicles.iter().enumerate() {
        let field = format!("vehicles[{k}]");
        let refused = |e: OfferError| unprocessable(&field, format!("{field}: {e}"));
        if request.vehicles[..k].contains(id) {
            return Err(refused(OfferError::Repeated(id.clone())));
        }
        let view = validate_vehicle_id(id)
            .ok()
            .and_then(|()| state.fleet.view(id))
            .ok_or_else(|| refused(OfferError::Unknown(id.clone())))?;
        let profile = state.fleet.profile(id);
        offers.push(offer(&view, profile.as_ref(), &request.inspection, &lines).map_err(refused)?);
    }
    let model = LineModel::sam(request.inspection.standoff_m);
    let allocation = allocate(&lines, &offers, &model)
        .map_err(|e| unprocessable("vehicles", format!("the lines cannot be shared: {e}")))?;
    Ok(FleetRun::new(
        &request.plan_id,
        &request.inspection,
        &allocation,
    ))
}

/// Every fleet inspection of this gateway, oldest id first; those of an earlier run of the
/// gateway as it kept them.
#[utoipa::path(get, path = "/fleet-inspections", tag = "fleet inspections",
    responses(
        (status = 200, description = "Every fleet inspection: live ones, then kept ones not live", body = [FleetRun]),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn list_fleet_inspections(
    State(state): State<AppState>,
) -> Result<Json<Vec<Value>>, ApiError> {
    let live = state.fleet_inspections.all();
    let mut out: Vec<Value> = live
        .iter()
        .map(|r| serde_json::to_value(r).unwrap_or(Value::Null))
        .collect();
    let kept = state
        .store
        .fleet_inspections()
        .map_err(super::lookup::store_error)?;
    for (id, run) in kept {
        if !live.iter().any(|r| r.id == id) {
            out.push(run);
        }
    }
    Ok(Json(out))
}

/// How the lines would be shared, without creating anything.
#[utoipa::path(post, path = "/fleet-inspections/preview", tag = "fleet inspections",
    request_body = FleetInspectionRequest,
    responses(
        (status = 200, description = "The run as it would be created (state planned)", body = FleetRun),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 422, description = "A field is unusable (named), or the lines cannot be shared", body = ErrorBody),
    ),
    security(("bearer" = [])))]
pub async fn preview_fleet_inspection(
    State(state): State<AppState>,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Json<FleetRun>, ApiError> {
    let Json(body) = body.map_err(super::audit::json_error)?;
    let request: FleetInspectionRequest = serde_json::from_value(body)
        .map_err(|e| unprocessable("body", format!("request body: {e}")))?;
    plan_run(&state, &request).map(Json)
}

/// Create a fleet inspection: its lines allocated, nothing sent until it is started.
#[utoipa::path(post, path = "/fleet-inspections", tag = "fleet inspections",
    params(("X-Kelpie-Operator" = Option<String>, Header, description = "The operator, for the audit trail")),
    request_body = FleetInspectionRequest,
    responses(
        (status = 201, description = "Created: the allocation, state planned", body = FleetRun),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 409, description = "The id is taken", body = ErrorBody),
        (status = 422, description = "A field is unusable (named), or the lines cannot be shared", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ),
    security(("bearer" = [])))]
pub async fn create_fleet_inspection(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Response, ApiError> {
    let audit = Audit {
        state: &state,
        who: operator_of(&headers),
        vehicle_id: String::new(),
        action: "fleet_inspection:create".into(),
        request: body
            .as_ref()
            .map(|Json(v)| v.clone())
            .unwrap_or(Value::Null),
    };
    let request: FleetInspectionRequest = audit.parse(body, None)?;
    let run = plan_run(&state, &request).map_err(|e| audit.refuse("invalid", e))?;
    let taken = state
        .store
        .fleet_inspections()
        .map_err(super::lookup::store_error)?
        .iter()
        .any(|(id, _)| *id == run.id);
    let entry = Entry {
        run: run.clone(),
        operator: audit.who.clone(),
    };
    if taken || !state.fleet_inspections.insert(entry) {
        let e = ApiError::new(
            StatusCode::CONFLICT,
            format!("fleet inspection {:?} exists; choose another id", run.id),
        )
        .with_field("plan_id");
        return Err(audit.refuse("invalid", e));
    }
    save(&state, &run);
    let effect = format!(
        "lines shared: {}",
        run.vehicles
            .iter()
            .map(|v| format!(
                "{} {:?}",
                v.vehicle_id,
                v.assignments
                    .first()
                    .map(|a| a.lines.clone())
                    .unwrap_or_default()
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if let Err(e) = state
        .store
        .audit(&audit.entry("accepted", None, Some(&effect)))
    {
        tracing::error!("could not write the audit trail: {e}");
    }
    Ok((StatusCode::CREATED, Json(run)).into_response())
}

/// One fleet inspection as it stands.
#[utoipa::path(get, path = "/fleet-inspections/{id}", tag = "fleet inspections",
    params(("id" = String, Path, description = "Fleet inspection id")),
    responses(
        (status = 200, description = "The run: each vehicle's assignments and what it flew", body = FleetRun),
        (status = 400, description = "Not a valid id", body = ErrorBody),
        (status = 404, description = "No such fleet inspection", body = ErrorBody),
    ))]
pub async fn get_fleet_inspection(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    check_id(&id)?;
    if let Some(entry) = state.fleet_inspections.get(&id) {
        return Ok(Json(serde_json::to_value(entry.run).unwrap_or(Value::Null)));
    }
    let kept = state
        .store
        .fleet_inspections()
        .map_err(super::lookup::store_error)?;
    kept.into_iter()
        .find(|(k, _)| *k == id)
        .map(|(_, run)| Json(run))
        .ok_or_else(|| not_found(&id))
}

/// The farm as the run's vehicles mapped it: each vehicle's newest map of the run's plans,
/// fused into one (a buoy seen by two vehicles is one buoy, with both as its sources), in the
/// frame of the prior farm's centre.
#[utoipa::path(get, path = "/fleet-inspections/{id}/map", tag = "fleet inspections",
    params(("id" = String, Path, description = "Fleet inspection id")),
    responses(
        (status = 200, description = "The fused map (empty until a vehicle has mapped the farm)", body = FusedFarmMap),
        (status = 400, description = "Not a valid id", body = ErrorBody),
        (status = 404, description = "No such fleet inspection on this gateway run", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_fleet_map(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<FusedFarmMap>, ApiError> {
    check_id(&id)?;
    let run = state
        .fleet_inspections
        .get(&id)
        .map(|e| e.run)
        .ok_or_else(|| not_found(&id))?;
    let prefix = format!("{id}/");
    let mut maps = Vec::new();
    for vehicle in run.vehicle_ids() {
        let visits = state
            .store
            .farm_maps(&vehicle)
            .map_err(super::lookup::store_error)?;
        let newest = visits
            .into_iter()
            .rev()
            .find(|v| v.plan_id.as_deref().is_some_and(|p| p.starts_with(&prefix)));
        if let Some(map) = newest.and_then(|v| serde_json::from_value::<FarmMap>(v.map).ok()) {
            maps.push(map);
        }
    }
    Ok(Json(fuse(&maps, &farm_frame(&run.plan))))
}

fn not_found(id: &str) -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        format!("no fleet inspection {id:?} on this gateway"),
    )
}

/// Start, pause, resume or stop the whole fleet inspection, or confirm its re-allocation.
#[utoipa::path(post, path = "/fleet-inspections/{id}/commands", tag = "fleet inspections",
    params(
        ("id" = String, Path, description = "Fleet inspection id"),
        ("X-Kelpie-Operator" = Option<String>, Header, description = "The operator, for the audit trail"),
    ),
    request_body = FleetCommandRequest,
    responses(
        (status = 200, description = "Done: the run and each vehicle's answer", body = FleetCommandReply),
        (status = 400, description = "Not a valid id, or malformed JSON", body = ErrorBody),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 404, description = "No such fleet inspection (or one of an earlier gateway run)", body = ErrorBody),
        (status = 409, description = "The run's state does not allow the command (named)", body = ErrorBody),
        (status = 422, description = "Unknown command", body = ErrorBody),
    ),
    security(("bearer" = [])))]
pub async fn post_fleet_command(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Json<FleetCommandReply>, ApiError> {
    check_id(&id)?;
    let mut audit = Audit {
        state: &state,
        who: operator_of(&headers),
        vehicle_id: String::new(),
        action: "fleet_inspection:command".into(),
        request: body
            .as_ref()
            .map(|Json(v)| serde_json::json!({"fleet_inspection": id, "body": v}))
            .unwrap_or(Value::Null),
    };
    let request: FleetCommandRequest = audit.parse(body, Some("command"))?;
    audit.action = format!("fleet_inspection:{}", request.command);
    let Some(entry) = state.fleet_inspections.get(&id) else {
        return Err(audit.refuse("invalid", not_found(&id)));
    };
    let conflict = |e: crate::fleet_inspection::RunError| {
        ApiError::new(
            StatusCode::CONFLICT,
            format!("fleet inspection {id:?}: {e}"),
        )
    };
    let outcome = match request.command.as_str() {
        "start" => state
            .fleet_inspections
            .update(&id, FleetRun::start)
            .unwrap_or(Ok(()))
            .map(|()| Vec::new()),
        "pause" => state
            .fleet_inspections
            .update(&id, FleetRun::pause)
            .unwrap_or(Ok(Vec::new())),
        "resume" => state
            .fleet_inspections
            .update(&id, FleetRun::resume)
            .unwrap_or(Ok(Vec::new())),
        "stop" => state
            .fleet_inspections
            .update(&id, FleetRun::stop)
            .unwrap_or(Ok(Vec::new())),
        "reallocate" => state
            .fleet_inspections
            .update(&id, FleetRun::confirm_reallocation)
            .unwrap_or(Ok(()))
            .map(|()| Vec::new()),
        other => {
            let e = unprocessable(
                "command",
                format!(
                    "unknown command {} (start, pause, resume, stop, reallocate)",
                    super::vehicle_id::shown(other)
                ),
            );
            return Err(audit.refuse("invalid", e));
        }
    };
    let actions = outcome.map_err(|e| audit.refuse("rejected", conflict(e)))?;
    if request.command == "start" {
        tokio::spawn(drive(state.clone(), id.clone()));
    }
    let mut answers = Vec::new();
    for action in &actions {
        let (result, _) = execute(&state, &entry, action).await;
        answers.push(VehicleAnswer {
            vehicle_id: action.vehicle_id().to_string(),
            accepted: result.is_ok(),
            detail: match &result {
                Ok(()) => "accepted".into(),
                Err(why) => why.clone(),
            },
        });
        state
            .fleet_inspections
            .update(&id, |run| run.sent(action, result, None));
    }
    let run = state
        .fleet_inspections
        .get(&id)
        .map(|e| e.run)
        .ok_or_else(|| not_found(&id))?;
    save(&state, &run);
    let effect = format!("now {:?}", run.state);
    if let Err(e) = state
        .store
        .audit(&audit.entry("accepted", None, Some(&effect)))
    {
        tracing::error!("could not write the audit trail: {e}");
    }
    Ok(Json(FleetCommandReply {
        run,
        vehicles: answers,
    }))
}

/// Keep `run` in the store as it stands (logged when the store fails: the run goes on).
fn save(state: &AppState, run: &FleetRun) {
    let json = serde_json::to_value(run).unwrap_or(Value::Null);
    let run_state = serde_json::to_value(run.state)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    if let Err(e) = state
        .store
        .save_fleet_inspection(&run.id, &run_state, &json, unix_now_s())
    {
        tracing::error!("could not keep fleet inspection {}: {e}", run.id);
    }
}

/// What vehicle `id` last said, for the run.
fn observe(state: &AppState, id: &str) -> Option<Observation> {
    let view = state.fleet.view(id)?;
    Some(Observation {
        online: view.online,
        time_unix_s: view.fix_time_unix_s,
        battery_fraction: view.battery_fraction,
        mission: view.mission,
    })
}

/// Send `action` through the audited path as the run's operator; `Ok` when the vehicle
/// accepted. Also the vehicle's clock after its answer.
async fn execute(
    state: &AppState,
    entry: &Entry,
    action: &Action,
) -> (Result<(), String>, Option<f64>) {
    let audit = |name: &str, request: Value| Audit {
        state,
        who: format!("{} (fleet inspection {})", entry.operator, entry.run.id),
        vehicle_id: action.vehicle_id().to_string(),
        action: name.to_string(),
        request,
    };
    let result = match action {
        Action::Upload { plan, .. } => {
            let request = serde_json::to_value(plan).unwrap_or(Value::Null);
            let audit = audit("mission:put", request);
            match send_plan(&audit, None, plan.clone()).await {
                Ok(response) => match answer_of::<MissionReply>(response).await {
                    Ok(reply) if reply.accepted => Ok(()),
                    Ok(reply) => Err(format!(
                        "plan {} rejected: {}",
                        plan.plan_id,
                        reply.reason.unwrap_or_default()
                    )),
                    Err(e) => Err(e.message),
                },
                Err(e) => Err(e.message),
            }
        }
        Action::Command { command, .. } => {
            let request = serde_json::json!({ "command": command.name() });
            let audit = audit(&format!("command:{}", command.name()), request);
            match send_command(&audit, None, *command).await {
                Ok(response) => match answer_of::<CommandAck>(response).await {
                    Ok(ack) if ack.accepted => Ok(()),
                    Ok(ack) => Err(format!(
                        "{} refused: {}",
                        command.name(),
                        ack.reason.unwrap_or_default()
                    )),
                    Err(e) => Err(e.message),
                },
                Err(e) => Err(e.message),
            }
        }
    };
    let clock = state
        .fleet
        .view(action.vehicle_id())
        .and_then(|v| v.fix_time_unix_s);
    (result, clock)
}

/// Drive started fleet inspection `id` until it ends: each period, step the run, send what it
/// asks, propose re-allocations, keep it in the store when it changed.
async fn drive(state: AppState, id: String) {
    let mut kept: Option<FleetRun> = None;
    loop {
        let Some(entry) = state.fleet_inspections.get(&id) else {
            return;
        };
        let actions = state
            .fleet_inspections
            .update(&id, |run| run.step(|v| observe(&state, v), unix_now_s()))
            .unwrap_or_default();
        for action in &actions {
            let (result, clock) = execute(&state, &entry, action).await;
            if let Err(why) = &result {
                tracing::warn!("fleet inspection {id}: {}: {why}", action.vehicle_id());
            }
            state
                .fleet_inspections
                .update(&id, |run| run.sent(action, result, clock));
        }
        propose_reallocation(&state, &id);
        let Some(run) = state.fleet_inspections.get(&id).map(|e| e.run) else {
            return;
        };
        if kept.as_ref() != Some(&run) {
            save(&state, &run);
            kept = Some(run.clone());
        }
        if matches!(run.state, RunState::Completed | RunState::Stopped) {
            tracing::info!("fleet inspection {id}: {:?}", run.state);
            return;
        }
        tokio::time::sleep(DRIVE_PERIOD).await;
    }
}

/// When the run has lines no vehicle will fly, work out who of the vehicles still in it should
/// (each as it is now: after the lines it still has) and propose that.
fn propose_reallocation(state: &AppState, id: &str) {
    let Some(entry) = state.fleet_inspections.get(id) else {
        return;
    };
    let run = entry.run;
    if !run.wants_reallocation() {
        return;
    }
    let unowned = run.unowned_lines();
    let all_lines = farm_lines(&run.plan);
    let lines: Vec<_> = all_lines
        .iter()
        .filter(|l| unowned.contains(&l.index))
        .cloned()
        .collect();
    let pass_s = run.plan.farm.line_length_m / run.plan.speed_mps.max(0.1);
    let offers: Vec<_> = run
        .vehicles
        .iter()
        .filter(|v| v.lost.is_none())
        .filter_map(|v| {
            let view = state.fleet.view(&v.vehicle_id)?;
            let profile = state.fleet.profile(&v.vehicle_id);
            let mut o = offer(&view, profile.as_ref(), &run.plan, &all_lines).ok()?;
            // It flies what it has first: each side of its unflown lines, then its new plan's
            // fix and circuit.
            let sides = v
                .assignments
                .iter()
                .filter(|a| {
                    !matches!(
                        a.stage,
                        crate::fleet_inspection::run::Stage::Completed
                            | crate::fleet_inspection::run::Stage::Ended
                    )
                })
                .flat_map(|a| a.lines.iter())
                .map(|l| {
                    2 - v
                        .done
                        .get(l)
                        .map_or(0, |s| s.iter().filter(|d| **d).count())
                })
                .sum::<usize>();
            o.ready_s =
                sides as f64 * pass_s + ready_s(&all_lines, o.north_m, o.east_m, o.speed_mps);
            Some(o)
        })
        .collect();
    if offers.is_empty() {
        return;
    }
    match allocate(&lines, &offers, &LineModel::sam(run.plan.standoff_m)) {
        Ok(allocation) => {
            let allocation = Allocation {
                shares: allocation
                    .shares
                    .into_iter()
                    .map(|mut s| {
                        s.lines = s
                            .lines
                            .iter()
                            .filter_map(|k| lines.get(*k).map(|l| l.index))
                            .collect();
                        s
                    })
                    .collect(),
                ..allocation
            };
            state
                .fleet_inspections
                .update(id, |run| run.propose(&allocation));
        }
        Err(e) => {
            state.fleet_inspections.update(id, |run| {
                let note = format!("lines {unowned:?} cannot be re-allocated: {e}");
                if run.notes.last() != Some(&note) {
                    run.notes.push(note);
                }
            });
        }
    }
}
