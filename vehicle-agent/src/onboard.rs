//! The vehicle as its shell sees it: something that advances in time, reports its state and
//! answers operator commands and plans.
//!
//! `link` drives an [`Onboard`] in real time over Zenoh; nothing here knows about Zenoh or clocks.

use protocol::{
    Command, CommandAck, FarmMap, MissionPut, MissionReply, MissionStatus, Telemetry, VehicleEvent,
};

/// A vehicle's autonomy together with its hardware, advanced by its caller.
pub trait Onboard: Send {
    /// Advance the vehicle to vehicle-clock time `t_s` (seconds since it started).
    fn advance_to(&mut self, t_s: f64);
    /// Current telemetry; `time_unix_s` is filled by the caller's clock offset.
    fn telemetry(&self) -> Telemetry;
    /// Current mission status.
    fn mission_status(&self) -> MissionStatus;
    /// Current farm map, if the vehicle has mapped anything.
    fn farm_map(&self) -> Option<FarmMap>;
    /// Events raised since the last call.
    fn drain_events(&mut self) -> Vec<VehicleEvent>;
    /// Apply an operator command and say what it did.
    fn command(&mut self, command: &Command) -> CommandAck;
    /// Accept a plan whole or reject it, keeping the old one.
    fn put_plan(&mut self, put: &MissionPut) -> MissionReply;
}
