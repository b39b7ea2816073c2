//! The inspection mission, the paper's ten steps as a state machine: GPS fix at the surface,
//! transit, circle the farm mapping buoys, then each line in turn (rope following once the rope
//! is seen, 180-degree turns, the next line predicted from the map or the previous rope and the
//! spacing), return and surface. It steers through [`Steer`]; it never reads truth or a clock.
//!
//! The phases live one family to a module: `fixes` (the surface fixes at home, by the farm and
//! between lines), `survey` (the circuit and the map it makes), `passes` (run-ins, rope following,
//! turns and rejoins on each line's sides) and `homing` (return and surface); `geometry` holds the
//! lines, passes and the circuit they share. This module holds the run's state and the loop that
//! hands each tick to its phase.

mod coverage;
mod fixes;
mod geometry;
mod homing;

mod pass_fit;
mod passes;
mod survey;

use protocol::{PathSegmentKind, PlanPoint};

use crate::control::{LosGuidance, PathFollower};
use crate::mission::LocalInspection;
use crate::perception::MapBuoy;
use hardware::pose::PoseEstimate;

use super::config::InspectionTuning;
use super::perceive::Sidescan;
use super::steer::Steer;

use coverage::Coverage;
use fixes::SurfaceFix;
use geometry::survey_corners;
pub use geometry::{LineGeom, Pass};

/// A rope fit is believed once it holds this many inliers (SAM: more than 15 detections).
pub const MIN_ROPE_INLIERS: usize = 15;
/// A rope fit whose inliers straddle less than this is too short to steer by, m.
pub const MIN_ROPE_SPAN_M: f64 = 3.0;
/// A gap this long between steps means the run was paused, s (the tree ticks at 3-10 Hz).
const RESUME_GAP_S: f64 = 2.0;
/// Depth below which the vehicle counts as surfaced, m.
pub const SURFACED_DEPTH_M: f64 = 0.3;
/// Progress once the vehicle leaves home, until the circuit starts.
const PROGRESS_TRANSIT: f64 = 0.02;
/// Share of the plan's progress given to each phase before and after the lines.
const PROGRESS_BEFORE_LINES: f64 = 0.2;
const PROGRESS_AFTER_LINES: f64 = 0.05;

/// Where the mission is.
#[derive(Debug, Clone)]
enum Phase {
    GpsFix {
        since_s: Option<f64>,
    },
    /// To the farm fix's point, at the transit depth.
    Transit {
        fix_at: [f64; 2],
    },
    /// At the farm's vicinity, a fix before the circuit: it ends the transit's dead-reckoning
    /// drift, and the filter learns the compass's bias from how far the dead reckoning moved
    /// from the fix at home (a bias turns the whole track about the last fix). The vehicle
    /// shuttles at the surface between the fix's point and the circuit's first corner
    /// (`outbound`: towards the corner), so a long wait does not carry it past the first leg.
    FarmFix {
        fix: SurfaceFix,
        from: [f64; 2],
        outbound: bool,
    },
    Survey {
        corner: usize,
    },
    /// Beyond a line's end after its second side, a fix under way on the pass's heading, then
    /// the turn onto `next`.
    LineFix {
        next: usize,
        heading_rad: f64,
        fix: SurfaceFix,
    },
    Approach {
        pass: usize,
    },
    Follow {
        pass: usize,
        on_rope: bool,
    },
    Turn {
        pass: usize,
        path: Box<PathFollower>,
    },
    /// Back onto a pass's track after a pause, run in from before the paused metres.
    Rejoin {
        pass: usize,
        along_m: f64,
    },
    Return,
    Surface,
    Done,
}

/// What the mission asks for this tick.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionStep {
    pub steer: Steer,
    pub point: PlanPoint,
    pub progress: f64,
    pub complete: bool,
    /// Following a detected rope (the tree's line-following branch).
    pub on_rope: bool,
    /// The sidescan is needed.
    pub sonar_on: bool,
}

/// One inspection run.
#[derive(Debug, Clone)]
pub struct Inspection {
    plan: LocalInspection,
    tuning: InspectionTuning,
    phase: Phase,
    home: Option<[f64; 2]>,
    corners: Vec<[f64; 2]>,
    lines: Vec<LineGeom>,
    passes: Vec<Pass>,
    /// Lines refined by their rope fits, for the line's other side and predicting the next.
    followed: Vec<Option<LineGeom>>,
    /// Along-track progress on each pass's track, m.
    along_m: Vec<f64>,
    mapped: Option<Vec<(MapBuoy, usize)>>,
    map_source: MapSource,
    /// The lines as the circuit placed them, before any pass refined them.
    circuit_lines: Option<Vec<LineGeom>>,
    /// The offset path of the last believable rope fit of the current pass.
    rope_held: Option<([f64; 2], [f64; 2])>,
    /// Along-track metres at which `rope_held` was last confirmed by a believable fit.
    rope_held_at_m: f64,
    /// The direction of the line as the current pass began: the rope fits' steady reference.
    pass_heading_rad: f64,
    /// What the pass's line had been placed at by earlier passes when it began; it stands again
    /// when the pass's own detections cannot place the line at its end.
    followed_at_pass_start: Option<LineGeom>,
    /// When the run was last stepped, s (a gap means the operator paused it).
    last_step_s: Option<f64>,
    /// When the last surface fix of the run ended, s.
    last_fix_s: Option<f64>,
    los: LosGuidance,
    /// Things the operator should hear of (a fix waited out), until the brain takes them.
    notes: Vec<String>,
    /// The home fix's wait ran out without GPS and that was reported.
    no_fix_reported: bool,
    /// What each line side's passes saw of the rope.
    coverage: Coverage,
    /// The current pass's rope detections already put into `coverage`.
    covered_upto: usize,
}

/// Where the inspection's lines come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapSource {
    /// The operator's prior (the circuit found nothing better).
    Prior,
    /// The ropes the circuit's sidescan saw.
    Ropes,
    /// The buoys the circuit mapped.
    Buoys,
}

impl Inspection {
    /// A run of `plan` starting now.
    pub fn new(plan: LocalInspection, tuning: InspectionTuning) -> Self {
        let lines: Vec<LineGeom> = plan
            .lines
            .iter()
            .map(|l| LineGeom {
                start: [l.start.north_m, l.start.east_m],
                end: [l.end.north_m, l.end.east_m],
            })
            .collect();
        let corners = survey_corners(&plan, tuning.survey_margin_m);
        let n = lines.len();
        let mut run = Self {
            plan,
            tuning,
            phase: Phase::GpsFix { since_s: None },
            home: None,
            corners,
            lines,
            followed: vec![None; n],
            along_m: Vec::new(),
            passes: Vec::new(),
            mapped: None,
            map_source: MapSource::Prior,
            circuit_lines: None,
            rope_held: None,
            rope_held_at_m: 0.0,
            pass_heading_rad: 0.0,
            followed_at_pass_start: None,
            last_step_s: None,
            last_fix_s: None,
            los: LosGuidance {
                lookahead_m: tuning.lookahead_m,
            },
            notes: Vec::new(),
            no_fix_reported: false,
            coverage: Coverage::default(),
            covered_upto: 0,
        };
        // Until the circuit ends where it began (the corner before line 0's start), the order
        // is the one from there; the circuit's end orders them again from where it is.
        let circuit_end = run
            .corners
            .last()
            .copied()
            .unwrap_or([run.plan.center.north_m, run.plan.center.east_m]);
        run.order_passes(circuit_end);
        run
    }

    /// The passes over the assigned lines in the sweep (across the farm either way, starting
    /// at either end of the lines) whose first track starts nearest `from`: lines between
    /// the assigned ones cost the same each way, so only the run-in differs. Ties keep the
    /// whole-farm order (to starboard, along the heading).
    fn order_passes(&mut self, from: [f64; 2]) {
        let mut best: Option<(f64, Vec<Pass>)> = None;
        for (ascending, forward) in [(true, true), (true, false), (false, true), (false, false)] {
            self.passes = Pass::sweep(&self.plan.assigned, ascending, forward);
            if self.passes.is_empty() {
                break;
            }
            let (start, _) = self.track(0);
            let d = (start[0] - from[0]).hypot(start[1] - from[1]);
            if best.as_ref().is_none_or(|(b, _)| d < *b - 1e-6) {
                best = Some((d, self.passes.clone()));
            }
        }
        self.passes = best.map(|(_, p)| p).unwrap_or_default();
        self.along_m = vec![0.0; self.passes.len()];
    }

    /// Warnings raised since the last call, for the vehicle's events.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }

    /// The buoys as mapped by the circuit (cluster means), once it is done.
    pub fn mapped_buoys(&self) -> Option<&[(MapBuoy, usize)]> {
        self.mapped.as_deref()
    }

    /// The lines the run steers by (prior, then map, then refined by ropes).
    pub fn lines(&self) -> Vec<LineGeom> {
        self.lines
            .iter()
            .zip(&self.followed)
            .map(|(l, f)| f.unwrap_or(*l))
            .collect()
    }

    /// What the run is doing now, in the plan preview's terms (surface fixes under way count as
    /// fixes, run-ins and rejoins as transit).
    pub fn segment(&self) -> PathSegmentKind {
        match self.phase {
            Phase::GpsFix { .. } | Phase::FarmFix { .. } | Phase::LineFix { .. } => {
                PathSegmentKind::GpsFix
            }
            Phase::Transit { .. } | Phase::Approach { .. } | Phase::Rejoin { .. } => {
                PathSegmentKind::Transit
            }
            Phase::Survey { .. } => PathSegmentKind::Survey,
            Phase::Follow { .. } => PathSegmentKind::Line,
            Phase::Turn { .. } => PathSegmentKind::Turn,
            Phase::Return => PathSegmentKind::Return,
            Phase::Surface | Phase::Done => PathSegmentKind::Surface,
        }
    }

    /// What the sidescan saw of each line side passed so far, for the farm map.
    pub fn coverage(&self) -> Vec<protocol::SideCoverage> {
        self.coverage.report()
    }

    /// Whether the run is following a detected rope.
    pub fn on_rope(&self) -> bool {
        matches!(self.phase, Phase::Follow { on_rope: true, .. })
    }

    /// One tick at `t_s`.
    pub fn step(&mut self, t_s: f64, pose: &PoseEstimate, sss: &mut Sidescan) -> MissionStep {
        // Not stepped for a while: the operator paused. A pass resumes with a run-in from
        // before the paused metres, since the vehicle drifted while it held.
        let resumed = self
            .last_step_s
            .is_some_and(|last| t_s - last > RESUME_GAP_S);
        self.last_step_s = Some(t_s);
        if resumed {
            if let Phase::Follow { pass, .. } = self.phase {
                self.phase = Phase::Rejoin {
                    pass,
                    along_m: self.along_m[pass],
                };
            }
        }
        loop {
            let phase = self.phase.clone();
            let step = match phase {
                Phase::GpsFix { since_s } => self.gps_fix(since_s, t_s, pose),
                Phase::Transit { fix_at } => self.transit(fix_at, t_s, pose),
                Phase::FarmFix {
                    fix,
                    from,
                    outbound,
                } => self.farm_fix(fix, from, outbound, t_s, pose, sss),
                Phase::LineFix {
                    next,
                    heading_rad,
                    fix,
                } => self.line_fix(next, heading_rad, fix, t_s, pose),
                Phase::Survey { corner } => self.survey(corner, pose, sss),
                Phase::Approach { pass } => self.approach(pass, pose, sss),
                Phase::Follow { pass, on_rope } => self.follow(pass, on_rope, t_s, pose, sss),
                Phase::Turn { pass, path } => self.turn(pass, path, pose, sss),
                Phase::Rejoin { pass, along_m } => self.rejoin(pass, along_m, pose, sss),
                Phase::Return => self.return_home(pose),
                Phase::Surface => self.surface(pose),
                Phase::Done => Some(self.done()),
            };
            if let Some(step) = step {
                return step;
            }
        }
    }

    fn out(&self, steer: Steer, point: PlanPoint, progress: f64, sonar_on: bool) -> MissionStep {
        MissionStep {
            steer,
            point,
            progress: progress.clamp(0.0, 1.0),
            complete: false,
            on_rope: self.on_rope(),
            sonar_on,
        }
    }

    /// A phase's answer for this tick (`None` from a phase means it moved on: tick again).
    fn emit(
        &self,
        steer: Steer,
        point: PlanPoint,
        progress: f64,
        sonar_on: bool,
    ) -> Option<MissionStep> {
        Some(self.out(steer, point, progress, sonar_on))
    }

    pub(super) fn goto(
        &self,
        pose: &PoseEstimate,
        to: [f64; 2],
        depth_m: f64,
        speed_mps: f64,
        sonar_on: bool,
    ) -> Steer {
        Steer::Go {
            heading_rad: (to[1] - pose.east_m).atan2(to[0] - pose.north_m),
            depth_m,
            speed_mps,
            sonar_on,
            turn_rate_radps: 0.0,
        }
    }

    /// The lines as the circuit placed them (prior, buoy map or ropes), once it is done.
    pub fn circuit_lines(&self) -> Option<&[LineGeom]> {
        self.circuit_lines.as_deref()
    }

    /// Where the lines the run steers by came from.
    pub fn map_source(&self) -> MapSource {
        self.map_source
    }

    pub(super) fn pass_point(&self, p: usize) -> PlanPoint {
        let pass = self.passes[p];
        PlanPoint::Line {
            line: pass.line,
            side: pass.line_side(),
            along_m: self.along_m[p],
        }
    }

    pub(super) fn pass_progress(&self, p: usize) -> f64 {
        let n = self.passes.len().max(1) as f64;
        let len = self.expected(self.passes[p].line).length_m().max(1e-6);
        let frac = (self.along_m[p] / len).clamp(0.0, 1.0);
        PROGRESS_BEFORE_LINES
            + (1.0 - PROGRESS_BEFORE_LINES - PROGRESS_AFTER_LINES) * (p as f64 + frac) / n
    }
}

#[cfg(test)]
mod tests {
    use super::geometry::{farm_fix_point, Pass};

    #[test]
    fn a_sweep_flies_both_sides_of_each_line_turning_towards_the_next() {
        let side = |p: &Pass| (p.line, p.starboard, p.forward);
        let to_starboard: Vec<_> = Pass::sweep(&[1, 3], true, true).iter().map(side).collect();
        assert_eq!(
            to_starboard,
            [
                (1, false, true),
                (1, true, false),
                (3, false, true),
                (3, true, false)
            ]
        );
        let to_port: Vec<_> = Pass::sweep(&[1, 3], false, false)
            .iter()
            .map(side)
            .collect();
        assert_eq!(
            to_port,
            [
                (3, true, false),
                (3, false, true),
                (1, true, false),
                (1, false, true)
            ]
        );
        assert_eq!(Pass::all(2), Pass::sweep(&[0, 1], true, true));
    }

    const CORNERS: [[f64; 2]; 5] = [
        [0.0, 0.0],
        [50.0, 0.0],
        [50.0, 20.0],
        [0.0, 20.0],
        [0.0, 0.0],
    ];

    #[test]
    fn a_far_home_puts_the_farm_fix_the_surface_run_before_the_first_corner() {
        assert_eq!(
            farm_fix_point([-200.0, -10.0], &CORNERS, 40.0, 30.0),
            [-30.0, 0.0]
        );
    }

    #[test]
    fn a_near_home_puts_the_farm_fix_back_along_the_first_leg_at_the_leg_length() {
        let home = [5.0, -5.0];
        let fix = farm_fix_point(home, &CORNERS, 40.0, 10.0);
        // Behind the first corner on the first leg's line (north of it runs the leg).
        assert!(fix[0] < -10.0 && fix[1].abs() < 1e-9, "{fix:?}");
        let d = (fix[0] - home[0]).hypot(fix[1] - home[1]);
        assert!((d - 40.0).abs() < 1e-9, "{d}");
    }

    #[test]
    fn no_circuit_means_the_fix_is_at_home() {
        assert_eq!(farm_fix_point([3.0, 4.0], &[], 40.0, 30.0), [3.0, 4.0]);
        assert_eq!(
            farm_fix_point([3.0, 4.0], &CORNERS[..1], 40.0, 30.0),
            [0.0, 0.0]
        );
    }
}
