//! Guidance and control: flyable paths through waypoints, line-of-sight guidance and the
//! cascaded PID autopilot that turns set-points into actuator commands within the hardware's
//! limits. Plain synchronous code with time passed in; it never reads a clock or the truth.

pub mod autopilot;
pub mod los;
pub mod path;
pub mod pid;

pub use autopilot::{Autopilot, AutopilotConfig, Setpoints};
pub use los::{heading_for_course, path_turn_rate_radps, LosGuidance, LosOutput, PathFollower};
pub use path::{line_turn, smooth_path, Path, PathError};
pub use pid::{Pid, PidGains, PidLimits};
