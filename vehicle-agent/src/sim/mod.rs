//! The simulated world (farm, sea, vehicle dynamics, sensors, sonar, faults); implements `Hardware`.
pub mod cli;
