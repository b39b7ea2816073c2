//! Kelpie plans to Neptus plans: a waypoint plan written as Neptus would have made it, for
//! PlanControl GET ("Download Active Plan"). [`super::plan::convert`] gives it back. Pure.

use imc::{
    Goto, Maneuver, PlanManeuver, PlanSpecification, PlanTransition, SpeedUnits, StationKeeping,
    ZUnits,
};
use protocol::{MissionPlan, PlanBody};

use super::actions::start_actions;

/// Why a Kelpie plan has no IMC form.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    #[error("plan {0:?} is a farm inspection, which has no Neptus form (it is planned on board)")]
    Inspection(String),
}

/// Neptus's timeout of an exported Goto, s (Kelpie vehicles do not time maneuvers out).
const EXPORT_TIMEOUT_S: u16 = 1000;

/// The maneuver id of waypoint `i` of a Kelpie plan, as PlanControlState names it (`wp-N`).
pub fn waypoint_maneuver_id(i: usize) -> String {
    format!("wp-{i}")
}

/// A Kelpie waypoint plan as Neptus would have made it: one Goto per waypoint (a StationKeeping
/// for a held one), `wp-N` ids, each maneuver's start actions setting the sidescan and camera
/// as its waypoint's `sensors` say.
pub fn to_spec(plan: &MissionPlan) -> Result<PlanSpecification, ExportError> {
    let PlanBody::Waypoints(waypoints) = &plan.body else {
        return Err(ExportError::Inspection(plan.plan_id.clone()));
    };
    let maneuvers = waypoints
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let data = match w.hold {
                None => Maneuver::Goto(Goto {
                    timeout: EXPORT_TIMEOUT_S,
                    lat: w.lat.to_radians(),
                    lon: w.lon.to_radians(),
                    z: w.depth_m as f32,
                    z_units: ZUnits::DEPTH,
                    speed: w.speed_mps as f32,
                    speed_units: SpeedUnits::METERS_PS,
                    roll: -1.0,
                    pitch: -1.0,
                    yaw: -1.0,
                    custom: String::new(),
                }),
                Some(hold) => Maneuver::StationKeeping(StationKeeping {
                    lat: w.lat.to_radians(),
                    lon: w.lon.to_radians(),
                    z: w.depth_m as f32,
                    z_units: ZUnits::DEPTH,
                    radius: hold.radius_m as f32,
                    duration: hold
                        .duration_s
                        .map_or(0, |d| d.round().clamp(1.0, f64::from(u16::MAX)) as u16),
                    speed: w.speed_mps as f32,
                    speed_units: SpeedUnits::METERS_PS,
                    custom: String::new(),
                }),
            };
            PlanManeuver {
                maneuver_id: waypoint_maneuver_id(i),
                data: Some(data),
                start_actions: start_actions(&w.sensors),
                end_actions: Vec::new(),
            }
        })
        .collect();
    let transitions = (1..waypoints.len())
        .map(|i| PlanTransition {
            source_man: waypoint_maneuver_id(i - 1),
            dest_man: waypoint_maneuver_id(i),
            conditions: "ManeuverIsDone".into(),
            actions: Vec::new(),
        })
        .collect();
    Ok(PlanSpecification {
        plan_id: plan.plan_id.clone(),
        description: "Kelpie waypoint plan".into(),
        start_man_id: if waypoints.is_empty() {
            String::new()
        } else {
            waypoint_maneuver_id(0)
        },
        maneuvers,
        transitions,
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::super::plan::{convert, ConvertedPlan};
    use super::*;
    use protocol::{StationHold, Waypoint};

    #[test]
    fn a_kelpie_plan_exported_for_neptus_converts_back_to_itself() {
        let plan = MissionPlan {
            plan_id: "http-plan".into(),
            body: PlanBody::Waypoints(vec![
                Waypoint {
                    lat: 58.25,
                    lon: 11.45,
                    depth_m: 2.0,
                    speed_mps: 1.5,
                    sensors: vec!["sidescan".into()],
                    hold: None,
                },
                Waypoint {
                    lat: 58.251,
                    lon: 11.451,
                    depth_m: 0.0,
                    speed_mps: 1.0,
                    sensors: vec![],
                    hold: Some(StationHold {
                        duration_s: Some(30.0),
                        radius_m: 10.0,
                    }),
                },
            ]),
        };
        let spec = to_spec(&plan).unwrap();
        assert_eq!(spec.start_man_id, "wp-0");
        assert_eq!(spec.transitions.len(), 1);
        let back = convert(&spec).unwrap();
        let (PlanBody::Waypoints(a), PlanBody::Waypoints(b)) = (&back.plan.body, &plan.body) else {
            panic!("waypoints")
        };
        for (a, b) in a.iter().zip(b) {
            assert!((a.lat - b.lat).abs() < 1e-12 && (a.lon - b.lon).abs() < 1e-12);
            assert_eq!(
                (a.depth_m, a.speed_mps, &a.sensors, a.hold),
                (b.depth_m, b.speed_mps, &b.sensors, b.hold),
                "same depth, speed, sensors and hold"
            );
        }
        assert_eq!(a.len(), b.len());
        assert_eq!(
            back.maneuver_of_waypoint,
            ConvertedPlan::from_kelpie(plan.clone()).maneuver_of_waypoint
        );
        assert!(imc::plan_md5(&spec).is_ok(), "encodable");
        let inspection = MissionPlan {
            plan_id: "farm".into(),
            body: PlanBody::Inspection(serde_json::from_value(serde_json::json!({
                "farm": {"center_lat": 58.25, "center_lon": 11.45, "heading_deg": 6.0, "lines": 2,
                         "line_length_m": 28.0, "spacing_m": 10.0, "buoys_per_line": 3,
                         "rope_depth_m": 2.0},
                "depth_m": 1.0, "speed_mps": 1.0, "standoff_m": 3.0
            }))
            .unwrap()),
        };
        assert!(matches!(
            to_spec(&inspection),
            Err(ExportError::Inspection(_))
        ));
    }
}
