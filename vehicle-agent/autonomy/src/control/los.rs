//! Line-of-sight guidance: the heading that steers onto a line or path, and the cross-track
//! error. Stateless apart from a path follower's progress; it never commands actuators.

use serde::{Deserialize, Serialize};

use super::path::Path;
use hardware::pose::wrap_angle;

/// SAM's LOS lookahead, 3.0 m (sam-system.md; 1-20 m configurable).
pub const SAM_LOOKAHEAD_M: f64 = 3.0;
/// Below this speed over ground the sideslip angle is meaningless and taken as zero, m/s.
const MIN_SPEED_FOR_SIDESLIP_MPS: f64 = 0.2;
/// Largest sideslip (crab) the guidance compensates, rad.
const MAX_SIDESLIP_RAD: f64 = 0.5;

/// What guidance asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LosOutput {
    /// Heading set-point, rad.
    pub heading_setpoint_rad: f64,
    /// Signed distance from the line, positive when the vehicle is to starboard of it, m.
    pub cross_track_m: f64,
    /// The line's heading at the closest point, rad.
    pub path_heading_rad: f64,
    /// Distance along the line or path of the closest point, m.
    pub along_m: f64,
}

/// `psi_d = psi_path + atan(-e / lookahead)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LosGuidance {
    /// Lookahead distance, m (smaller converges faster but oscillates).
    pub lookahead_m: f64,
}

impl Default for LosGuidance {
    fn default() -> Self {
        Self {
            lookahead_m: SAM_LOOKAHEAD_M,
        }
    }
}

impl LosGuidance {
    /// The LOS law for a given path heading and cross-track error.
    pub fn heading_for(&self, path_heading_rad: f64, cross_track_m: f64) -> f64 {
        let lookahead = if self.lookahead_m.is_finite() && self.lookahead_m > 0.0 {
            self.lookahead_m
        } else {
            SAM_LOOKAHEAD_M
        };
        wrap_angle(path_heading_rad + (-cross_track_m / lookahead).atan())
    }

    /// Guidance onto the straight line from `start` to `end` (north, east), extended past both.
    pub fn segment(&self, start: (f64, f64), end: (f64, f64), n: f64, e: f64) -> LosOutput {
        let heading = (end.1 - start.1).atan2(end.0 - start.0);
        let (s, c) = heading.sin_cos();
        let (dn, de) = (n - start.0, e - start.1);
        let along = dn * c + de * s;
        let cross = -dn * s + de * c;
        LosOutput {
            heading_setpoint_rad: self.heading_for(heading, cross),
            cross_track_m: cross,
            path_heading_rad: heading,
            along_m: along,
        }
    }

    /// Guidance onto the closest point of a whole path.
    pub fn path(&self, path: &Path, n: f64, e: f64) -> LosOutput {
        let (s, cross, heading) = path.closest(n, e);
        LosOutput {
            heading_setpoint_rad: self.heading_for(heading, cross),
            cross_track_m: cross,
            path_heading_rad: heading,
            along_m: s,
        }
    }
}

/// Follows a [`Path`] from start to end: the closest point is searched only a window ahead of
/// the progress made so far, so a path that passes near itself is flown in order.
#[derive(Debug, Clone, PartialEq)]
pub struct PathFollower {
    pub path: Path,
    pub guidance: LosGuidance,
    /// Progress along the path, m (never decreases).
    pub s_m: f64,
    /// How far ahead of the progress the closest point may be searched, m.
    pub window_m: f64,
}

impl PathFollower {
    /// Start at the beginning of `path`; the search window is a few lookaheads long.
    pub fn new(path: Path, guidance: LosGuidance) -> Self {
        let window_m = (4.0 * guidance.lookahead_m).max(10.0);
        Self {
            path,
            guidance,
            s_m: 0.0,
            window_m,
        }
    }

    /// Guidance from position (n, e); advances the progress.
    pub fn update(&mut self, n: f64, e: f64) -> LosOutput {
        let p = self
            .path
            .closest_between(n, e, self.s_m, self.s_m + self.window_m);
        self.s_m = self.s_m.max(p.s_m);
        LosOutput {
            heading_setpoint_rad: self
                .guidance
                .heading_for(p.path_heading_rad, p.cross_track_m),
            cross_track_m: p.cross_track_m,
            path_heading_rad: p.path_heading_rad,
            along_m: p.s_m,
        }
    }

    /// Whether the vehicle has come within `tolerance_m` of the path's end.
    pub fn finished(&self, tolerance_m: f64) -> bool {
        self.s_m >= self.path.length_m() - tolerance_m
    }
}

/// How far ahead (in time at the current speed) the path's curvature is read for the turn-rate
/// feed-forward, s: a SAM-like hull needs 3-5 s to build up its yaw rate (checked on
/// `sim::SimWorld`: 3 s halves the cross-track error through Figure 14's turns; 5 s is too early).
pub const TURN_RATE_PREVIEW_S: f64 = 3.0;

/// The yaw rate the path asks for a little ahead of `along_m` at `speed_mps` (speed times the
/// curvature there), rad/s, positive to starboard: the feed-forward of
/// [`crate::control::Autopilot::update_with_turn_rate`].
pub fn path_turn_rate_radps(path: &Path, along_m: f64, speed_mps: f64) -> f64 {
    if !(along_m.is_finite() && speed_mps.is_finite()) {
        return 0.0;
    }
    let speed = speed_mps.max(0.0);
    speed * path.curvature_at(along_m + speed * TURN_RATE_PREVIEW_S)
}

/// Turn a course (direction of travel over ground) set-point into a heading set-point using the
/// sideslip the DVL sees (`v` over `u`): in a cross current the vehicle must crab to hold a line.
pub fn heading_for_course(course_rad: f64, u_mps: f64, v_mps: f64) -> f64 {
    if !(u_mps.is_finite() && v_mps.is_finite())
        || u_mps.hypot(v_mps) < MIN_SPEED_FOR_SIDESLIP_MPS
        || u_mps <= 0.0
    {
        return wrap_angle(course_rad);
    }
    let sideslip = v_mps
        .atan2(u_mps)
        .clamp(-MAX_SIDESLIP_RAD, MAX_SIDESLIP_RAD);
    wrap_angle(course_rad - sideslip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_the_line_the_setpoint_is_the_line_heading() {
        let los = LosGuidance { lookahead_m: 3.0 };
        let out = los.segment((0.0, 0.0), (10.0, 0.0), 5.0, 0.0);
        assert!(out.heading_setpoint_rad.abs() < 1e-12 && out.cross_track_m.abs() < 1e-12);
    }

    #[test]
    fn starboard_of_a_north_line_steers_to_port_by_atan_of_error_over_lookahead() {
        let los = LosGuidance { lookahead_m: 3.0 };
        let out = los.segment((0.0, 0.0), (10.0, 0.0), 5.0, 3.0);
        assert!((out.cross_track_m - 3.0).abs() < 1e-12);
        assert!((out.heading_setpoint_rad + std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn crab_angle_points_the_nose_into_the_current() {
        // Drifting to starboard (v > 0): head to port of the course.
        assert!(heading_for_course(0.0, 1.0, 0.1) < -0.09);
    }
}
