//! The kinematic vehicle: a point that turns, dives and speeds up within SAM-like rate limits and
//! flies waypoint plans through the real mission manager and waypoint executor.
//!
//! `vehicle-agent run --kinematic` flies it instead of the full stack (simulator, navigation,
//! control, behaviour tree), for rehearsing the shore side: it has no sensors, so it knows its
//! position exactly and starts at once with no GPS wait, and it costs next to no CPU; it refuses
//! inspection plans, which need sidescan perception. At start it runs a demonstration plan, a
//! 20 m square at 2 m depth near the farm origin, looping until the operator sends something else.

use protocol::geo::LocalFrame;
use protocol::{
    Command, CommandAck, FarmMap, MissionPlan, MissionPut, MissionReply, MissionState,
    MissionStatus, PlanBody, Telemetry, VehicleEvent, VehicleProfile, Waypoint,
};

use autonomy::mission::{
    ArrivalTolerance, LocalPoint, MissionConfig, MissionManager, NedPosition, WaypointExecutor,
};

use crate::onboard::Onboard;
use hardware::pose::wrap_angle;
use protocol::mission::{OperatingArea, VehicleLimits};

/// Id of the demonstration plan loaded at start.
pub const DEMO_PLAN_ID: &str = "demo-square";
/// Side of the demonstration square, m.
const SQUARE_SIDE_M: f64 = 20.0;
/// Depth of the demonstration square, m.
const SQUARE_DEPTH_M: f64 = 2.0;
/// Speed of the demonstration square, m/s.
const SQUARE_SPEED_MPS: f64 = 1.0;
/// Turn-rate limit, rad/s (about an 8 m turn radius at 1 m/s, like SAM at full thrust vector).
const MAX_YAW_RATE_RADPS: f64 = 0.12;
/// Vertical speed limit, m/s.
const MAX_VERTICAL_MPS: f64 = 0.3;
/// Acceleration limit, m/s^2.
const MAX_ACCEL_MPS2: f64 = 0.5;
/// Line-of-sight lookahead along a leg, m (sam-system.md: 3 m).
const LOOKAHEAD_M: f64 = 3.0;
/// Integration step, s.
const STEP_S: f64 = 0.01;
/// Radius of the operating area around the farm origin, m.
const OPERATING_RADIUS_M: f64 = 2000.0;

/// A kinematic vehicle flying waypoint plans.
pub struct KinematicVehicle {
    id: String,
    frame: LocalFrame,
    t_s: f64,
    north_m: f64,
    east_m: f64,
    depth_m: f64,
    heading_rad: f64,
    speed_mps: f64,
    manager: MissionManager,
    executor: Option<WaypointExecutor>,
    /// Revision the executor was built for.
    executor_revision: u64,
}

impl KinematicVehicle {
    /// A vehicle at the surface near the origin, `seed` choosing where its square lies so that
    /// several vehicles do not overlap, running the demonstration square.
    pub fn new(id: &str, frame: LocalFrame, seed: u64) -> Self {
        let angle = (seed % 8) as f64 * std::f64::consts::FRAC_PI_4;
        let (cn, ce) = (30.0 * angle.cos(), 30.0 * angle.sin());
        let config = MissionConfig {
            limits: VehicleLimits::sam(),
            area: OperatingArea::radius(frame, OPERATING_RADIUS_M).ok(),
            frame,
        };
        let mut vehicle = Self {
            id: id.to_string(),
            frame,
            t_s: 0.0,
            north_m: cn - SQUARE_SIDE_M / 2.0,
            east_m: ce - SQUARE_SIDE_M / 2.0,
            depth_m: 0.0,
            heading_rad: std::f64::consts::FRAC_PI_2,
            speed_mps: 0.0,
            manager: MissionManager::new(id, config),
            executor: None,
            executor_revision: 0,
        };
        let demo = vehicle.demo_plan(cn, ce);
        vehicle.manager.put_plan(demo, "boot", 0.0);
        vehicle
            .manager
            .command(protocol::CommandKind::Start, "boot", 0.0);
        vehicle
    }

    fn demo_plan(&self, cn: f64, ce: f64) -> MissionPlan {
        let h = SQUARE_SIDE_M / 2.0;
        let corners = [(-h, h), (h, h), (h, -h), (-h, -h)];
        let waypoints = corners
            .iter()
            .map(|(dn, de)| {
                let (lat, lon) = self.frame.to_geo(cn + dn, ce + de);
                Waypoint {
                    lat,
                    lon,
                    depth_m: SQUARE_DEPTH_M,
                    speed_mps: SQUARE_SPEED_MPS,
                    sensors: vec![],
                    hold: None,
                }
            })
            .collect();
        MissionPlan {
            plan_id: DEMO_PLAN_ID.into(),
            body: PlanBody::Waypoints(waypoints),
        }
    }

    /// Heading, depth and speed set-points for this instant.
    fn setpoints(&mut self) -> (Option<f64>, f64, f64) {
        let surface = (None, 0.0, 0.0);
        if self.manager.emergency() {
            return surface;
        }
        match self.manager.state() {
            MissionState::Running => {}
            MissionState::Paused => return (None, self.depth_m, 0.0),
            _ => return surface,
        }
        if self.executor_revision != self.manager.revision() || self.executor.is_none() {
            self.executor = match (self.manager.local_plan(), self.manager.plan()) {
                (Some(local), Some(valid)) => {
                    WaypointExecutor::from_plan(local, ArrivalTolerance::default())
                        .map(|e| e.with_transit_start(LocalPoint::new(self.north_m, self.east_m)))
                        .and_then(|e| e.with_holds_from(valid.plan()))
                        .ok()
                }
                _ => None,
            };
            self.executor_revision = self.manager.revision();
        }
        let (Some(executor), Some(current)) = (&mut self.executor, self.manager.current().cloned())
        else {
            return surface;
        };
        let position = NedPosition {
            north_m: self.north_m,
            east_m: self.east_m,
            depth_m: self.depth_m,
        };
        let Ok(step) = executor.step_at(self.t_s, &position, &current) else {
            return surface;
        };
        let leg = executor.legs()[step.leg].clone();
        if step.complete {
            let _ = self.manager.complete(self.t_s);
            if self
                .manager
                .plan()
                .is_some_and(|p| p.plan().plan_id == DEMO_PLAN_ID)
            {
                self.manager
                    .command(protocol::CommandKind::Start, "demo-loop", self.t_s);
            }
            return (None, leg.depth_m, 0.0);
        }
        // Refused only while not running: nothing to report then.
        let _ = self
            .manager
            .report_progress(self.t_s, step.point.clone(), step.progress);
        if let Some(hold) = step.hold {
            // On station: stop and keep depth; drifted out: straight back to the station.
            if !hold.returning {
                return (None, leg.depth_m, 0.0);
            }
            let back = (leg.to.east_m - self.east_m).atan2(leg.to.north_m - self.north_m);
            return (Some(back), leg.depth_m, leg.speed_mps);
        }
        let heading = match leg.from {
            Some(from) if leg.length_m() > 0.0 => {
                let path = (leg.to.east_m - from.east_m).atan2(leg.to.north_m - from.north_m);
                path + (-step.cross_track_m / LOOKAHEAD_M).atan()
            }
            _ => (leg.to.east_m - self.east_m).atan2(leg.to.north_m - self.north_m),
        };
        (Some(heading), leg.depth_m, leg.speed_mps)
    }

    fn step(&mut self, dt: f64) {
        let (heading, depth, speed) = self.setpoints();
        if let Some(wanted) = heading {
            let error = wrap_angle(wanted - self.heading_rad);
            let rate = (error * 0.5).clamp(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS);
            self.heading_rad = wrap_angle(self.heading_rad + rate * dt);
        }
        self.speed_mps += (speed - self.speed_mps).clamp(-MAX_ACCEL_MPS2 * dt, MAX_ACCEL_MPS2 * dt);
        self.north_m += self.speed_mps * self.heading_rad.cos() * dt;
        self.east_m += self.speed_mps * self.heading_rad.sin() * dt;
        let dz = (depth - self.depth_m).clamp(-MAX_VERTICAL_MPS * dt, MAX_VERTICAL_MPS * dt);
        self.depth_m = (self.depth_m + dz).max(0.0);
        self.t_s += dt;
    }

    /// The mission manager, for inspection in tests.
    pub fn manager(&self) -> &MissionManager {
        &self.manager
    }
}

impl Onboard for KinematicVehicle {
    fn advance_to(&mut self, t_s: f64) {
        while self.t_s + STEP_S <= t_s {
            self.step(STEP_S);
        }
    }

    fn telemetry(&self) -> Telemetry {
        let (lat, lon) = self.frame.to_geo(self.north_m, self.east_m);
        Telemetry {
            vehicle_id: self.id.clone(),
            time_unix_s: self.t_s,
            lat,
            lon,
            north_m: self.north_m,
            east_m: self.east_m,
            depth_m: self.depth_m,
            altitude_m: None,
            heading_deg: self.heading_rad.to_degrees().rem_euclid(360.0),
            pitch_deg: 0.0,
            speed_mps: self.speed_mps,
            position_std_m: 0.0,
            mode: self.manager.mode(),
            battery_fraction: 1.0,
            bt_tip: Some("KinematicWaypoints".into()),
            // It flies no autopilot whose set-points could be shown.
            depth_setpoint_m: None,
            heading_setpoint_deg: None,
        }
    }

    fn mission_status(&self) -> MissionStatus {
        self.manager.status(self.t_s)
    }

    fn farm_map(&self) -> Option<FarmMap> {
        None
    }

    fn drain_events(&mut self) -> Vec<VehicleEvent> {
        self.manager.take_events()
    }

    fn command(&mut self, command: &Command) -> CommandAck {
        self.manager.handle_command(command, self.t_s)
    }

    fn put_plan(&mut self, put: &MissionPut) -> MissionReply {
        if matches!(put.plan.body, PlanBody::Inspection(_)) {
            return MissionReply {
                vehicle_id: self.id.clone(),
                request_id: put.request_id.clone(),
                plan_id: put.plan.plan_id.clone(),
                accepted: false,
                revision: self.manager.revision(),
                hash: self.manager.hash().map(str::to_string),
                reason: Some(
                    "this kinematic vehicle has no sidescan: it flies waypoint plans only".into(),
                ),
            };
        }
        self.manager.handle_put(put, self.t_s)
    }

    fn profile(&self) -> VehicleProfile {
        VehicleProfile {
            vehicle_id: self.id.clone(),
            origin: self.frame,
            limits: self.manager.config().limits.clone(),
            // A point with no battery model, flying waypoint plans only.
            energy: None,
            inspection: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{CommandKind, PlanPoint, VehicleMode};

    fn command(kind: CommandKind) -> Command {
        Command {
            command: kind,
            issued_by: "test".into(),
            request_id: "1".into(),
        }
    }

    fn frame() -> LocalFrame {
        LocalFrame::new(58.0, 11.0)
    }

    #[test]
    fn drives_the_demonstration_square_at_two_metres() {
        let mut v = KinematicVehicle::new("a", frame(), 0);
        let start = v.telemetry();
        v.advance_to(60.0);
        let later = v.telemetry();
        assert!(
            (later.depth_m - SQUARE_DEPTH_M).abs() < 0.05,
            "{}",
            later.depth_m
        );
        let moved = (later.north_m - start.north_m).hypot(later.east_m - start.east_m);
        assert!(moved > 10.0, "moved {moved} m");
        assert_eq!(later.mode, VehicleMode::Executing);
        // It loops: after several laps it is still running the square near the origin.
        v.advance_to(600.0);
        let t = v.telemetry();
        assert_eq!(t.mode, VehicleMode::Executing);
        assert!(t.north_m.abs() < 60.0 && t.east_m.abs() < 60.0);
    }

    #[test]
    fn flies_an_uploaded_plan_to_its_end() {
        let mut v = KinematicVehicle::new("a", frame(), 0);
        let (lat, lon) = frame().to_geo(-20.0, 40.0);
        let put = MissionPut {
            plan: MissionPlan {
                plan_id: "p".into(),
                body: PlanBody::Waypoints(vec![Waypoint {
                    lat,
                    lon,
                    depth_m: 3.0,
                    speed_mps: 1.5,
                    sensors: vec![],
                    hold: None,
                }]),
            },
            issued_by: "op".into(),
            request_id: "r".into(),
        };
        let reply = v.put_plan(&put);
        assert!(reply.accepted, "{reply:?}");
        assert_eq!(
            v.mission_status().state,
            MissionState::Running,
            "replace while running runs"
        );
        v.advance_to(200.0);
        let t = v.telemetry();
        assert_eq!(v.mission_status().state, MissionState::Completed);
        assert!((t.north_m + 20.0).hypot(t.east_m - 40.0) < 3.0, "{t:?}");
    }

    #[test]
    fn pause_holds_and_resume_continues_on_the_same_leg() {
        let mut v = KinematicVehicle::new("a", frame(), 1);
        v.advance_to(40.0);
        assert!(v.command(&command(CommandKind::Pause)).accepted);
        let paused_at = v.mission_status().paused_at.clone();
        assert!(
            matches!(paused_at, Some(PlanPoint::Waypoint { .. })),
            "{paused_at:?}"
        );
        v.advance_to(50.0);
        let held = v.telemetry();
        v.advance_to(60.0);
        let still = v.telemetry();
        assert!((held.north_m - still.north_m).hypot(held.east_m - still.east_m) < 0.01);
        assert_eq!(still.mode, VehicleMode::Paused);
        assert!(v.command(&command(CommandKind::Resume)).accepted);
        let Some(PlanPoint::Waypoint {
            leg: paused_leg, ..
        }) = paused_at
        else {
            unreachable!()
        };
        assert!(matches!(
            v.mission_status().current,
            Some(PlanPoint::Waypoint { leg, .. }) if leg == paused_leg
        ));
        v.advance_to(70.0);
        assert!(v.telemetry().speed_mps > 0.5);
    }

    #[test]
    fn abort_surfaces_and_latches_until_cleared() {
        let mut v = KinematicVehicle::new("a", frame(), 2);
        v.advance_to(20.0);
        assert!(v.command(&command(CommandKind::Abort)).accepted);
        assert_eq!(v.telemetry().mode, VehicleMode::Emergency);
        v.advance_to(40.0);
        assert_eq!(v.telemetry().depth_m, 0.0);
        assert!(!v.command(&command(CommandKind::Start)).accepted);
        assert!(v.command(&command(CommandKind::ClearEmergency)).accepted);
        assert!(v.command(&command(CommandKind::Start)).accepted);
    }
}
