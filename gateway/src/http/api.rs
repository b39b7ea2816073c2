//! The read side of the shore API: the fleet, farm maps, tracks, mission revisions and the
//! audit trail. Commanding lives in `commands`.

use std::collections::BTreeMap;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::Json;
use protocol::mission::{validate, VehicleLimits};
use protocol::{FarmMap, MissionPlan, VehicleEvent};
use serde::Deserialize;
use serde_json::{json, Value};

use super::error::ErrorBody;
use super::lookup::{known, query_of, store_error, unknown_vehicle};
use super::vehicle_id::VehicleId;
use super::{ApiError, AppState};
use crate::fleet::VehicleView;
use crate::store::{AuditEntry, MissionRecord};

/// Most audit entries one `GET /api/events` returns.
pub const MAX_EVENTS_PAGE: usize = 5000;

/// Every vehicle ever seen, sorted by id.
#[utoipa::path(get, path = "/vehicles", tag = "fleet",
    responses((status = 200, description = "Every vehicle ever seen", body = [VehicleView])))]
pub async fn list_vehicles(State(state): State<AppState>) -> Json<Vec<VehicleView>> {
    Json(state.fleet.views())
}

/// One vehicle.
#[utoipa::path(get, path = "/vehicles/{id}", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "The vehicle", body = VehicleView),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
    ))]
pub async fn get_vehicle(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<VehicleView>, ApiError> {
    state
        .fleet
        .view(id.as_str())
        .map(Json)
        .ok_or_else(|| unknown_vehicle(id.as_str()))
}

/// The vehicle's latest events (the newest 1000, oldest first), each once and in order: those
/// raised while the link was down arrive by replay when it returns.
#[utoipa::path(get, path = "/vehicles/{id}/events", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "Its events, oldest first", body = [VehicleEvent]),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
    ))]
pub async fn get_vehicle_events(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<Vec<VehicleEvent>>, ApiError> {
    state
        .fleet
        .events(id.as_str())
        .map(Json)
        .ok_or_else(|| unknown_vehicle(id.as_str()))
}

/// `?format=` of the farm map.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct FarmQuery {
    /// `json` (default) or `geojson`.
    pub format: Option<String>,
}

/// The farm as the vehicle has mapped it: buoys (with covariance), lines and the rope fit.
#[utoipa::path(get, path = "/vehicles/{id}/farm", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]"), FarmQuery),
    responses(
        (status = 200, description = "The map (a GeoJSON FeatureCollection with format=geojson)", body = FarmMap),
        (status = 400, description = "Not a valid vehicle id, or an unknown format", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
    ))]
pub async fn get_farm(
    State(state): State<AppState>,
    id: VehicleId,
    query: Result<Query<FarmQuery>, QueryRejection>,
) -> Result<Json<Value>, ApiError> {
    let query = query_of(query)?;
    let id = id.as_str();
    known(&state, id)?;
    let map = state.fleet.map(id).unwrap_or_else(|| FarmMap {
        vehicle_id: id.to_string(),
        ..Default::default()
    });
    match query.format.as_deref() {
        None | Some("json") => Ok(Json(serde_json::to_value(map).unwrap_or(Value::Null))),
        Some("geojson") => Ok(Json(farm_geojson(&map))),
        Some(other) => Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            format!(
                "format {} is not known (json, geojson)",
                super::vehicle_id::shown(other)
            ),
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

/// Every vehicle's recent track for the browser, `(lat, lon)` points oldest first.
#[utoipa::path(get, path = "/tracks", tag = "fleet",
    responses((status = 200, description = "Vehicle id to its recent [lat, lon] points",
        body = BTreeMap<String, Vec<[f64; 2]>>)))]
pub async fn get_tracks(State(state): State<AppState>) -> Json<BTreeMap<String, Vec<[f64; 2]>>> {
    Json(state.fleet.tracks())
}

/// `?since=` of the stored track.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct TrackQuery {
    /// Only points at or after this time, seconds since the Unix epoch.
    pub since: Option<f64>,
}

/// The durable, downsampled track: `[[time_unix_s, lat, lon, depth_m], ...]`.
#[utoipa::path(get, path = "/vehicles/{id}/track", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]"), TrackQuery),
    responses(
        (status = 200, description = "[time_unix_s, lat, lon, depth_m] points, one per 2 m moved and at least one per 5 s", body = Vec<[f64; 4]>),
        (status = 400, description = "Not a valid vehicle id, or a malformed query", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_stored_track(
    State(state): State<AppState>,
    id: VehicleId,
    query: Result<Query<TrackQuery>, QueryRejection>,
) -> Result<Json<Vec<[f64; 4]>>, ApiError> {
    let query = query_of(query)?;
    known(&state, id.as_str())?;
    state
        .store
        .track(id.as_str(), query.since.unwrap_or(0.0))
        .map(Json)
        .map_err(store_error)
}

/// Every mission revision the vehicle accepted, oldest first.
#[utoipa::path(get, path = "/vehicles/{id}/missions", tag = "fleet",
    params(("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]")),
    responses(
        (status = 200, description = "Accepted revisions", body = [MissionRecord]),
        (status = 400, description = "Not a valid vehicle id", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_missions(
    State(state): State<AppState>,
    id: VehicleId,
) -> Result<Json<Vec<MissionRecord>>, ApiError> {
    known(&state, id.as_str())?;
    state
        .store
        .missions(Some(id.as_str()))
        .map(Json)
        .map_err(store_error)
}

/// Paging of the audit trail.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct EventsQuery {
    /// Only entries about this vehicle.
    pub vehicle: Option<String>,
    /// Only entries with a larger id.
    pub after: Option<i64>,
    /// At most this many entries (default 500, at most 5000).
    pub limit: Option<usize>,
}

/// The audit trail, oldest first: who asked what of which vehicle, and what came of it.
#[utoipa::path(get, path = "/events", tag = "audit", params(EventsQuery),
    responses(
        (status = 200, description = "Audit entries", body = [AuditEntry]),
        (status = 400, description = "A query parameter of the wrong type", body = ErrorBody),
        (status = 503, description = "The store failed", body = ErrorBody),
    ))]
pub async fn get_events(
    State(state): State<AppState>,
    query: Result<Query<EventsQuery>, QueryRejection>,
) -> Result<Json<Vec<AuditEntry>>, ApiError> {
    let query = query_of(query)?;
    let limit = query.limit.unwrap_or(500).min(MAX_EVENTS_PAGE);
    state
        .store
        .audit_trail(query.vehicle.as_deref(), query.after.unwrap_or(0), limit)
        .map(Json)
        .map_err(store_error)
}

/// Check a plan against the vehicle's limits and the operating area before it is sent: 422
/// naming the field at fault.
pub fn check_plan(plan: &MissionPlan) -> Result<(), ApiError> {
    validate(plan, &VehicleLimits::sam(), None)
        .map(|_| ())
        .map_err(|e| {
            ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()).with_field(e.field)
        })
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
            coverage: Vec::new(),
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
}
