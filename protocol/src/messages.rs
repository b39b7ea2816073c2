//! The messages of the Kelpie key space. Positions on the wire are WGS-84 degrees (`lat`, `lon`)
//! plus the local NED frame in metres from the farm origin where that helps the reader.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::codec::Message;

/// What the vehicle is doing, as the operator sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum VehicleMode {
    /// No plan running; holding or drifting at the surface.
    #[default]
    Idle,
    /// Running a plan (waypoints or an inspection, line following included).
    Executing,
    /// A plan is paused and can be resumed from where it stopped.
    Paused,
    /// Emergency surfacing or surfaced after an emergency; latched until cleared.
    Emergency,
}

/// `kelpie/v/{id}/telemetry`: pose, velocities, mode and health at 10 Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Telemetry {
    pub vehicle_id: String,
    /// Vehicle clock, seconds since the Unix epoch (simulated time in simulation).
    pub time_unix_s: f64,
    pub lat: f64,
    pub lon: f64,
    /// Local frame position, metres north and east of the farm origin.
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    /// Altitude above the seabed; `None` when the altimeter or DVL has no bottom lock.
    pub altitude_m: Option<f64>,
    /// Heading clockwise from north, 0-360.
    pub heading_deg: f64,
    pub pitch_deg: f64,
    pub speed_mps: f64,
    /// One-sigma horizontal position uncertainty of the estimate.
    pub position_std_m: f64,
    pub mode: VehicleMode,
    pub battery_fraction: f64,
    /// The name of the deepest running behaviour-tree node, if any.
    pub bt_tip: Option<String>,
    /// The depth the autopilot is holding or making for; `None` with the controllers off
    /// (at the surface, idle or surfacing). Absent in telemetry from older vehicles.
    #[serde(default)]
    pub depth_setpoint_m: Option<f64>,
    /// The heading the autopilot is steering, 0-360; `None` when it steers none (holding,
    /// drifting at the surface).
    #[serde(default)]
    pub heading_setpoint_deg: Option<f64>,
}

impl Message for Telemetry {
    const KIND: &'static str = "telemetry";
}

/// Lifecycle of the vehicle's current plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum MissionState {
    /// No plan loaded.
    #[default]
    None,
    /// Plan loaded, waiting for start.
    Ready,
    Running,
    Paused,
    /// Ended by the operator's stop.
    Stopped,
    Completed,
    /// Ended by an abort or an emergency.
    Aborted,
}

/// A point in a plan: which leg or line, and how far along it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum PlanPoint {
    /// Leg `leg` of a waypoint plan (from waypoint `leg` to `leg + 1`; 0 is the transit to the first).
    Waypoint { leg: usize, along_m: f64 },
    /// A farm line being inspected on one side.
    Line {
        line: usize,
        side: Side,
        along_m: f64,
    },
    /// A named phase of the inspection that is not a line (transit, circling, return).
    Phase { name: String },
}

/// Side of a rope or of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Port,
    Starboard,
}

/// `kelpie/v/{id}/mission/status`: published on change and at 1 Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MissionStatus {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    pub plan_id: Option<String>,
    /// Revision of the accepted plan; increases with every accepted plan.
    pub revision: u64,
    /// [`MissionPlan::content_hash`] of the accepted plan.
    pub hash: Option<String>,
    pub state: MissionState,
    /// Fraction of the plan done, 0-1.
    pub progress: f64,
    pub current: Option<PlanPoint>,
    /// Where the plan paused; set while paused.
    pub paused_at: Option<PlanPoint>,
}

impl Message for MissionStatus {
    const KIND: &'static str = "mission_status";
}

/// A buoy as the vehicle has mapped it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct BuoyEstimate {
    pub id: usize,
    pub lat: f64,
    pub lon: f64,
    pub north_m: f64,
    pub east_m: f64,
    /// Covariance of (north, east) in m^2.
    pub cov_ne_m2: [[f64; 2]; 2],
    /// Number of detections supporting it.
    pub count: usize,
    /// When the sidescan last saw it (the latest detection that lies on it); absent from older
    /// vehicles.
    #[serde(default)]
    pub last_seen_unix_s: Option<f64>,
}

/// An end of a mapped line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MapPoint {
    pub lat: f64,
    pub lon: f64,
    pub north_m: f64,
    pub east_m: f64,
}

/// A farm line (rope between buoys) as mapped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LineEstimate {
    pub id: usize,
    pub start: MapPoint,
    pub end: MapPoint,
    pub heading_deg: f64,
    /// One-sigma lateral uncertainty of the line's position.
    pub lateral_std_m: f64,
    pub buoy_ids: Vec<usize>,
}

/// The current RANSAC fit of the rope being followed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RopeFit {
    pub start: MapPoint,
    pub end: MapPoint,
    pub inlier_ratio: f64,
    pub detections: usize,
}

/// `kelpie/v/{id}/map`: the farm as the vehicle has mapped it, at 1 Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FarmMap {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    pub buoys: Vec<BuoyEstimate>,
    pub lines: Vec<LineEstimate>,
    pub rope_fit: Option<RopeFit>,
    /// What the sidescan saw of each line side this plan has passed along; absent from older
    /// vehicles.
    #[serde(default)]
    pub coverage: Vec<SideCoverage>,
}

/// One side of one line as the vehicle's passes along it saw it: where along the line the
/// sidescan detected the rope on that side at the standoff. The shore's inspection report is
/// made from these (the track alone cannot say: the vehicle's estimate drifts metres from the
/// rope it follows by sonar).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct SideCoverage {
    /// The line's index in the prior's layout (as in [`PlanPoint::Line`]).
    pub line: usize,
    /// The side of the rope the vehicle passed along (looking from the line's start to its end).
    pub side: Side,
    /// The line's length as the vehicle's line model has it, m.
    pub length_m: f64,
    /// Stretches where the rope was seen, `[from, to]` m from the line's start, ascending and
    /// apart.
    pub seen_m: Vec<[f64; 2]>,
    /// The pass along this side has ended (its stretches are final).
    pub passed: bool,
    /// How far the rope seen on this pass lies at most from the straight line between where it
    /// was seen at the pass's two ends, m: a rope that sags or bows in the current.
    pub bow_m: Option<f64>,
}

impl Message for FarmMap {
    const KIND: &'static str = "map";
}

/// How much an event matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    Info,
    Warning,
    Error,
    Critical,
}

/// `kelpie/v/{id}/events`: emergencies, faults, transitions and command outcomes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct VehicleEvent {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    pub severity: Severity,
    /// Short machine-readable category: `emergency`, `fault`, `transition`, `command`, ...
    pub category: String,
    pub text: String,
}

impl Message for VehicleEvent {
    const KIND: &'static str = "event";
}

/// Status of one behaviour-tree node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum NodeStatus {
    Idle,
    Running,
    Success,
    Failure,
}

/// One node of a behaviour-tree snapshot, in depth-first order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct BtNode {
    pub name: String,
    pub depth: usize,
    pub status: NodeStatus,
}

/// `kelpie/v/{id}/bt`: the behaviour tree after a tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct BtSnapshot {
    pub vehicle_id: String,
    pub time_unix_s: f64,
    pub nodes: Vec<BtNode>,
}

impl Message for BtSnapshot {
    const KIND: &'static str = "bt";
}

/// Operator commands answered on `kelpie/v/{id}/cmd`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum CommandKind {
    Start,
    Stop,
    Pause,
    Resume,
    /// Emergency surface.
    Abort,
    /// Clear a latched emergency once the operator has dealt with it.
    ClearEmergency,
}

impl CommandKind {
    /// Parse the command's wire name (`"start"`, `"pause"`, ...).
    pub fn from_name(name: &str) -> Option<Self> {
        serde_json::from_value(serde_json::Value::String(name.to_string())).ok()
    }

    /// The command's wire name.
    pub fn name(self) -> &'static str {
        match self {
            CommandKind::Start => "start",
            CommandKind::Stop => "stop",
            CommandKind::Pause => "pause",
            CommandKind::Resume => "resume",
            CommandKind::Abort => "abort",
            CommandKind::ClearEmergency => "clear_emergency",
        }
    }
}

/// A command query sent to `kelpie/v/{id}/cmd`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Command {
    pub command: CommandKind,
    /// Who issued it (operator and shore station), for the audit trail.
    pub issued_by: String,
    /// Chosen by the sender; echoed in the ack.
    pub request_id: String,
}

impl Message for Command {
    const KIND: &'static str = "command";
}

/// The vehicle's reply to a [`Command`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct CommandAck {
    pub vehicle_id: String,
    pub request_id: String,
    pub command: CommandKind,
    pub accepted: bool,
    /// Why it was refused, or what it did.
    pub reason: Option<String>,
    /// The vehicle's mode after the command.
    pub mode: VehicleMode,
}

impl Message for CommandAck {
    const KIND: &'static str = "command_ack";
}

/// One waypoint of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Waypoint {
    pub lat: f64,
    pub lon: f64,
    pub depth_m: f64,
    pub speed_mps: f64,
    /// Sensors to run on the leg to this waypoint (e.g. `"sidescan"`).
    #[serde(default)]
    pub sensors: Vec<String>,
    /// Station keeping here before the plan moves on (Neptus's StationKeeping). Absent in
    /// plain waypoint plans, whose JSON and content hash are unchanged by this field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hold: Option<StationHold>,
}

/// Hold station at a waypoint: once the vehicle has reached it, stay within `radius_m` of it
/// for `duration_s`, going back whenever it drifts farther out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct StationHold {
    /// How long to hold, counted from arrival while the plan runs; absent holds until the
    /// operator stops or replaces the plan (Neptus's duration 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Farther than this from the waypoint the vehicle goes back to it.
    pub radius_m: f64,
}

/// The operator's belief about a farm, the subject of an inspection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FarmPrior {
    /// Centre of the farm.
    pub center_lat: f64,
    pub center_lon: f64,
    /// Direction of the lines, clockwise from north.
    pub heading_deg: f64,
    pub lines: usize,
    pub line_length_m: f64,
    pub spacing_m: f64,
    pub buoys_per_line: usize,
    pub rope_depth_m: f64,
}

/// An inspection of a farm: find it from the prior, map it, follow its lines (every line, or
/// the vehicle's share of a fleet inspection) on both sides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct InspectionPlan {
    pub farm: FarmPrior,
    /// Depth to run at while following lines.
    pub depth_m: f64,
    pub speed_mps: f64,
    /// Horizontal distance kept from the rope.
    pub standoff_m: f64,
    /// Which of the prior's lines (0-based, in `FarmPrior::layout` order) this vehicle follows,
    /// on both sides; absent means all. A fleet inspection gives each vehicle its share; the
    /// whole farm is still found and mapped. Absent in single-vehicle plans, whose JSON and
    /// content hash are unchanged by this field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lines: Option<Vec<usize>>,
    /// Depth of the way in to the farm and the way back, m; absent means the vehicle's own
    /// transit depth. A fleet inspection gives vehicles whose ways cross different depths, so
    /// they pass over and under each other. Absent in single-vehicle plans, whose JSON and
    /// content hash are unchanged by this field.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transit_depth_m: Option<f64>,
}

/// What a plan asks the vehicle to do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlanBody {
    Waypoints(Vec<Waypoint>),
    Inspection(InspectionPlan),
}

/// A mission plan as the operator uploads it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MissionPlan {
    pub plan_id: String,
    #[serde(flatten)]
    pub body: PlanBody,
}

impl MissionPlan {
    /// SHA-256 (hex) of the plan's canonical JSON: the same plan always gives the same hash, so
    /// the operator can check that the vehicle runs exactly the plan that was sent.
    pub fn content_hash(&self) -> String {
        let canonical = serde_json::to_vec(self).unwrap_or_default();
        let digest = Sha256::digest(&canonical);
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// A plan query sent to `kelpie/v/{id}/mission`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MissionPut {
    pub plan: MissionPlan,
    pub issued_by: String,
    pub request_id: String,
}

impl Message for MissionPut {
    const KIND: &'static str = "mission_put";
}

/// The vehicle's answer to a [`MissionPut`]: accepted whole, or rejected with the old plan kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct MissionReply {
    pub vehicle_id: String,
    pub request_id: String,
    pub plan_id: String,
    pub accepted: bool,
    /// Revision given to the plan when accepted; the current revision when rejected.
    pub revision: u64,
    pub hash: Option<String>,
    pub reason: Option<String>,
}

impl Message for MissionReply {
    const KIND: &'static str = "mission_reply";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode, DecodeError};

    fn telemetry() -> Telemetry {
        Telemetry {
            vehicle_id: "sam-1".into(),
            time_unix_s: 1_700_000_000.25,
            lat: 58.25,
            lon: 11.45,
            north_m: 3.5,
            east_m: -2.0,
            depth_m: 2.0,
            altitude_m: Some(13.0),
            heading_deg: 90.0,
            pitch_deg: -1.0,
            speed_mps: 1.2,
            position_std_m: 0.4,
            mode: VehicleMode::Executing,
            battery_fraction: 0.9,
            bt_tip: Some("FollowLine".into()),
            depth_setpoint_m: Some(2.0),
            heading_setpoint_deg: None,
        }
    }

    fn plan() -> MissionPlan {
        MissionPlan {
            plan_id: "p1".into(),
            body: PlanBody::Waypoints(vec![Waypoint {
                lat: 58.25,
                lon: 11.45,
                depth_m: 2.0,
                speed_mps: 1.0,
                sensors: vec!["sidescan".into()],
                hold: None,
            }]),
        }
    }

    #[test]
    fn every_message_round_trips() {
        let t = telemetry();
        assert_eq!(decode::<Telemetry>(&encode(&t)), Ok(t));
        let s = MissionStatus {
            vehicle_id: "a".into(),
            time_unix_s: 1.0,
            plan_id: Some("p".into()),
            revision: 3,
            hash: Some("ab".into()),
            state: MissionState::Paused,
            progress: 0.5,
            current: Some(PlanPoint::Line {
                line: 1,
                side: Side::Port,
                along_m: 12.5,
            }),
            paused_at: Some(PlanPoint::Waypoint {
                leg: 2,
                along_m: 1.0,
            }),
        };
        assert_eq!(decode::<MissionStatus>(&encode(&s)), Ok(s));
        let c = Command {
            command: CommandKind::Pause,
            issued_by: "op".into(),
            request_id: "r1".into(),
        };
        assert_eq!(decode::<Command>(&encode(&c)), Ok(c));
        let a = CommandAck {
            vehicle_id: "a".into(),
            request_id: "r1".into(),
            command: CommandKind::Pause,
            accepted: false,
            reason: Some("no plan".into()),
            mode: VehicleMode::Idle,
        };
        assert_eq!(decode::<CommandAck>(&encode(&a)), Ok(a));
        let m = MissionPut {
            plan: plan(),
            issued_by: "op".into(),
            request_id: "r2".into(),
        };
        assert_eq!(decode::<MissionPut>(&encode(&m)), Ok(m));
        let e = VehicleEvent {
            vehicle_id: "a".into(),
            time_unix_s: 2.0,
            severity: Severity::Critical,
            category: "emergency".into(),
            text: "leak".into(),
        };
        assert_eq!(decode::<VehicleEvent>(&encode(&e)), Ok(e));
        let map = FarmMap {
            vehicle_id: "a".into(),
            buoys: vec![BuoyEstimate {
                id: 0,
                lat: 1.0,
                lon: 2.0,
                north_m: 3.0,
                east_m: 4.0,
                cov_ne_m2: [[0.1, 0.0], [0.0, 0.1]],
                count: 12,
                last_seen_unix_s: Some(3.5),
            }],
            ..FarmMap::default()
        };
        assert_eq!(decode::<FarmMap>(&encode(&map)), Ok(map));
        let bt = BtSnapshot {
            vehicle_id: "a".into(),
            time_unix_s: 0.0,
            nodes: vec![BtNode {
                name: "Root".into(),
                depth: 0,
                status: NodeStatus::Running,
            }],
        };
        assert_eq!(decode::<BtSnapshot>(&encode(&bt)), Ok(bt));
    }

    #[test]
    fn a_hold_is_optional_and_leaves_plain_plans_unchanged() {
        let plain = serde_json::to_value(plan()).expect("serializes");
        assert!(plain["waypoints"][0].get("hold").is_none(), "{plain}");
        let old_json = r#"{"plan_id": "p1", "waypoints": [{"lat": 58.25, "lon": 11.45,
            "depth_m": 2.0, "speed_mps": 1.0, "sensors": ["sidescan"]}]}"#;
        let old: MissionPlan = serde_json::from_str(old_json).expect("old plans still parse");
        assert_eq!(old, plan());
        assert_eq!(old.content_hash(), plan().content_hash());
        let mut held = plan();
        if let PlanBody::Waypoints(w) = &mut held.body {
            w[0].hold = Some(StationHold {
                duration_s: Some(20.0),
                radius_m: 10.0,
            });
        }
        let json = serde_json::to_value(&held).expect("serializes");
        assert_eq!(json["waypoints"][0]["hold"]["duration_s"], 20.0);
        let back: MissionPlan = serde_json::from_value(json).expect("parses");
        assert_eq!(back, held);
        assert_ne!(held.content_hash(), plan().content_hash());
        let forever: StationHold =
            serde_json::from_str(r#"{"radius_m": 5}"#).expect("no duration: until stopped");
        assert_eq!(forever.duration_s, None);
    }

    #[test]
    fn plan_body_uses_the_http_shape() {
        let json = serde_json::to_value(plan()).expect("serializes");
        assert!(json.get("waypoints").is_some(), "{json}");
        assert_eq!(json["plan_id"], "p1");
    }

    #[test]
    fn telemetry_and_buoys_from_older_vehicles_have_no_setpoints_or_last_seen() {
        let mut value: serde_json::Value =
            serde_json::from_slice(&encode(&telemetry())).expect("json");
        let fields = value.as_object_mut().expect("object");
        fields.remove("depth_setpoint_m");
        fields.remove("heading_setpoint_deg");
        let bytes = serde_json::to_vec(&value).expect("json");
        let old = decode::<Telemetry>(&bytes).expect("older telemetry decodes");
        assert_eq!(old.depth_setpoint_m, None);
        assert_eq!(old.heading_setpoint_deg, None);
        let buoy: BuoyEstimate = serde_json::from_str(
            r#"{"id": 0, "lat": 1, "lon": 2, "north_m": 3, "east_m": 4,
                "cov_ne_m2": [[1, 0], [0, 1]], "count": 2}"#,
        )
        .expect("older buoy parses");
        assert_eq!(buoy.last_seen_unix_s, None);
    }

    #[test]
    fn unknown_extra_fields_are_tolerated() {
        let mut value: serde_json::Value =
            serde_json::from_slice(&encode(&telemetry())).expect("json");
        value["added_by_a_newer_vehicle"] = serde_json::json!({"x": 1});
        let bytes = serde_json::to_vec(&value).expect("json");
        assert_eq!(decode::<Telemetry>(&bytes), Ok(telemetry()));
    }

    #[test]
    fn bad_or_foreign_json_is_rejected_with_the_reason() {
        assert!(matches!(
            decode::<Telemetry>(b"{not json"),
            Err(DecodeError::Json(_))
        ));
        assert_eq!(
            decode::<Telemetry>(b"[1,2]"),
            Err(DecodeError::NotAnObject("an array"))
        );
        assert_eq!(
            decode::<Telemetry>(br#"{"lat": 1}"#),
            Err(DecodeError::MissingSchema)
        );
        assert_eq!(
            decode::<Telemetry>(br#"{"schema": 99, "kind": "telemetry"}"#),
            Err(DecodeError::SchemaVersion {
                expected: 1,
                found: 99
            })
        );
        let ack = encode(&Command {
            command: CommandKind::Stop,
            issued_by: "x".into(),
            request_id: "1".into(),
        });
        assert_eq!(
            decode::<Telemetry>(&ack),
            Err(DecodeError::WrongKind {
                expected: "telemetry",
                found: "command".into()
            })
        );
        let err = decode::<Telemetry>(br#"{"schema": 1, "kind": "telemetry", "lat": "north"}"#)
            .unwrap_err();
        assert!(
            matches!(
                err,
                DecodeError::Invalid {
                    kind: "telemetry",
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            err.to_string().contains("invalid telemetry message"),
            "{err}"
        );
    }

    #[test]
    fn command_names_parse() {
        for c in [
            CommandKind::Start,
            CommandKind::Stop,
            CommandKind::Pause,
            CommandKind::Resume,
            CommandKind::Abort,
        ] {
            assert_eq!(CommandKind::from_name(c.name()), Some(c));
        }
        assert_eq!(CommandKind::from_name("explode"), None);
    }

    #[test]
    fn plan_hash_is_stable_and_content_sensitive() {
        let a = plan();
        let mut b = plan();
        assert_eq!(a.content_hash(), b.content_hash());
        if let PlanBody::Waypoints(w) = &mut b.body {
            w[0].depth_m = 2.5;
        }
        assert_ne!(a.content_hash(), b.content_hash());
        assert_eq!(a.content_hash().len(), 64);
    }

    /// A single-vehicle inspection written before fleet inspections (no `lines`) parses, and
    /// writes back byte for byte, so its content hash is what it always was.
    #[test]
    fn an_inspection_without_its_share_of_lines_keeps_its_json_and_hash() {
        let text = r#"{"plan_id":"i","inspection":{"farm":{"center_lat":58.25,"center_lon":11.45,"heading_deg":6.0,"lines":4,"line_length_m":28.0,"spacing_m":10.0,"buoys_per_line":3,"rope_depth_m":2.0},"depth_m":1.5,"speed_mps":1.0,"standoff_m":3.0}}"#;
        let plan: MissionPlan = serde_json::from_str(text).expect("plan");
        let PlanBody::Inspection(ins) = &plan.body else {
            panic!("an inspection");
        };
        assert_eq!(ins.lines, None);
        assert_eq!(ins.transit_depth_m, None);
        assert_eq!(serde_json::to_string(&plan).expect("json"), text);
        let mut share = plan.clone();
        if let PlanBody::Inspection(ins) = &mut share.body {
            ins.lines = Some(vec![2, 3]);
        }
        let json = serde_json::to_string(&share).expect("json");
        assert!(json.contains(r#""lines":[2,3]"#), "{json}");
        assert_eq!(
            serde_json::from_str::<MissionPlan>(&json).expect("back"),
            share
        );
        assert_ne!(share.content_hash(), plan.content_hash());
    }

    /// A fleet inspection's transit depth is written only when given, and changes the hash.
    #[test]
    fn a_transit_depth_is_written_when_given_and_changes_the_hash() {
        let text = r#"{"plan_id":"i","inspection":{"farm":{"center_lat":58.25,"center_lon":11.45,"heading_deg":6.0,"lines":4,"line_length_m":28.0,"spacing_m":10.0,"buoys_per_line":3,"rope_depth_m":2.0},"depth_m":1.5,"speed_mps":1.0,"standoff_m":3.0,"lines":[1]}}"#;
        let plan: MissionPlan = serde_json::from_str(text).expect("plan");
        assert_eq!(serde_json::to_string(&plan).expect("json"), text);
        let mut deep = plan.clone();
        if let PlanBody::Inspection(ins) = &mut deep.body {
            ins.transit_depth_m = Some(3.0);
        }
        let json = serde_json::to_string(&deep).expect("json");
        assert!(json.contains(r#""transit_depth_m":3.0"#), "{json}");
        assert_eq!(
            serde_json::from_str::<MissionPlan>(&json).expect("back"),
            deep
        );
        assert_ne!(deep.content_hash(), plan.content_hash());
    }

    /// The page hashes the plan it sends; the vehicle hashes the plan it parsed. A coordinate a
    /// map click gave (here one serde_json's fast float parser reads one bit off) must come
    /// through as the same double, or the operator is told the vehicle runs another plan.
    #[test]
    fn a_plan_parses_to_the_very_coordinates_it_was_written_with() {
        let text = r#"{"plan_id":"p","waypoints":[{"lat":58.251430148000644,"lon":11.450961828231812,"depth_m":2.0,"speed_mps":1.0,"sensors":["sidescan"]}]}"#;
        let plan: MissionPlan = serde_json::from_str(text).expect("plan");
        let PlanBody::Waypoints(w) = &plan.body else {
            panic!("a waypoint plan");
        };
        assert_eq!(w[0].lat.to_bits(), 58.251430148000644f64.to_bits());
        assert_eq!(serde_json::to_string(&plan).expect("json"), text);
    }
}
