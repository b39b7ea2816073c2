//! What the mission asks of the vehicle each tick, and the one place that turns it into actuator
//! commands through the cascaded autopilot. Never decides where to go; never reads truth.

use crate::control::{Autopilot, AutopilotConfig, Setpoints};
use hardware::pose::PoseEstimate;
use hardware::ActuatorCommand;

/// The mission's request for this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Steer {
    /// Hold a heading, depth and speed.
    Go {
        heading_rad: f64,
        depth_m: f64,
        speed_mps: f64,
        sonar_on: bool,
        /// Yaw rate the path itself asks for (on an arc), fed forward, rad/s; 0 on straights.
        turn_rate_radps: f64,
    },
    /// Stop the propeller and keep this depth with buoyancy (stop, pause).
    Hold { depth_m: f64 },
    /// Propeller off and buoyant, controllers off: float up (emergency, end of mission, waiting).
    Surface,
}

/// The autopilot behind [`Steer`].
#[derive(Debug, Clone)]
pub struct Helm {
    autopilot: Autopilot,
    config: AutopilotConfig,
    last: ActuatorCommand,
}

impl Helm {
    pub fn new(config: AutopilotConfig) -> Self {
        Self {
            autopilot: Autopilot::new(config.clone()),
            config,
            last: ActuatorCommand::SURFACE,
        }
    }

    /// The command for `steer` at `t_s` from the estimate `pose`.
    pub fn command(&mut self, t_s: f64, pose: &PoseEstimate, steer: Steer) -> ActuatorCommand {
        let cmd = match steer {
            Steer::Go {
                heading_rad,
                depth_m,
                speed_mps,
                sonar_on,
                turn_rate_radps,
            } => {
                let sp = Setpoints {
                    heading_rad,
                    depth_m,
                    speed_mps,
                };
                ActuatorCommand {
                    sonar_on,
                    ..self
                        .autopilot
                        .update_with_turn_rate(t_s, pose, sp, turn_rate_radps)
                }
            }
            Steer::Hold { depth_m } => {
                let sp = Setpoints {
                    heading_rad: pose.heading_rad,
                    depth_m,
                    speed_mps: 0.0,
                };
                ActuatorCommand {
                    sonar_on: false,
                    ..self.autopilot.update(t_s, pose, sp)
                }
            }
            Steer::Surface => {
                // Controllers off: start afresh when the vehicle is driven again.
                self.autopilot = Autopilot::new(self.config.clone());
                ActuatorCommand::SURFACE
            }
        };
        self.last = cmd;
        cmd
    }

    /// The command given last.
    pub fn last(&self) -> ActuatorCommand {
        self.last
    }
}
