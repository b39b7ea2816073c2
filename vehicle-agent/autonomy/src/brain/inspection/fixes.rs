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

    /// Whether the fix is done at `t_s`: `Some(true)` up long enough with a good estimate,
    /// `Some(false)` waited out without one, `None` still waiting.
    pub(super) fn done(
        &mut self,
        t_s: f64,
        pose: &PoseEstimate,
        tu: &InspectionTuning,
    ) -> Option<bool> {
        if pose.depth_m <= SURFACED_DEPTH_M {
            self.surfaced_s.get_or_insert(t_s);
        }
        let fixed = self.surfaced_s.is_some_and(|at| {
            t_s - at >= tu.gps_min_wait_s && pose.position_std_m() <= tu.gps_good_std_m
        });
        if fixed {
            Some(true)
        } else {
            (t_s - self.since_s >= tu.gps_wait_s).then_some(false)
        }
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
    /// A fix under way waited out without GPS: the run carries on by dead reckoning, and says so.
    fn note_no_fix(&mut self, what: &str, waited_s: f64, pose: &PoseEstimate) {
        self.notes.push(format!(
            "{what}: no GPS fix in {waited_s:.0} s at the surface; carrying on by dead reckoning \
             (position known to {:.1} m)",
            pose.position_std_m()
        ));
    }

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
        let waited_out = t_s - since >= tu.gps_wait_s;
        // Never dive blind: without a fix the dead reckoning starts wherever the filter guessed.
        let usable = pose.position_std_m() <= tu.gps_dive_max_std_m;
        if waited_out && !usable && !self.no_fix_reported {
            self.no_fix_reported = true;
            self.notes.push(format!(
                "no GPS fix in {:.0} s at the surface (position known to {:.0} m): waiting at the \
                 surface, not diving without one",
                t_s - since,
                pose.position_std_m()
            ));
        }
        if good || (waited_out && usable) {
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

    /// To the farm fix's point at the transit depth.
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
                from: fix_at,
                outbound: true,
            };
            return None;
        }
        let steer = self.goto(pose, target, self.transit_depth_m(pose), speed, false);
        self.emit(steer, phase_point("transit"), PROGRESS_TRANSIT, false)
    }

    /// The fix by the farm, under way on the first leg's line, before the circuit: towards the
    /// first corner and, while no fix has come by the corner, back towards `from` and again
    /// (a wait run straight on would carry the vehicle past the first leg, which the circuit
    /// would then skip).
    pub(super) fn farm_fix(
        &mut self,
        mut fix: SurfaceFix,
        from: [f64; 2],
        outbound: bool,
        t_s: f64,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let speed = self.plan.speed_mps;
        if let Some(fixed) = fix.done(t_s, pose, &tu) {
            if !fixed {
                self.note_no_fix("farm fix", tu.gps_wait_s, pose);
            }
            self.last_fix_s = Some(t_s);
            // Diving on the first leg's line, by its first corner.
            self.phase = Phase::Survey { corner: 0 };
            sss.collect_buoys = true;
            sss.survey_rope_depth_m = Some(self.plan.rope_depth_m);
            return None;
        }
        let corner = self.corners[0];
        let (a, b) = if outbound {
            (from, corner)
        } else {
            (corner, from)
        };
        let los = self
            .los
            .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        // Reached the end of this run with no fix yet: the next tick runs the other way.
        let turn_back = len > tu.arrival_m && los.along_m >= len;
        self.phase = Phase::FarmFix {
            fix,
            from,
            outbound: outbound != turn_back,
        };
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
        if let Some(fixed) = fix.done(t_s, pose, &tu) {
            if !fixed {
                self.note_no_fix("line fix", tu.gps_wait_s, pose);
            }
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
