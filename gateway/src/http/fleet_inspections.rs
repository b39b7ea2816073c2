//! `/api/fleet-inspections`: one farm inspected by several vehicles. The operator describes the
//! farm once and names the vehicles; the gateway allocates the lines (`farm::allocate`), and,
//! once started, gives each vehicle its share as an ordinary inspection plan, starts the held
//! ones when their hold has passed, follows what each flies, and proposes a given-up vehicle's
//! lines to the others for the operator to confirm. Every plan and command goes through the
//! same audited path as an operator's own, in the name of the operator who created the run.

use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use protocol::keys::validate_vehicle_id;
use protocol::{InspectionPlan, MissionPlan, PlanBody};
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::api::check_plan;
use super::audit::{operator_of, Audit};
use super::error::ErrorBody;
use super::fleet_runner::{drive, execute, save};
use super::{ApiError, AppState};
use crate::farm::{allocate, fuse, FusedFarmMap, LineModel};
use crate::fleet_inspection::depth_separation::separate;
use crate::fleet_inspection::run::FleetRun;
use crate::fleet_inspection::{farm_frame, farm_lines, offer, Entry, OfferError, MAX_ID_CHARS};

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
pub(super) fn check_id(id: &str) -> Result<(), ApiError> {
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
    check_id(&request.plan_id).map_err(|e| unprocessable("plan_id", e.message))?;
    if request.inspection.lines.is_some() {
        return Err(unprocessable(
            "inspection.lines",
            "inspection.lines: a fleet inspection shares the whole farm; leave lines out".into(),
        ));
    }
    if request.inspection.transit_depth_m.is_some() {
        return Err(unprocessable(
            "inspection.transit_depth_m",
            "inspection.transit_depth_m: a fleet inspection sets each vehicle's transit depth \
             where its way crosses another's; leave transit_depth_m out"
                .into(),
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
    let depths = separate(&lines, request.inspection.standoff_m, &offers, &allocation)
        .map_err(|e| unprocessable("vehicles", format!("vehicles: {e}")))?;
    Ok(FleetRun::new(
        &request.plan_id,
        &request.inspection,
        &allocation,
        &depths,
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
    let (_, maps) =
        super::visit_reports::visit_maps(&state, &run).map_err(super::lookup::store_error)?;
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
