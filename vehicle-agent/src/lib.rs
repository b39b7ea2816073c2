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
pub mod peers;
pub mod perception;
pub mod pose;
pub mod sim;

/// The local frame of a scenario's farm origin: a built-in name or a scenario TOML file.
pub fn origin_for_scenario(name_or_path: &str) -> anyhow::Result<protocol::geo::LocalFrame> {
    let scenario = sim::scenario::Scenario::load(name_or_path)
        .map_err(|e| anyhow::anyhow!("--scenario {name_or_path}: {e}"))?;
    Ok(scenario.frame())
}
