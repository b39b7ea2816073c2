//! The simulated world that stands in for the sea: the farm (wavy ropes, kelp, buoys, anchors), the
//! seabed and current, SAM-like vehicle dynamics, the navigation sensors, the sidescan sonar and
//! injected faults, all behind the one [`Hardware`](hardware::Hardware) trait.
//!
//! This crate is the vehicle's hardware in simulation, as ArduPilot's SITL is: the autonomy runs
//! against it through `hardware` and cannot tell. It must not know the autonomy (it does not
//! depend on the `autonomy` crate). Its ground truth ([`SimWorld::truth`]) is for scoring
//! ([`evaluate`]), the [`harness`] autopilot and pictures ([`waterfall`]) only; a simulated vehicle
//! (autonomy + simulator) is composed where the binaries are built, in `vehicle-agent`.

pub mod calibration;
pub mod dynamics;
pub mod environment;
pub mod evaluate;
pub mod farm;
pub mod faults;
pub mod harness;
pub mod recording;
pub mod scenario;
pub mod sensors;
pub mod sidescan_stats;
pub mod sonar;
pub mod spatial;
pub mod truth;
pub mod waterfall;
pub mod world;

pub use dynamics::{VehicleParams, VehicleState};
pub use scenario::{FaultKind, FaultSpec, Scenario, ScenarioError};
pub use truth::Truth;
pub use world::{SimWorld, PHYSICS_STEP_S};
