//! Plans and operator commands: validation against the vehicle's limits and operating area,
//! conversion into the local frame, the mission state machine and the waypoint executor.
//! Plain synchronous code: no clock, socket or thread; time is the `t_s` passed in.
//!
//! Flow: the link hands a `MissionPut` to [`MissionManager::handle_put`] and a `Command` to
//! [`MissionManager::handle_command`] and publishes the replies; each tick the behaviour tree asks
//! [`MissionManager::is_running`], steps the [`WaypointExecutor`] with the pose and
//! [`MissionManager::current`], and reports back with [`MissionManager::report_progress`] and
//! [`MissionManager::complete`]; the link publishes [`MissionManager::status`] and
//! [`MissionManager::take_events`].

mod executor;
mod limits;
mod local;
mod manager;
mod validate;

pub use executor::{
    ArrivalTolerance, ExecStep, ExecutorError, NedPosition, WaypointExecutor, SAM_PASS_RADIUS_M,
    SAM_WAYPOINT_TOLERANCE_M,
};
pub use limits::{
    AreaError, AreaShape, Containment, OperatingArea, VehicleLimits, DEFAULT_MAX_WAYPOINTS,
    SAM_MAX_DEPTH_M, SAM_MAX_SPEED_MPS, SAM_MIN_SPEED_MPS, SAM_SENSORS,
};
pub use local::{FarmLine, Leg, LocalInspection, LocalPlan, LocalPoint};
pub use manager::{
    describe, MissionConfig, MissionManager, ProgressError, INSPECTION_START_PHASE,
    MAX_PENDING_EVENTS,
};
pub use validate::{
    validate, PlanError, PlanProblem, ValidPlan, MAX_BUOYS_PER_LINE, MAX_FARM_LINES,
    MAX_HEADING_DEG, MAX_LINE_LENGTH_M, MAX_LINE_SPACING_M, MAX_PLAN_ID_CHARS, MAX_STANDOFF_M,
    MIN_BUOYS_PER_LINE, MIN_LINE_LENGTH_M, MIN_LINE_SPACING_M, MIN_STANDOFF_M,
};
