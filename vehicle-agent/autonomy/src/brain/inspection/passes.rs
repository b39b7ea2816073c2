//! The passes along each line's two sides: the run-in onto a pass's track, rope following on the
//! side-gated RANSAC fit, the line refitted through the whole pass at its end, the 180-degree
//! turn onto the next pass, and the rejoin after a pause.

use protocol::Side;

use crate::control::{heading_for_course, line_turn, path_turn_rate_radps, PathFollower};
use crate::perception::offset_path;
use hardware::pose::{wrap_angle, PoseEstimate};

use super::fixes::SurfaceFix;
use super::geometry::{dist, unit, LineGeom};
use super::pass_fit::refit_line;
use super::{Inspection, MissionStep, Phase, MIN_ROPE_INLIERS, MIN_ROPE_SPAN_M};
use crate::brain::perceive::{RopeWatch, Sidescan};
use crate::brain::steer::Steer;

/// The last believable rope fit is kept this far past its last confirmation, m.
const ROPE_HOLD_M: f64 = 15.0;

impl Inspection {
    /// The run-in onto a pass's track.
    pub(super) fn approach(
        &mut self,
        pass: usize,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let depth = self.plan.depth_m;
        let speed = self.plan.speed_mps;
        let half = 0.5 * self.expected(self.passes[pass].line).length_m();
        if let Err(lead) = self.run_in(pass, -tu.lead_in_m, half, pose) {
            let steer = self.goto(pose, lead, depth, speed, true);
            return self.emit(steer, self.pass_point(pass), self.pass_progress(pass), true);
        }
        self.start_pass(pass, sss);
        None
    }

    /// Along a pass: on the rope's offset path once the rope is believed, else on the expected track.
    pub(super) fn follow(
        &mut self,
        pass: usize,
        on_rope: bool,
        t_s: f64,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let depth = self.plan.depth_m;
        let speed = self.plan.speed_mps;
        let (from, to) = self.track(pass);
        let len = (to[0] - from[0]).hypot(to[1] - from[1]);
        let on_track = self.los.segment(
            (from[0], from[1]),
            (to[0], to[1]),
            pose.north_m,
            pose.east_m,
        );
        self.along_m[pass] = on_track.along_m.clamp(0.0, len);
        self.note_coverage(pass, sss);
        if on_track.along_m >= len + tu.overrun_m {
            sss.rope_watch = None;
            let line = self.passes[pass].line;
            let side = self.passes[pass].line_side();
            self.coverage
                .pass_ended(line, side, &self.expected(line), sss.pass_ropes());
            self.learn_line(pass, sss);
            if pass + 1 == self.passes.len() {
                self.cluster_buoys(sss);
                sss.collect_buoys = false;
            }
            self.finish_pass(pass, t_s);
            return None;
        }
        let rope = self.rope_track(pass, sss, on_track.along_m);
        let now_on_rope = rope.is_some();
        // Until a rope fit is held, the rope is taken from either side: a line model metres off
        // can put the vehicle over the rope or past it, where the rope shows on the other side.
        // Once held, only the side facing the rope (the neighbour's rope lies on the other).
        if let Some(watch) = sss.rope_watch.as_mut() {
            watch.side = now_on_rope.then(|| self.passes[pass].rope_side());
        }
        if now_on_rope != on_rope {
            self.phase = Phase::Follow {
                pass,
                on_rope: now_on_rope,
            };
        }
        let los = match rope {
            Some((a, b)) => self
                .los
                .segment((a[0], a[1]), (b[0], b[1]), pose.north_m, pose.east_m),
            None => on_track,
        };
        // Along a line the course over ground is what matters: crab into the
        // cross current by the sideslip the DVL sees.
        let steer = Steer::Go {
            heading_rad: heading_for_course(los.heading_setpoint_rad, pose.u_mps, pose.v_mps),
            depth_m: depth,
            speed_mps: speed,
            sonar_on: true,
            turn_rate_radps: 0.0,
        };
        self.emit(steer, self.pass_point(pass), self.pass_progress(pass), true)
    }

    /// The 180-degree turn onto the next pass.
    pub(super) fn turn(
        &mut self,
        pass: usize,
        mut path: Box<PathFollower>,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let depth = self.plan.depth_m;
        let speed = self.plan.speed_mps;
        let los = path.update(pose.north_m, pose.east_m);
        if path.finished(tu.arrival_m) {
            self.start_pass(pass, sss);
            return None;
        }
        let steer = Steer::Go {
            heading_rad: los.heading_setpoint_rad,
            depth_m: depth,
            speed_mps: speed,
            sonar_on: true,
            turn_rate_radps: path_turn_rate_radps(&path.path, los.along_m, speed),
        };
        self.phase = Phase::Turn { pass, path };
        self.emit(steer, self.pass_point(pass), self.pass_progress(pass), true)
    }

    /// Back onto a pass after a pause, from before the paused metres.
    pub(super) fn rejoin(
        &mut self,
        pass: usize,
        along_m: f64,
        pose: &PoseEstimate,
        sss: &mut Sidescan,
    ) -> Option<MissionStep> {
        let tu = self.tuning;
        let depth = self.plan.depth_m;
        let speed = self.plan.speed_mps;
        if let Err(lead) = self.run_in(pass, along_m - tu.lead_in_m, along_m, pose) {
            let steer = self.goto(pose, lead, depth, speed, true);
            return self.emit(steer, self.pass_point(pass), self.pass_progress(pass), true);
        }
        // The line learnt before the pause guides the run-in; the rope is found
        // afresh (the vehicle drifted while it held).
        sss.clear_rope();
        self.covered_upto = 0;
        self.rope_held = None;
        self.phase = Phase::Follow {
            pass,
            on_rope: false,
        };
        None
    }

    /// The rope detections the pass accepted since the last tick, into the line side's
    /// coverage (placed on the line the pass steers by), each judged from where the vehicle
    /// took its ping, not where it is now (the tracker decides pings late).
    fn note_coverage(&mut self, p: usize, sss: &Sidescan) {
        let pass = self.passes[p];
        let geom = self.expected(pass.line);
        let ropes = sss.pass_ropes();
        let origins = sss.pass_rope_origins();
        for (&rope, &from) in ropes.iter().zip(origins).skip(self.covered_upto) {
            self.coverage.see(
                pass.line,
                pass.line_side(),
                &geom,
                from,
                rope,
                self.plan.standoff_m,
            );
        }
        self.covered_upto = ropes.len();
    }

    /// The believed line `i`: its own rope fit from its first side, else the neighbouring line's
    /// rope (to port, else to starboard) moved by the spacing (fresh, where the circuit's map was made long ago in a drifting
    /// dead-reckoning frame), else the map's or the prior's.
    pub(super) fn expected(&self, line: usize) -> LineGeom {
        if let Some(own) = self.followed[line] {
            return own;
        }
        if line > 0 {
            if let Some(prev) = self.followed[line - 1] {
                return prev.shifted(self.plan.spacing_m);
            }
        }
        // A sweep to port follows the line to starboard first.
        if let Some(Some(next)) = self.followed.get(line + 1) {
            return next.shifted(-self.plan.spacing_m);
        }
        self.lines[line]
    }

    /// The track of pass `p` (the line shifted by the standoff to the pass's side), in travel
    /// order.
    pub(super) fn track(&self, p: usize) -> ([f64; 2], [f64; 2]) {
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
        self.covered_upto = 0;
        self.rope_held = None;
        let pass = self.passes[p];
        let l = self.expected(pass.line);
        self.pass_heading_rad = l.heading_rad();
        self.followed_at_pass_start = self.followed[pass.line];
        self.coverage.begin(pass.line, pass.line_side(), &l);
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
            side: None,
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
        // Judged against the line as the pass began: each accepted fit moves the line, and a
        // check against the moved line let a sunken rope's half turn it 20 degrees a fit.
        let travel = if pass.forward {
            self.pass_heading_rad
        } else {
            wrap_angle(self.pass_heading_rad + std::f64::consts::PI)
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
        let fit = fit.steadied(self.pass_heading_rad, sss.detector_kind().fit_steadying_m());
        let path = offset_path(&fit, self.plan.standoff_m, vehicle_side);
        // Remember the rope as the farm line (ends ordered along the farm heading). The ends
        // are the circuit's, put on the rope: putting the last fit's ends on each new fit
        // shortened the line by the cosine of every small turn between fits, metres a pass.
        let on_rope = |q: [f64; 2]| {
            let d = fit.direction;
            let s = (q[0] - fit.point[0]) * d[0] + (q[1] - fit.point[1]) * d[1];
            [fit.point[0] + s * d[0], fit.point[1] + s * d[1]]
        };
        let ends = self.lines[pass.line];
        self.followed[pass.line] = Some(LineGeom {
            start: on_rope(ends.start),
            end: on_rope(ends.end),
        });
        self.rope_held = Some((path.start, path.end));
        self.rope_held_at_m = along_m;
        self.rope_held
    }

    /// The line refitted through every detection the pass accepted (see
    /// [`refit_line`]); unchanged when they do not place it.
    fn learn_line(&mut self, p: usize, sss: &Sidescan) {
        let line = self.passes[p].line;
        let expected = self.expected(line);
        let (a, b) = self.track(p);
        if let Some(fit) = refit_line(
            sss.pass_ropes(),
            &expected,
            unit(a, b),
            self.tuning.rope_max_angle_rad,
        ) {
            self.followed[line] = Some(fit);
        } else {
            // The rope fits along the way moved the line; without a pass-long fit to confirm
            // them, the last local fit (a sinking rope's, say) is not the line.
            self.followed[line] = self.followed_at_pass_start;
        }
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
        // Passes come in pairs, a line's two sides: odd passes end a line.
        let fix_due = self.tuning.line_fix_every_s.is_some_and(|every| {
            p % 2 == 1 && self.last_fix_s.is_none_or(|last| t_s - last >= every)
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
    pub(super) fn turn_onto(&mut self, next: usize, from: [f64; 2], heading_rad: f64) {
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
}
