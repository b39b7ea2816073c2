//! A closed-loop run of the on-board chain (EKF -> path following -> autopilot) against a
//! stepped vehicle, logging estimate, set-points and truth for evaluation and plots. The loop
//! itself sees only sensor readings; truth is read solely to fill the log.

use super::autopilot::{Autopilot, AutopilotConfig, Setpoints};
use super::los::{heading_for_course, LosGuidance, PathFollower};
use super::path::{smooth_path, Path, PathError};
use super::plant::TestPlant;
use crate::hardware::{ActuatorCommand, Hardware, SensorReading, Stamped};
use crate::nav::{Ekf, NavConfig};
use crate::pose::PoseEstimate;
use protocol::geo::LocalFrame;

/// A vehicle whose time can be advanced, and whose truth a harness may read for evaluation.
pub trait SteppedVehicle: Hardware {
    /// Advance the world by `dt_s`.
    fn step_world(&mut self, dt_s: f64);
    /// Ground truth, for the log only.
    fn truth_pose(&self) -> PoseEstimate;
}

impl SteppedVehicle for TestPlant {
    fn step_world(&mut self, dt_s: f64) {
        self.step(dt_s);
    }
    fn truth_pose(&self) -> PoseEstimate {
        self.truth()
    }
}

/// What to fly.
#[derive(Debug, Clone, PartialEq)]
pub struct RunPlan {
    /// Waypoints (north, east), m.
    pub waypoints: Vec<(f64, f64)>,
    pub min_turn_radius_m: f64,
    pub depth_m: f64,
    pub speed_mps: f64,
    pub guidance: LosGuidance,
    /// Control period, s (SAM's loops ran at 100 Hz; 50 Hz here).
    pub control_dt_s: f64,
    /// Stop after this long even if the path is not finished, s.
    pub max_duration_s: f64,
    /// Compensate the sideslip a cross current causes (course, not heading, follows LOS).
    pub compensate_sideslip: bool,
}

/// One logged control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSample {
    pub t_s: f64,
    pub estimate: PoseEstimate,
    pub truth: PoseEstimate,
    pub setpoints: Setpoints,
    /// What the autopilot commanded.
    pub command: ActuatorCommand,
    /// Cross-track error of the estimate and of the truth against the smoothed path, m.
    pub cross_track_est_m: f64,
    pub cross_track_true_m: f64,
    /// Index of the waypoint being flown to.
    pub leg: usize,
}

/// The log of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunLog {
    pub path: Path,
    pub samples: Vec<RunSample>,
    /// Times at which the waypoint being flown to changed, s.
    pub waypoint_changes_s: Vec<f64>,
    /// Whether the end of the path was reached.
    pub finished: bool,
}

/// Distance from the end of the path at which the run is complete, m (SAM: tolerance 1.5-5 m).
const FINISH_TOLERANCE_M: f64 = 1.5;

/// Fly `plan` with the full on-board chain on `vehicle`, starting the EKF from `initial`.
pub fn run_plan<V: SteppedVehicle>(
    vehicle: &mut V,
    plan: &RunPlan,
    nav: NavConfig,
    autopilot: AutopilotConfig,
    origin: LocalFrame,
    initial: Option<PoseEstimate>,
) -> Result<RunLog, PathError> {
    let path = smooth_path(&plan.waypoints, plan.min_turn_radius_m)?;
    let waypoint_s: Vec<f64> = plan
        .waypoints
        .iter()
        .map(|&(n, e)| path.closest(n, e).0)
        .collect();
    let mut follower = PathFollower::new(path.clone(), plan.guidance);
    let mut ekf = Ekf::new(nav, origin, initial);
    let mut ap = Autopilot::new(autopilot);
    let mut readings: Vec<Stamped<SensorReading>> = Vec::new();
    let mut samples = Vec::new();
    let mut changes = Vec::new();
    let mut leg = 1usize;
    let dt = plan.control_dt_s.max(1e-3);
    let steps = (plan.max_duration_s / dt).ceil() as usize;
    let mut finished = false;
    for _ in 0..steps {
        readings.clear();
        vehicle.poll(&mut readings);
        for r in &readings {
            // A reading the filter refuses is simply not used; the run goes on.
            let _ = ekf.handle(r);
        }
        let t_s = vehicle.now_s();
        ekf.predict_to(t_s);
        let est = ekf.estimate();
        let los = follower.update(est.north_m, est.east_m);
        let heading_sp = if plan.compensate_sideslip {
            heading_for_course(los.heading_setpoint_rad, est.u_mps, est.v_mps)
        } else {
            los.heading_setpoint_rad
        };
        let sp = Setpoints {
            heading_rad: heading_sp,
            depth_m: plan.depth_m,
            speed_mps: plan.speed_mps,
        };
        let cmd = ap.update(t_s, &est, sp);
        vehicle.actuate(&cmd);
        let truth = vehicle.truth_pose();
        let true_cross = path
            .closest_between(
                truth.north_m,
                truth.east_m,
                los.along_m - 5.0,
                los.along_m + 5.0,
            )
            .cross_track_m;
        let new_leg = 1 + waypoint_s
            .iter()
            .skip(1)
            .filter(|&&s| s <= follower.s_m + 1e-6)
            .count();
        let new_leg = new_leg.min(plan.waypoints.len().saturating_sub(1)).max(1);
        if new_leg != leg {
            changes.push(t_s);
            leg = new_leg;
        }
        samples.push(RunSample {
            t_s,
            estimate: est,
            truth,
            setpoints: sp,
            command: cmd,
            cross_track_est_m: los.cross_track_m,
            cross_track_true_m: true_cross,
            leg,
        });
        if follower.finished(FINISH_TOLERANCE_M) {
            finished = true;
            break;
        }
        vehicle.step_world(dt);
    }
    Ok(RunLog {
        path,
        samples,
        waypoint_changes_s: changes,
        finished,
    })
}
