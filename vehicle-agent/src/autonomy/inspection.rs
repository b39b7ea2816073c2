//! The inspection mission, the paper's ten steps as a state machine: GPS fix at the surface,
//! transit, circle the farm mapping buoys, then each line in turn (rope following once the rope
//! is seen, 180-degree turns, the next line predicted from the map or the previous rope and the
//! spacing), return and surface. It steers through [`Steer`]; it never reads truth or a clock.

use protocol::{PlanPoint, Side};

use crate::control::{
    heading_for_course, line_turn, path_turn_rate_radps, LosGuidance, PathFollower,
};
use crate::mission::LocalInspection;
use crate::perception::{farm_circuit, offset_path, BuoyClusterer, FarmMap, MapBuoy, VbgmmConfig};
use crate::pose::{wrap_angle, PoseEstimate};

use super::config::InspectionTuning;
use super::perceive::{RopeWatch, Sidescan};
use super::steer::Steer;
use super::survey_map::{fit_line_trimmed, lines_from_ropes, PriorShape, Quadratic};

/// A rope fit is believed once it holds this many inliers (SAM: more than 15 detections).
pub const MIN_ROPE_INLIERS: usize = 15;
/// A rope fit whose inliers straddle less than this is too short to steer by, m.
pub const MIN_ROPE_SPAN_M: f64 = 3.0;
/// A gap this long between steps means the run was paused, s (the tree ticks at 3-10 Hz).
const RESUME_GAP_S: f64 = 2.0;
/// The last believable rope fit is kept this far past its last confirmation, m.
const ROPE_HOLD_M: f64 = 15.0;
/// A pass's detections farther than this from their own line are not the rope, m.
const PASS_FIT_TRIM_M: f64 = 1.0;
/// Largest correction of a line's position at a pass's end for the rope's bow, m.
const BOW_MAX_M: f64 = 3.0;
/// A pass's detections must cover this share of the line to place it.
const PASS_FIT_MIN_SPAN: f64 = 0.3;
/// Depth below which the vehicle counts as surfaced, m.
pub const SURFACED_DEPTH_M: f64 = 0.3;
/// Progress once the vehicle leaves home, until the circuit starts.
const PROGRESS_TRANSIT: f64 = 0.02;
/// Share of the plan's progress given to each phase before and after the lines.
const PROGRESS_BEFORE_LINES: f64 = 0.2;
const PROGRESS_AFTER_LINES: f64 = 0.05;

/// A straight farm line, ends ordered along the farm heading (north_m, east_m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineGeom {
    pub start: [f64; 2],
    pub end: [f64; 2],
}

impl LineGeom {
    pub fn length_m(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }
    pub fn heading_rad(&self) -> f64 {
        (self.end[1] - self.start[1]).atan2(self.end[0] - self.start[0])
    }
    /// Shifted by `d_m` to starboard of its heading.
    pub fn shifted(&self, d_m: f64) -> LineGeom {
        let h = self.heading_rad();
        let (dn, de) = (-h.sin() * d_m, h.cos() * d_m);
        LineGeom {
            start: [self.start[0] + dn, self.start[1] + de],
            end: [self.end[0] + dn, self.end[1] + de],
        }
    }
}

/// One pass along a line: which line, on which side of its rope, in which direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pass {
    pub line: usize,
    /// The vehicle keeps to starboard of the rope looking along the farm heading (else port).
    pub starboard: bool,
    /// Travels along the farm heading (else against it).
    pub forward: bool,
}

impl Pass {
    /// Every line on both sides, in the order flown: line i to port going along the heading,
    /// a 180-degree turn round its end, back on its starboard side, a turn onto line i + 1.
    pub fn all(lines: usize) -> Vec<Pass> {
        (0..lines)
            .flat_map(|line| {
                [
                    Pass {
                        line,
                        starboard: false,
                        forward: true,
                    },
                    Pass {
                        line,
                        starboard: true,
                        forward: false,
                    },
                ]
            })
            .collect()
    }

    /// The side of the vehicle the rope is on during this pass.
    pub fn rope_side(&self) -> Side {
        if self.starboard == self.forward {
            Side::Port
        } else {
            Side::Starboard
        }
    }

    /// The side of the line (looking along the farm heading) the vehicle is on.
    pub fn line_side(&self) -> Side {
        if self.starboard {
            Side::Starboard
        } else {
            Side::Port
        }
    }
}

/// Where the mission is.
#[derive(Debug, Clone)]
enum Phase {
    GpsFix {
        since_s: Option<f64>,
    },
    /// To the farm fix's point, at the survey depth.
    Transit {
        fix_at: [f64; 2],
    },
    /// At the farm's vicinity, a fix before the circuit: it ends the transit's dead-reckoning
    /// drift, and the filter learns the compass's bias from how far the dead reckoning moved
    /// from the fix at home (a bias turns the whole track about the last fix).
    FarmFix {
        fix: SurfaceFix,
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

/// A fix taken at the surface under way: since when it is wanted and since when the vehicle is
/// up.
#[derive(Debug, Clone, Copy)]
struct SurfaceFix {
    since_s: f64,
    surfaced_s: Option<f64>,
}

impl SurfaceFix {
    fn new(t_s: f64) -> Self {
        Self {
            since_s: t_s,
            surfaced_s: None,
        }
    }

    /// Whether the fix is done at `t_s`: up long enough with a good estimate, or waited out.
    fn done(&mut self, t_s: f64, pose: &PoseEstimate, tu: &InspectionTuning) -> bool {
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
fn surface_under_way(heading_rad: f64, speed_mps: f64) -> Steer {
    Steer::Go {
        heading_rad,
        depth_m: 0.0,
        speed_mps,
        sonar_on: false,
        turn_rate_radps: 0.0,
    }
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
    /// When the run was last stepped, s (a gap means the operator paused it).
    last_step_s: Option<f64>,
    /// When the last surface fix of the run ended, s.
    last_fix_s: Option<f64>,
    los: LosGuidance,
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
        let passes = Pass::all(n);
        Self {
            plan,
            tuning,
            phase: Phase::GpsFix { since_s: None },
            home: None,
            corners,
            lines,
            followed: vec![None; n],
            along_m: vec![0.0; passes.len()],
            passes,
            mapped: None,
            map_source: MapSource::Prior,
            circuit_lines: None,
            rope_held: None,
            rope_held_at_m: 0.0,
            last_step_s: None,
            last_fix_s: None,
            los: LosGuidance {
                lookahead_m: tuning.lookahead_m,
            },
        }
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

    /// Whether the run is following a detected rope.
    pub fn on_rope(&self) -> bool {
        matches!(self.phase, Phase::Follow { on_rope: true, .. })
    }

    /// One tick at `t_s`.
    pub fn step(&mut self, t_s: f64, pose: &PoseEstimate, sss: &mut Sidescan) -> MissionStep {
        let tu = self.tuning;
        let depth = self.plan.depth_m;
        let speed = self.plan.speed_mps;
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
            match phase {
                Phase::GpsFix { since_s } => {
                    let since = since_s.unwrap_or(t_s);
                    self.phase = Phase::GpsFix {
                        since_s: Some(since),
                    };
                    let good = pose.position_std_m() <= tu.gps_good_std_m
                        && t_s - since >= tu.gps_min_wait_s;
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
                        continue;
                    }
                    return self.out(Steer::Surface, phase_point("gps_fix"), 0.0, false);
                }
                Phase::Transit { fix_at } => {
                    let target = fix_at;
                    if dist(pose, target) <= tu.arrival_m {
                        self.phase = Phase::FarmFix {
                            fix: SurfaceFix::new(t_s),
                        };
                        continue;
                    }
                    let steer = self.goto(pose, target, tu.survey_depth_m, speed, false);
                    return self.out(steer, phase_point("transit"), PROGRESS_TRANSIT, false);
                }
                Phase::FarmFix { mut fix } => {
                    if fix.done(t_s, pose, &tu) {
                        self.last_fix_s = Some(t_s);
                        // Diving on the first leg's line, by its first corner.
                        self.phase = Phase::Survey { corner: 0 };
                        sss.collect_buoys = true;
                        sss.survey_rope_depth_m = Some(self.plan.rope_depth_m);
                        continue;
                    }
                    self.phase = Phase::FarmFix { fix };
                    // Along the first leg's line, outside the farm by the circuit's margin.
                    let (a, b) = (
                        self.corners[0],
                        self.corners.get(1).copied().unwrap_or(self.corners[0]),
                    );
                    let los =
                        self.los
                            .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m);
                    let steer = surface_under_way(los.heading_setpoint_rad, speed);
                    return self.out(steer, phase_point("gps_fix"), PROGRESS_TRANSIT, false);
                }
                Phase::LineFix {
                    next,
                    heading_rad,
                    mut fix,
                } => {
                    if fix.done(t_s, pose, &tu) {
                        self.last_fix_s = Some(t_s);
                        self.turn_onto(next, [pose.north_m, pose.east_m], heading_rad);
                        continue;
                    }
                    self.phase = Phase::LineFix {
                        next,
                        heading_rad,
                        fix,
                    };
                    let steer = surface_under_way(heading_rad, speed);
                    return self.out(
                        steer,
                        phase_point("gps_fix"),
                        self.pass_progress(next),
                        false,
                    );
                }
                Phase::Survey { corner } => {
                    let k = self.corners.len().saturating_sub(1).max(1);
                    let (a, b) = (
                        self.corners[corner.min(k - 1)],
                        self.corners[(corner + 1).min(k)],
                    );
                    let los =
                        self.los
                            .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m);
                    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                    if los.along_m >= len - tu.arrival_m {
                        if corner + 1 >= k {
                            self.build_map(sss);
                            self.circuit_lines = Some(self.lines.clone());
                            // Buoys are still collected along the lines: they pass 3 m away
                            // there, and the final map clusters every detection.
                            sss.survey_rope_depth_m = None;
                            self.phase = Phase::Approach { pass: 0 };
                        } else {
                            self.phase = Phase::Survey { corner: corner + 1 };
                        }
                        continue;
                    }
                    let steer = Steer::Go {
                        heading_rad: los.heading_setpoint_rad,
                        depth_m: tu.survey_depth_m,
                        speed_mps: speed,
                        sonar_on: true,
                        turn_rate_radps: 0.0,
                    };
                    let p = PROGRESS_TRANSIT
                        + (PROGRESS_BEFORE_LINES - PROGRESS_TRANSIT)
                            * (corner as f64 + (los.along_m / len).clamp(0.0, 1.0))
                            / k as f64;
                    return self.out(steer, phase_point("survey"), p, true);
                }
                Phase::Approach { pass } => {
                    let half = 0.5 * self.expected(self.passes[pass].line).length_m();
                    if let Err(lead) = self.run_in(pass, -tu.lead_in_m, half, pose) {
                        let steer = self.goto(pose, lead, depth, speed, true);
                        return self.out(
                            steer,
                            self.pass_point(pass),
                            self.pass_progress(pass),
                            true,
                        );
                    }
                    self.start_pass(pass, sss);
                    continue;
                }
                Phase::Follow { pass, on_rope } => {
                    let (from, to) = self.track(pass);
                    let len = (to[0] - from[0]).hypot(to[1] - from[1]);
                    let on_track = self.los.segment(
                        (from[0], from[1]),
                        (to[0], to[1]),
                        pose.north_m,
                        pose.east_m,
                    );
                    self.along_m[pass] = on_track.along_m.clamp(0.0, len);
                    if on_track.along_m >= len + tu.overrun_m {
                        sss.rope_watch = None;
                        self.learn_line(pass, sss);
                        if pass + 1 == self.passes.len() {
                            self.cluster_buoys(sss);
                            sss.collect_buoys = false;
                        }
                        self.finish_pass(pass, t_s);
                        continue;
                    }
                    let rope = self.rope_track(pass, sss, on_track.along_m);
                    let now_on_rope = rope.is_some();
                    if now_on_rope != on_rope {
                        self.phase = Phase::Follow {
                            pass,
                            on_rope: now_on_rope,
                        };
                    }
                    let los = match rope {
                        Some((a, b)) => {
                            self.los
                                .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m)
                        }
                        None => on_track,
                    };
                    // Along a line the course over ground is what matters: crab into the
                    // cross current by the sideslip the DVL sees.
                    let steer = Steer::Go {
                        heading_rad: heading_for_course(
                            los.heading_setpoint_rad,
                            pose.u_mps,
                            pose.v_mps,
                        ),
                        depth_m: depth,
                        speed_mps: speed,
                        sonar_on: true,
                        turn_rate_radps: 0.0,
                    };
                    return self.out(steer, self.pass_point(pass), self.pass_progress(pass), true);
                }
                Phase::Turn { pass, mut path } => {
                    let los = path.update(pose.north_m, pose.east_m);
                    if path.finished(tu.arrival_m) {
                        self.start_pass(pass, sss);
                        continue;
                    }
                    let steer = Steer::Go {
                        heading_rad: los.heading_setpoint_rad,
                        depth_m: depth,
                        speed_mps: speed,
                        sonar_on: true,
                        turn_rate_radps: path_turn_rate_radps(&path.path, los.along_m, speed),
                    };
                    self.phase = Phase::Turn { pass, path };
                    return self.out(steer, self.pass_point(pass), self.pass_progress(pass), true);
                }
                Phase::Rejoin { pass, along_m } => {
                    if let Err(lead) = self.run_in(pass, along_m - tu.lead_in_m, along_m, pose) {
                        let steer = self.goto(pose, lead, depth, speed, true);
                        return self.out(
                            steer,
                            self.pass_point(pass),
                            self.pass_progress(pass),
                            true,
                        );
                    }
                    // The line learnt before the pause guides the run-in; the rope is found
                    // afresh (the vehicle drifted while it held).
                    sss.clear_rope();
                    self.rope_held = None;
                    self.phase = Phase::Follow {
                        pass,
                        on_rope: false,
                    };
                    continue;
                }
                Phase::Return => {
                    let home = self.home.unwrap_or([pose.north_m, pose.east_m]);
                    // Home needs no precision, and a radius inside the turning circle orbits.
                    if dist(pose, home) <= tu.arrival_m.max(2.0 * tu.min_turn_radius_m) {
                        self.phase = Phase::Surface;
                        continue;
                    }
                    let steer = self.goto(pose, home, tu.survey_depth_m, speed, false);
                    return self.out(
                        steer,
                        phase_point("return"),
                        1.0 - PROGRESS_AFTER_LINES,
                        false,
                    );
                }
                Phase::Surface => {
                    if pose.depth_m <= SURFACED_DEPTH_M {
                        self.phase = Phase::Done;
                        continue;
                    }
                    return self.out(
                        Steer::Surface,
                        phase_point("surface"),
                        1.0 - 0.5 * PROGRESS_AFTER_LINES,
                        false,
                    );
                }
                Phase::Done => {
                    let mut step = self.out(Steer::Surface, phase_point("surface"), 1.0, false);
                    step.complete = true;
                    return step;
                }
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

    fn goto(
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

    /// The believed line `i`: its own rope fit from its first side, else the previous line's rope
    /// moved by the spacing (fresh, where the circuit's map was made long ago in a drifting
    /// dead-reckoning frame), else the map's or the prior's.
    fn expected(&self, line: usize) -> LineGeom {
        if let Some(own) = self.followed[line] {
            return own;
        }
        if line > 0 {
            if let Some(prev) = self.followed[line - 1] {
                return prev.shifted(self.plan.spacing_m);
            }
        }
        self.lines[line]
    }

    /// The track of pass `p` (the line shifted by the standoff to the pass's side), in travel
    /// order.
    fn track(&self, p: usize) -> ([f64; 2], [f64; 2]) {
        let pass = self.passes[p];
        let offset = if pass.starboard {
            self.plan.standoff_m
        } else {
            -self.plan.standoff_m
        };
        let t = self.expected(pass.line).shifted(offset);
        if pass.forward {
            (t.start, t.end)
        } else {
            (t.end, t.start)
        }
    }

    /// The run-in onto pass `p`'s track from `from_along_m`: done (`Ok`) within a turning circle of
    /// that point, or once on the track between it and `until_along_m` heading along it; else the
    /// point to make for. Past the point, the track's own line-of-sight takes over: a goto that
    /// must hit a point inside the turning circle orbits it.
    fn run_in(
        &self,
        p: usize,
        from_along_m: f64,
        until_along_m: f64,
        pose: &PoseEstimate,
    ) -> Result<(), [f64; 2]> {
        let tu = &self.tuning;
        let (from, to) = self.track(p);
        let dir = unit(from, to);
        let lead = [
            from[0] + dir[0] * from_along_m,
            from[1] + dir[1] * from_along_m,
        ];
        let on_track = self.los.segment(
            (from[0], from[1]),
            (to[0], to[1]),
            pose.north_m,
            pose.east_m,
        );
        let heading_err = wrap_angle(pose.heading_rad - on_track.path_heading_rad).abs();
        let lined_up = on_track.along_m >= from_along_m
            && on_track.along_m < until_along_m
            && on_track.cross_track_m.abs() <= tu.arrival_m
            && heading_err < std::f64::consts::FRAC_PI_4;
        if dist(pose, lead) <= tu.arrival_m.max(2.0 * tu.min_turn_radius_m) || lined_up {
            Ok(())
        } else {
            Err(lead)
        }
    }

    fn start_pass(&mut self, p: usize, sss: &mut Sidescan) {
        sss.clear_rope();
        self.rope_held = None;
        let pass = self.passes[p];
        let l = self.expected(pass.line);
        let (start, end) = if pass.forward {
            (l.start, l.end)
        } else {
            (l.end, l.start)
        };
        // Between two lines both ropes are in view: only the side facing this rope, and only
        // detections nearer this line than the next one.
        let gate_m = self
            .tuning
            .rope_gate_m
            .min(0.5 * self.plan.spacing_m)
            .max(1.0);
        sss.rope_watch = Some(RopeWatch {
            start,
            end,
            side: Some(pass.rope_side()),
            depth_m: self.plan.rope_depth_m,
            gate_m,
        });
        self.phase = Phase::Follow {
            pass: p,
            on_rope: false,
        };
    }

    /// The offset path from the rope fit, when it is believable.
    fn rope_track(
        &mut self,
        p: usize,
        sss: &Sidescan,
        along_m: f64,
    ) -> Option<([f64; 2], [f64; 2])> {
        // A held fit nothing has confirmed for a while is stale (its rope left the view, and
        // the estimate drifts under it).
        if along_m - self.rope_held_at_m > ROPE_HOLD_M {
            self.rope_held = None;
        }
        let pass = self.passes[p];
        let Some(fit) = sss.rope_fit() else {
            return self.rope_held;
        };
        let span = (fit.end[0] - fit.start[0]).hypot(fit.end[1] - fit.start[1]);
        let expected = self.expected(pass.line);
        let travel = if pass.forward {
            expected.heading_rad()
        } else {
            wrap_angle(expected.heading_rad() + std::f64::consts::PI)
        };
        if fit.n < MIN_ROPE_INLIERS
            || span < MIN_ROPE_SPAN_M
            || wrap_angle(fit.heading_rad() - travel).abs() > self.tuning.rope_max_angle_rad
        {
            // The last believed fit of this pass stays: dropping back to the map's line, which
            // may cross the rope, loses the rope for good.
            return self.rope_held;
        }
        // The vehicle is on the rope's other side from where it sees the rope.
        let vehicle_side = match pass.rope_side() {
            Side::Port => Side::Starboard,
            Side::Starboard => Side::Port,
        };
        let path = offset_path(&fit, self.plan.standoff_m, vehicle_side);
        // Remember the rope as the farm line (ends ordered along the farm heading).
        let on_rope = |q: [f64; 2]| {
            let d = fit.direction;
            let s = (q[0] - fit.point[0]) * d[0] + (q[1] - fit.point[1]) * d[1];
            [fit.point[0] + s * d[0], fit.point[1] + s * d[1]]
        };
        self.followed[pass.line] = Some(LineGeom {
            start: on_rope(expected.start),
            end: on_rope(expected.end),
        });
        self.rope_held = Some((path.start, path.end));
        self.rope_held_at_m = along_m;
        self.rope_held
    }

    /// The rope over the whole pass, fitted through every detection the pass accepted: a long
    /// baseline that places the line's other side and the next line better than the last
    /// few metres' fit.
    fn learn_line(&mut self, p: usize, sss: &Sidescan) {
        let line = self.passes[p].line;
        let expected = self.expected(line);
        let points = sss.pass_ropes();
        let Some((c, d)) = fit_line_trimmed(points, PASS_FIT_TRIM_M) else {
            return;
        };
        let (lo, hi) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                let s = (q[0] - c[0]) * d[0] + (q[1] - c[1]) * d[1];
                (lo.min(s), hi.max(s))
            });
        let along_heading = wrap_angle(d[1].atan2(d[0]) - expected.heading_rad()).abs();
        let parallel = along_heading.min(std::f64::consts::PI - along_heading);
        if points.len() < MIN_ROPE_INLIERS
            || hi - lo < PASS_FIT_MIN_SPAN * expected.length_m()
            || parallel > self.tuning.rope_max_angle_rad
        {
            return;
        }
        // A long rope bows (metres over 200 m) and the next pass starts where this one ended:
        // the line keeps the whole pass's direction but goes through the rope's position at
        // the pass's end, from a quadratic fit of the detections' offsets along it.
        let (a, b) = self.track(p);
        let travel = unit(a, b);
        let end_s = if d[0] * travel[0] + d[1] * travel[1] >= 0.0 {
            hi
        } else {
            lo
        };
        let normal = [-d[1], d[0]];
        let samples: Vec<(f64, f64)> = points
            .iter()
            .map(|q| {
                let (dn, de) = (q[0] - c[0], q[1] - c[1]);
                (dn * d[0] + de * d[1], dn * normal[0] + de * normal[1])
            })
            .filter(|(_, r)| r.abs() <= PASS_FIT_TRIM_M)
            .collect();
        let shift = Quadratic::fit(&samples)
            .map_or(0.0, |q| q.at(end_s))
            .clamp(-BOW_MAX_M, BOW_MAX_M);
        let c = [c[0] + shift * normal[0], c[1] + shift * normal[1]];
        let on_line = |q: [f64; 2]| {
            let s = (q[0] - c[0]) * d[0] + (q[1] - c[1]) * d[1];
            [c[0] + s * d[0], c[1] + s * d[1]]
        };
        self.followed[line] = Some(LineGeom {
            start: on_line(expected.start),
            end: on_line(expected.end),
        });
    }

    fn finish_pass(&mut self, p: usize, t_s: f64) {
        self.along_m[p] = self.expected(self.passes[p].line).length_m();
        let next = p + 1;
        if next >= self.passes.len() {
            self.phase = Phase::Return;
            return;
        }
        let (start, end) = self.track(p);
        let heading = (end[1] - start[1]).atan2(end[0] - start[0]);
        // A fix after a line's second side: beyond the line's end, outside the farm.
        let fix_due = self.tuning.line_fix_every_s.is_some_and(|every| {
            self.passes[p].starboard && self.last_fix_s.is_none_or(|last| t_s - last >= every)
        });
        if fix_due {
            self.phase = Phase::LineFix {
                next,
                heading_rad: heading,
                fix: SurfaceFix::new(t_s),
            };
            return;
        }
        let dir = [heading.cos(), heading.sin()];
        let turn_from = [
            end[0] + dir[0] * self.tuning.overrun_m,
            end[1] + dir[1] * self.tuning.overrun_m,
        ];
        self.turn_onto(next, turn_from, heading);
    }

    /// The 180-degree turn from `from` on `heading_rad` onto pass `next`'s track (or a run-in
    /// when no turn fits).
    fn turn_onto(&mut self, next: usize, from: [f64; 2], heading_rad: f64) {
        let dir = [heading_rad.cos(), heading_rad.sin()];
        // The next track's start, across the current direction (positive to starboard).
        let (next_start, _) = self.track(next);
        let lateral = (next_start[0] - from[0]) * -dir[1] + (next_start[1] - from[1]) * dir[0];
        match line_turn(
            from[0],
            from[1],
            heading_rad,
            lateral.abs().max(0.5),
            lateral > 0.0,
            self.tuning.min_turn_radius_m,
        ) {
            Ok(path) => {
                self.phase = Phase::Turn {
                    pass: next,
                    path: Box::new(PathFollower::new(path, self.los)),
                }
            }
            Err(_) => self.phase = Phase::Approach { pass: next },
        }
    }

    /// Cluster every buoy detection so far into the buoy map; false when there is nothing to map.
    fn cluster_buoys(&mut self, sss: &Sidescan) -> bool {
        let expected_buoys = self.plan.lines.iter().map(|l| l.buoys.len()).sum::<usize>();
        let clusterer = BuoyClusterer {
            config: VbgmmConfig::default(),
            max_components: expected_buoys.max(1),
        };
        let Ok(mixture) = clusterer.fit(sss.buoy_points()) else {
            return false;
        };
        let buoys: Vec<(MapBuoy, usize)> = mixture
            .components
            .iter()
            .map(|c| (MapBuoy::from(c), c.count.round().max(0.0) as usize))
            .collect();
        let any = !buoys.is_empty();
        self.mapped = Some(buoys);
        any
    }

    /// The farm's lines from the circuit: from its rope detections when a rope stands out, else
    /// from the buoy map; the buoys are clustered either way.
    fn build_map(&mut self, sss: &Sidescan) {
        let clustered = self.cluster_buoys(sss);
        let prior = PriorShape {
            center: [self.plan.center.north_m, self.plan.center.east_m],
            heading_rad: self.plan.heading_rad,
            lines: self.lines.len(),
            spacing_m: self.plan.spacing_m,
            line_length_m: self.plan.line_length_m,
            heading_tolerance_rad: self.tuning.map_heading_tolerance_rad,
        };
        if let Some(farm) = lines_from_ropes(sss.survey_ropes(), &prior) {
            self.lines = farm.lines;
            self.map_source = MapSource::Ropes;
            return;
        }
        if !clustered {
            return;
        }
        let buoys: Vec<MapBuoy> = self.mapped.iter().flatten().map(|(b, _)| *b).collect();
        let Ok(fit) = FarmMap::fit(
            &buoys,
            self.plan.heading_rad,
            self.tuning.map_heading_tolerance_rad,
            self.lines.len(),
        ) else {
            return;
        };
        if fit.lines.len() != self.lines.len() {
            return;
        }
        // Lines the prior's spacing cannot explain are clutter, not the farm.
        let spacing_ok = fit.lines.windows(2).all(|w| {
            let a = LineGeom {
                start: w[0].start,
                end: w[0].end,
            };
            let mid = [
                (w[1].start[0] + w[1].end[0]) / 2.0,
                (w[1].start[1] + w[1].end[1]) / 2.0,
            ];
            let d = crate::autonomy::perceive::distance_to_line(a.start, a.end, mid);
            (d - self.plan.spacing_m).abs() <= 0.3 * self.plan.spacing_m
        });
        if !spacing_ok {
            return;
        }
        let flipped =
            wrap_angle(fit.heading_rad - self.plan.heading_rad).abs() > std::f64::consts::FRAC_PI_2;
        let mut lines: Vec<LineGeom> = fit
            .lines
            .iter()
            .map(|l| {
                let g = LineGeom {
                    start: l.start,
                    end: l.end,
                };
                if flipped {
                    LineGeom {
                        start: g.end,
                        end: g.start,
                    }
                } else {
                    g
                }
            })
            .collect();
        if flipped {
            lines.reverse();
        }
        // A line shorter than half the prior's length lost buoys: keep the prior's length, centred.
        for (i, l) in lines.iter_mut().enumerate() {
            let prior = self.lines[i];
            if l.length_m() < 0.5 * prior.length_m() {
                let mid = [(l.start[0] + l.end[0]) / 2.0, (l.start[1] + l.end[1]) / 2.0];
                let h = l.heading_rad();
                let half = prior.length_m() / 2.0;
                *l = LineGeom {
                    start: [mid[0] - half * h.cos(), mid[1] - half * h.sin()],
                    end: [mid[0] + half * h.cos(), mid[1] + half * h.sin()],
                };
            }
        }
        self.lines = lines;
        self.map_source = MapSource::Buoys;
    }

    /// The lines as the circuit placed them (prior, buoy map or ropes), once it is done.
    pub fn circuit_lines(&self) -> Option<&[LineGeom]> {
        self.circuit_lines.as_deref()
    }

    /// Where the lines the run steers by came from.
    pub fn map_source(&self) -> MapSource {
        self.map_source
    }

    fn pass_point(&self, p: usize) -> PlanPoint {
        let pass = self.passes[p];
        PlanPoint::Line {
            line: pass.line,
            side: pass.line_side(),
            along_m: self.along_m[p],
        }
    }

    fn pass_progress(&self, p: usize) -> f64 {
        let n = self.passes.len().max(1) as f64;
        let len = self.expected(self.passes[p].line).length_m().max(1e-6);
        let frac = (self.along_m[p] / len).clamp(0.0, 1.0);
        PROGRESS_BEFORE_LINES
            + (1.0 - PROGRESS_BEFORE_LINES - PROGRESS_AFTER_LINES) * (p as f64 + frac) / n
    }
}

fn phase_point(name: &str) -> PlanPoint {
    PlanPoint::Phase {
        name: name.to_string(),
    }
}

fn dist(pose: &PoseEstimate, p: [f64; 2]) -> f64 {
    (p[0] - pose.north_m).hypot(p[1] - pose.east_m)
}

fn unit(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (dn, de) = (b[0] - a[0], b[1] - a[1]);
    let l = dn.hypot(de).max(1e-9);
    [dn / l, de / l]
}

/// Where to surface for the fix before the circuit: on the line of the circuit's first leg, at
/// least `run_m` before its first corner (the vehicle runs along the leg at the surface while it
/// fixes, and dives by the corner), and at least `leg_m` from home, so the fix shows how far the
/// dead reckoning drifted on the way.
fn farm_fix_point(home: [f64; 2], corners: &[[f64; 2]], leg_m: f64, run_m: f64) -> [f64; 2] {
    let Some(&first) = corners.first() else {
        return home;
    };
    let back = match corners.get(1) {
        Some(&next) => unit(next, first),
        None => return first,
    };
    // |first + s * back - home| = leg_m, the smallest s >= 0.
    let w = [first[0] - home[0], first[1] - home[1]];
    let b = w[0] * back[0] + w[1] * back[1];
    let c = w[0] * w[0] + w[1] * w[1] - leg_m * leg_m;
    let far_enough = if c >= 0.0 {
        0.0
    } else {
        -b + (b * b - c).sqrt()
    };
    let s = far_enough.max(run_m.max(0.0));
    [first[0] + s * back[0], first[1] + s * back[1]]
}

/// The circuit round the prior farm at `margin_m`, starting at the corner before line 0's start.
fn survey_corners(plan: &LocalInspection, margin_m: f64) -> Vec<[f64; 2]> {
    farm_circuit(
        [plan.center.north_m, plan.center.east_m],
        plan.heading_rad,
        plan.lines.len(),
        plan.spacing_m,
        plan.line_length_m,
        margin_m,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
