//! Navigation: an extended Kalman filter for dead reckoning from IMU, compass, DVL, depth and
//! surface GPS. Plain synchronous code: readings and time in, a [`PoseEstimate`](crate::pose::PoseEstimate)
//! with covariance out. It never reads a clock, the simulator's truth or anything but its inputs.

pub mod config;
pub mod ekf;
pub mod model;

pub use config::NavConfig;
pub use ekf::{Applied, Ekf, NavError, RejectCounts};
pub use model::{StateVector, STATE_DIM};

/// The name the rest of the stack may use for the filter.
pub type Navigator = Ekf;
