//! The Neptus bridge end to end: `gateway --sim 2` on loopback and a Neptus console emulated in
//! Python on imcpy (`tests/neptus/console.py`), which checks discovery, connection, plan upload and
//! sync, start / pause / resume / stop, malformed datagrams and Abort for both vehicles; a
//! StationKeeping that holds; a plan database that outlives a gateway restart; a plan made as
//! Neptus makes it for a vehicle with payloads, flown with the sidescan on and audited; progress
//! on a single Goto; and a console off the allow-list that cannot command.

use std::net::UdpSocket;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use kelpie_tests::{binary, free_port, http, python, wait_for, ChildGuard, TempDir};
use serde_json::Value;

/// Ports Neptus listens for Announce on by default.
const DEFAULT_ANNOUNCE_BASE: u16 = 30100;
/// Vehicle IMC ports a test's gateway may use, from its base.
const SERVICE_PORT_SPAN: u16 = 64;

/// `count` consecutive UDP ports on 127.0.0.1 that were all free a moment ago.
fn free_udp_range(count: u16) -> u16 {
    for _ in 0..200 {
        let base = UdpSocket::bind("127.0.0.1:0")
            .and_then(|s| s.local_addr())
            .map(|a| a.port())
            .expect("an ephemeral UDP port");
        if base.checked_add(count).is_none() {
            continue;
        }
        let held: Vec<_> = (base..base + count)
            .map(|p| UdpSocket::bind(("127.0.0.1", p)))
            .collect();
        if held.iter().all(Result::is_ok) {
            return base;
        }
    }
    panic!("no {count} consecutive free UDP ports on 127.0.0.1");
}

struct Gateway {
    child: ChildGuard,
    service_base: u16,
    http_port: u16,
}

/// A gateway with `sim` simulated vehicles keeping its state in `data`.
fn start_gateway(sim: usize, announce: Option<u16>, data: &Path) -> Gateway {
    start_gateway_with(sim, announce, data, &[])
}

/// The same with `extra` gateway arguments.
fn start_gateway_with(sim: usize, announce: Option<u16>, data: &Path, extra: &[&str]) -> Gateway {
    let http_port = free_port();
    let service_base = free_udp_range(SERVICE_PORT_SPAN);
    let mut args = vec![
        "--http".to_string(),
        format!("127.0.0.1:{http_port}"),
        "--zenoh-listen".into(),
        format!("tcp/127.0.0.1:{}", free_port()),
        "--data-dir".into(),
        data.display().to_string(),
        "--token".into(),
        "test-token".into(),
        "--sim".into(),
        sim.to_string(),
        "--neptus-port-base".into(),
        service_base.to_string(),
    ];
    if let Some(base) = announce {
        args.push("--neptus-announce-ports".into());
        args.push(format!("{base}-{}", base + 4));
    }
    args.extend(extra.iter().map(|a| a.to_string()));
    let child = ChildGuard::spawn("gateway", binary("gateway"), &args);
    let up = wait_for(Duration::from_secs(30), || {
        http(http_port, "GET", "/api/vehicles", None, None).ok()
    });
    assert!(up.is_some(), "the gateway's HTTP API did not come up");
    Gateway {
        child,
        service_base,
        http_port,
    }
}

fn run_console(announce_base: u16, gateway: &Gateway, vehicles: usize, scenario: &str) -> Value {
    run_console_with(announce_base, gateway, vehicles, scenario, &[])
}

fn run_console_with(
    announce_base: u16,
    gateway: &Gateway,
    vehicles: usize,
    scenario: &str,
    extra: &[&str],
) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("neptus/console.py");
    let out = Command::new(python())
        .arg(&script)
        .args(["--announce-base", &announce_base.to_string()])
        .args(["--vehicles", &vehicles.to_string()])
        .args([
            "--service-ports",
            &format!(
                "{}-{}",
                gateway.service_base,
                gateway.service_base + SERVICE_PORT_SPAN - 1
            ),
        ])
        .args(["--scenario", scenario])
        .args(extra)
        .output()
        .expect("running the Python console");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| {
        panic!(
            "the console printed no JSON ({e}): {stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(
        out.status.success() && report["ok"] == true,
        "the Neptus console's checks failed: {report:#}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report
}

#[test]
fn neptus_console_plans_starts_stops_and_aborts_two_vehicles() {
    // A free announce range, so this test never fights another gateway or a real Neptus.
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-full");
    let gateway = start_gateway(2, Some(announce), &data.0);
    let report = run_console(announce, &gateway, 2, "full");
    let vehicles = report["vehicles"].as_object().expect("vehicles");
    assert_eq!(vehicles.len(), 2, "{report:#}");
    let addresses: Vec<u64> = vehicles
        .values()
        .map(|v| v["address"].as_u64().expect("address"))
        .collect();
    assert_ne!(
        addresses[0], addresses[1],
        "each vehicle is its own IMC system"
    );
    let ports: Vec<u64> = vehicles
        .values()
        .map(|v| v["port"].as_u64().unwrap())
        .collect();
    assert_ne!(ports[0], ports[1], "each vehicle has its own UDP socket");
    for (name, v) in vehicles {
        assert!(
            v["connected"]["messages_in_3s"].as_u64().unwrap() >= 3,
            "{name}: {v:#}"
        );
        assert!(
            v["plan_db"]["md5"].as_str().unwrap().len() == 32,
            "{name}: {v:#}"
        );
        assert_eq!(
            v["mission"]["man_id"], "1",
            "{name} runs the first Goto first: {v:#}"
        );
        assert!(v["malformed"]["entities"]
            .as_str()
            .unwrap()
            .contains("Navigation"));
        assert_eq!(v["abort"]["blocked"], true, "{name}: {v:#}");
    }
}

#[test]
fn neptus_console_on_the_default_ports_sees_both_vehicles_connect() {
    // Ports 30100-30104 are machine-wide: the console waits (up to a minute) until it can bind
    // them, so runs of this test from several checkouts take turns instead of failing.
    let data = TempDir::new("neptus-discover");
    let gateway = start_gateway(2, None, &data.0);
    let report = run_console(DEFAULT_ANNOUNCE_BASE, &gateway, 2, "discover");
    assert_eq!(
        report["vehicles"].as_object().map(|v| v.len()),
        Some(2),
        "{report:#}"
    );
}

/// Seconds the StationKeeping of the station test holds.
const HOLD_S: u64 = 20;

#[test]
fn a_station_keeping_holds_near_the_station_for_its_duration_then_the_plan_ends() {
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-station");
    let gateway = start_gateway(1, Some(announce), &data.0);
    let hold = HOLD_S.to_string();
    let report = run_console_with(
        announce,
        &gateway,
        1,
        "station",
        &["--hold-s", hold.as_str()],
    );
    let station = &report["vehicles"]["sim-1"]["station"];
    eprintln!("station keeping: {station}");
    let held_s = station["held_s"].as_f64().expect("held_s");
    assert!(
        held_s >= HOLD_S as f64 - 1.0,
        "the plan went on only after the hold: {station:#}"
    );
    assert!(
        station["max_offset_m"].as_f64().expect("offset") <= 10.0,
        "within the 10 m radius: {station:#}"
    );
    assert!(
        station["plan_states_during_hold"].as_u64().expect("count") >= HOLD_S / 2,
        "PlanControlState EXECUTING kept coming during the hold: {station:#}"
    );
}

#[test]
fn the_plan_database_outlives_a_gateway_restart_with_the_same_md5() {
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-restart");
    let mut gateway = start_gateway(1, Some(announce), &data.0);
    let uploaded = run_console_with(announce, &gateway, 1, "upload", &["--plan-id", "kept"]);
    let md5 = uploaded["vehicles"]["sim-1"]["plan_db"]["md5"]
        .as_str()
        .expect("md5")
        .to_string();
    assert_eq!(md5.len(), 32);
    // kill -9, then a new gateway on the same data directory.
    gateway.child.kill();
    drop(gateway);
    let gateway = start_gateway(1, Some(announce), &data.0);
    let synced = run_console_with(announce, &gateway, 1, "synced", &["--plan-id", "kept"]);
    let db = &synced["vehicles"]["sim-1"]["plan_db"];
    assert_eq!(
        db["md5"],
        md5.as_str(),
        "Neptus finds the plan synchronized: {db:#}"
    );
    assert_eq!(db["plans_listed"], serde_json::json!(["kept"]), "{db:#}");
    assert_eq!(db["maneuvers"], 2, "{db:#}");
}

#[test]
fn the_http_plan_model_takes_a_station_hold_and_names_a_bad_one() {
    let data = TempDir::new("neptus-http-hold");
    let gateway = start_gateway(1, Some(free_udp_range(5)), &data.0);
    let online = wait_for(Duration::from_secs(20), || {
        let v = http(gateway.http_port, "GET", "/api/vehicles/sim-1", None, None).ok()?;
        (v.status == 200 && v.json()["online"] == true).then_some(())
    });
    assert!(online.is_some(), "sim-1 came online");
    let put = |radius_m: f64| {
        let plan = serde_json::json!({
            "plan_id": "hold-http",
            "waypoints": [{"lat": 58.2496, "lon": 11.4462, "depth_m": 0.0, "speed_mps": 1.0,
                           "hold": {"duration_s": 30.0, "radius_m": radius_m}}]
        });
        http(
            gateway.http_port,
            "PUT",
            "/api/vehicles/sim-1/mission",
            Some("test-token"),
            Some(&plan.to_string()),
        )
        .expect("http")
    };
    let accepted = put(10.0);
    assert_eq!(accepted.status, 200, "{}", accepted.body);
    assert_eq!(accepted.json()["accepted"], true, "{}", accepted.body);
    let refused = put(1.0);
    assert_eq!(refused.status, 422, "{}", refused.body);
    assert_eq!(
        refused.json()["field"],
        "waypoints[0].hold.radius_m",
        "{}",
        refused.body
    );
    let schema = http(gateway.http_port, "GET", "/api/openapi.json", None, None).expect("http");
    let hold = &schema.json()["components"]["schemas"]["Waypoint"]["properties"]["hold"];
    assert!(hold.is_object(), "the OpenAPI Waypoint documents hold");
}

/// The audit trail of `vehicle`, as `/api/events` serves it.
fn events(gateway: &Gateway, vehicle: &str) -> Vec<Value> {
    let path = format!("/api/events?vehicle={vehicle}&limit=1000");
    let r = http(gateway.http_port, "GET", &path, None, None).expect("http");
    assert_eq!(r.status, 200, "{}", r.body);
    r.json().as_array().cloned().unwrap_or_default()
}

/// The entries of `action` whose `who` names the console at `address`.
fn entries<'a>(events: &'a [Value], action: &str, address: &str) -> Vec<&'a Value> {
    events
        .iter()
        .filter(|e| e["action"] == action && e["who"].as_str().unwrap_or("").contains(address))
        .collect()
}

/// Twice as fast as real time: the GPS wait and the legs take half the wall time.
const FAST: &[&str] = &["--sim-time-scale", "2"];

#[test]
fn a_plan_made_for_a_vehicle_with_payloads_is_flown_with_the_sidescan_on_and_audited() {
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-payloads");
    let gateway = start_gateway(1, Some(announce), &data.0);
    let report = run_console(announce, &gateway, 1, "payloads");
    let p = &report["vehicles"]["sim-1"]["payloads"];
    eprintln!("payloads: {p}");
    let plan_id = p["plan_id"].as_str().expect("plan_id");
    assert_eq!(p["start_reply_plan"], plan_id, "{p:#}");
    assert_eq!(p["stop_reply_plan"], plan_id, "{p:#}");
    assert_eq!(p["sidescan_active"], true, "{p:#}");

    // The vehicle was given the plan with the sidescan on the first leg only.
    let missions = http(
        gateway.http_port,
        "GET",
        "/api/vehicles/sim-1/missions",
        None,
        None,
    )
    .expect("http")
    .json();
    let flown = missions
        .as_array()
        .and_then(|m| m.iter().rev().find(|m| m["plan_id"] == plan_id))
        .unwrap_or_else(|| panic!("{plan_id} is a mission revision: {missions:#}"));
    let waypoints = &flown["plan"]["waypoints"];
    assert_eq!(
        waypoints[0]["sensors"],
        serde_json::json!(["sidescan"]),
        "{flown:#}"
    );
    assert_eq!(waypoints[1]["sensors"], serde_json::json!([]), "{flown:#}");
    assert!(
        flown["issued_by"]
            .as_str()
            .unwrap_or("")
            .contains("neptus:"),
        "{flown:#}"
    );

    // Every command is in the audit trail with the console's IMC and network address.
    let console = format!("127.0.0.1:{}", p["console_port"]);
    let trail = events(&gateway, "sim-1");
    for action in [
        "neptus_plan:set",
        "mission:put",
        "command:start",
        "command:stop",
    ] {
        let found = entries(&trail, action, &console);
        assert!(!found.is_empty(), "no {action} by {console}: {trail:#?}");
        let who = found[0]["who"].as_str().unwrap_or("");
        assert!(
            who.contains("(0x4001)") || who.contains(":0x4001@"),
            "{who}"
        );
        assert_eq!(found[0]["outcome"], "accepted", "{:#}", found[0]);
        assert_eq!(found[0]["request"]["console"]["address"], console.as_str());
    }
}

#[test]
fn a_single_goto_reports_plan_progress_above_zero_and_growing() {
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-progress");
    let gateway = start_gateway_with(1, Some(announce), &data.0, FAST);
    let report = run_console(announce, &gateway, 1, "progress");
    let p = &report["vehicles"]["sim-1"]["progress"];
    eprintln!("progress: {p}");
    let (first, later) = (p["first"].as_f64().unwrap(), p["later"].as_f64().unwrap());
    assert!(first > 0.0 && later > first, "{p:#}");
    assert_eq!(p["man_id"], "1", "{p:#}");
}

#[test]
fn a_console_off_the_allow_list_cannot_start_a_plan_while_an_allowed_one_can() {
    let announce = free_udp_range(5);
    let data = TempDir::new("neptus-trust");
    let gateway = start_gateway_with(1, Some(announce), &data.0, &["--neptus-allow", "127.0.0.1"]);
    let report = run_console(announce, &gateway, 1, "trust");
    let t = &report["vehicles"]["sim-1"]["trust"];
    eprintln!("trust: {t}");
    assert!(
        t["refused_info"]
            .as_str()
            .unwrap_or("")
            .contains("may not command sim-1"),
        "{t:#}"
    );
    let trail = events(&gateway, "sim-1");
    let stranger = format!("127.0.0.2:{}", t["stranger_port"]);
    let refused: Vec<&Value> = trail
        .iter()
        .filter(|e| e["who"].as_str().unwrap_or("").contains(&stranger))
        .collect();
    assert!(!refused.is_empty(), "the refusal is audited: {trail:#?}");
    assert!(
        refused.iter().all(|e| e["outcome"] == "unauthorized"),
        "{refused:#?}"
    );
    let console = format!("127.0.0.1:{}", t["console_port"]);
    let started = entries(&trail, "command:start", &console);
    assert_eq!(started.len(), 1, "{trail:#?}");
    assert_eq!(started[0]["outcome"], "accepted");
}
