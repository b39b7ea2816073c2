//! Navigation: an extended Kalman filter for dead reckoning from IMU, compass, DVL, depth and
//! surface GPS. Plain synchronous code: readings and time in, a [`PoseEstimate`](hardware::pose::PoseEstimate)
//! with covariance out. It never reads a clock, the simulator's truth or anything but its inputs.
//!
//! State (11): north, east, depth (m); heading (rad); body velocity over ground u, v, w (m/s);
//! yaw-gyro bias (rad/s); compass bias (rad); the GPS receiver's slowly wandering error, north
//! and east (m, first-order Gauss-Markov). Prediction integrates the gyro (bias removed) through
//! ZYX Euler kinematics with the AHRS roll and pitch, and holds body velocity as a random walk
//! (so a DVL dropout makes the position covariance grow with t^3; faster at the surface, where
//! no DVL sees the vehicle start and stop). Compass (true heading plus its bias), DVL, depth and
//! GPS (only shallower than `gps_max_depth_m`; position plus wander) correct it; each innovation
//! is chi-square gated at 99.9 % and a sensor gated `reanchor_after` times in a row is let back
//! in. The compass bias becomes observable when GPS fixes bracket a DVL-aided leg: the
//! dead-reckoned displacement, rotated by the heading error, disagrees with the fixes. Water
//! current is not a state: the DVL measures velocity over ground, which is what dead reckoning
//! needs.

pub mod config;
pub mod ekf;
pub mod model;

pub use config::NavConfig;
pub use ekf::{Applied, Ekf, NavError, RejectCounts};
pub use model::{StateVector, STATE_DIM};

/// The name the rest of the stack may use for the filter.
pub type Navigator = Ekf;
