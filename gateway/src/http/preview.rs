//! `POST /api/plans/preview?vehicle=ID`: the path a plan would be flown along, asked of the
//! vehicle (its own planning code answers on `mission/preview`), as GeoJSON. Never plans here.

use std::time::Duration;

use axum::extract::rejection::{JsonRejection, QueryRejection};
use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::Json;
use protocol::keys::Topic;
use protocol::{
    decode, encode, MissionPlan, PathSegmentKind, PlanPreview, PreviewReply, PreviewRequest,
    RefusalKind,
};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

use super::api::check_plan;
use super::audit::json_error;
use super::error::ErrorBody;
use super::lookup::{known, offline_vehicle, query_of};
use super::vehicle_id::VehicleId;
use super::{ApiError, AppState};
use crate::vehicle_query::{ask_vehicle, AskError};

/// How long a vehicle has to work out a preview (a long inspection takes it a second or two).
pub const PREVIEW_TIMEOUT: Duration = Duration::from_secs(15);

/// `?vehicle=` of the preview.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PreviewQuery {
    /// The vehicle whose planning code previews the plan, from where it is now.
    pub vehicle: Option<String>,
}

/// The previewed path as the page draws it.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct PreviewBody {
    pub plan_id: String,
    /// The plan's content hash (what the vehicle would report after accepting it).
    pub hash: String,
    /// Horizontal length of the path, m.
    pub length_m: f64,
    /// Vehicle time from start to completion, fixes included, s.
    pub estimated_duration_s: f64,
    /// GeoJSON FeatureCollection: LineStrings with `properties.segment` (`transit`, `gps_fix`,
    /// `survey`, `line` with `line` and `side`, `turn`, `return`, `surface`; waypoint legs carry
    /// `leg`), and Points `{"segment": "gps_fix", "name"}` where the vehicle fixes at the surface.
    #[schema(value_type = Object)]
    pub path: Value,
}

/// The path the vehicle would fly for a plan, worked out by its own planning code.
#[utoipa::path(post, path = "/plans/preview", tag = "fleet",
    params(PreviewQuery),
    request_body = MissionPlan,
    responses(
        (status = 200, description = "The path, its length and duration", body = PreviewBody),
        (status = 400, description = "No or a bad vehicle id, or malformed JSON", body = ErrorBody),
        (status = 401, description = "Missing or wrong bearer token", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
        (status = 409, description = "Vehicle offline", body = ErrorBody),
        (status = 415, description = "Body not declared JSON", body = ErrorBody),
        (status = 422, description = "The plan breaks a limit (field names it), as an upload would be refused, or does not finish", body = ErrorBody),
        (status = 501, description = "The vehicle cannot preview plans", body = ErrorBody),
        (status = 502, description = "Link failure or a bad answer from the vehicle", body = ErrorBody),
        (status = 504, description = "The vehicle did not answer in time", body = ErrorBody),
    ),
    security(("bearer" = []))
)]
pub async fn post_preview(
    State(state): State<AppState>,
    query: Result<Query<PreviewQuery>, QueryRejection>,
    body: Result<Json<Value>, JsonRejection>,
) -> Result<Json<PreviewBody>, ApiError> {
    let query = query_of(query)?;
    let Some(id) = query.vehicle else {
        return Err(ApiError::new(
            StatusCode::BAD_REQUEST,
            "which vehicle should preview the plan? give ?vehicle=ID",
        )
        .with_field("vehicle"));
    };
    let id = VehicleId::parse(&id).map_err(|e| e.with_field("vehicle"))?;
    let plan = plan_of(body)?;
    check_plan(&plan)?;
    known(&state, id.as_str())?;
    if !state.fleet.is_online(id.as_str()) {
        return Err(offline_vehicle(id.as_str()));
    }
    let request = PreviewRequest {
        plan,
        request_id: format!("{:016x}", rand::random::<u64>()),
    };
    let bytes = ask_vehicle(
        &state.session,
        id.as_str(),
        Topic::Preview,
        encode(&request),
        PREVIEW_TIMEOUT,
    )
    .await
    .map_err(ask_error)?;
    let reply: PreviewReply = decode(&bytes).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_GATEWAY,
            format!("vehicle answered with a bad preview: {e}"),
        )
    })?;
    match (reply.preview, reply.refusal) {
        (Some(preview), _) => Ok(Json(body_of(&preview))),
        (None, Some(refusal)) => {
            let status = match refusal.kind {
                RefusalKind::Invalid | RefusalKind::TooLong => StatusCode::UNPROCESSABLE_ENTITY,
                RefusalKind::Unsupported => StatusCode::NOT_IMPLEMENTED,
            };
            let error = ApiError::new(status, refusal.reason);
            Err(match refusal.field {
                Some(field) => error.with_field(field),
                None => error,
            })
        }
        (None, None) => Err(ApiError::new(
            StatusCode::BAD_GATEWAY,
            "vehicle answered with neither a preview nor a refusal",
        )),
    }
}

/// The body as a plan: a JSON object of the upload's shape, or 400/415/422 naming what is wrong.
fn plan_of(body: Result<Json<Value>, JsonRejection>) -> Result<MissionPlan, ApiError> {
    let Json(body) = body.map_err(json_error)?;
    if !body.is_object() {
        return Err(ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            "request body: expected a JSON object (a plan)",
        ));
    }
    serde_json::from_value(body).map_err(|e| {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("request body: {e}"),
        )
    })
}

fn ask_error(e: AskError) -> ApiError {
    let status = match e {
        AskError::BadId(_) => StatusCode::NOT_FOUND,
        AskError::Link(_) => StatusCode::BAD_GATEWAY,
        AskError::Timeout { .. } => StatusCode::GATEWAY_TIMEOUT,
    };
    ApiError::new(status, e.to_string())
}

fn segment_name(kind: PathSegmentKind) -> Value {
    serde_json::to_value(kind).unwrap_or(Value::Null)
}

/// The vehicle's preview as the page's GeoJSON: one LineString per stretch, one Point per fix.
pub fn body_of(preview: &PlanPreview) -> PreviewBody {
    let lines = preview.pieces.iter().map(|piece| {
        let mut properties = json!({ "segment": segment_name(piece.segment) });
        if let Some(line) = piece.line {
            properties["line"] = json!(line);
        }
        if let Some(side) = piece.side {
            properties["side"] = serde_json::to_value(side).unwrap_or(Value::Null);
        }
        if let Some(leg) = piece.leg {
            properties["leg"] = json!(leg);
        }
        let coordinates: Vec<[f64; 2]> = piece.points.iter().map(|p| [p.lon, p.lat]).collect();
        json!({
            "type": "Feature",
            "geometry": {"type": "LineString", "coordinates": coordinates},
            "properties": properties,
        })
    });
    let fixes = preview.fixes.iter().map(|fix| {
        json!({
            "type": "Feature",
            "geometry": {"type": "Point", "coordinates": [fix.lon, fix.lat]},
            "properties": {"segment": "gps_fix", "name": fix.name},
        })
    });
    PreviewBody {
        plan_id: preview.plan_id.clone(),
        hash: preview.hash.clone(),
        length_m: preview.length_m,
        estimated_duration_s: preview.estimated_duration_s,
        path: json!({
            "type": "FeatureCollection",
            "features": lines.chain(fixes).collect::<Vec<_>>(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{LatLon, PathFix, PathPiece, Side};

    #[test]
    fn a_preview_becomes_line_strings_by_segment_and_fix_points() {
        let preview = PlanPreview {
            plan_id: "p".into(),
            hash: "h".into(),
            length_m: 10.0,
            estimated_duration_s: 20.0,
            pieces: vec![PathPiece {
                segment: PathSegmentKind::Line,
                line: Some(1),
                side: Some(Side::Starboard),
                leg: None,
                points: vec![
                    LatLon {
                        lat: 58.0,
                        lon: 11.0,
                    },
                    LatLon {
                        lat: 58.1,
                        lon: 11.1,
                    },
                ],
            }],
            fixes: vec![PathFix {
                name: "home fix".into(),
                lat: 58.0,
                lon: 11.0,
            }],
        };
        let body = body_of(&preview);
        let features = body.path["features"].as_array().expect("features");
        assert_eq!(features.len(), 2);
        assert_eq!(
            features[0]["properties"],
            json!({"segment": "line", "line": 1, "side": "starboard"})
        );
        assert_eq!(
            features[0]["geometry"]["coordinates"],
            json!([[11.0, 58.0], [11.1, 58.1]])
        );
        assert_eq!(
            features[1]["properties"],
            json!({"segment": "gps_fix", "name": "home fix"})
        );
        assert_eq!(features[1]["geometry"]["type"], "Point");
    }
}
