//! Zenoh's mutual-TLS link carries heavy traffic both ways at once, every message intact and in
//! order. This is the station's link to each vehicle: telemetry and sonar up, commands and plans
//! down, at the same time on one TLS stream. The released `zenoh-link-tls` let its reader and
//! writer touch that one rustls stream at once, and now and then the race killed a station or a
//! vehicle (SIGILL in Zenoh's transmit thread); the workspace patches it
//! (`third_party/zenoh-link-tls/KELPIE.md`). A crash here fails the test by killing its process.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use gateway::pki;
use kelpie_tests::{admit_vehicle, GatewayPorts, TempDir};
use vehicle_agent::link::{client_config, Credentials};
use zenoh::qos::CongestionControl;

/// How long both ends publish, s: thousands of records each way, interleaved.
const PUBLISH_S: f64 = 8.0;
/// Bytes a message: several TLS records each (a record holds at most 16 KiB).
const PAYLOAD_BYTES: usize = 40 * 1024;
/// How long the last messages may take to arrive once publishing stops, s.
const DRAIN_S: u64 = 30;

/// The bytes of message `seq`: its number, then a pattern that depends on it, so a message
/// corrupted or swapped on the way shows.
fn message(seq: u64) -> Vec<u8> {
    let mut bytes = seq.to_le_bytes().to_vec();
    bytes.extend(
        (0..PAYLOAD_BYTES - 8).map(|i| (seq as usize).wrapping_mul(31).wrapping_add(i) as u8),
    );
    bytes
}

/// What one subscriber saw: messages received in order and intact, and the first fault.
#[derive(Default)]
struct Receipt {
    received: AtomicU64,
    faults: std::sync::Mutex<Vec<String>>,
}

impl Receipt {
    fn take(&self, bytes: &[u8]) {
        let expected = self.received.load(Ordering::SeqCst);
        if bytes != message(expected).as_slice() {
            let got = bytes
                .get(..8)
                .and_then(|b| b.try_into().ok())
                .map(u64::from_le_bytes);
            let mut faults = self.faults.lock().unwrap_or_else(|e| e.into_inner());
            faults.push(format!(
                "message {expected}: got {} bytes numbered {got:?}",
                bytes.len()
            ));
        }
        self.received.fetch_add(1, Ordering::SeqCst);
    }
}

/// The shore end: a router listening on `endpoint` with the gateway's certificate from
/// `pki_dir`, mutual TLS, no access control (the fleet's rules would refuse puts to a vehicle;
/// the link, not the rules, is under test here).
fn shore_router(endpoint: &str, pki_dir: &std::path::Path) -> zenoh::Config {
    let file = |name: &str| format!("\"{}\"", pki_dir.join(name).display());
    let mut c = zenoh::Config::default();
    for (k, v) in [
        ("mode", "\"router\"".to_string()),
        ("listen/endpoints", format!("[\"{endpoint}\"]")),
        ("scouting/multicast/enabled", "false".into()),
        ("transport/link/tls/root_ca_certificate", file(pki::CA_CERT)),
        (
            "transport/link/tls/listen_certificate",
            file(pki::GATEWAY_CERT),
        ),
        (
            "transport/link/tls/listen_private_key",
            file(pki::GATEWAY_KEY),
        ),
        ("transport/link/tls/enable_mtls", "true".into()),
    ] {
        c.insert_json5(k, &v).expect(k);
    }
    c
}

#[test]
fn a_tls_link_carries_heavy_traffic_both_ways_at_once_intact() {
    let data = TempDir::new("zenoh-tls-duplex");
    let gw = GatewayPorts::new(&data.0, "shore");
    gw.ensure_pki();
    let shore = shore_router(&gw.zenoh_endpoint, &data.0.join(pki::PKI_DIR));
    // The vehicle end exactly as `vehicle-agent run` configures it.
    let credentials =
        Credentials::from_dir(&admit_vehicle(&data.0, "sam-1")).expect("sam-1's bundle");
    let sam = client_config(&gw.zenoh_endpoint, &credentials).expect("vehicle config");
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("tokio");
    let (sent, up, down) = rt.block_on(async {
        let shore = zenoh::open(shore).await.expect("shore session");
        let sam = zenoh::open(sam).await.expect("vehicle session over TLS");
        let up = Arc::new(Receipt::default());
        let down = Arc::new(Receipt::default());
        let seen = Arc::clone(&up);
        let _up_sub = shore
            .declare_subscriber("duplex/up")
            .callback(move |s| seen.take(&s.payload().to_bytes()))
            .await
            .expect("shore subscribes");
        let seen = Arc::clone(&down);
        let _down_sub = sam
            .declare_subscriber("duplex/down")
            .callback(move |s| seen.take(&s.payload().to_bytes()))
            .await
            .expect("vehicle subscribes");
        // Both subscriptions known at the far end before anything is published.
        tokio::time::sleep(Duration::from_secs(1)).await;
        let publish = |session: zenoh::Session, key: &'static str| async move {
            let publisher = session
                .declare_publisher(key)
                .congestion_control(CongestionControl::Block)
                .await
                .expect("publisher");
            let start = Instant::now();
            let mut seq = 0;
            while start.elapsed().as_secs_f64() < PUBLISH_S {
                publisher.put(message(seq)).await.expect("put");
                seq += 1;
            }
            seq
        };
        let (ups, downs) = tokio::join!(
            tokio::spawn(publish(sam.clone(), "duplex/up")),
            tokio::spawn(publish(shore.clone(), "duplex/down")),
        );
        let sent = (ups.expect("up task"), downs.expect("down task"));
        let deadline = Instant::now() + Duration::from_secs(DRAIN_S);
        while (up.received.load(Ordering::SeqCst) < sent.0
            || down.received.load(Ordering::SeqCst) < sent.1)
            && Instant::now() < deadline
        {
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        (sent, up, down)
    });
    for (way, sent, receipt) in [("up", sent.0, &up), ("down", sent.1, &down)] {
        let faults = receipt.faults.lock().unwrap_or_else(|e| e.into_inner());
        assert!(
            faults.is_empty(),
            "{way}: {} faults, first {:?}",
            faults.len(),
            faults.first()
        );
        assert_eq!(
            receipt.received.load(Ordering::SeqCst),
            sent,
            "{way}: received vs sent"
        );
        // Enough traffic that reads and writes interleave thousands of times.
        assert!(sent >= 200, "{way}: only {sent} messages in {PUBLISH_S} s");
        println!("{way}: {sent} messages of {PAYLOAD_BYTES} B intact and in order");
    }
}
