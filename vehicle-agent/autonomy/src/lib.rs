//! Kelpie's on-board autonomy: everything that decides what the vehicle does, and nothing else.
//!
//! `nav` (the EKF), `control` (paths, line-of-sight guidance, the PID cascade), `perception`
//! (sidescan detection, buoy map, rope RANSAC), `bt` (the behaviour-tree engine), `mission` (plans
//! and commands) and `brain` (the Kelpie tree and the inspection, tying them together). It sees a
//! vehicle only through the `hardware` crate's readings and commands, and the shore only through
//! `protocol` messages. It must not know the simulator: this crate does not depend on `sim`, so no
//! ground truth can reach it. Plain synchronous code: no clock, socket, thread or `async`; time is
//! a value passed in.

pub mod brain;
pub mod bt;
pub mod control;
pub mod mission;
pub mod nav;
pub mod perception;
