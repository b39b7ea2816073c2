//! Zenoh configuration of the shore router: explicit TLS endpoints, multicast scouting off, every
//! session authenticated by a certificate of the fleet's CA (mutual TLS), and access control: a
//! gateway may do anything, a vehicle only publish and answer under its own `kelpie/v/{id}/`.
//! Configuration only; it never opens a session.

use anyhow::{anyhow, bail};
use serde_json::{json, Value};

use crate::pki::{FleetList, Identity};

/// Every message kind Zenoh's access control knows.
const ALL_MESSAGES: [&str; 9] = [
    "put",
    "delete",
    "declare_subscriber",
    "query",
    "reply",
    "declare_queryable",
    "liveliness_token",
    "liveliness_query",
    "declare_liveliness_subscriber",
];

/// What a vehicle may send under its own prefix: its streams, its queryables' declarations
/// and answers, its liveliness token.
const VEHICLE_SENDS: [&str; 5] = [
    "put",
    "delete",
    "declare_queryable",
    "reply",
    "liveliness_token",
];

/// What the router passes to a vehicle under its own prefix: the shore's queries (commands,
/// plans).
const VEHICLE_RECEIVES: [&str; 1] = ["query"];

/// What a vehicle may learn of the shore anywhere under `kelpie/`: which keys are subscribed
/// (so its publishers know someone listens), nothing else.
const VEHICLE_SEES: [&str; 2] = ["declare_subscriber", "declare_liveliness_subscriber"];

/// The router's TLS files.
#[derive(Debug, Clone)]
pub struct RouterTls {
    pub ca_cert: std::path::PathBuf,
    pub cert: std::path::PathBuf,
    pub key: std::path::PathBuf,
}

/// Refuse an endpoint that is not TLS: only TLS carries the certificate that names a session.
pub fn require_tls(flag: &str, endpoint: &str) -> anyhow::Result<()> {
    if endpoint.starts_with("tls/") {
        Ok(())
    } else {
        bail!(
            "{flag} {endpoint}: must be a tls/HOST:PORT endpoint (every session is \
             authenticated by its certificate; see docs/security.md)"
        )
    }
}

/// The access-control section for `fleet`: default deny, gateways everything, each vehicle its
/// own prefix.
pub fn access_control(fleet: &FleetList) -> anyhow::Result<Value> {
    let mut rules = vec![
        json!({
            "id": "gateway-all",
            "messages": ALL_MESSAGES,
            "flows": ["ingress", "egress"],
            "permission": "allow",
            "key_exprs": ["**"],
        }),
        json!({
            "id": "vehicle-sees",
            "messages": VEHICLE_SEES,
            "flows": ["egress"],
            "permission": "allow",
            "key_exprs": ["kelpie/**"],
        }),
    ];
    let mut subjects = Vec::new();
    let mut policies = Vec::new();
    let gateways: Vec<String> = fleet
        .gateways
        .iter()
        .map(|g| Identity::gateway(g).map(|i| i.common_name()))
        .collect::<Result<_, _>>()?;
    if !gateways.is_empty() {
        subjects.push(json!({"id": "gateways", "cert_common_names": gateways}));
        policies.push(json!({"rules": ["gateway-all"], "subjects": ["gateways"]}));
    }
    for id in &fleet.vehicles {
        let cn = Identity::vehicle(id)?.common_name();
        let own = [format!("kelpie/v/{id}"), format!("kelpie/v/{id}/**")];
        rules.push(json!({
            "id": format!("vehicle-{id}-sends"),
            "messages": VEHICLE_SENDS,
            "flows": ["ingress"],
            "permission": "allow",
            "key_exprs": own,
        }));
        rules.push(json!({
            "id": format!("vehicle-{id}-receives"),
            "messages": VEHICLE_RECEIVES,
            "flows": ["egress"],
            "permission": "allow",
            "key_exprs": own,
        }));
        subjects.push(json!({"id": format!("vehicle-{id}"), "cert_common_names": [cn]}));
        policies.push(json!({
            "rules": [format!("vehicle-{id}-sends"), format!("vehicle-{id}-receives"), "vehicle-sees"],
            "subjects": [format!("vehicle-{id}")],
        }));
    }
    Ok(json!({
        "enabled": true,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }))
}

/// A router listening on `listen` and connecting to the routers in `connect`, all over mutual
/// TLS with `tls`, admitting `fleet`.
pub fn router_config(
    listen: &str,
    connect: &[String],
    tls: &RouterTls,
    fleet: &FleetList,
) -> anyhow::Result<zenoh::Config> {
    require_tls("--zenoh-listen", listen)?;
    for endpoint in connect {
        require_tls("--zenoh-connect", endpoint)?;
    }
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: String| {
        config
            .insert_json5(key, &value)
            .map_err(|e| anyhow!("zenoh config {key}: {e}"))
    };
    let path = |p: &std::path::Path| serde_json::to_string(&p.display().to_string());
    set("mode", "\"router\"".into())?;
    set("listen/endpoints", serde_json::to_string(&[listen])?)?;
    set("connect/endpoints", serde_json::to_string(connect)?)?;
    set("scouting/multicast/enabled", "false".into())?;
    set("connect/timeout_ms", "-1".into())?;
    set("connect/exit_on_failure", "false".into())?;
    set(
        "transport/link/tls/root_ca_certificate",
        path(&tls.ca_cert)?,
    )?;
    set("transport/link/tls/listen_certificate", path(&tls.cert)?)?;
    set("transport/link/tls/listen_private_key", path(&tls.key)?)?;
    set("transport/link/tls/connect_certificate", path(&tls.cert)?)?;
    set("transport/link/tls/connect_private_key", path(&tls.key)?)?;
    set("transport/link/tls/enable_mtls", "true".into())?;
    set("access_control", access_control(fleet)?.to_string())?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_tls_endpoints_are_taken_naming_the_flag() {
        let err = require_tls("--zenoh-listen", "tcp/127.0.0.1:7447").expect_err("tcp");
        assert!(err.to_string().starts_with("--zenoh-listen tcp/"), "{err}");
        assert!(require_tls("--zenoh-listen", "tls/127.0.0.1:7447").is_ok());
    }

    #[test]
    fn each_vehicle_gets_its_own_prefix_and_nothing_else() {
        let mut fleet = FleetList::default();
        fleet.vehicles.insert("sam-1".into());
        fleet.gateways.insert("shore".into());
        let acl = access_control(&fleet).expect("acl");
        let rules = acl["rules"].as_array().expect("rules");
        let sends = rules
            .iter()
            .find(|r| r["id"] == "vehicle-sam-1-sends")
            .expect("sends");
        assert_eq!(
            sends["key_exprs"],
            json!(["kelpie/v/sam-1", "kelpie/v/sam-1/**"])
        );
        assert!(!sends["messages"]
            .as_array()
            .expect("messages")
            .contains(&json!("query")));
        assert_eq!(acl["default_permission"], "deny");
        assert_eq!(
            acl["subjects"][0]["cert_common_names"],
            json!(["gateway.shore"])
        );
    }
}
