//! Neptus plans to Kelpie plans: a PlanSpecification's Goto, FollowPath and StationKeeping
//! maneuvers, followed through their transitions from `start_man_id`, become a waypoint plan (a
//! StationKeeping is a waypoint with a hold), their payload actions the waypoints' `sensors`
//! (`actions`); `export` goes the other way. Pure conversion; it never stores or sends anything.

use std::collections::{BTreeMap, BTreeSet};

use imc::{Goto, Maneuver, PlanSpecification, SpeedUnits, StationKeeping, ZUnits};
use protocol::geo::LocalFrame;
use protocol::mission::VehicleLimits;
use protocol::{MissionPlan, PlanBody, StationHold, Waypoint};

use super::actions::{ActionError, Payloads, Place};
use super::export::waypoint_maneuver_id;

/// An RPM speed as the Neptus console shows it: 1.5 m/s per 1000 rpm (its fixed conversion, the
/// same for every vehicle; its "Go here" sends 1000 rpm labelled "S=1.50 m/s"). The bridge flies
/// what the console shows rather than SAM's propeller curve (2.5 m/s at 1525 rpm), which would
/// fly that "1.50 m/s" at 1.64.
pub const MPS_PER_RPM: f64 = 1.5 / 1000.0;
/// Speed taken as 100 % when a maneuver gives its speed in percent: the vehicle's speed limit.
pub const FULL_SPEED_MPS: f64 = protocol::mission::SAM_MAX_SPEED_MPS;

/// Why a Neptus plan cannot become a Kelpie plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("plan {plan_id:?} has no maneuvers")]
    NoManeuvers { plan_id: String },
    #[error("start maneuver {id:?} is not in the plan")]
    UnknownStart { id: String },
    #[error("transition from {from:?} goes to {to:?}, which is not in the plan")]
    UnknownTarget { from: String, to: String },
    #[error("the plan returns to maneuver {id:?}; Kelpie plans must end (no loops)")]
    Loop { id: String },
    #[error("maneuver {id:?} is empty")]
    EmptyManeuver { id: String },
    #[error("maneuver {id:?}: z in units {units} is not supported (use DEPTH)")]
    ZUnits { id: String, units: u8 },
    #[error("maneuver {id:?}: speed units {units} are not supported (use m/s, RPM or %)")]
    SpeedUnits { id: String, units: u8 },
    #[error("maneuver {id:?}: {what} {value} is not valid")]
    BadValue {
        id: String,
        what: &'static str,
        value: f64,
    },
    #[error("maneuver {id:?}: a FollowPath needs at least one point")]
    EmptyPath { id: String },
    #[error("maneuver {id:?}: station radius {radius_m} m is below the vehicle's smallest, {min_m} m (its arrival tolerance)")]
    StationRadius {
        id: String,
        radius_m: f64,
        min_m: f64,
    },
    #[error("{0}")]
    Action(#[from] ActionError),
}

/// A converted plan with, for each waypoint, the Neptus maneuver it came from, so the vehicle's
/// progress (leg k = transit to waypoint k) can be reported with Neptus's maneuver ids.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvertedPlan {
    pub plan: MissionPlan,
    /// (maneuver_id, IMC maneuver type) of each waypoint, in order.
    pub maneuver_of_waypoint: Vec<(String, u16)>,
    /// What the plan asked that does not apply to a Kelpie vehicle (accepted, not carried out).
    pub notes: Vec<String>,
}

impl ConvertedPlan {
    /// The Neptus maneuver of leg `leg` of the waypoint plan.
    pub fn maneuver_of_leg(&self, leg: usize) -> Option<&(String, u16)> {
        self.maneuver_of_waypoint
            .get(leg)
            .or(self.maneuver_of_waypoint.last())
    }

    /// A plan made in Kelpie (the HTTP API), named as `export::to_spec` writes it: waypoint N is
    /// maneuver `wp-N`, a Goto, or a StationKeeping when it holds.
    pub fn from_kelpie(plan: MissionPlan) -> Self {
        let maneuver_of_waypoint = match &plan.body {
            PlanBody::Waypoints(w) => w
                .iter()
                .enumerate()
                .map(|(i, w)| {
                    let kind = if w.hold.is_some() {
                        <StationKeeping as imc::MessageType>::ID
                    } else {
                        <Goto as imc::MessageType>::ID
                    };
                    (waypoint_maneuver_id(i), kind)
                })
                .collect(),
            PlanBody::Inspection(_) => Vec::new(),
        };
        Self {
            plan,
            maneuver_of_waypoint,
            notes: Vec::new(),
        }
    }

    /// The Kelpie sensors on during leg `leg`.
    pub fn sensors_of_leg(&self, leg: usize) -> &[String] {
        match &self.plan.body {
            PlanBody::Waypoints(w) => w.get(leg).map_or(&[], |w| w.sensors.as_slice()),
            PlanBody::Inspection(_) => &[],
        }
    }
}

fn finite(id: &str, what: &'static str, value: f64) -> Result<f64, PlanError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(PlanError::BadValue {
            id: id.to_string(),
            what,
            value,
        })
    }
}

fn speed_mps(id: &str, speed: f32, units: SpeedUnits) -> Result<f64, PlanError> {
    let speed = finite(id, "speed", f64::from(speed))?;
    let mps = match units {
        SpeedUnits::METERS_PS => speed,
        SpeedUnits::RPM => speed * MPS_PER_RPM,
        SpeedUnits::PERCENTAGE => speed / 100.0 * FULL_SPEED_MPS,
        other => {
            return Err(PlanError::SpeedUnits {
                id: id.to_string(),
                units: other.0,
            })
        }
    };
    if mps <= 0.0 {
        return Err(PlanError::BadValue {
            id: id.to_string(),
            what: "speed",
            value: speed,
        });
    }
    Ok(mps)
}

/// Depth of a maneuver's z; `None` for z_units NONE (keep the previous depth).
fn depth_m(id: &str, z: f32, units: ZUnits) -> Result<Option<f64>, PlanError> {
    let z = finite(id, "z", f64::from(z))?;
    match units {
        ZUnits::DEPTH => Ok(Some(z)),
        ZUnits::NONE => Ok(None),
        other => Err(PlanError::ZUnits {
            id: id.to_string(),
            units: other.0,
        }),
    }
}

fn position_deg(id: &str, lat_rad: f64, lon_rad: f64) -> Result<(f64, f64), PlanError> {
    let lat = finite(id, "lat", lat_rad)?.to_degrees();
    let lon = finite(id, "lon", lon_rad)?.to_degrees();
    if !(-90.0..=90.0).contains(&lat) {
        return Err(PlanError::BadValue {
            id: id.to_string(),
            what: "lat (deg)",
            value: lat,
        });
    }
    Ok((lat, lon))
}

/// A StationKeeping's hold: IMC's `duration` 0 means until stopped.
fn station_hold(id: &str, radius: f32, duration_s: u16) -> Result<StationHold, PlanError> {
    let radius_m = finite(id, "radius", f64::from(radius))?;
    let min_m = VehicleLimits::sam().min_hold_radius_m;
    if radius_m < min_m {
        return Err(PlanError::StationRadius {
            id: id.to_string(),
            radius_m,
            min_m,
        });
    }
    Ok(StationHold {
        duration_s: (duration_s > 0).then_some(f64::from(duration_s)),
        radius_m,
    })
}

/// The waypoints of one maneuver. `depth` carries the previous depth for z_units NONE.
fn waypoints_of(
    id: &str,
    maneuver: &Maneuver,
    depth: &mut f64,
) -> Result<Vec<Waypoint>, PlanError> {
    let mut set_depth = |z: Option<f64>| {
        if let Some(z) = z {
            *depth = z;
        }
        *depth
    };
    match maneuver {
        Maneuver::Goto(g) => {
            let (lat, lon) = position_deg(id, g.lat, g.lon)?;
            Ok(vec![Waypoint {
                lat,
                lon,
                depth_m: set_depth(depth_m(id, g.z, g.z_units)?),
                speed_mps: speed_mps(id, g.speed, g.speed_units)?,
                sensors: Vec::new(),
                hold: None,
            }])
        }
        // Go to the station at `speed`, then hold within `radius` for `duration` s (0: until
        // the plan is stopped), at the surface (z 0) or the depth given.
        Maneuver::StationKeeping(s) => {
            let (lat, lon) = position_deg(id, s.lat, s.lon)?;
            Ok(vec![Waypoint {
                lat,
                lon,
                depth_m: set_depth(depth_m(id, s.z, s.z_units)?),
                speed_mps: speed_mps(id, s.speed, s.speed_units)?,
                sensors: Vec::new(),
                hold: Some(station_hold(id, s.radius, s.duration)?),
            }])
        }
        Maneuver::FollowPath(f) => {
            if f.points.is_empty() {
                return Err(PlanError::EmptyPath { id: id.to_string() });
            }
            let (lat, lon) = position_deg(id, f.lat, f.lon)?;
            let base = set_depth(depth_m(id, f.z, f.z_units)?);
            let speed = speed_mps(id, f.speed, f.speed_units)?;
            let frame = LocalFrame::new(lat, lon);
            f.points
                .iter()
                .map(|p| {
                    let north = finite(id, "point x", f64::from(p.x))?;
                    let east = finite(id, "point y", f64::from(p.y))?;
                    let down = finite(id, "point z", f64::from(p.z))?;
                    let (lat, lon) = frame.to_geo(north, east);
                    Ok(Waypoint {
                        lat,
                        lon,
                        depth_m: base + down,
                        speed_mps: speed,
                        sensors: Vec::new(),
                        hold: None,
                    })
                })
                .collect()
        }
    }
}

/// Convert a Neptus plan: start at `start_man_id` (the first maneuver when empty), follow the
/// first transition out of each maneuver until none is left.
pub fn convert(spec: &PlanSpecification) -> Result<ConvertedPlan, PlanError> {
    let first = spec
        .maneuvers
        .first()
        .ok_or_else(|| PlanError::NoManeuvers {
            plan_id: spec.plan_id.clone(),
        })?;
    let by_id: BTreeMap<&str, &imc::PlanManeuver> = spec
        .maneuvers
        .iter()
        .map(|m| (m.maneuver_id.as_str(), m))
        .collect();
    let start = if spec.start_man_id.is_empty() {
        first.maneuver_id.as_str()
    } else {
        spec.start_man_id.as_str()
    };
    let mut current = *by_id.get(start).ok_or_else(|| PlanError::UnknownStart {
        id: start.to_string(),
    })?;
    let mut visited = BTreeSet::new();
    let mut waypoints = Vec::new();
    let mut maneuver_of_waypoint = Vec::new();
    let mut depth = 0.0;
    let mut payloads = Payloads::new();
    payloads.apply(&spec.start_actions, Place::PlanStart)?;
    loop {
        let id = current.maneuver_id.as_str();
        if !visited.insert(id) {
            return Err(PlanError::Loop { id: id.to_string() });
        }
        let maneuver = current
            .data
            .as_ref()
            .ok_or_else(|| PlanError::EmptyManeuver { id: id.to_string() })?;
        payloads.apply(&current.start_actions, |index| Place::ManeuverStart {
            maneuver: id.to_string(),
            index,
        })?;
        let sensors = payloads.sensors();
        for mut w in waypoints_of(id, maneuver, &mut depth)? {
            w.sensors = sensors.clone();
            waypoints.push(w);
            maneuver_of_waypoint.push((id.to_string(), maneuver.id()));
        }
        payloads.apply(&current.end_actions, |index| Place::ManeuverEnd {
            maneuver: id.to_string(),
            index,
        })?;
        let Some(next) = spec.transitions.iter().find(|t| t.source_man == id) else {
            break;
        };
        payloads.apply(&next.actions, |index| Place::Transition {
            from: id.to_string(),
            to: next.dest_man.clone(),
            index,
        })?;
        current = *by_id
            .get(next.dest_man.as_str())
            .ok_or_else(|| PlanError::UnknownTarget {
                from: id.to_string(),
                to: next.dest_man.clone(),
            })?;
    }
    payloads.apply(&spec.end_actions, Place::PlanEnd)?;
    Ok(ConvertedPlan {
        plan: MissionPlan {
            plan_id: spec.plan_id.clone(),
            body: PlanBody::Waypoints(waypoints),
        },
        maneuver_of_waypoint,
        notes: payloads.into_notes(),
    })
}

/// A one-maneuver plan, for a PlanControl START that carries a maneuver instead of a plan id.
pub fn single_maneuver_plan(plan_id: &str, maneuver: Maneuver) -> PlanSpecification {
    PlanSpecification {
        plan_id: plan_id.to_string(),
        start_man_id: "1".into(),
        maneuvers: vec![imc::PlanManeuver {
            maneuver_id: "1".into(),
            data: Some(maneuver),
            ..Default::default()
        }],
        ..Default::default()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use imc::{FollowPath, Goto, PathPoint, PlanManeuver, PlanTransition, StationKeeping};

    pub(crate) fn goto(lat: f64, lon: f64, depth: f32) -> Maneuver {
        Maneuver::Goto(Goto {
            timeout: 1000,
            lat: lat.to_radians(),
            lon: lon.to_radians(),
            z: depth,
            z_units: ZUnits::DEPTH,
            speed: 1.2,
            speed_units: SpeedUnits::METERS_PS,
            roll: -1.0,
            pitch: -1.0,
            yaw: -1.0,
            custom: String::new(),
        })
    }

    pub(crate) fn spec(plan_id: &str, maneuvers: Vec<(&str, Maneuver)>) -> PlanSpecification {
        let transitions = maneuvers
            .windows(2)
            .map(|w| PlanTransition {
                source_man: w[0].0.into(),
                dest_man: w[1].0.into(),
                conditions: "ManeuverIsDone".into(),
                actions: vec![],
            })
            .collect();
        PlanSpecification {
            plan_id: plan_id.into(),
            start_man_id: maneuvers
                .first()
                .map(|m| m.0.to_string())
                .unwrap_or_default(),
            maneuvers: maneuvers
                .into_iter()
                .map(|(id, m)| PlanManeuver {
                    maneuver_id: id.into(),
                    data: Some(m),
                    ..Default::default()
                })
                .collect(),
            transitions,
            ..Default::default()
        }
    }

    fn waypoints(c: &ConvertedPlan) -> &[Waypoint] {
        match &c.plan.body {
            PlanBody::Waypoints(w) => w,
            PlanBody::Inspection(_) => panic!("not waypoints"),
        }
    }

    #[test]
    fn two_gotos_become_two_waypoints_in_transition_order() {
        let mut s = spec(
            "two",
            vec![
                ("a", goto(58.25, 11.45, 2.0)),
                ("b", goto(58.26, 11.46, 3.0)),
            ],
        );
        // Declared out of order: only the transitions decide.
        s.maneuvers.reverse();
        let c = convert(&s).unwrap();
        let w = waypoints(&c);
        assert_eq!(c.plan.plan_id, "two");
        assert_eq!(w.len(), 2);
        assert!((w[0].lat - 58.25).abs() < 1e-12 && (w[1].lon - 11.46).abs() < 1e-12);
        assert_eq!((w[0].depth_m, w[1].depth_m), (2.0, 3.0));
        assert!((w[0].speed_mps - 1.2).abs() < 1e-6);
        assert_eq!(
            c.maneuver_of_waypoint,
            vec![("a".into(), 450), ("b".into(), 450)]
        );
        assert_eq!(c.maneuver_of_leg(7), Some(&("b".to_string(), 450)));
    }

    #[test]
    fn follow_path_points_are_metre_offsets_and_station_keeping_is_a_held_waypoint() {
        let path = Maneuver::FollowPath(FollowPath {
            lat: 58.25_f64.to_radians(),
            lon: 11.45_f64.to_radians(),
            z: 2.0,
            z_units: ZUnits::DEPTH,
            speed: 1000.0,
            speed_units: SpeedUnits::RPM,
            points: vec![
                PathPoint {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                PathPoint {
                    x: 100.0,
                    y: 50.0,
                    z: 1.0,
                },
            ],
            ..Default::default()
        });
        let station = Maneuver::StationKeeping(StationKeeping {
            lat: 58.3_f64.to_radians(),
            lon: 11.5_f64.to_radians(),
            z: 0.0,
            z_units: ZUnits::DEPTH,
            radius: 10.0,
            duration: 60,
            speed: 50.0,
            speed_units: SpeedUnits::PERCENTAGE,
            custom: String::new(),
        });
        let c = convert(&spec("p", vec![("path", path), ("sk", station)])).unwrap();
        let w = waypoints(&c);
        assert_eq!(w.len(), 3);
        let (n, e) = LocalFrame::new(58.25, 11.45).to_local(w[1].lat, w[1].lon);
        assert!(
            (n - 100.0).abs() < 1e-6 && (e - 50.0).abs() < 1e-6,
            "{n} {e}"
        );
        assert_eq!(w[1].depth_m, 3.0);
        assert!(
            (w[0].speed_mps - 1.5).abs() < 1e-9,
            "1000 rpm is the 1.5 m/s the Neptus console shows"
        );
        assert!((w[2].speed_mps - 0.5 * FULL_SPEED_MPS).abs() < 1e-9);
        assert_eq!(c.maneuver_of_waypoint[2], ("sk".into(), 461));
        assert_eq!((w[0].hold, w[1].hold), (None, None));
        assert_eq!(
            w[2].hold,
            Some(StationHold {
                duration_s: Some(60.0),
                radius_m: 10.0
            })
        );
        assert_eq!(w[2].depth_m, 0.0, "z 0 in DEPTH holds at the surface");
    }

    fn station(radius: f32, duration: u16, z: f32, z_units: ZUnits) -> Maneuver {
        Maneuver::StationKeeping(StationKeeping {
            lat: 58.3_f64.to_radians(),
            lon: 11.5_f64.to_radians(),
            z,
            z_units,
            radius,
            duration,
            speed: 1.0,
            speed_units: SpeedUnits::METERS_PS,
            custom: String::new(),
        })
    }

    #[test]
    fn station_keeping_for_duration_0_holds_until_stopped_at_the_depth_given() {
        let c = convert(&spec(
            "sk",
            vec![
                ("go", goto(58.25, 11.45, 4.0)),
                ("sk", station(20.0, 0, 0.0, ZUnits::NONE)),
                ("deep", station(15.0, 30, 6.0, ZUnits::DEPTH)),
            ],
        ))
        .unwrap();
        let w = waypoints(&c);
        let forever = w[1].hold.expect("a hold");
        assert_eq!(forever.duration_s, None, "IMC duration 0 is unlimited");
        assert_eq!(forever.radius_m, 20.0);
        assert_eq!(w[1].depth_m, 4.0, "z_units NONE keeps the Goto's depth");
        assert_eq!(w[2].depth_m, 6.0);
        assert_eq!(w[2].hold.and_then(|h| h.duration_s), Some(30.0));
        // The converted plan is one the vehicle accepts.
        assert!(protocol::mission::validate(&c.plan, &VehicleLimits::sam(), None).is_ok());
    }

    #[test]
    fn a_station_radius_inside_the_arrival_tolerance_or_not_finite_is_refused() {
        let min_m = VehicleLimits::sam().min_hold_radius_m;
        let err = convert(&spec(
            "r",
            vec![("sk", station(1.0, 20, 0.0, ZUnits::DEPTH))],
        ))
        .unwrap_err();
        assert_eq!(
            err,
            PlanError::StationRadius {
                id: "sk".into(),
                radius_m: 1.0,
                min_m
            }
        );
        assert!(err.to_string().contains("station radius 1 m"), "{err}");
        assert!(matches!(
            convert(&spec(
                "n",
                vec![("sk", station(f32::NAN, 20, 0.0, ZUnits::DEPTH))]
            )),
            Err(PlanError::BadValue { what: "radius", .. })
        ));
        assert!(matches!(
            convert(&spec(
                "a",
                vec![("sk", station(10.0, 20, 3.0, ZUnits::ALTITUDE))]
            )),
            Err(PlanError::ZUnits { units: 2, .. })
        ));
    }

    /// The start actions Neptus puts in a LAUV plan's maneuvers (every payload of the vehicle
    /// type, each with all its maneuver settings).
    pub(crate) fn lauv_payloads(sidescan: bool) -> Vec<imc::Message> {
        let set = |entity: &str, params: &[(&str, &str)]| {
            imc::Message::SetEntityParameters(imc::SetEntityParameters {
                name: entity.into(),
                params: params
                    .iter()
                    .map(|(n, v)| imc::EntityParameter {
                        name: (*n).into(),
                        value: (*v).into(),
                    })
                    .collect(),
            })
        };
        vec![
            set(
                "Sidescan",
                &[
                    ("Active", if sidescan { "true" } else { "false" }),
                    ("Frequency", "770"),
                    ("Range", "30"),
                ],
            ),
            set("LBL", &[("Active", "false")]),
            set("Camera", &[("Active", "true")]),
        ]
    }

    #[test]
    fn neptus_payload_start_actions_become_each_waypoint_s_sensors() {
        let mut s = spec(
            "survey",
            vec![
                ("1", goto(58.25, 11.45, 2.0)),
                ("2", goto(58.26, 11.46, 2.0)),
            ],
        );
        s.maneuvers[0].start_actions = lauv_payloads(true);
        s.maneuvers[1].start_actions = lauv_payloads(false);
        let c = convert(&s).expect("a LAUV plan is accepted");
        let w = waypoints(&c);
        assert_eq!(w[0].sensors, vec!["sidescan", "camera"]);
        assert_eq!(w[1].sensors, vec!["camera"]);
        assert!(
            c.notes.iter().any(|n| n.contains("Sidescan Frequency")),
            "{:?}",
            c.notes
        );
        assert!(
            c.notes.iter().any(|n| n.starts_with("LBL")),
            "{:?}",
            c.notes
        );
        assert!(protocol::mission::validate(&c.plan, &VehicleLimits::sam(), None).is_ok());
        // An action that would make the plan unsafe is refused, naming where it is.
        s.maneuvers[1].end_actions = vec![imc::Message::Abort(imc::Abort {})];
        let err = convert(&s).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("maneuver \"2\" end action 0 (Abort)"),
            "{err}"
        );
    }

    #[test]
    fn bad_plans_are_rejected_with_the_reason() {
        assert!(matches!(
            convert(&spec("e", vec![])),
            Err(PlanError::NoManeuvers { .. })
        ));
        let mut looped = spec(
            "l",
            vec![("a", goto(58.0, 11.0, 1.0)), ("b", goto(58.1, 11.0, 1.0))],
        );
        looped.transitions.push(PlanTransition {
            source_man: "b".into(),
            dest_man: "a".into(),
            ..Default::default()
        });
        assert_eq!(convert(&looped), Err(PlanError::Loop { id: "a".into() }));
        let mut dangling = spec("d", vec![("a", goto(58.0, 11.0, 1.0))]);
        dangling.transitions.push(PlanTransition {
            source_man: "a".into(),
            dest_man: "zz".into(),
            ..Default::default()
        });
        assert!(matches!(
            convert(&dangling),
            Err(PlanError::UnknownTarget { .. })
        ));
        let mut alt = goto(58.0, 11.0, 5.0);
        if let Maneuver::Goto(g) = &mut alt {
            g.z_units = ZUnits::ALTITUDE;
        }
        assert!(matches!(
            convert(&spec("z", vec![("a", alt)])),
            Err(PlanError::ZUnits { units: 2, .. })
        ));
        let mut nan = goto(58.0, 11.0, 1.0);
        if let Maneuver::Goto(g) = &mut nan {
            g.lat = f64::NAN;
        }
        assert!(matches!(
            convert(&spec("n", vec![("a", nan)])),
            Err(PlanError::BadValue { .. })
        ));
        let mut start = spec("s", vec![("a", goto(58.0, 11.0, 1.0))]);
        start.start_man_id = "nope".into();
        assert!(matches!(
            convert(&start),
            Err(PlanError::UnknownStart { .. })
        ));
    }
}
