//! A closed-loop run of the on-board chain (EKF -> path following -> autopilot) against a
//! stepped vehicle (the simulator `sim::SimWorld`, or the test plant), logging estimate,
//! set-points and truth for evaluation and plots. The loop itself sees only sensor readings;
//! truth is read solely to fill the log.

use super::plant::TestPlant;
use autonomy::control::autopilot::{Autopilot, AutopilotConfig, Setpoints};
use autonomy::control::los::{heading_for_course, path_turn_rate_radps, LosGuidance, PathFollower};
use autonomy::control::path::{smooth_path, Path, PathError};
use autonomy::nav::{Ekf, NavConfig};
use hardware::pose::PoseEstimate;
use hardware::{ActuatorCommand, Hardware, SensorReading, Stamped};
use protocol::geo::LocalFrame;
use sim::SimWorld;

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

/// The real simulator: physics in fixed 10 ms steps, truth from its evaluation side only.
impl SteppedVehicle for SimWorld {
    fn step_world(&mut self, dt_s: f64) {
        self.step(dt_s);
    }
    fn truth_pose(&self) -> PoseEstimate {
        self.truth().pose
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
/// Half-width of the window around the follower's progress in which the truth's cross-track
/// error is measured, m (keeps a path that passes near itself from matching the wrong part).
const TRUTH_WINDOW_M: f64 = 5.0;

/// The on-board chain of one run, stepped one control period at a time, so a caller can change
/// the depth set-point on the way (surface legs, dives) and look at the filter between steps.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    path: Path,
    waypoint_s: Vec<f64>,
    follower: PathFollower,
    ekf: Ekf,
    autopilot: Autopilot,
    readings: Vec<Stamped<SensorReading>>,
    /// Depth set-point in force, m.
    pub depth_m: f64,
    /// Speed set-point in force, m/s.
    pub speed_mps: f64,
    compensate_sideslip: bool,
    leg: usize,
}

impl ClosedLoop {
    /// The chain for `plan`, its EKF started from `initial`.
    pub fn new(
        plan: &RunPlan,
        nav: NavConfig,
        autopilot: AutopilotConfig,
        origin: LocalFrame,
        initial: Option<PoseEstimate>,
    ) -> Result<Self, PathError> {
        let path = smooth_path(&plan.waypoints, plan.min_turn_radius_m)?;
        let waypoint_s = plan
            .waypoints
            .iter()
            .map(|&(n, e)| path.closest(n, e).0)
            .collect();
        Ok(Self {
            follower: PathFollower::new(path.clone(), plan.guidance),
            path,
            waypoint_s,
            ekf: Ekf::new(nav, origin, initial),
            autopilot: Autopilot::new(autopilot),
            readings: Vec::new(),
            depth_m: plan.depth_m,
            speed_mps: plan.speed_mps,
            compensate_sideslip: plan.compensate_sideslip,
            leg: 1,
        })
    }

    /// The smoothed path being flown.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The navigation filter (for its covariance, biases and gate counts).
    pub fn ekf(&self) -> &Ekf {
        &self.ekf
    }

    /// Distance flown along the path so far, m.
    pub fn progress_m(&self) -> f64 {
        self.follower.s_m
    }

    /// Whether the end of the path has been reached.
    pub fn finished(&self) -> bool {
        self.follower.finished(FINISH_TOLERANCE_M)
    }

    /// One control period: fuse what the vehicle reported, steer, command. The world is not
    /// advanced (the caller steps it). Truth is read only to fill the sample.
    pub fn step<V: SteppedVehicle>(&mut self, vehicle: &mut V) -> RunSample {
        self.readings.clear();
        vehicle.poll(&mut self.readings);
        for r in &self.readings {
            // A reading the filter refuses is simply not used; the run goes on.
            let _ = self.ekf.handle(r);
        }
        let t_s = vehicle.now_s();
        self.ekf.predict_to(t_s);
        let est = self.ekf.estimate();
        let los = self.follower.update(est.north_m, est.east_m);
        let heading_sp = if self.compensate_sideslip {
            heading_for_course(los.heading_setpoint_rad, est.u_mps, est.v_mps)
        } else {
            los.heading_setpoint_rad
        };
        let sp = Setpoints {
            heading_rad: heading_sp,
            depth_m: self.depth_m,
            speed_mps: self.speed_mps,
        };
        let turn_rate = path_turn_rate_radps(&self.path, los.along_m, est.u_mps);
        let cmd = self
            .autopilot
            .update_with_turn_rate(t_s, &est, sp, turn_rate);
        vehicle.actuate(&cmd);
        let truth = vehicle.truth_pose();
        let true_cross = self
            .path
            .closest_between(
                truth.north_m,
                truth.east_m,
                los.along_m - TRUTH_WINDOW_M,
                los.along_m + TRUTH_WINDOW_M,
            )
            .cross_track_m;
        let passed = self
            .waypoint_s
            .iter()
            .skip(1)
            .filter(|&&s| s <= self.follower.s_m + 1e-6)
            .count();
        self.leg = (1 + passed)
            .min(self.waypoint_s.len().saturating_sub(1))
            .max(1);
        RunSample {
            t_s,
            estimate: est,
            truth,
            setpoints: sp,
            command: cmd,
            cross_track_est_m: los.cross_track_m,
            cross_track_true_m: true_cross,
            leg: self.leg,
        }
    }
}

/// Fly `plan` with the full on-board chain on `vehicle`, starting the EKF from `initial`.
pub fn run_plan<V: SteppedVehicle>(
    vehicle: &mut V,
    plan: &RunPlan,
    nav: NavConfig,
    autopilot: AutopilotConfig,
    origin: LocalFrame,
    initial: Option<PoseEstimate>,
) -> Result<RunLog, PathError> {
    let mut chain = ClosedLoop::new(plan, nav, autopilot, origin, initial)?;
    let mut samples = Vec::new();
    let mut changes = Vec::new();
    let mut leg = 1usize;
    let dt = plan.control_dt_s.max(1e-3);
    let steps = (plan.max_duration_s / dt).ceil() as usize;
    let mut finished = false;
    for _ in 0..steps {
        let sample = chain.step(vehicle);
        if sample.leg != leg {
            changes.push(sample.t_s);
            leg = sample.leg;
        }
        samples.push(sample);
        if chain.finished() {
            finished = true;
            break;
        }
        vehicle.step_world(dt);
    }
    Ok(RunLog {
        path: chain.path.clone(),
        samples,
        waypoint_changes_s: changes,
        finished,
    })
}
