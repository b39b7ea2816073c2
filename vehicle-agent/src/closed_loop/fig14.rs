//! The paper's Figure 14 re-created: a waypoint run flown by the full chain on the simulator
//! (`sim::SimWorld`, or the test plant), then plots of heading and depth against their
//! set-points with the moments the waypoint changed. Builds plots as data; the CLI writes files.

use super::plant::{PlantConfig, TestPlant};
use super::run::{run_plan, RunLog, RunPlan};
use crate::plot::{LinePlot, Series};
use autonomy::control::autopilot::AutopilotConfig;
use autonomy::control::los::LosGuidance;
use autonomy::control::path::PathError;
use autonomy::nav::NavConfig;
use hardware::pose::{wrap_angle, PoseEstimate};
use sim::{Scenario, SimWorld};

/// Minimum turn radius the plant can fly at 1 m/s with margin, m (it reaches about 4 m).
pub const PLANT_MIN_TURN_RADIUS_M: f64 = 5.0;

/// Smallest turn radius paths for the simulator's SAM model are smoothed to, m. At 1 m/s with
/// the thrust vector at its limit it turns on 5.4 m, but needs 3-5 s to build up the yaw rate;
/// on 10 m arcs (60 % of its rate) Figure 14's turns are flown within about 0.7 m.
pub const SIM_MIN_TURN_RADIUS_M: f64 = 10.0;
/// LOS lookahead the simulator's SAM model needs to converge without oscillating, m (its yaw
/// responds with a ~5 s time constant; SAM's 3 m overshoots on it).
pub const SIM_LOOKAHEAD_M: f64 = 6.0;
/// The cross current of the Figure 14 runs, m/s (east).
pub const FIG14_CURRENT_E_MPS: f64 = 0.1;

/// A lawn-mower over three 30 m lines: 6 m apart (a bulb turn, closer than two radii), then
/// 12 m apart (a plain U-turn), flown at 2 m depth and 1 m/s from the surface.
pub fn fig14_plan() -> RunPlan {
    RunPlan {
        waypoints: vec![
            (0.0, 0.0),
            (30.0, 0.0),
            (30.0, 6.0),
            (0.0, 6.0),
            (0.0, 18.0),
            (30.0, 18.0),
        ],
        min_turn_radius_m: PLANT_MIN_TURN_RADIUS_M,
        depth_m: 2.0,
        speed_mps: 1.0,
        guidance: LosGuidance::default(),
        control_dt_s: 0.02,
        max_duration_s: 400.0,
        compensate_sideslip: true,
    }
}

/// [`fig14_plan`] with the path smoothing and lookahead the simulator needs.
pub fn fig14_plan_sim() -> RunPlan {
    RunPlan {
        min_turn_radius_m: SIM_MIN_TURN_RADIUS_M,
        guidance: LosGuidance {
            lookahead_m: SIM_LOOKAHEAD_M,
        },
        ..fig14_plan()
    }
}

/// Fly [`fig14_plan_sim`] on the real simulator (open water 15 m deep, a 0.1 m/s cross
/// current, sonar off), from rest on the surface at the origin, the filter started at the
/// start position to 1 m as after a GPS fix.
pub fn run_fig14_sim(seed: u64) -> Result<RunLog, PathError> {
    let mut scenario = Scenario {
        name: "figure-14".into(),
        ..Scenario::default()
    };
    scenario.environment.current_e_mps = FIG14_CURRENT_E_MPS;
    scenario.vehicle.start_n_m = 0.0;
    scenario.vehicle.start_e_m = 0.0;
    scenario.vehicle.start_depth_m = 0.0;
    let mut world = SimWorld::new(&scenario, seed);
    let frame = world.frame();
    let initial = PoseEstimate {
        cov_ne_m2: [[1.0, 0.0], [0.0, 1.0]],
        heading_var_rad2: 0.1,
        ..PoseEstimate::default()
    };
    let autopilot = AutopilotConfig {
        sonar_on: false,
        ..AutopilotConfig::default()
    };
    run_plan(
        &mut world,
        &fig14_plan_sim(),
        NavConfig::default(),
        autopilot,
        frame,
        Some(initial),
    )
}

/// Fly [`fig14_plan`] on the test plant in a 0.1 m/s cross current.
pub fn run_fig14(seed: u64) -> Result<RunLog, PathError> {
    let plant_cfg = PlantConfig {
        current_ne_mps: (0.0, FIG14_CURRENT_E_MPS),
        ..PlantConfig::default()
    };
    let origin = plant_cfg.origin;
    let mut plant = TestPlant::new(plant_cfg, seed);
    let initial = PoseEstimate {
        cov_ne_m2: [[1.0, 0.0], [0.0, 1.0]],
        heading_var_rad2: 0.1,
        ..PoseEstimate::default()
    };
    run_plan(
        &mut plant,
        &fig14_plan(),
        NavConfig::default(),
        AutopilotConfig::default(),
        origin,
        Some(initial),
    )
}

const SETPOINT: [u8; 3] = [220, 40, 40];
const ESTIMATE: [u8; 3] = [30, 90, 200];

/// Heading (deg, unwrapped) and depth (m) against set-points, marks at waypoint changes.
pub fn fig14_plots(log: &RunLog) -> (LinePlot, LinePlot) {
    let mut sp_pts = Vec::with_capacity(log.samples.len());
    let mut est_pts = Vec::with_capacity(log.samples.len());
    let mut unwrapped: Option<f64> = None;
    for s in &log.samples {
        let sp = match unwrapped {
            Some(prev) => prev + wrap_angle(s.setpoints.heading_rad - prev),
            None => s.setpoints.heading_rad,
        };
        unwrapped = Some(sp);
        sp_pts.push((s.t_s, sp.to_degrees()));
        est_pts.push((
            s.t_s,
            (sp + wrap_angle(s.estimate.heading_rad - sp)).to_degrees(),
        ));
    }
    let heading = LinePlot {
        title: "Heading and its set-point".into(),
        x_label: "time (s)".into(),
        y_label: "heading (deg)".into(),
        series: vec![
            Series {
                label: "set-point".into(),
                color: SETPOINT,
                points: sp_pts,
            },
            Series {
                label: "estimate".into(),
                color: ESTIMATE,
                points: est_pts,
            },
        ],
        marks_x: log.waypoint_changes_s.clone(),
        marks_label: "waypoint change".into(),
        width: 1000,
        height: 500,
    };
    let depth = LinePlot {
        title: "Depth and its set-point".into(),
        x_label: "time (s)".into(),
        y_label: "depth (m)".into(),
        series: vec![
            Series {
                label: "set-point".into(),
                color: SETPOINT,
                points: log
                    .samples
                    .iter()
                    .map(|s| (s.t_s, s.setpoints.depth_m))
                    .collect(),
            },
            Series {
                label: "estimate".into(),
                color: ESTIMATE,
                points: log
                    .samples
                    .iter()
                    .map(|s| (s.t_s, s.estimate.depth_m))
                    .collect(),
            },
        ],
        marks_x: log.waypoint_changes_s.clone(),
        marks_label: "waypoint change".into(),
        width: 1000,
        height: 500,
    };
    (heading, depth)
}
