//! The simulation harness: runs the brain against `sim::SimWorld` at a fixed step as fast as the
//! CPU allows, applies scripted operator commands, scores the run against the simulator's truth
//! and writes the report. It is the only autonomy-side code that reads truth, and only to score.

pub mod faults;
pub mod report;
pub mod run;
pub mod scene;

pub use report::{EmergencyReport, LineReport, Outcome, Report};
pub use run::{
    inspection_plan, run_mission, waypoint_plan, PauseOnLine, RunOptions, ScriptAction, ScriptItem,
};
/// The share of a line side passed at standoff that counts it inspected.
pub use sim::evaluate::INSPECTED_FRACTION;
