//! Guidance and control: path smoothing, line-of-sight guidance, cascaded PID.
pub mod cli;
