//! The on-board brain wired together: navigation, watchdogs and safety, the Kelpie behaviour
//! tree, the mission manager, waypoint plans and the inspection mission with sidescan perception.
//! Functional core: readings and `t_s` in, actuator commands out; it never reads the simulator's
//! truth, a clock or a socket.

pub mod autonomy;
pub mod config;
pub mod detection_log;
pub mod inspection;
pub mod liveness;
pub mod perceive;
pub mod preview;
pub mod safety;
pub mod steer;
pub mod survey_map;
pub mod tree;
pub mod watchdog;
pub mod waterfall_tap;
pub mod waypoint_run;

pub use autonomy::Autonomy;
pub use config::{AutonomyConfig, InspectionTuning, SafetyLimits, SensorWatch, StuckWatch};
pub use perceive::DetectorKind;
