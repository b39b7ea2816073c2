//! What the page reads of a vehicle besides its state: its raw sidescan detections, the farm maps
//! of earlier visits and its limits and energy figures. Read-only; nothing here is sent on.

use std::collections::BTreeMap;

use axum::extract::State;
use axum::http::StatusCode;
use axum::Json;
use protocol::{FarmMap, RawDetection};
use serde::Serialize;

use super::error::ErrorBody;
use super::lookup::{known, store_error};
use super::vehicle_id::VehicleId;
use super::{ApiError, AppState};
use crate::fleet::DETECTION_HISTORY;

/// The newest raw detections the vehicle sent, oldest first (at most 5000, kept in memory).
#[utoipa::path(get, path = "/vehicles/{id}/detections", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "Detections placed by the vehicle's estimate", body = [RawDetection]),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
    ))]
pub async fn get_detections(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<Vec<RawDetection>>, ApiError> {
    known(&state, id.as_str())?;
    Ok(Json(state.fleet.detections(id.as_str(), DETECTION_HISTORY)))
}

/// The farm map the vehicle made on one visit (one plan revision).
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct Visit {
    pub plan_id: Option<String>,
    pub revision: Option<i64>,
    /// When the map was last updated on that visit, s since the Unix epoch.
    pub time_unix_s: f64,
    pub map: FarmMap,
}

/// Every visit's farm map, oldest first (the store keeps the last map of each plan revision).
#[utoipa::path(get, path = "/vehicles/{id}/farm/visits", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "The map of each visit", body = [Visit]),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_visits(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<Vec<Visit>>, ApiError> {
    known(&state, id.as_str())?;
    let visits = state.store.farm_maps(id.as_str()).map_err(store_error)?;
    // A map stored by an older gateway that no longer reads as one is left out, not an error.
    Ok(Json(
        visits
            .into_iter()
            .filter_map(|v| {
                let map = serde_json::from_value(v.map).ok()?;
                Some(Visit {
                    plan_id: v.plan_id,
                    revision: v.revision,
                    time_unix_s: v.time_unix_s,
                    map,
                })
            })
            .collect(),
    ))
}

/// What a plan may ask of the vehicle and what its energy estimate needs, from the vehicle's
/// own configuration (the names are those of the page's vehicle model).
#[derive(Debug, Serialize, PartialEq, utoipa::ToSchema)]
pub struct Limits {
    pub vehicle_id: String,
    pub max_depth_m: f64,
    pub max_speed_mps: f64,
    pub min_speed_mps: f64,
    pub max_waypoints: usize,
    pub sensors: Vec<String>,
    pub min_hold_radius_m: f64,
    /// The energy figures; absent for a vehicle that models no energy.
    pub battery_capacity_wh: Option<f64>,
    pub hotel_power_w: Option<f64>,
    pub sensor_power_w: Option<BTreeMap<String, f64>>,
    pub drag_quadratic_n_per_mps2: Option<f64>,
    pub drag_linear_n_per_mps: Option<f64>,
    pub propulsion_efficiency: Option<f64>,
}

/// The vehicle's limits and energy figures, as it reported them.
#[utoipa::path(get, path = "/vehicles/{id}/limits", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "Limits and energy figures", body = Limits),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle, or it has not reported its limits yet", body = ErrorBody),
    ))]
pub async fn get_limits(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<Limits>, ApiError> {
    known(&state, id.as_str())?;
    let Some(profile) = state.fleet.profile(id.as_str()) else {
        return Err(ApiError::new(
            StatusCode::NOT_FOUND,
            format!(
                "vehicle {:?} has not reported its limits yet (it does every few seconds while online)",
                id.as_str()
            ),
        ));
    };
    let l = profile.limits;
    let e = profile.energy;
    Ok(Json(Limits {
        vehicle_id: profile.vehicle_id,
        max_depth_m: l.max_depth_m,
        max_speed_mps: l.max_speed_mps,
        min_speed_mps: l.min_speed_mps,
        max_waypoints: l.max_waypoints,
        sensors: l.sensors,
        min_hold_radius_m: l.min_hold_radius_m,
        battery_capacity_wh: e.as_ref().map(|e| e.battery_capacity_wh),
        hotel_power_w: e.as_ref().map(|e| e.hotel_power_w),
        sensor_power_w: e.as_ref().map(|e| e.sensor_power_w.clone()),
        drag_quadratic_n_per_mps2: e.as_ref().map(|e| e.drag_quadratic_n_per_mps2),
        drag_linear_n_per_mps: e.as_ref().map(|e| e.drag_linear_n_per_mps),
        propulsion_efficiency: e.as_ref().map(|e| e.propulsion_efficiency),
    }))
}
