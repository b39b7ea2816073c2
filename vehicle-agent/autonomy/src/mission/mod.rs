//! Plans and operator commands on the vehicle: conversion of a validated plan into the local
//! frame, the mission state machine and the waypoint executor. Validation itself is shared
//! contract (`protocol::mission`), run here again before a plan is accepted.
//! Plain synchronous code: no clock, socket or thread; time is the `t_s` passed in.
//!
//! Flow: the link hands a `MissionPut` to [`MissionManager::handle_put`] and a `Command` to
//! [`MissionManager::handle_command`] and publishes the replies; each tick the behaviour tree asks
//! [`MissionManager::is_running`], steps the [`WaypointExecutor`] with the pose and
//! [`MissionManager::current`], and reports back with [`MissionManager::report_progress`] and
//! [`MissionManager::complete`]; the link publishes [`MissionManager::status`] and
//! [`MissionManager::take_events`].

mod executor;
mod local;
mod manager;

pub use executor::{
    ArrivalTolerance, ExecStep, ExecutorError, NedPosition, WaypointExecutor, SAM_PASS_RADIUS_M,
    SAM_WAYPOINT_TOLERANCE_M,
};
pub use local::{FarmLine, Leg, LocalInspection, LocalPlan, LocalPoint};
pub use manager::{
    describe, MissionConfig, MissionManager, ProgressError, INSPECTION_START_PHASE,
    MAX_PENDING_EVENTS,
};
