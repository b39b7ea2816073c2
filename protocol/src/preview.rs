//! The plan preview: the path a vehicle would fly for a plan, worked out by the vehicle's own
//! planning code and asked for on `kelpie/v/{id}/mission/preview`. Data only; it plans nothing.

use serde::{Deserialize, Serialize};

use crate::codec::Message;
use crate::messages::{MissionPlan, Side};

/// A preview query: the plan exactly as it would be uploaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PreviewRequest {
    pub plan: MissionPlan,
    /// Chosen by the sender; echoed in the reply.
    pub request_id: String,
}

impl Message for PreviewRequest {
    const KIND: &'static str = "preview_request";
}

/// What the vehicle is doing along a stretch of its path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PathSegmentKind {
    /// Going somewhere (to the farm, a waypoint, a run-in onto a line).
    Transit,
    /// At or near the surface for a GPS fix (standing or under way).
    GpsFix,
    /// The circuit round the farm that maps it.
    Survey,
    /// Along a farm line on one side.
    Line,
    /// The 180-degree turn from one pass onto the next.
    Turn,
    /// Back home.
    Return,
    /// Floating up at the end.
    Surface,
}

/// A WGS-84 position, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LatLon {
    pub lat: f64,
    pub lon: f64,
}

/// One stretch of the previewed path, all of one kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PathPiece {
    pub segment: PathSegmentKind,
    /// The farm line of a `line` stretch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub line: Option<usize>,
    /// The side of the line a `line` stretch runs on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub side: Option<Side>,
    /// The leg of a waypoint plan (0 is the transit to the first waypoint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<usize>,
    pub points: Vec<LatLon>,
}

/// Where the path stops for a surface fix, with a name for the operator (`home fix`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PathFix {
    pub name: String,
    pub lat: f64,
    pub lon: f64,
}

/// The path a plan would be flown along from where the vehicle is now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PlanPreview {
    pub plan_id: String,
    /// [`MissionPlan::content_hash`] of the previewed plan, so the page can tell the preview
    /// belongs to the plan it uploads.
    pub hash: String,
    /// Horizontal length of the path, m.
    pub length_m: f64,
    /// Vehicle time from start to completion, fixes and waits included, s.
    pub estimated_duration_s: f64,
    pub pieces: Vec<PathPiece>,
    pub fixes: Vec<PathFix>,
}

/// Why a vehicle gave no preview.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum RefusalKind {
    /// The plan is not one the vehicle would accept (the reason names the field).
    Invalid,
    /// This vehicle cannot preview (it flies nothing the planning code could replay).
    Unsupported,
    /// The plan would not finish within the preview's horizon.
    TooLong,
}

/// A preview refused, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PreviewRefusal {
    pub kind: RefusalKind,
    /// The plan field at fault, as the upload's validation names it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    pub reason: String,
}

/// The vehicle's answer to a [`PreviewRequest`]: a preview or a refusal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct PreviewReply {
    pub vehicle_id: String,
    pub request_id: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preview: Option<PlanPreview>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refusal: Option<PreviewRefusal>,
}

impl Message for PreviewReply {
    const KIND: &'static str = "preview_reply";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};
    use crate::messages::{PlanBody, Waypoint};

    #[test]
    fn a_preview_and_a_refusal_round_trip() {
        let plan = MissionPlan {
            plan_id: "p".into(),
            body: PlanBody::Waypoints(vec![Waypoint {
                lat: 58.0,
                lon: 11.0,
                depth_m: 1.0,
                speed_mps: 1.0,
                sensors: vec![],
                hold: None,
            }]),
        };
        let request = PreviewRequest {
            plan: plan.clone(),
            request_id: "r".into(),
        };
        assert_eq!(decode::<PreviewRequest>(&encode(&request)), Ok(request));
        let reply = PreviewReply {
            vehicle_id: "v".into(),
            request_id: "r".into(),
            preview: Some(PlanPreview {
                plan_id: "p".into(),
                hash: plan.content_hash(),
                length_m: 12.5,
                estimated_duration_s: 40.0,
                pieces: vec![PathPiece {
                    segment: PathSegmentKind::Line,
                    line: Some(1),
                    side: Some(Side::Port),
                    leg: None,
                    points: vec![LatLon { lat: 1.0, lon: 2.0 }],
                }],
                fixes: vec![PathFix {
                    name: "home fix".into(),
                    lat: 1.0,
                    lon: 2.0,
                }],
            }),
            refusal: None,
        };
        let json = serde_json::to_value(&reply).expect("json");
        assert_eq!(json["preview"]["pieces"][0]["segment"], "line");
        assert!(json["preview"]["pieces"][0].get("leg").is_none(), "{json}");
        assert_eq!(decode::<PreviewReply>(&encode(&reply)), Ok(reply));
        let refused = PreviewReply {
            vehicle_id: "v".into(),
            request_id: "r".into(),
            preview: None,
            refusal: Some(PreviewRefusal {
                kind: RefusalKind::Invalid,
                field: Some("waypoints[0].depth_m".into()),
                reason: "too deep".into(),
            }),
        };
        assert_eq!(decode::<PreviewReply>(&encode(&refused)), Ok(refused));
    }
}
