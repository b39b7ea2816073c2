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

impl Steer {
    /// The depth (m) and heading (rad) the autopilot is asked to hold; `None` for what it does
    /// not control (no heading while holding, nothing with the controllers off at the surface).
    pub fn setpoints(&self) -> (Option<f64>, Option<f64>) {
        match *self {
            Steer::Go {
                heading_rad,
                depth_m,
                ..
            } => (Some(depth_m), Some(heading_rad)),
            Steer::Hold { depth_m } => (Some(depth_m), None),
            Steer::Surface => (None, None),
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setpoints_are_what_the_autopilot_controls() {
        let go = Steer::Go {
            heading_rad: 1.0,
            depth_m: 2.0,
            speed_mps: 1.0,
            sonar_on: true,
            turn_rate_radps: 0.0,
        };
        assert_eq!(go.setpoints(), (Some(2.0), Some(1.0)));
        assert_eq!(Steer::Hold { depth_m: 3.0 }.setpoints(), (Some(3.0), None));
        assert_eq!(Steer::Surface.setpoints(), (None, None));
    }
}
