//! Kelpie's on-board autonomy stack, one library used by the `vehicle-agent` binary.
//!
//! The functional core (`nav`, `control`, `perception`, `bt`, `mission`) is plain synchronous code:
//! readings and time in, commands out. `sim` is the simulated hardware behind [`hardware::Hardware`];
//! `link` is the only async code, the shell that talks Zenoh.

pub mod bt;
pub mod control;
pub mod hardware;
pub mod link;
pub mod mission;
pub mod nav;
pub mod perception;
pub mod pose;
pub mod sim;
