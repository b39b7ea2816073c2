//! The walking-skeleton vehicle: a kinematic point that drives a small square at 2 m depth near the
//! farm origin and obeys start, stop, pause, resume and abort.
//!
//! It exists so the shore, the link and the browser have a vehicle to show before the full stack
//! (simulator, navigation, control, behaviour tree) drives `vehicle-agent run`. It never claims to
//! run an uploaded plan: plans are rejected with the reason.

use protocol::geo::LocalFrame;
use protocol::{
    Command, CommandAck, CommandKind, FarmMap, MissionPut, MissionReply, MissionState,
    MissionStatus, PlanPoint, Severity, Telemetry, VehicleEvent, VehicleMode,
};

use crate::onboard::Onboard;
use crate::pose::wrap_angle;

/// Side of the square, m.
const SQUARE_SIDE_M: f64 = 20.0;
/// Depth the square is driven at, m.
const SQUARE_DEPTH_M: f64 = 2.0;
/// Cruise speed, m/s (SAM cruises at 1-2 m/s).
const SPEED_MPS: f64 = 1.0;
/// Turn-rate limit, rad/s (about an 8 m turn radius at 1 m/s).
const MAX_YAW_RATE_RADPS: f64 = 0.12;
/// Vertical speed limit, m/s.
const MAX_VERTICAL_MPS: f64 = 0.3;
/// Integration step, s.
const STEP_S: f64 = 0.01;
/// A corner counts as reached within this distance, m.
const CORNER_TOLERANCE_M: f64 = 2.0;

/// A kinematic vehicle driving a square.
pub struct SkeletonVehicle {
    id: String,
    frame: LocalFrame,
    t_s: f64,
    north_m: f64,
    east_m: f64,
    depth_m: f64,
    heading_rad: f64,
    speed_mps: f64,
    corners: [(f64, f64); 4],
    next_corner: usize,
    mode: VehicleMode,
    events: Vec<VehicleEvent>,
}

impl SkeletonVehicle {
    /// A vehicle at rest at the surface, `seed` placing its square around the origin so that
    /// several vehicles do not overlap.
    pub fn new(id: &str, frame: LocalFrame, seed: u64) -> Self {
        let slot = (seed % 8) as f64;
        let angle = slot * std::f64::consts::FRAC_PI_4;
        let (cn, ce) = (30.0 * angle.cos(), 30.0 * angle.sin());
        let h = SQUARE_SIDE_M / 2.0;
        let corners = [
            (cn - h, ce - h),
            (cn - h, ce + h),
            (cn + h, ce + h),
            (cn + h, ce - h),
        ];
        let mut vehicle = Self {
            id: id.to_string(),
            frame,
            t_s: 0.0,
            north_m: corners[0].0,
            east_m: corners[0].1,
            depth_m: 0.0,
            heading_rad: std::f64::consts::FRAC_PI_2,
            speed_mps: 0.0,
            corners,
            next_corner: 1,
            mode: VehicleMode::Executing,
            events: Vec::new(),
        };
        vehicle.event(
            Severity::Info,
            "transition",
            "started the demonstration square",
        );
        vehicle
    }

    fn event(&mut self, severity: Severity, category: &str, text: &str) {
        self.events.push(VehicleEvent {
            vehicle_id: self.id.clone(),
            time_unix_s: self.t_s,
            severity,
            category: category.to_string(),
            text: text.to_string(),
        });
    }

    fn step(&mut self, dt: f64) {
        let (target_depth, target_speed) = match self.mode {
            VehicleMode::Executing => (SQUARE_DEPTH_M, SPEED_MPS),
            VehicleMode::Paused => (self.depth_m, 0.0),
            VehicleMode::Idle | VehicleMode::Emergency => (0.0, 0.0),
        };
        if self.mode == VehicleMode::Executing {
            let (tn, te) = self.corners[self.next_corner];
            let (dn, de) = (tn - self.north_m, te - self.east_m);
            if dn.hypot(de) < CORNER_TOLERANCE_M {
                self.next_corner = (self.next_corner + 1) % self.corners.len();
            }
            let wanted = de.atan2(dn);
            let error = wrap_angle(wanted - self.heading_rad);
            let rate = (error * 0.5).clamp(-MAX_YAW_RATE_RADPS, MAX_YAW_RATE_RADPS);
            self.heading_rad = wrap_angle(self.heading_rad + rate * dt);
        }
        self.speed_mps += (target_speed - self.speed_mps).clamp(-0.5 * dt, 0.5 * dt);
        self.north_m += self.speed_mps * self.heading_rad.cos() * dt;
        self.east_m += self.speed_mps * self.heading_rad.sin() * dt;
        let dz = (target_depth - self.depth_m).clamp(-MAX_VERTICAL_MPS * dt, MAX_VERTICAL_MPS * dt);
        self.depth_m = (self.depth_m + dz).max(0.0);
        self.t_s += dt;
    }

    fn mission_state(&self) -> MissionState {
        match self.mode {
            VehicleMode::Executing => MissionState::Running,
            VehicleMode::Paused => MissionState::Paused,
            VehicleMode::Idle => MissionState::Stopped,
            VehicleMode::Emergency => MissionState::Aborted,
        }
    }
}

impl Onboard for SkeletonVehicle {
    fn advance_to(&mut self, t_s: f64) {
        while self.t_s + STEP_S <= t_s {
            self.step(STEP_S);
        }
    }

    fn telemetry(&self) -> Telemetry {
        let (lat, lon) = self.frame.to_geo(self.north_m, self.east_m);
        let heading_deg = self.heading_rad.to_degrees().rem_euclid(360.0);
        Telemetry {
            vehicle_id: self.id.clone(),
            time_unix_s: self.t_s,
            lat,
            lon,
            north_m: self.north_m,
            east_m: self.east_m,
            depth_m: self.depth_m,
            altitude_m: None,
            heading_deg,
            pitch_deg: 0.0,
            speed_mps: self.speed_mps,
            position_std_m: 0.0,
            mode: self.mode,
            battery_fraction: 1.0,
            bt_tip: Some("DemoSquare".into()),
        }
    }

    fn mission_status(&self) -> MissionStatus {
        MissionStatus {
            vehicle_id: self.id.clone(),
            time_unix_s: self.t_s,
            plan_id: Some("demo-square".into()),
            revision: 0,
            hash: None,
            state: self.mission_state(),
            progress: 0.0,
            current: Some(PlanPoint::Waypoint {
                leg: self.next_corner,
                along_m: 0.0,
            }),
            paused_at: None,
        }
    }

    fn farm_map(&self) -> Option<FarmMap> {
        None
    }

    fn drain_events(&mut self) -> Vec<VehicleEvent> {
        std::mem::take(&mut self.events)
    }

    fn command(&mut self, command: &Command) -> CommandAck {
        use VehicleMode::*;
        let (accepted, reason, next) = match (command.command, self.mode) {
            (CommandKind::Abort, _) => (true, "emergency surfacing".to_string(), Emergency),
            (CommandKind::ClearEmergency, Emergency) => (true, "emergency cleared".into(), Idle),
            (_, Emergency) => (
                false,
                "an emergency is latched: clear it first".into(),
                Emergency,
            ),
            (CommandKind::ClearEmergency, m) => (false, "no emergency to clear".into(), m),
            (CommandKind::Start, Idle) => (true, "square started".into(), Executing),
            (CommandKind::Start, m) => (false, "already running".into(), m),
            (CommandKind::Pause, Executing) => (true, "holding position".into(), Paused),
            (CommandKind::Pause, m) => (false, "nothing is running to pause".into(), m),
            (CommandKind::Resume, Paused) => (true, "resumed the square".into(), Executing),
            (CommandKind::Resume, m) => (false, "not paused".into(), m),
            (CommandKind::Stop, Idle) => (false, "already stopped".into(), Idle),
            (CommandKind::Stop, _) => (true, "stopped; surfacing and holding".into(), Idle),
        };
        self.mode = next;
        let text = format!(
            "{} by {}: {}",
            command.command.name(),
            command.issued_by,
            reason
        );
        self.event(
            if accepted {
                Severity::Info
            } else {
                Severity::Warning
            },
            "command",
            &text,
        );
        CommandAck {
            vehicle_id: self.id.clone(),
            request_id: command.request_id.clone(),
            command: command.command,
            accepted,
            reason: Some(reason),
            mode: self.mode,
        }
    }

    fn put_plan(&mut self, put: &MissionPut) -> MissionReply {
        MissionReply {
            vehicle_id: self.id.clone(),
            request_id: put.request_id.clone(),
            plan_id: put.plan.plan_id.clone(),
            accepted: false,
            revision: 0,
            hash: None,
            reason: Some("this vehicle runs the demonstration square only".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(kind: CommandKind) -> Command {
        Command {
            command: kind,
            issued_by: "test".into(),
            request_id: "1".into(),
        }
    }

    #[test]
    fn drives_the_square_at_two_metres() {
        let mut v = SkeletonVehicle::new("a", LocalFrame::new(58.0, 11.0), 0);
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
        assert!(later.north_m.abs() < 60.0 && later.east_m.abs() < 60.0);
    }

    #[test]
    fn pause_holds_and_resume_continues() {
        let mut v = SkeletonVehicle::new("a", LocalFrame::new(58.0, 11.0), 1);
        v.advance_to(20.0);
        assert!(v.command(&command(CommandKind::Pause)).accepted);
        v.advance_to(30.0);
        let held = v.telemetry();
        v.advance_to(40.0);
        let still = v.telemetry();
        assert!((held.north_m - still.north_m).hypot(held.east_m - still.east_m) < 0.01);
        assert_eq!(still.mode, VehicleMode::Paused);
        assert!(v.command(&command(CommandKind::Resume)).accepted);
        v.advance_to(50.0);
        assert!(v.telemetry().speed_mps > 0.5);
    }

    #[test]
    fn abort_latches_until_cleared() {
        let mut v = SkeletonVehicle::new("a", LocalFrame::new(58.0, 11.0), 2);
        v.advance_to(10.0);
        assert!(v.command(&command(CommandKind::Abort)).accepted);
        let ack = v.command(&command(CommandKind::Start));
        assert!(!ack.accepted);
        assert_eq!(ack.mode, VehicleMode::Emergency);
        v.advance_to(40.0);
        assert_eq!(v.telemetry().depth_m, 0.0);
        assert!(v.command(&command(CommandKind::ClearEmergency)).accepted);
        assert!(v.command(&command(CommandKind::Start)).accepted);
    }
}
