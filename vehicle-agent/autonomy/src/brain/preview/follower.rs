//! The ideal vehicle the plan preview flies: a point that does what [`Steer`] asks within SAM-like
//! rate limits (no current, no waves, no estimation error), so the preview shows the path the
//! planning code itself lays out. Pure kinematics; it never reads a clock.

use hardware::pose::{wrap_angle, PoseEstimate};

use crate::brain::steer::Steer;

/// Speed change limit, m/s^2 (the kinematic vehicle's; SAM reaches cruise in a few seconds).
const MAX_ACCEL_MPS2: f64 = 0.5;
/// Climb and dive rate, m/s (the kinematic vehicle's; SAM's VBS and thrust vector).
const MAX_VERTICAL_MPS: f64 = 0.3;
/// Slowest speed the turn-rate limit is worked out at, m/s (a stopped point still turns).
const MIN_TURN_SPEED_MPS: f64 = 0.3;

/// A point vehicle flying the mission's requests.
#[derive(Debug, Clone, Copy)]
pub struct IdealFollower {
    /// Tightest turn it flies, m (the radius the planner plans its turns with).
    pub min_turn_radius_m: f64,
}

impl IdealFollower {
    /// `pose` after `dt_s` of flying `steer`; the position is known exactly (no covariance).
    pub fn advance(&self, pose: &PoseEstimate, steer: Steer, dt_s: f64) -> PoseEstimate {
        let (heading_sp, depth_sp, speed_sp) = match steer {
            Steer::Go {
                heading_rad,
                depth_m,
                speed_mps,
                ..
            } => (Some(heading_rad), depth_m, speed_mps),
            Steer::Hold { depth_m } => (None, depth_m, 0.0),
            Steer::Surface => (None, 0.0, 0.0),
        };
        let speed = approach(pose.u_mps, speed_sp, MAX_ACCEL_MPS2 * dt_s);
        let heading = match heading_sp {
            Some(h) => {
                let max_rate = speed.max(MIN_TURN_SPEED_MPS) / self.min_turn_radius_m.max(1e-3);
                let turn =
                    wrap_angle(h - pose.heading_rad).clamp(-max_rate * dt_s, max_rate * dt_s);
                wrap_angle(pose.heading_rad + turn)
            }
            None => pose.heading_rad,
        };
        let depth = approach(pose.depth_m, depth_sp.max(0.0), MAX_VERTICAL_MPS * dt_s);
        let mean_speed = 0.5 * (pose.u_mps + speed);
        PoseEstimate {
            t_s: pose.t_s + dt_s,
            north_m: pose.north_m + mean_speed * heading.cos() * dt_s,
            east_m: pose.east_m + mean_speed * heading.sin() * dt_s,
            depth_m: depth,
            heading_rad: heading,
            u_mps: speed,
            v_mps: 0.0,
            w_mps: 0.0,
            yaw_rate_radps: wrap_angle(heading - pose.heading_rad) / dt_s.max(1e-9),
            cov_ne_m2: [[0.0; 2]; 2],
            ..*pose
        }
    }
}

/// `from` moved toward `to` by at most `step`.
fn approach(from: f64, to: f64, step: f64) -> f64 {
    from + (to - from).clamp(-step, step)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn go(heading_rad: f64) -> Steer {
        Steer::Go {
            heading_rad,
            depth_m: 2.0,
            speed_mps: 1.0,
            sonar_on: false,
            turn_rate_radps: 0.0,
        }
    }

    #[test]
    fn it_turns_no_tighter_than_its_radius_and_dives_at_its_rate() {
        let f = IdealFollower {
            min_turn_radius_m: 6.0,
        };
        let mut pose = PoseEstimate {
            u_mps: 1.0,
            ..Default::default()
        };
        // Half a turn asked for at once takes pi * 6 m at 1 m/s.
        let mut t = 0.0;
        while (pose.heading_rad.abs() - std::f64::consts::PI).abs() > 1e-6 && t < 100.0 {
            pose = f.advance(&pose, go(std::f64::consts::PI - 1e-9), 0.1);
            t += 0.1;
        }
        assert!((t - 6.0 * std::f64::consts::PI).abs() < 0.2, "{t} s");
        assert!(
            (pose.east_m - 12.0).abs() < 0.2,
            "turned across 2 radii: {}",
            pose.east_m
        );
        assert!((pose.depth_m - 2.0).abs() < 1e-9, "at depth after 19 s");
        let up = f.advance(&pose, Steer::Surface, 1.0);
        assert!((up.depth_m - 1.7).abs() < 1e-9);
        assert!((up.u_mps - 0.5).abs() < 1e-9);
    }
}
