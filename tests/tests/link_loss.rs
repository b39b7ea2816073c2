//! A 60 s link loss across processes: `vehicle-agent run` flies an inspection; its gateway is
//! killed (SIGKILL) and, 60 s later, restarted on the same data directory and ports. The vehicle
//! carries on meanwhile, is shown online within 5 s of the router's return, and every event and
//! every sidescan detection it raised while the shore was away reaches the gateway
//! (`GET /api/vehicles/{id}/events`, `.../detections`), each once. What the vehicle raised is read
//! from its own log (`event seq=N ...`, `detections seq=N count=K ...`).

use std::collections::HashMap;
use std::fs::File;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use kelpie_tests::{
    binary, run_args, vehicle_credentials, wait_for, ChildGuard, GatewayPorts, TempDir,
};
use serde_json::json;
use sim::Scenario;
use vehicle_agent::harness::inspection_plan;

const ID: &str = "sam-1";
/// The vehicle's clock runs this much faster than the wall clock: the 60 s without a shore are
/// some 600 s of the inspection (about 800 s in all).
const TIME_SCALE: &str = "10";
/// How long the shore is away (the case).
const LINK_DOWN: Duration = Duration::from_secs(60);
/// The vehicle must be shown online this soon after the router is back (the bound; the
/// vehicle retries its link every second).
const ONLINE_WITHIN: Duration = Duration::from_secs(5);
/// Longest wait for the replayed events to be applied after the return (loaded machine).
const REPLAY_LIMIT: Duration = Duration::from_secs(30);

/// The `name=value` fields of each line of the vehicle's log that holds ` {marker} ` (the first
/// of a name counts: an event's text comes last and may hold `=` too).
fn logged(log: &Path, marker: &str) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let marker = format!(" {marker} ");
    text.lines()
        .filter(|l| l.contains(&marker))
        .map(|l| {
            let mut fields = HashMap::new();
            for (k, v) in l.split_whitespace().filter_map(|w| w.split_once('=')) {
                fields.entry(k.to_string()).or_insert_with(|| v.to_string());
            }
            fields
        })
        .collect()
}

/// One event as the vehicle logged it: (number, its stamp, category).
fn logged_events(log: &Path) -> Vec<(u64, f64, String)> {
    logged(log, "event")
        .into_iter()
        .filter_map(|f| {
            Some((
                f.get("seq")?.parse().ok()?,
                f.get("t_unix_s")?.parse().ok()?,
                f.get("category")?.clone(),
            ))
        })
        .collect()
}

/// One detection batch as the vehicle logged it: its number, how many detections, and the
/// times of its first and last.
#[derive(Debug, Clone, Copy)]
struct LoggedBatch {
    seq: u64,
    count: usize,
    first_t: f64,
    last_t: f64,
}

fn logged_batches(log: &Path) -> Vec<LoggedBatch> {
    logged(log, "detections")
        .into_iter()
        .filter_map(|f| {
            Some(LoggedBatch {
                seq: f.get("seq")?.parse().ok()?,
                count: f.get("count")?.parse().ok()?,
                first_t: f.get("first_t_unix_s")?.parse().ok()?,
                last_t: f.get("last_t_unix_s")?.parse().ok()?,
            })
        })
        .collect()
}

/// The JSON array the gateway answers `GET /api/vehicles/{ID}/{feed}` with (empty if it does
/// not answer).
fn shore_feed(gw: &GatewayPorts, feed: &str) -> Vec<serde_json::Value> {
    kelpie_tests::http(
        gw.http_port,
        "GET",
        &format!("/api/vehicles/{ID}/{feed}"),
        None,
        None,
    )
    .ok()
    .filter(|r| r.status == 200)
    .map(|r| r.json())
    .and_then(|v| v.as_array().cloned())
    .unwrap_or_default()
}

/// The times of the detections the shore holds for the vehicle.
fn shore_detection_times(gw: &GatewayPorts) -> Vec<f64> {
    shore_feed(gw, "detections")
        .iter()
        .filter_map(|d| d["time_unix_s"].as_f64())
        .collect()
}

/// The last `lines` lines of the vehicle's log, for a failure's message.
fn log_tail(log: &Path, lines: usize) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let all: Vec<&str> = text.lines().collect();
    all[all.len().saturating_sub(lines)..].join("\n")
}

fn shore_events(gw: &GatewayPorts) -> Vec<(f64, String)> {
    shore_feed(gw, "events")
        .iter()
        .filter_map(|e| {
            Some((
                e["time_unix_s"].as_f64()?,
                e["category"].as_str()?.to_string(),
            ))
        })
        .collect()
}

#[test]
fn a_vehicle_flies_on_through_60_s_without_its_gateway_and_the_shore_gets_every_event() {
    let data = TempDir::new("link-loss");
    let gw = GatewayPorts::new(&data.0, "shore-link").with_vehicles(&[ID]);
    let mut gateway = gw.start(&["--no-neptus"]);

    let log_path = data.0.join("vehicle.log");
    let log = File::create(&log_path).expect("vehicle log");
    let credentials = vehicle_credentials(&data.0, ID);
    let child = Command::new(binary("vehicle-agent"))
        .args(run_args(
            ID,
            &gw.zenoh_endpoint,
            &credentials,
            1,
            &["--time-scale", TIME_SCALE],
        ))
        .env("RUST_LOG", "warn,vehicle_agent::link::publish=debug")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(log.try_clone().expect("log"))
        .stderr(log)
        .spawn()
        .expect("starting vehicle-agent");
    let _vehicle = ChildGuard::new(ID, child);
    assert!(gw.wait_online(ID, Duration::from_secs(30)), "{ID} online");

    let scenario = Scenario::builtin("kristineberg").expect("built-in scenario");
    let plan = serde_json::to_string(&inspection_plan(&scenario)).expect("plan JSON");
    let reply = gw.send("PUT", &format!("/api/vehicles/{ID}/mission"), &plan);
    assert_eq!(reply.json()["accepted"], true, "{}", reply.body);
    let ack = gw.send(
        "POST",
        &format!("/api/vehicles/{ID}/commands"),
        &json!({"command": "start"}).to_string(),
    );
    assert_eq!(ack.json()["accepted"], true, "{}", ack.body);
    // Under way (past its GPS wait) before the shore goes.
    let before = wait_for(Duration::from_secs(120), || {
        let m = gw.vehicle(ID)?["mission"].clone();
        (m["state"] == "running" && m["progress"].as_f64()? > 0.02).then_some(m)
    })
    .expect("the inspection under way");
    let progress_before = before["progress"].as_f64().unwrap_or(0.0);

    gateway.kill();
    let last_seq_before = logged_events(&log_path).last().map_or(0, |e| e.0);
    let last_batch_before = logged_batches(&log_path).last().map_or(0, |b| b.seq);
    std::thread::sleep(LINK_DOWN);
    let raised_while_away: Vec<(u64, f64, String)> = logged_events(&log_path)
        .into_iter()
        .filter(|e| e.0 > last_seq_before)
        .collect();
    let batches_while_away: Vec<LoggedBatch> = logged_batches(&log_path)
        .into_iter()
        .filter(|b| b.seq > last_batch_before)
        .collect();

    let gateway_back = gw.start(&["--no-neptus"]);
    let back = Instant::now();
    assert!(
        gw.wait_online(ID, ONLINE_WITHIN),
        "{ID} not online within {ONLINE_WITHIN:?} of the gateway's return"
    );
    eprintln!(
        "online {:.1} s after the gateway answered",
        back.elapsed().as_secs_f64()
    );

    // The vehicle carried on: it raised events while alone and is further along.
    assert!(
        !raised_while_away.is_empty(),
        "the vehicle raised no event in 60 s without its shore; its log ends:\n{}",
        log_tail(&log_path, 40)
    );
    let after = wait_for(Duration::from_secs(20), || {
        let m = gw.vehicle(ID)?["mission"].clone();
        m["progress"].is_f64().then_some(m)
    })
    .expect("mission status after the return");
    let progress_after = after["progress"].as_f64().unwrap_or(0.0);
    assert!(
        progress_after > progress_before || after["state"] == "completed",
        "the mission did not go on: {progress_before} then {after}"
    );

    // Every event raised while the shore was away is there, each once.
    let missing = |shore: &[(f64, String)]| -> Vec<(u64, f64, String)> {
        raised_while_away
            .iter()
            .filter(|(_, t, c)| !shore.iter().any(|(st, sc)| st == t && sc == c))
            .cloned()
            .collect()
    };
    let delivered = wait_for(REPLAY_LIMIT, || {
        let shore = shore_events(&gw);
        missing(&shore).is_empty().then_some(shore)
    });
    let shore = delivered.unwrap_or_else(|| {
        panic!(
            "events raised while the link was down never reached the shore: {:?}",
            missing(&shore_events(&gw))
        )
    });
    for (seq, t, c) in &raised_while_away {
        let copies = shore.iter().filter(|(st, sc)| st == t && sc == c).count();
        assert_eq!(copies, 1, "event {seq} ({c} at {t}) arrived {copies} times");
    }
    eprintln!(
        "{} events raised during the 60 s without a shore, all delivered once",
        raised_while_away.len()
    );

    // Every detection placed while the shore was away is there, each once: the shore holds
    // as many in the batches' time span as the vehicle logged sending.
    let sent: usize = batches_while_away.iter().map(|b| b.count).sum();
    assert!(
        sent > 0,
        "the vehicle placed no detection in 60 s without its shore; its log ends:\n{}",
        log_tail(&log_path, 40)
    );
    let (from, to) = (
        batches_while_away[0].first_t,
        batches_while_away[batches_while_away.len() - 1].last_t,
    );
    let in_span = |times: &[f64]| times.iter().filter(|t| (from..=to).contains(*t)).count();
    let delivered = wait_for(REPLAY_LIMIT, || {
        let held = in_span(&shore_detection_times(&gw));
        (held >= sent).then_some(held)
    });
    assert_eq!(
        delivered.unwrap_or_else(|| in_span(&shore_detection_times(&gw))),
        sent,
        "detections placed while the link was down ({} batches)",
        batches_while_away.len()
    );
    eprintln!(
        "{sent} detections in {} batches placed during the 60 s without a shore, all delivered once",
        batches_while_away.len()
    );
    drop(gateway_back);
}
