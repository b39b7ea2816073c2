//! Sidescan perception: change points, detection to position, buoy clustering, rope RANSAC, farm map.
pub mod cli;
