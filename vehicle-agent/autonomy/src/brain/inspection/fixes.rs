//! The surface fixes: at home before the dive, by the farm before the circuit (the filter learns
//! the compass's bias and the DVL's scale from how far the dead reckoning drifted), and beyond a
//! line's end between lines when the receiver is worth it.

use hardware::pose::PoseEstimate;

use super::geometry::{dist, farm_fix_point, phase_point};
use super::{Inspection, MissionStep, Phase, PROGRESS_TRANSIT, SURFACED_DEPTH_M};
use crate::brain::config::InspectionTuning;
use crate::brain::perceive::Sidescan;
use crate::brain::steer::Steer;

/// A fix taken at the surface under way: since when it is wanted and since when the vehicle is
/// up.
#[derive(Debug, Clone, Copy)]
pub(super) struct SurfaceFix {
    since_s: f64,
    surfaced_s: Option<f64>,
}

impl SurfaceFix {
    pub(super) fn new(t_s: f64) -> Self {
        Self {
            since_s: t_s,
            surfaced_s: None,
        }
    }

    /// Whether the fix is done at `t_s`: up long enough with a good estimate, or waited out.
    pub(super) fn done(&mut self, t_s: f64, pose: &PoseEstimate, tu: &InspectionTuning) -> bool {
        if pose.depth_m <= SURFACED_DEPTH_M {
            self.surfaced_s.get_or_insert(t_s);
        }
        let fixed = self.surfaced_s.is_some_and(|at| {
            t_s - at >= tu.gps_min_wait_s && pose.position_std_m() <= tu.gps_good_std_m
        });
        fixed || t_s - self.since_s >= tu.gps_wait_s
    }
}

/// Up at the surface under way on `heading_rad`: the velocity the filter carries from the DVL
/// holds until GPS takes over (a vehicle that stops drifts off what the filter knows in the
/// seconds between them).
pub(super) fn surface_under_way(heading_rad: f64, speed_mps: f64) -> Steer {
    Steer::Go {
        heading_rad,
        depth_m: 0.0,
        speed_mps,
        sonar_on: false,
        turn_rate_radps: 0.0,
    }
}

impl Inspection {
    /// At the surface before leaving: a good fix, or the wait is out; home is where it leaves.
    pub(super) fn gps_fix(
        &mut self,
        since_s: Option<f64>,
        t_s: f64,
        pose: &PoseEstimate,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let since = since_s.unwrap_or(t_s);
        self.phase = Phase::GpsFix {
            since_s: Some(since),
        };
        let good = pose.position_std_m() <= tu.gps_good_std_m && t_s - since >= tu.gps_min_wait_s;
        if good || t_s - since >= tu.gps_wait_s {
            // Home is where the vehicle leaves the surface with a good fix.
            let home = [pose.north_m, pose.east_m];
            self.home = Some(home);
            self.last_fix_s = Some(t_s);
            self.phase = Phase::Transit {
                fix_at: farm_fix_point(
                    home,
                    &self.corners,
                    tu.calibration_leg_m,
                    tu.farm_fix_run_m,
                ),
            };
            return None;
        }
        self.emit(Steer::Surface, phase_point("gps_fix"), 0.0, false)
    }

    /// To the farm fix's point at the survey depth.
    pub(super) fn transit(
        &mut self,
        fix_at: [f64; 2],
        t_s: f64,
        pose: &PoseEstimate,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        let target = fix_at;
        if dist(pose, target) <= tu.arrival_m {
            self.phase = Phase::FarmFix {
                fix: SurfaceFix::new(t_s),
            };
            return None;
        }
        let steer = self.goto(pose, target, tu.survey_depth_m, speed, false);
        self.emit(steer, phase_point("transit"), PROGRESS_TRANSIT, false)
    }

    /// The fix by the farm, under way along the first leg, before the circuit.
    pub(super) fn farm_fix(
        &mut self,
        mut fix: SurfaceFix,
        t_s: f64,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        if fix.done(t_s, pose, &tu) {
            self.last_fix_s = Some(t_s);
            // Diving on the first leg's line, by its first corner.
            self.phase = Phase::Survey { corner: 0 };
            sss.collect_buoys = true;
            sss.survey_rope_depth_m = Some(self.plan.rope_depth_m);
            return None;
        }
        self.phase = Phase::FarmFix { fix };
        // Along the first leg's line, outside the farm by the circuit's margin.
        let (a, b) = (
            self.corners[0],
            self.corners.get(1).copied().unwrap_or(self.corners[0]),
        );
        let los = self
            .los
            .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m);
        let steer = surface_under_way(los.heading_setpoint_rad, speed);
        self.emit(steer, phase_point("gps_fix"), PROGRESS_TRANSIT, false)
    }

    /// The fix beyond a line's end, then the turn onto pass `next`.
    pub(super) fn line_fix(
        &mut self,
        next: usize,
        heading_rad: f64,
        mut fix: SurfaceFix,
        t_s: f64,
        pose: &PoseEstimate,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        if fix.done(t_s, pose, &tu) {
            self.last_fix_s = Some(t_s);
            self.turn_onto(next, [pose.north_m, pose.east_m], heading_rad);
            return None;
        }
        self.phase = Phase::LineFix {
            next,
            heading_rad,
            fix,
        };
        let steer = surface_under_way(heading_rad, speed);
        self.emit(
            steer,
            phase_point("gps_fix"),
            self.pass_progress(next),
            false,
        )
    }
}
