//! Zenoh configuration of a vehicle: a client of the shore router over mutual TLS with the
//! vehicle's own certificate, multicast scouting off. Configuration only; it never connects.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail};

/// The files of a vehicle's credentials bundle (`gateway credentials vehicle ID` writes them).
pub const CA_CERT: &str = "ca.pem";
pub const VEHICLE_CERT: &str = "vehicle.pem";
pub const VEHICLE_KEY: &str = "vehicle.key";

/// Longest wait between attempts to reach the shore router again, ms.
pub const RECONNECT_PERIOD_MS: u64 = 1000;

/// A vehicle's TLS identity: the fleet's CA, its certificate (common name = its id) and key.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Credentials {
    pub ca_cert: PathBuf,
    pub cert: PathBuf,
    pub key: PathBuf,
}

impl Credentials {
    /// The bundle in `dir` (`ca.pem`, `vehicle.pem`, `vehicle.key`); a missing file is named.
    pub fn from_dir(dir: &Path) -> anyhow::Result<Self> {
        let creds = Self {
            ca_cert: dir.join(CA_CERT),
            cert: dir.join(VEHICLE_CERT),
            key: dir.join(VEHICLE_KEY),
        };
        for file in [&creds.ca_cert, &creds.cert, &creds.key] {
            if !file.is_file() {
                bail!(
                    "--credentials {}: {} is missing (issue the bundle with `gateway credentials \
                     vehicle ID`, docs/security.md)",
                    dir.display(),
                    file.display()
                );
            }
        }
        Ok(creds)
    }
}

/// A client configuration connecting to `endpoint` (`tls/HOST:PORT`) and nothing else, presenting
/// `credentials`.
pub fn client_config(endpoint: &str, credentials: &Credentials) -> anyhow::Result<zenoh::Config> {
    if !endpoint.starts_with("tls/") {
        bail!(
            "--connect {endpoint}: must be a tls/HOST:PORT endpoint (the shore router admits \
             only sessions with a fleet certificate)"
        );
    }
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| anyhow!("zenoh config {key}: {e}"))
    };
    let path = |p: &Path| serde_json::to_string(&p.display().to_string());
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
    // After a link loss, try again every second (Zenoh's default backs off to 4 s): the shore
    // shows the vehicle online within a few seconds of its router's return.
    // (`connect/retry` is absent by default, so it is set whole: a key below it is refused.)
    set(
        &mut config,
        "connect/retry",
        format!("{{\"period_max_ms\": {RECONNECT_PERIOD_MS}}}"),
    )?;
    set(
        &mut config,
        "transport/link/tls/root_ca_certificate",
        path(&credentials.ca_cert)?,
    )?;
    set(
        &mut config,
        "transport/link/tls/connect_certificate",
        path(&credentials.cert)?,
    )?;
    set(
        &mut config,
        "transport/link/tls/connect_private_key",
        path(&credentials.key)?,
    )?;
    set(&mut config, "transport/link/tls/enable_mtls", "true".into())?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_bundle_file_and_a_plain_tcp_endpoint_are_refused_by_name() {
        let err = Credentials::from_dir(Path::new("/nonexistent/bundle")).expect_err("missing");
        assert!(err.to_string().contains("ca.pem"), "{err}");
        let creds = Credentials {
            ca_cert: "ca.pem".into(),
            cert: "vehicle.pem".into(),
            key: "vehicle.key".into(),
        };
        let err = client_config("tcp/127.0.0.1:7447", &creds).expect_err("tcp");
        assert!(err.to_string().starts_with("--connect tcp/"), "{err}");
        let config = client_config("tls/127.0.0.1:7447", &creds).expect("tls");
        let retry = config.get_json("connect/retry").expect("retry set");
        assert!(retry.contains("1000"), "reconnects every second: {retry}");
    }
}
