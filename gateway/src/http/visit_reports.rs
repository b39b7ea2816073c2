//! The report of each visit: a fleet inspection's, or an inspection one vehicle flew alone
//! ([`super::solo_visits`]). Made from the store's farm maps of the visit's plans and its mission
//! records, compared with the previous kept visit of the same farm; kept in the store when the
//! visit ends and served from there after (a fleet inspection's made afresh while it flies).
//! `GET /api/fleet-inspections/{id}/report` (JSON), `.../report.geojson`, and
//! `GET /api/inspection-reports` (the kept visits). The printable page is `web/report.html`.
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;
use protocol::{FarmMap, FarmPrior, InspectionPlan};
use serde::Serialize;
use serde_json::Value;

use super::audit::unix_now_s;
use super::error::ErrorBody;
use super::{ApiError, AppState};
use crate::farm::{
    fuse, geojson, inspection_report, same_farm, FusedFarmMap, InspectionReport, PlanRevision,
    VehicleVisit, VisitInput,
};
use crate::fleet_inspection::farm_frame;
use crate::fleet_inspection::run::{FleetRun, RunState};
use crate::store::StoreError;

/// The farm maps of `run`'s visit: every vehicle's last map of each of the run's plans, and the
/// newest of each vehicle (the ones fused).
pub(super) fn visit_maps(
    state: &AppState,
    run: &FleetRun,
) -> Result<(Vec<FarmMap>, Vec<FarmMap>), StoreError> {
    let prefix = format!("{}/", run.id);
    let (mut all, mut newest) = (Vec::new(), Vec::new());
    for vehicle in run.vehicle_ids() {
        let maps: Vec<FarmMap> = state
            .store
            .farm_maps(&vehicle)?
            .into_iter()
            .filter(|v| v.plan_id.as_deref().is_some_and(|p| p.starts_with(&prefix)))
            .filter_map(|v| serde_json::from_value::<FarmMap>(v.map).ok())
            .collect();
        if let Some(last) = maps.last() {
            newest.push(last.clone());
        }
        all.extend(maps);
    }
    Ok((all, newest))
}

/// Who flew what of `run`, from the store's mission records and maps.
fn vehicles_of(
    state: &AppState,
    run: &FleetRun,
    maps: &[FarmMap],
) -> Result<Vec<VehicleVisit>, StoreError> {
    let prefix = format!("{}/", run.id);
    let mut out = Vec::new();
    for v in &run.vehicles {
        let plans: Vec<PlanRevision> = state
            .store
            .missions(Some(&v.vehicle_id))?
            .into_iter()
            .filter(|m| m.plan_id.starts_with(&prefix))
            .map(|m| PlanRevision {
                lines: v
                    .assignments
                    .iter()
                    .find(|a| a.plan_id == m.plan_id)
                    .map(|a| a.lines.clone())
                    .unwrap_or_default(),
                plan_id: m.plan_id,
                revision: m.revision,
                hash: m.hash,
                accepted_unix_s: m.accepted_unix_s,
                issued_by: m.issued_by,
            })
            .collect();
        out.push(VehicleVisit {
            vehicle_id: v.vehicle_id.clone(),
            from_unix_s: plans.first().map(|p| p.accepted_unix_s),
            to_unix_s: maps
                .iter()
                .filter(|m| m.vehicle_id == v.vehicle_id)
                .map(|m| m.time_unix_s)
                .reduce(f64::max),
            plans,
            lost: v.lost.clone(),
        });
    }
    Ok(out)
}

/// The newest kept report of another visit than `id` to `farm`, as (id, fused map).
fn previous_visit(
    state: &AppState,
    id: &str,
    farm: &FarmPrior,
) -> Result<Option<(String, FusedFarmMap)>, StoreError> {
    let kept = state.store.inspection_reports()?;
    Ok(kept
        .into_iter()
        .rev()
        .filter(|(kept_id, _)| kept_id != id)
        .filter_map(|(id, v)| {
            serde_json::from_value::<InspectionReport>(v)
                .ok()
                .map(|r| (id, r))
        })
        .find(|(_, r)| same_farm(farm, &r.farm))
        .map(|(id, r)| (id, r.map)))
}

/// What a visit's report is made from, whoever flew it (a fleet inspection, or one vehicle's
/// own inspection plan).
pub(super) struct Visit<'a> {
    pub id: &'a str,
    /// The plan of the whole farm.
    pub plan: &'a InspectionPlan,
    /// The visit's state in words (`completed`, `stopped`, `aborted`, `running`).
    pub state: &'a str,
    /// Whether the report is the one kept (the visit has ended).
    pub kept: bool,
    pub vehicles: Vec<VehicleVisit>,
    /// Every farm map of the visit.
    pub maps: Vec<FarmMap>,
    /// Each vehicle's newest map of the visit: the ones fused.
    pub newest: Vec<FarmMap>,
}

/// The report of `visit`, compared with the store's previous kept visit of its farm.
pub(super) fn report_of_visit(
    state: &AppState,
    visit: Visit<'_>,
) -> Result<InspectionReport, StoreError> {
    let frame = farm_frame(visit.plan);
    let previous = previous_visit(state, visit.id, &visit.plan.farm)?;
    Ok(inspection_report(VisitInput {
        id: visit.id,
        made_unix_s: unix_now_s(),
        state: visit.state,
        kept: visit.kept,
        farm: &visit.plan.farm,
        frame: &frame,
        vehicles: visit.vehicles,
        maps: &visit.maps,
        fused: fuse(&visit.newest, &frame),
        previous: previous.as_ref().map(|(id, map)| (id.as_str(), map)),
    }))
}

/// The report of `run` as the store has its visit now.
pub(super) fn make_report(
    state: &AppState,
    run: &FleetRun,
    kept: bool,
) -> Result<InspectionReport, StoreError> {
    let (all, newest) = visit_maps(state, run)?;
    let run_state = serde_json::to_value(run.state)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    let vehicles = vehicles_of(state, run, &all)?;
    report_of_visit(
        state,
        Visit {
            id: &run.id,
            plan: &run.plan,
            state: &run_state,
            kept,
            vehicles,
            maps: all,
            newest,
        },
    )
}

/// Keep `report` in the store as its visit's (replacing any kept before).
pub(super) fn keep(state: &AppState, report: &InspectionReport) -> Result<(), StoreError> {
    let json = serde_json::to_value(report).unwrap_or(Value::Null);
    state
        .store
        .save_inspection_report(&report.id, report.made_unix_s, &json)
}

/// Make and keep the report of `run`, whose visit has ended (logged when the store fails).
pub(super) fn keep_report(state: &AppState, run: &FleetRun) {
    let kept = make_report(state, run, true).and_then(|report| keep(state, &report));
    if let Err(e) = kept {
        tracing::error!(
            "could not keep the report of fleet inspection {}: {e}",
            run.id
        );
    }
}

/// The report of visit `id`: the kept one, else made now from a run of this gateway.
fn report_of(state: &AppState, id: &str) -> Result<Value, ApiError> {
    super::fleet_inspections::check_id(id)?;
    if let Some(report) = state
        .store
        .inspection_report(id)
        .map_err(super::lookup::store_error)?
    {
        return Ok(report);
    }
    let run = state
        .fleet_inspections
        .get(id)
        .map(|e| e.run)
        .ok_or_else(|| {
            ApiError::new(
                StatusCode::NOT_FOUND,
                format!("no fleet inspection {id:?} on this gateway and no report kept of it"),
            )
        })?;
    let report = make_report(state, &run, false).map_err(super::lookup::store_error)?;
    Ok(serde_json::to_value(report).unwrap_or(Value::Null))
}

/// The visit's inspection report: per line and side the share inspected and each uncovered
/// stretch, each buoy against the prior and the previous visit (moved by how much, removed,
/// new), ropes not seen or sagging, and who flew which plans when. Kept once the visit ends (a
/// fleet inspection, or an inspection a vehicle flew alone); a fleet inspection's is made afresh
/// while it flies (`kept: false`).
#[utoipa::path(get, path = "/fleet-inspections/{id}/report", tag = "inspection reports",
    params(("id" = String, Path, description = "The visit: a fleet inspection's id, or a solo inspection's report id ({vehicle}-{plan}-r{revision})")),
    responses(
        (status = 200, description = "The report", body = InspectionReport),
        (status = 400, description = "Not a valid id", body = ErrorBody),
        (status = 404, description = "No such fleet inspection and no report kept of it", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_report(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Value>, ApiError> {
    report_of(&state, &id).map(Json)
}

/// The report as GeoJSON: buoys (`kind` `buoy`, `status` seen/moved/new/removed), prior buoys
/// not found (`prior_buoy`), the lines, uncovered stretches and stretches of rope not seen.
#[utoipa::path(get, path = "/fleet-inspections/{id}/report.geojson", tag = "inspection reports",
    params(("id" = String, Path, description = "The visit: a fleet inspection's id, or a solo inspection's report id ({vehicle}-{plan}-r{revision})")),
    responses(
        (status = 200, description = "A GeoJSON FeatureCollection", content_type = "application/geo+json"),
        (status = 400, description = "Not a valid id", body = ErrorBody),
        (status = 404, description = "No such fleet inspection and no report kept of it", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_report_geojson(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let value = report_of(&state, &id)?;
    let report: InspectionReport = serde_json::from_value(value).map_err(|e| {
        ApiError::new(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("the kept report of {id:?} cannot be read: {e}"),
        )
    })?;
    Ok((
        [(header::CONTENT_TYPE, "application/geo+json")],
        geojson(&report).to_string(),
    )
        .into_response())
}

/// One kept visit in the list.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct ReportSummary {
    pub id: String,
    pub made_unix_s: f64,
    pub state: String,
    pub center_lat: f64,
    pub center_lon: f64,
    pub lines: usize,
    pub lines_inspected: usize,
    pub uncovered_m: f64,
    pub buoys_found: usize,
    pub buoys_missing: usize,
    /// Buoys moved or removed since the previous visit.
    pub buoys_moved: usize,
    pub buoys_removed: usize,
    pub previous_visit: Option<String>,
    pub vehicles: Vec<String>,
}

impl From<&InspectionReport> for ReportSummary {
    fn from(r: &InspectionReport) -> Self {
        use crate::farm::VisitChange;
        let changes = &r.buoys.since_previous;
        Self {
            id: r.id.clone(),
            made_unix_s: r.made_unix_s,
            state: r.state.clone(),
            center_lat: r.farm.center_lat,
            center_lon: r.farm.center_lon,
            lines: r.lines.len(),
            lines_inspected: r.lines_inspected,
            uncovered_m: r.uncovered_m,
            buoys_found: r.buoys.found,
            buoys_missing: r.buoys.missing,
            buoys_moved: changes
                .iter()
                .filter(|c| matches!(c, VisitChange::Seen { moved: true, .. }))
                .count(),
            buoys_removed: changes
                .iter()
                .filter(|c| matches!(c, VisitChange::Removed { .. }))
                .count(),
            previous_visit: r.previous_visit.clone(),
            vehicles: r.vehicles.iter().map(|v| v.vehicle_id.clone()).collect(),
        }
    }
}

/// Every kept visit report, newest first, in brief.
#[utoipa::path(get, path = "/inspection-reports", tag = "inspection reports",
    responses(
        (status = 200, description = "The kept visits", body = [ReportSummary]),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn list_reports(
    State(state): State<AppState>,
) -> Result<Json<Vec<ReportSummary>>, ApiError> {
    let kept = state
        .store
        .inspection_reports()
        .map_err(super::lookup::store_error)?;
    Ok(Json(
        kept.iter()
            .rev()
            .filter_map(|(_, v)| serde_json::from_value::<InspectionReport>(v.clone()).ok())
            .map(|r| ReportSummary::from(&r))
            .collect(),
    ))
}

/// Whether a run in `state` has ended its visit.
pub(super) fn visit_ended(state: RunState) -> bool {
    matches!(state, RunState::Completed | RunState::Stopped)
}
