//! Zenoh configuration of a vehicle: a client of the shore router, multicast scouting off.

use anyhow::anyhow;

/// A client configuration connecting to `endpoint` (e.g. `tcp/127.0.0.1:7447`) and nothing else.
pub fn client_config(endpoint: &str) -> anyhow::Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| anyhow!("zenoh config {key}: {e}"))
    };
    set(&mut config, "mode", "\"client\"".into())?;
    set(
        &mut config,
        "connect/endpoints",
        serde_json::to_string(&[endpoint])?,
    )?;
    set(&mut config, "scouting/multicast/enabled", "false".into())?;
    // Keep retrying until the router is there rather than failing at start.
    set(&mut config, "connect/timeout_ms", "-1".into())?;
    set(&mut config, "connect/exit_on_failure", "false".into())?;
    Ok(config)
}
