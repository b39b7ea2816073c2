//! Set-up shared by the mission and tree specifications: the two test sites, waypoints and plans
//! placed in a site's local frame, a mission manager with SAM's limits, and a stand-in for
//! guidance. Each test file keeps only what is particular to what it specifies.
#![allow(dead_code)] // each test binary uses its own part of this

use autonomy::mission::{LocalPoint, MissionConfig, MissionManager, NedPosition};
use protocol::geo::LocalFrame;
use protocol::mission::VehicleLimits;
use protocol::{FarmPrior, InspectionPlan, MissionPlan, PlanBody, Waypoint};

/// Small algae farm origin (sam-system.md).
pub fn algae_farm() -> LocalFrame {
    LocalFrame::new(58.250833, 11.450283)
}

/// Kristineberg test site origin (sam-system.md).
pub fn kristineberg() -> LocalFrame {
    LocalFrame::new(58.249721, 11.44624)
}

/// A waypoint `north_m`, `east_m` from the frame's origin at 2 m and 1 m/s, no sensors, no hold;
/// change what a test is about with struct update syntax.
pub fn waypoint(frame: &LocalFrame, north_m: f64, east_m: f64) -> Waypoint {
    let (lat, lon) = frame.to_geo(north_m, east_m);
    Waypoint {
        lat,
        lon,
        depth_m: 2.0,
        speed_mps: 1.0,
        sensors: vec![],
        hold: None,
    }
}

/// A waypoint plan through `points` (north, east in metres) of the frame.
pub fn waypoint_plan(frame: &LocalFrame, plan_id: &str, points: &[(f64, f64)]) -> MissionPlan {
    MissionPlan {
        plan_id: plan_id.into(),
        body: PlanBody::Waypoints(
            points
                .iter()
                .map(|&(north_m, east_m)| waypoint(frame, north_m, east_m))
                .collect(),
        ),
    }
}

/// Where a farm lies and how it is laid out, in the frame of a test site.
pub struct FarmLayout {
    pub center_north_m: f64,
    pub center_east_m: f64,
    pub lines: usize,
    pub line_length_m: f64,
    pub spacing_m: f64,
}

/// An inspection of a north-running farm at 2 m, 1 m/s, 3 m stand-off, three buoys a line.
pub fn inspection_plan(frame: &LocalFrame, plan_id: &str, farm: FarmLayout) -> MissionPlan {
    let (center_lat, center_lon) = frame.to_geo(farm.center_north_m, farm.center_east_m);
    MissionPlan {
        plan_id: plan_id.into(),
        body: PlanBody::Inspection(InspectionPlan {
            farm: FarmPrior {
                center_lat,
                center_lon,
                heading_deg: 0.0,
                lines: farm.lines,
                line_length_m: farm.line_length_m,
                spacing_m: farm.spacing_m,
                buoys_per_line: 3,
                rope_depth_m: 2.0,
            },
            depth_m: 2.0,
            speed_mps: 1.0,
            standoff_m: 3.0,
            lines: None,
            transit_depth_m: None,
        }),
    }
}

/// A mission manager for `sam-1` with SAM's limits and no operating area.
pub fn manager(frame: LocalFrame) -> MissionManager {
    MissionManager::new(
        "sam-1",
        MissionConfig {
            limits: VehicleLimits::sam(),
            area: None,
            frame,
        },
    )
}

/// Moves a point toward a target at a fixed speed: a stand-in for guidance, not a vehicle model.
pub fn move_toward(position: &mut NedPosition, target: LocalPoint, speed_mps: f64, dt_s: f64) {
    let (dn, de) = (
        target.north_m - position.north_m,
        target.east_m - position.east_m,
    );
    let distance_m = dn.hypot(de);
    let step_m = (speed_mps * dt_s).min(distance_m);
    if distance_m > 0.0 {
        position.north_m += dn / distance_m * step_m;
        position.east_m += de / distance_m * step_m;
    }
}
