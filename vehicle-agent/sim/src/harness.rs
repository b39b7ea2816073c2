//! A TEST AND VISUALISATION HARNESS, not autonomy: a tiny autopilot that reads the simulator's
//! ground truth to steer the vehicle along a true rope at a lateral offset and depth.
//!
//! It exists for the waterfall picture and for sim tests. The autonomy stack must never use it
//! (it cheats: it knows where the rope really is).

use super::truth::Truth;
use hardware::pose::wrap_angle;
use hardware::{ActuatorCommand, THRUST_VECTOR_LIMIT_RAD};

/// Steers along line `line` at `offset_m` (positive: right of the rope looking along the line).
#[derive(Debug, Clone, PartialEq)]
pub struct HarnessAutopilot {
    pub line: usize,
    pub offset_m: f64,
    pub depth_m: f64,
    pub rpm: f64,
    /// Line-of-sight lookahead distance, m.
    pub lookahead_m: f64,
    /// Follow the line from its last buoy toward its first.
    pub reverse: bool,
}

/// Heading-error gain to thrust-vector angle, rad/rad.
const HEADING_GAIN: f64 = 1.0;
/// Yaw-rate damping, rad per rad/s.
const YAW_RATE_GAIN: f64 = 0.8;
/// Depth error to pitch set-point, rad/m, and the pitch set-point limit.
const DEPTH_GAIN: f64 = 0.3;
const PITCH_LIMIT_RAD: f64 = 0.35;
/// Pitch error to thrust-vector angle, and pitch-rate damping.
const PITCH_GAIN: f64 = 1.5;
const PITCH_RATE_GAIN: f64 = 1.0;

impl HarnessAutopilot {
    /// A harness at 1.5 m depth and about 1 m/s (620 rpm).
    pub fn new(line: usize, offset_m: f64) -> Self {
        HarnessAutopilot {
            line,
            offset_m,
            depth_m: 1.5,
            rpm: 620.0,
            lookahead_m: 4.0,
            reverse: false,
        }
    }

    /// Direction of the line (first point to last, or the reverse), rad clockwise from north.
    pub fn line_heading_rad(&self, truth: &Truth) -> Option<f64> {
        let rope = truth.farm.rope(self.line)?;
        let (a, b) = (rope.points.first()?, rope.points.last()?);
        let h = (b.east_m - a.east_m).atan2(b.north_m - a.north_m);
        Some(if self.reverse {
            wrap_angle(h + std::f64::consts::PI)
        } else {
            h
        })
    }

    /// The command for this instant; `None` if the line does not exist.
    pub fn command(&self, truth: &Truth) -> Option<ActuatorCommand> {
        let path = self.line_heading_rad(truth)?;
        let pose = &truth.pose;
        let (_, lateral) = truth.rope_offset(self.line, pose.north_m, pose.east_m)?;
        // Cross-track error, positive when right of the desired path (in the direction of travel).
        let cross = if self.reverse {
            -lateral - self.offset_m
        } else {
            lateral - self.offset_m
        };
        let desired = wrap_angle(path + (-cross).atan2(self.lookahead_m));
        let heading_err = wrap_angle(desired - pose.heading_rad);
        let yaw = (HEADING_GAIN * heading_err - YAW_RATE_GAIN * truth.vehicle.r_radps)
            .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD);
        let pitch_sp =
            (-DEPTH_GAIN * (self.depth_m - pose.depth_m)).clamp(-PITCH_LIMIT_RAD, PITCH_LIMIT_RAD);
        let pitch = (-PITCH_GAIN * (pitch_sp - pose.pitch_rad)
            + PITCH_RATE_GAIN * truth.vehicle.q_radps)
            .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD);
        Some(ActuatorCommand {
            rpm: self.rpm,
            thrust_yaw_rad: yaw,
            thrust_pitch_rad: pitch,
            vbs_fraction: 0.5,
            sonar_on: true,
        })
    }
}
