//! The vehicle program around the autonomy: the Zenoh link to the shore (`link`, the only async
//! code on the vehicle), the IMC mission log (`logbook`), the command line (`cli`), and the
//! composition of a simulated vehicle, autonomy + simulator (`simulated`), with what runs and
//! scores it against the simulator's truth (`harness`, `closed_loop`, `sss_evaluate`).
//!
//! This is the one crate that knows both the autonomy (`autonomy`) and the simulated world (`sim`):
//! it plugs one into the other through `hardware`, as a real vehicle's drivers would be plugged in.
//! The shore links it only to host `gateway --sim` vehicles. The `kinematic` point vehicle is the
//! stand-in for rehearsing the shore side alone.

pub mod cli;
pub mod closed_loop;
pub mod harness;
pub mod kinematic;
pub mod link;
pub mod logbook;
pub mod onboard;
pub mod peers;
pub mod plot;
pub mod simulated;
pub mod sss_evaluate;
pub mod sss_recording;
pub mod sss_track;
pub mod sss_waterfall;

/// The local frame of a scenario's farm origin: a built-in name or a scenario TOML file.
pub fn origin_for_scenario(name_or_path: &str) -> anyhow::Result<protocol::geo::LocalFrame> {
    let scenario = sim::scenario::Scenario::load(name_or_path)
        .map_err(|e| anyhow::anyhow!("--scenario {name_or_path}: {e}"))?;
    Ok(scenario.frame())
}
