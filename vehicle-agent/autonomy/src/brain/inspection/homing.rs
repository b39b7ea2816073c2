//! The end of the run: home at the transit depth, up at home, done. The transit depth (also
//! the way to the farm's) is the plan's `transit_depth_m` outside the circuit round the farm,
//! the survey depth inside it: a fleet inspection gives vehicles whose ways cross different
//! depths, and only outside the circuit's margin is the water clear of ropes at every depth.

use hardware::pose::PoseEstimate;

use super::geometry::{dist, phase_point};
use super::{Inspection, MissionStep, Phase, PROGRESS_AFTER_LINES, SURFACED_DEPTH_M};
use crate::brain::steer::Steer;

impl Inspection {
    /// Depth of the way to the farm and the way home where the vehicle is now: the plan's
    /// transit depth outside the circuit round the farm, else (no transit depth, or within the
    /// circuit, near the ropes and where the circuit runs) the survey depth.
    pub(super) fn transit_depth_m(&self, pose: &PoseEstimate) -> f64 {
        match self.plan.transit_depth_m {
            Some(depth_m) if !within(&self.corners, [pose.north_m, pose.east_m]) => depth_m,
            _ => self.tuning.survey_depth_m,
        }
    }

    /// Home at the transit depth.
    pub(super) fn return_home(&mut self, pose: &PoseEstimate) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        let home = self.home.unwrap_or([pose.north_m, pose.east_m]);
        // Home needs no precision, and a radius inside the turning circle orbits.
        if dist(pose, home) <= tu.arrival_m.max(2.0 * tu.min_turn_radius_m) {
            self.phase = Phase::Surface;
            return None;
        }
        let depth_m = self.transit_depth_m(pose);
        let steer = self.goto(pose, home, depth_m, speed, false);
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

/// Whether `p` (north, east) lies within the closed ring `corners` (even-odd rule; no ring, not
/// within).
fn within(corners: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    for w in corners.windows(2) {
        let (a, b) = (w[0], w[1]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let north_m = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < north_m {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::within;

    #[test]
    fn a_point_is_within_the_circuit_only_inside_its_ring() {
        let ring = [
            [0.0, 0.0],
            [50.0, 0.0],
            [50.0, 20.0],
            [0.0, 20.0],
            [0.0, 0.0],
        ];
        assert!(within(&ring, [25.0, 10.0]));
        assert!(!within(&ring, [60.0, 10.0]));
        assert!(!within(&ring, [25.0, -1.0]));
        assert!(!within(&[], [0.0, 0.0]));
    }
}
