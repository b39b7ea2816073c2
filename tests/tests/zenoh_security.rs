//! Who may talk to the shore router: a session without a fleet certificate is refused, and an
//! admitted vehicle can neither speak for another vehicle (telemetry, liveliness) nor command it.

use std::time::Duration;

use kelpie_tests::{wait_for, GatewayPorts, TempDir};
use protocol::keys::{vehicle_key, Topic};
use protocol::{encode, Command, CommandKind, Telemetry, VehicleMode};

/// How long an intruder's query waits for an answer that must not come, s (the gateway's own
/// commands time out after 3 s).
const QUERY_WAIT_S: f64 = 3.0;

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio")
}

/// A client configuration for `endpoint` that gives up after 5 s instead of retrying forever.
fn client(endpoint: &str) -> zenoh::Config {
    let mut c = zenoh::Config::default();
    for (key, value) in [
        ("mode", "\"client\"".to_string()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
        ("scouting/multicast/enabled", "false".into()),
        ("connect/timeout_ms", "5000".into()),
        ("connect/exit_on_failure", "true".into()),
    ] {
        c.insert_json5(key, &value).expect(key);
    }
    c
}

fn with_tls(
    mut c: zenoh::Config,
    ca: &std::path::Path,
    bundle: Option<&std::path::Path>,
) -> zenoh::Config {
    let s = |p: &std::path::Path| format!("\"{}\"", p.display());
    c.insert_json5("transport/link/tls/root_ca_certificate", &s(ca))
        .expect("ca");
    if let Some(dir) = bundle {
        c.insert_json5(
            "transport/link/tls/connect_certificate",
            &s(&dir.join("vehicle.pem")),
        )
        .expect("cert");
        c.insert_json5(
            "transport/link/tls/connect_private_key",
            &s(&dir.join("vehicle.key")),
        )
        .expect("key");
        c.insert_json5("transport/link/tls/enable_mtls", "true")
            .expect("mtls");
    }
    c
}

#[test]
fn a_session_without_a_fleet_certificate_is_refused() {
    let data = TempDir::new("zenoh-refused");
    let other = TempDir::new("zenoh-other-ca");
    let gw = GatewayPorts::new(&data.0, "shore");
    let _gateway = gw.start(&["--no-neptus"]);
    let ca = data.0.join("pki").join("ca.pem");
    let plain_tcp = gw.zenoh_endpoint.replacen("tls/", "tcp/", 1);
    // A certificate from another CA: well-formed TLS, not of this fleet.
    let stranger = GatewayPorts::new(&other.0, "elsewhere").admit("sam-1");
    let rt = runtime();
    rt.block_on(async {
        let attempts = [
            (
                "no certificate",
                with_tls(client(&gw.zenoh_endpoint), &ca, None),
            ),
            ("plain TCP to the TLS port", client(&plain_tcp)),
            (
                "another CA's certificate",
                with_tls(client(&gw.zenoh_endpoint), &ca, Some(&stranger)),
            ),
        ];
        for (what, config) in attempts {
            let session = zenoh::open(config).await;
            assert!(session.is_err(), "{what}: the router accepted the session");
        }
    });
}

fn telemetry(id: &str, lat: f64) -> Telemetry {
    Telemetry {
        vehicle_id: id.to_string(),
        time_unix_s: 0.0,
        lat,
        lon: 0.0,
        north_m: 0.0,
        east_m: 0.0,
        depth_m: 0.0,
        altitude_m: None,
        heading_deg: 0.0,
        pitch_deg: 0.0,
        speed_mps: 0.0,
        position_std_m: 1.0,
        mode: VehicleMode::Idle,
        battery_fraction: 1.0,
        bt_tip: None,
        depth_setpoint_m: None,
        heading_setpoint_deg: None,
    }
}

#[test]
fn a_vehicle_cannot_speak_for_or_command_another_vehicle() {
    let data = TempDir::new("zenoh-impostor");
    let gw = GatewayPorts::new(&data.0, "shore").with_vehicles(&["sam-1", "mallory"]);
    let _gateway = gw.start(&["--no-neptus"]);
    let _sam = gw.start_vehicle_with("sam-1", 1, &["--kinematic"]);
    assert!(
        gw.wait_online("sam-1", Duration::from_secs(20)),
        "sam-1 online"
    );
    let running = wait_for(Duration::from_secs(10), || {
        (gw.vehicle("sam-1")?["mode"] == "executing").then_some(())
    });
    assert!(running.is_some(), "sam-1 flies its demonstration square");

    let ca = data.0.join("pki").join("ca.pem");
    let mallory = kelpie_tests::vehicle_credentials(&data.0, "mallory");
    let rt = runtime();
    let replies = rt.block_on(async {
        let session = zenoh::open(with_tls(client(&gw.zenoh_endpoint), &ca, Some(&mallory)))
            .await
            .expect("mallory's own certificate opens a session");
        let key = |id: &str, topic| vehicle_key(id, topic).expect("key");
        // Its own id: allowed, so the refusals below are the access control, not a dead session.
        let _own = session
            .liveliness()
            .declare_token(key("mallory", Topic::Alive))
            .await
            .expect("own token");
        // Another vehicle's id and an invented one.
        let _fake_sam = session
            .liveliness()
            .declare_token(key("sam-1", Topic::Alive))
            .await;
        let _ghost = session
            .liveliness()
            .declare_token(key("ghost", Topic::Alive))
            .await;
        for _ in 0..30 {
            let _ = session
                .put(
                    key("mallory", Topic::Telemetry),
                    encode(&telemetry("mallory", 10.0)),
                )
                .await;
            let _ = session
                .put(
                    key("sam-1", Topic::Telemetry),
                    encode(&telemetry("sam-1", -45.0)),
                )
                .await;
            let _ = session
                .put(
                    key("ghost", Topic::Telemetry),
                    encode(&telemetry("ghost", -45.0)),
                )
                .await;
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        let stop = encode(&Command {
            command: CommandKind::Stop,
            issued_by: "mallory".into(),
            request_id: "intrusion".into(),
        });
        let mut replies = 0;
        for target in ["kelpie/v/sam-1/cmd", "kelpie/v/*/cmd", "kelpie/**"] {
            let answers = session
                .get(target)
                .payload(stop.clone())
                .timeout(Duration::from_secs_f64(QUERY_WAIT_S))
                .await
                .expect("query sent");
            while let Ok(reply) = answers.recv_async().await {
                if reply.result().is_ok() {
                    replies += 1;
                }
            }
        }
        replies
    });
    assert_eq!(
        replies, 0,
        "a vehicle's query of another vehicle's cmd was answered"
    );

    // Its own telemetry reached the registry ...
    let own = wait_for(Duration::from_secs(10), || {
        let v = gw.vehicle("mallory")?;
        (v["lat"].as_f64()? == 10.0).then_some(v)
    });
    assert!(own.is_some(), "mallory's own telemetry never arrived");
    // ... the impostures did not.
    assert!(gw.vehicle("ghost").is_none(), "a vehicle invented 'ghost'");
    let sam = gw.vehicle("sam-1").expect("sam-1 listed");
    assert!(
        sam["lat"].as_f64().is_some_and(|lat| lat > 50.0),
        "sam-1's position was overwritten: {sam}"
    );
    assert_eq!(
        sam["mode"], "executing",
        "sam-1 obeyed another vehicle's stop: {sam}"
    );
    assert_eq!(sam["online"], true);
}
