//! The plan contract both sides check: a vehicle's limits and operating area, and the validation
//! of a plan against them. The shore runs it before it forwards a plan (a 422 names the field), the
//! vehicle runs it again before it accepts one, so both refuse the same plans with the same words.
//! Pure functions over the messages of this crate: no IO, no clock.

mod limits;
mod validate;

pub use limits::{
    AreaError, AreaShape, Containment, OperatingArea, VehicleLimits, DEFAULT_MAX_WAYPOINTS,
    SAM_MAX_DEPTH_M, SAM_MAX_SPEED_MPS, SAM_MIN_SPEED_MPS, SAM_SENSORS,
};
pub use validate::{
    validate, PlanError, PlanProblem, ValidPlan, MAX_BUOYS_PER_LINE, MAX_FARM_LINES,
    MAX_HEADING_DEG, MAX_LINE_LENGTH_M, MAX_LINE_SPACING_M, MAX_PLAN_ID_CHARS, MAX_STANDOFF_M,
    MIN_BUOYS_PER_LINE, MIN_LINE_LENGTH_M, MIN_LINE_SPACING_M, MIN_STANDOFF_M,
};
