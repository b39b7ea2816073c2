//! Kelpie's on-board autonomy stack, one library used by the `vehicle-agent` binary.
//!
//! The functional core (`nav`, `control`, `perception`, `bt`, `mission`) is plain synchronous code:
//! readings and time in, commands out. `sim` is the simulated hardware behind [`hardware::Hardware`];
//! `link` is the only async code, the shell that talks Zenoh.

pub mod autonomy;
pub mod bt;
pub mod control;
pub mod hardware;
pub mod harness;
pub mod kinematic;
pub mod link;
pub mod logbook;
pub mod mission;
pub mod nav;
pub mod onboard;
pub mod perception;
pub mod pose;
pub mod sim;

/// The local frame of a scenario's farm origin.
///
/// Until the simulator's scenarios are wired in, only the built-in Kristineberg origin is known.
pub fn origin_for_scenario(name: &str) -> anyhow::Result<protocol::geo::LocalFrame> {
    match name {
        // The paper's test site (sam-system.md).
        "kristineberg" => Ok(protocol::geo::LocalFrame::new(58.249721, 11.44624)),
        // The original small simulated farm (sam-system.md).
        "small-farm" => Ok(protocol::geo::LocalFrame::new(58.250833, 11.450283)),
        other => anyhow::bail!(
            "--scenario: unknown scenario {other:?} (known: kristineberg, small-farm)"
        ),
    }
}
