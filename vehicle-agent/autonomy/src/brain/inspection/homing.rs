//! The end of the run: home at the survey depth, up at home, done.

use hardware::pose::PoseEstimate;

use super::geometry::{dist, phase_point};
use super::{Inspection, MissionStep, Phase, PROGRESS_AFTER_LINES, SURFACED_DEPTH_M};
use crate::brain::steer::Steer;

impl Inspection {
    /// Home at the survey depth.
    pub(super) fn return_home(&mut self, pose: &PoseEstimate) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        let home = self.home.unwrap_or([pose.north_m, pose.east_m]);
        // Home needs no precision, and a radius inside the turning circle orbits.
        if dist(pose, home) <= tu.arrival_m.max(2.0 * tu.min_turn_radius_m) {
            self.phase = Phase::Surface;
            return None;
        }
        let steer = self.goto(pose, home, tu.survey_depth_m, speed, false);
        self.emit(
            steer,
            phase_point("return"),
            1.0 - PROGRESS_AFTER_LINES,
            false,
        )
    }

    /// Up at home.
    pub(super) fn surface(&mut self, pose: &PoseEstimate) -> Option<MissionStep> {
        if pose.depth_m <= SURFACED_DEPTH_M {
            self.phase = Phase::Done;
            return None;
        }
        self.emit(
            Steer::Surface,
            phase_point("surface"),
            1.0 - 0.5 * PROGRESS_AFTER_LINES,
            false,
        )
    }

    /// Surfaced at home: the run is complete.
    pub(super) fn done(&self) -> MissionStep {
        let mut step = self.out(Steer::Surface, phase_point("surface"), 1.0, false);
        step.complete = true;
        step
    }
}
