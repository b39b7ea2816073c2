//! The cascaded autopilot: heading -> yaw rate -> thrust-vector yaw; depth -> pitch ->
//! thrust-vector pitch, plus buoyancy trim; speed -> propeller rpm. Every output is saturated
//! and slew-limited inside the hardware's limits; it never reads a clock or a sensor itself.

use serde::{Deserialize, Serialize};

use super::pid::{Pid, PidGains, PidLimits};
use hardware::pose::{wrap_angle, PoseEstimate};
use hardware::{ActuatorCommand, RPM_LIMIT, THRUST_VECTOR_LIMIT_RAD};

/// SAM: 2.5 m/s at 1525 rpm (sam-system.md), the speed feed-forward slope.
pub const SAM_RPM_PER_MPS: f64 = 1525.0 / 2.5;
/// Neutral VBS fill.
pub const VBS_NEUTRAL: f64 = 0.5;

/// What the autopilot is asked to hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoints {
    pub heading_rad: f64,
    pub depth_m: f64,
    pub speed_mps: f64,
}

/// Gains and limits of every loop. Defaults are tuned for a SAM-sized vehicle (see
/// `control::plant` for the model they were tuned on) and documented per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AutopilotConfig {
    /// Heading error (rad) -> yaw-rate set-point (rad/s). SAM: Kp 1.0; 0.5 here keeps the
    /// heading loop slower than the yaw-rate loop on a hull with a 5 s yaw time constant
    /// (the simulator's SAM model; checked on it and on `control::plant`).
    pub heading: PidGains,
    /// Largest yaw-rate set-point, rad/s (SAM +-0.5; our plant reaches about 0.3 at 1 m/s).
    pub max_yaw_rate_radps: f64,
    /// Yaw-rate error (rad/s) -> thrust-vector yaw (rad), positive turns to starboard. SAM:
    /// Kp -0.5 (opposite sign convention); Kp 2.0, Ki 0.5 here: the rate loop must be the fastest.
    pub yaw_rate: PidGains,
    /// Depth error (m, positive = too shallow) -> nose-down pitch set-point (rad). SAM: Kp 0.8,
    /// Ki 0.008, Kd 0.008. Kd 0.6 here damps the simulator's dive from the surface.
    pub depth: PidGains,
    /// Largest pitch set-point, rad (SAM +-0.5).
    pub max_pitch_rad: f64,
    /// Pitch error (rad, positive = nose too low) -> nose-up thrust-vector pitch (rad).
    pub pitch: PidGains,
    /// Depth error (m) -> VBS fill change from neutral (fraction): slow static trim. Ki 0.002:
    /// at 0.01 the fill wound up during a 2 m dive from the surface and the simulator's SAM
    /// overshot to 3.5 m (2.5 m now, settled within 0.1 m after 20 s instead of 50 s).
    pub vbs: PidGains,
    /// Fastest VBS fill change, per second (a pump, not a fin).
    pub vbs_rate_per_s: f64,
    /// Speed error (m/s) -> rpm on top of the feed-forward. SAM: Kp 45, Ki 0.05, Kd 6.
    pub speed: PidGains,
    /// Feed-forward rpm per m/s of speed set-point.
    pub rpm_per_mps: f64,
    /// Fastest thrust-vector change, rad/s (servo slew).
    pub thrust_vector_rate_radps: f64,
    /// Fastest rpm change, rpm/s.
    pub rpm_rate_per_s: f64,
    /// Whether to ping the sidescan while the autopilot runs.
    pub sonar_on: bool,
}

impl Default for AutopilotConfig {
    fn default() -> Self {
        Self {
            heading: PidGains {
                kp: 0.5,
                ki: 0.0,
                kd: 0.0,
            },
            max_yaw_rate_radps: 0.3,
            yaw_rate: PidGains {
                kp: 2.0,
                ki: 0.5,
                kd: 0.0,
            },
            depth: PidGains {
                kp: 0.5,
                ki: 0.02,
                kd: 0.6,
            },
            max_pitch_rad: 0.35,
            pitch: PidGains {
                kp: 0.8,
                ki: 0.1,
                kd: 0.15,
            },
            vbs: PidGains {
                kp: 0.05,
                ki: 0.002,
                kd: 0.0,
            },
            vbs_rate_per_s: 0.05,
            speed: PidGains {
                kp: 200.0,
                ki: 50.0,
                kd: 0.0,
            },
            rpm_per_mps: SAM_RPM_PER_MPS,
            thrust_vector_rate_radps: 0.6,
            rpm_rate_per_s: 1000.0,
            sonar_on: true,
        }
    }
}

/// Intermediate set-points of the cascade, for logs and plots.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CascadeState {
    pub yaw_rate_setpoint_radps: f64,
    pub pitch_setpoint_rad: f64,
}

/// The cascade of PID loops turning set-points and an estimate into actuator commands.
#[derive(Debug, Clone)]
pub struct Autopilot {
    config: AutopilotConfig,
    heading: Pid,
    yaw_rate: Pid,
    depth: Pid,
    pitch: Pid,
    vbs: Pid,
    speed: Pid,
    cascade: CascadeState,
    last: ActuatorCommand,
}

impl Autopilot {
    /// An autopilot at rest (fins centred, propeller stopped, buoyancy neutral).
    pub fn new(config: AutopilotConfig) -> Self {
        let tv = THRUST_VECTOR_LIMIT_RAD;
        let tv_rate = config.thrust_vector_rate_radps.abs();
        Self {
            heading: Pid::new(
                config.heading,
                PidLimits::symmetric(config.max_yaw_rate_radps.abs(), f64::INFINITY),
            ),
            yaw_rate: Pid::new(config.yaw_rate, PidLimits::symmetric(tv, tv_rate)),
            depth: Pid::new(
                config.depth,
                PidLimits::symmetric(config.max_pitch_rad.abs(), f64::INFINITY),
            ),
            pitch: Pid::new(config.pitch, PidLimits::symmetric(tv, tv_rate)),
            vbs: Pid::new(
                config.vbs,
                PidLimits {
                    out_min: -VBS_NEUTRAL,
                    out_max: 1.0 - VBS_NEUTRAL,
                    rate_per_s: config.vbs_rate_per_s.abs(),
                },
            ),
            speed: Pid::new(
                config.speed,
                PidLimits::symmetric(RPM_LIMIT, config.rpm_rate_per_s.abs()),
            ),
            cascade: CascadeState::default(),
            last: ActuatorCommand::IDLE,
            config,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &AutopilotConfig {
        &self.config
    }

    /// The inner loops' set-points from the last update.
    pub fn cascade(&self) -> CascadeState {
        self.cascade
    }

    /// One control step at `t_s`. Non-finite estimates or set-points hold the last command.
    pub fn update(&mut self, t_s: f64, pose: &PoseEstimate, sp: Setpoints) -> ActuatorCommand {
        self.update_with_turn_rate(t_s, pose, sp, 0.0)
    }

    /// [`Autopilot::update`] with the yaw rate the path itself asks for (speed times the path's
    /// curvature, rad/s) fed forward into the heading loop: on an arc the heading set-point keeps
    /// turning, and a proportional loop alone lags it by `rate / kp` and drifts outwards.
    pub fn update_with_turn_rate(
        &mut self,
        t_s: f64,
        pose: &PoseEstimate,
        sp: Setpoints,
        turn_rate_radps: f64,
    ) -> ActuatorCommand {
        let turn_rate_radps = if turn_rate_radps.is_finite() {
            turn_rate_radps
        } else {
            0.0
        };
        let inputs = [
            t_s,
            pose.heading_rad,
            pose.yaw_rate_radps,
            pose.depth_m,
            pose.pitch_rad,
            pose.u_mps,
            sp.heading_rad,
            sp.depth_m,
            sp.speed_mps,
        ];
        if inputs.iter().any(|v| !v.is_finite()) {
            return self.last;
        }
        // Heading -> yaw rate; the measured yaw rate is the heading error's derivative.
        let heading_error = wrap_angle(sp.heading_rad - pose.heading_rad);
        let r_sp = self.heading.update(
            t_s,
            heading_error,
            Some(turn_rate_radps - pose.yaw_rate_radps),
            turn_rate_radps,
        );
        let thrust_yaw = self
            .yaw_rate
            .update(t_s, r_sp - pose.yaw_rate_radps, None, 0.0);

        // Depth -> pitch (nose down to go deeper); pitch -> thrust-vector pitch.
        let depth_error = sp.depth_m - pose.depth_m;
        // Depth rate over ground is the error's negative derivative (vertical speed from pitch and w).
        let depth_rate = -pose.u_mps * pose.pitch_rad.sin() + pose.w_mps * pose.pitch_rad.cos();
        let nose_down = self.depth.update(t_s, depth_error, Some(-depth_rate), 0.0);
        let pitch_sp = -nose_down;
        let nose_up = self.pitch.update(t_s, pitch_sp - pose.pitch_rad, None, 0.0);
        let thrust_pitch = -nose_up;
        let vbs = VBS_NEUTRAL + self.vbs.update(t_s, depth_error, None, 0.0);

        // Speed -> rpm with a feed-forward from the set-point.
        let rpm = self.speed.update(
            t_s,
            sp.speed_mps - pose.u_mps,
            None,
            self.config.rpm_per_mps * sp.speed_mps,
        );

        self.cascade = CascadeState {
            yaw_rate_setpoint_radps: r_sp,
            pitch_setpoint_rad: pitch_sp,
        };
        self.last = ActuatorCommand {
            rpm: rpm.clamp(-RPM_LIMIT, RPM_LIMIT),
            thrust_yaw_rad: thrust_yaw.clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
            thrust_pitch_rad: thrust_pitch.clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
            vbs_fraction: vbs.clamp(0.0, 1.0),
            sonar_on: self.config.sonar_on,
        };
        self.last
    }
}
