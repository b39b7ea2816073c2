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
pub use sim::evaluate::{BUOY_MATCH_M, INSPECTED_FRACTION};

/// Buoys of `buoys` (latitude and longitude read, local positions ignored) against the true
/// buoys of `scenario`'s world for `seed`: (present, matched within [`BUOY_MATCH_M`], RMSE of
/// the matched, m). For scoring a map the shore made, a fleet's fused map say.
pub fn score_buoy_estimates(
    scenario: &sim::Scenario,
    seed: u64,
    buoys: &[protocol::BuoyEstimate],
) -> (usize, usize, Option<f64>) {
    let world = sim::SimWorld::new(scenario, seed);
    let frame = world.frame();
    let map = protocol::FarmMap {
        buoys: buoys
            .iter()
            .map(|b| {
                let mut b = b.clone();
                (b.north_m, b.east_m) = frame.to_local(b.lat, b.lon);
                b
            })
            .collect(),
        ..protocol::FarmMap::default()
    };
    sim::evaluate::score_buoys(world.truth(), Some(&map))
}
