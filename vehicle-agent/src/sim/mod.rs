//! The simulated world that stands in for the sea: the farm (wavy ropes, kelp, buoys, anchors), the
//! seabed and current, SAM-like vehicle dynamics, the navigation sensors, the sidescan sonar and
//! injected faults, all behind the one [`Hardware`](crate::hardware::Hardware) trait.
//!
//! The autonomy stack never sees the simulator's ground truth: [`SimWorld::truth`] and the
//! [`harness`] autopilot exist for evaluation and pictures only.

pub mod cli;
pub mod dynamics;
pub mod environment;
pub mod farm;
pub mod faults;
pub mod harness;
pub mod scenario;
pub mod sensors;
pub mod sonar;
pub mod truth;
pub mod waterfall;
pub mod world;

pub use dynamics::{VehicleParams, VehicleState};
pub use scenario::{FaultKind, FaultSpec, Scenario, ScenarioError};
pub use truth::Truth;
pub use world::{SimWorld, PHYSICS_STEP_S};
