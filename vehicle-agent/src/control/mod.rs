//! Guidance and control: flyable paths through waypoints, line-of-sight guidance and the
//! cascaded PID autopilot that turns set-points into actuator commands within the hardware's
//! limits. Plain synchronous code with time passed in; it never reads a clock or the truth
//! (only `run`'s evaluation log and the test `plant` touch truth).

pub mod autopilot;
pub mod cli;
pub mod fig14;
pub mod font;
pub mod los;
pub mod path;
pub mod pid;
pub mod plant;
pub mod plot;
pub mod run;

pub use autopilot::{Autopilot, AutopilotConfig, Setpoints};
pub use los::{heading_for_course, path_turn_rate_radps, LosGuidance, LosOutput, PathFollower};
pub use path::{line_turn, smooth_path, Path, PathError};
pub use pid::{Pid, PidGains, PidLimits};
