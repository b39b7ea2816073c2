//! The vehicle as its shell sees it: something that advances in time, reports its state and
//! answers operator commands and plans.
//!
//! `link` drives an [`Onboard`] in real time over Zenoh; nothing here knows about Zenoh or clocks.

use autonomy::brain::preview::Planner;
use protocol::{
    Command, CommandAck, Detections, FarmMap, MissionPut, MissionReply, MissionStatus, SonarFrame,
    Telemetry, VehicleEvent, VehicleProfile,
};

/// A vehicle's autonomy together with its hardware, advanced by its caller.
pub trait Onboard: Send {
    /// Advance the vehicle to vehicle-clock time `t_s` (seconds since it started).
    fn advance_to(&mut self, t_s: f64);
    /// Current telemetry; `time_unix_s` is filled by the caller's clock offset.
    fn telemetry(&self) -> Telemetry;
    /// Current mission status.
    fn mission_status(&self) -> MissionStatus;
    /// Current farm map, if the vehicle has mapped anything (buoys' `last_seen_unix_s` in vehicle
    /// seconds, for the caller to stamp).
    fn farm_map(&self) -> Option<FarmMap>;
    /// Events raised since the last call.
    fn drain_events(&mut self) -> Vec<VehicleEvent>;
    /// Apply an operator command and say what it did.
    fn command(&mut self, command: &Command) -> CommandAck;
    /// Accept a plan whole or reject it, keeping the old one.
    fn put_plan(&mut self, put: &MissionPut) -> MissionReply;
    /// What the vehicle is (frame origin, limits, energy figures), from its configuration.
    fn profile(&self) -> VehicleProfile;
    /// The newest sidescan row of both sides, once per new ping; times in vehicle seconds.
    /// A vehicle without a sidescan has none.
    fn sonar_frame(&mut self) -> Option<SonarFrame> {
        None
    }
    /// Up to `max` detections placed since the last call; times in vehicle seconds.
    fn drain_detections(&mut self, _max: usize) -> Option<Detections> {
        None
    }
    /// What its planning code needs to preview a plan from where it is now; `None` for a
    /// vehicle that flies nothing the planning code could replay.
    fn planner(&self) -> Option<Planner> {
        None
    }
}
