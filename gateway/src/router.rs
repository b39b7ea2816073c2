//! Zenoh configuration of the shore router: explicit endpoints, multicast scouting off.

use anyhow::anyhow;

/// A router listening on `listen` and connecting to the routers in `connect`.
pub fn router_config(listen: &str, connect: &[String]) -> anyhow::Result<zenoh::Config> {
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| anyhow!("zenoh config {key}: {e}"))
    };
    set("mode", "\"router\"".into())?;
    set("listen/endpoints", serde_json::to_string(&[listen])?)?;
    set("connect/endpoints", serde_json::to_string(connect)?)?;
    set("scouting/multicast/enabled", "false".into())?;
    set("connect/timeout_ms", "-1".into())?;
    set("connect/exit_on_failure", "false".into())?;
    Ok(config)
}
