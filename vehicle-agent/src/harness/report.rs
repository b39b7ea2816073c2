//! The JSON report of one simulated mission: outcome, per-line inspection, tracking, mapping and
//! navigation figures, emergencies and the operator's exchanges. Plain serialisable data.

use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Completed,
    Emergency,
    Aborted,
    Timeout,
}

pub use sim::evaluate::LineReport;

/// One emergency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmergencyReport {
    pub t_s: f64,
    pub reason: String,
    /// When the vehicle's GPS antenna was first out of the water afterwards.
    pub surfaced_t_s: Option<f64>,
    /// First command after the emergency was raised: seconds after it, and whether it surfaces.
    pub first_surface_command_t_s: Option<f64>,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub scenario: String,
    pub seed: u64,
    pub outcome: Outcome,
    pub mission_complete: bool,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// sim_time_s / wall_time_s.
    pub speedup: f64,
    pub lines: Vec<LineReport>,
    pub lines_total: usize,
    pub lines_inspected: usize,
    pub xtrack_rms_m: Option<f64>,
    pub depth_rms_m: Option<f64>,
    pub buoys_total: usize,
    pub buoys_mapped: usize,
    pub buoy_rmse_m: Option<f64>,
    /// The map's shape: buoys matched and their RMSE once the offset the whole map shares (the
    /// navigation error when it was made) is removed, and that offset's length.
    #[serde(default)]
    pub buoys_mapped_aligned: usize,
    #[serde(default)]
    pub buoy_rmse_aligned_m: Option<f64>,
    #[serde(default)]
    pub map_offset_m: Option<f64>,
    pub nav_error_max_m: f64,
    pub nav_error_final_m: f64,
    pub emergencies: Vec<EmergencyReport>,
    pub surfaced: bool,
    /// Operator exchanges: (t_s, what, accepted, reason).
    pub operator: Vec<OperatorExchange>,
    /// Time spent following a detected rope, s.
    pub rope_following_s: f64,
    /// Sidescan pings processed, rope detections accepted, buoy detections kept.
    pub pings: u64,
    pub rope_detections: u64,
    pub buoy_detections: usize,
    /// Where the inspection's lines came from: `prior`, `ropes` (the circuit's rope
    /// detections) or `buoys` (the circuit's buoy map); absent for waypoint plans.
    #[serde(default)]
    pub map_source: Option<autonomy::brain::inspection::MapSource>,
    /// Every event the vehicle raised (mission, commands, faults, emergencies), oldest first.
    #[serde(default)]
    pub events: Vec<protocol::VehicleEvent>,
    /// Time the vehicle had no link to the shore (a `comms_loss` fault), s: the operator's
    /// scripted actions wait on shore meanwhile.
    #[serde(default)]
    pub link_down_s: f64,
    /// Buoys in the vehicle's farm map at the end.
    #[serde(default)]
    pub map_buoys: usize,
    /// Largest true crab angle (heading against the course over the ground) with the sidescan
    /// on and under way, deg.
    #[serde(default)]
    pub max_crab_deg: f64,
    /// Deepest the vehicle truly went, m.
    #[serde(default)]
    pub max_depth_m: f64,
    /// What the vehicle itself says its sidescan saw of each line side (its farm map's
    /// coverage, which the shore's report is made from), beside the truth-scored `lines`.
    #[serde(default)]
    pub coverage: Vec<protocol::SideCoverage>,
    /// The vehicle's farm map at the end (buoys with their covariances, lines), as it would
    /// publish it: what the shore fuses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub farm_map: Option<protocol::FarmMap>,
}

/// One scripted command or plan and the vehicle's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperatorExchange {
    pub t_s: f64,
    pub what: String,
    pub accepted: bool,
    pub reason: Option<String>,
    pub revision: Option<u64>,
    pub hash: Option<String>,
}
