//! The walking skeleton end to end: a gateway and two `vehicle-agent run` processes on loopback.

use std::time::Duration;

use kelpie_tests::{
    binary, distance_m, http, run_args, vehicle_credentials, wait_for, waypoint_plan, ChildGuard,
    GatewayPorts, TempDir,
};
use serde_json::Value;

struct Fleet {
    http_port: u16,
    ports: GatewayPorts,
    _gateway: ChildGuard,
    _data: TempDir,
}

/// The vehicles these tests run, admitted to the fleet before the gateway starts.
const VEHICLES: [&str; 4] = ["alpha", "bravo", "charlie", "echo"];

fn start_gateway() -> Fleet {
    let data = TempDir::new("fleet");
    let ports = GatewayPorts::new(&data.0, "shore").with_vehicles(&VEHICLES);
    let gateway = ports.start(&[]);
    Fleet {
        http_port: ports.http_port,
        ports,
        _gateway: gateway,
        _data: data,
    }
}

/// The vehicles' clocks run this much faster than the wall clock (the full stack waits 20 s at
/// the surface for a GPS fix before it dives).
const TIME_SCALE: &str = "10";

fn start_vehicle(fleet: &Fleet, id: &str, seed: u64) -> ChildGuard {
    fleet
        .ports
        .start_vehicle_with(id, seed, &["--time-scale", TIME_SCALE])
}

/// Upload a short waypoint plan to `id` and start it.
fn fly(fleet: &Fleet, id: &str) {
    let plan = waypoint_plan(&format!("leg-{id}"), 2.0, &[(60.0, 0.0), (60.0, 40.0)]);
    for (method, path, body) in [
        ("PUT", format!("/api/vehicles/{id}/mission"), plan),
        (
            "POST",
            format!("/api/vehicles/{id}/commands"),
            r#"{"command": "start"}"#.to_string(),
        ),
    ] {
        let r = http(
            fleet.http_port,
            method,
            &path,
            Some("test-token"),
            Some(&body),
        )
        .expect("http");
        assert_eq!(r.status, 200, "{method} {path}: {}", r.body);
        assert_eq!(r.json()["accepted"], true, "{method} {path}: {}", r.body);
    }
}

fn vehicles(port: u16) -> Vec<Value> {
    http(port, "GET", "/api/vehicles", None, None)
        .ok()
        .and_then(|r| r.json().as_array().cloned())
        .unwrap_or_default()
}

fn vehicle(port: u16, id: &str) -> Option<Value> {
    vehicles(port).into_iter().find(|v| v["id"] == id)
}

/// How far a vehicle must go to count as moving, m (well above the few metres the estimate
/// wanders with GPS noise at the surface).
const MOVED_M: f64 = 15.0;
/// Position uncertainty of a GPS fix, m.
const FIX_STD_M: f64 = 2.5;

#[test]
fn two_vehicles_appear_move_and_go_offline_when_killed() {
    let fleet = start_gateway();
    let _alpha = start_vehicle(&fleet, "alpha", 1);
    let mut bravo = start_vehicle(&fleet, "bravo", 2);

    let both_online = wait_for(Duration::from_secs(10), || {
        let list = vehicles(fleet.http_port);
        let online = |id: &str| {
            list.iter()
                .any(|v| v["id"] == id && v["online"] == true && v["lat"].is_f64())
        };
        (online("alpha") && online("bravo")).then_some(list)
    });
    let first = both_online.expect("both vehicles online with positions within 10 s");
    for v in &first {
        for field in [
            "id",
            "online",
            "lat",
            "lon",
            "depth_m",
            "heading_deg",
            "mode",
        ] {
            assert!(v.get(field).is_some(), "{field} missing in {v}");
        }
    }

    // A full-stack vehicle waits at the surface for a plan; given one, it goes.
    for id in ["alpha", "bravo"] {
        assert_eq!(
            vehicle(fleet.http_port, id).expect("listed")["mode"],
            "idle"
        );
        fly(&fleet, id);
    }
    for id in ["alpha", "bravo"] {
        // From where it is once it has a GPS fix (before that it believes itself at the origin).
        let start = wait_for(Duration::from_secs(30), || {
            let v = vehicle(fleet.http_port, id)?;
            (v["position_std_m"].as_f64()? <= FIX_STD_M).then_some(v)
        })
        .unwrap_or_else(|| panic!("{id} got no GPS fix"));
        let moved = wait_for(Duration::from_secs(60), || {
            let now = vehicle(fleet.http_port, id)?;
            (distance_m(&start, &now) >= MOVED_M).then_some(())
        });
        assert!(moved.is_some(), "{id} did not move {MOVED_M} m: {start}");
    }

    bravo.kill();
    let offline = wait_for(Duration::from_secs(5), || {
        let v = vehicle(fleet.http_port, "bravo")?;
        (v["online"] == false).then_some(v)
    });
    assert!(
        offline.is_some(),
        "bravo still online 5 s after it was killed"
    );
    assert_eq!(
        vehicle(fleet.http_port, "alpha").expect("alpha listed")["online"],
        true
    );
}

#[test]
fn commands_need_the_token_and_are_acknowledged_by_the_vehicle() {
    let fleet = start_gateway();
    let _vehicle = start_vehicle(&fleet, "charlie", 3);
    let online = wait_for(Duration::from_secs(10), || {
        (vehicle(fleet.http_port, "charlie")?["online"] == true).then_some(())
    });
    assert!(online.is_some(), "charlie online");
    fly(&fleet, "charlie");

    let body = r#"{"command": "pause"}"#;
    let refused = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/charlie/commands",
        Some("wrong"),
        Some(body),
    )
    .expect("http");
    assert_eq!(refused.status, 401, "{}", refused.body);
    assert!(refused.json()["error"]
        .as_str()
        .is_some_and(|e| e.contains("token")));

    let ack = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/charlie/commands",
        Some("test-token"),
        Some(body),
    )
    .expect("http");
    assert_eq!(ack.status, 200, "{}", ack.body);
    let ack = ack.json();
    assert_eq!(ack["accepted"], true, "{ack}");
    assert_eq!(ack["mode"], "paused");
    let paused = wait_for(Duration::from_secs(2), || {
        (vehicle(fleet.http_port, "charlie")?["mode"] == "paused").then_some(())
    });
    assert!(paused.is_some(), "mode paused within 2 s");

    let unknown = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/nobody/commands",
        Some("test-token"),
        Some(body),
    )
    .expect("http");
    assert_eq!(unknown.status, 404, "{}", unknown.body);
    let bad = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/charlie/commands",
        Some("test-token"),
        Some("{oops"),
    )
    .expect("http");
    assert_eq!(bad.status, 400, "{}", bad.body);
    let wrong = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/charlie/commands",
        Some("test-token"),
        Some(r#"{"command":"fly"}"#),
    )
    .expect("http");
    assert_eq!(wrong.status, 422, "{}", wrong.body);
    let huge = format!(r#"{{"command": "{}"}}"#, "x".repeat(300 * 1024));
    let too_big = http(
        fleet.http_port,
        "POST",
        "/api/vehicles/charlie/commands",
        Some("test-token"),
        Some(&huge),
    )
    .expect("http");
    assert_eq!(too_big.status, 413, "{}", too_big.body);
    let openapi = http(fleet.http_port, "GET", "/api/openapi.json", None, None).expect("http");
    assert_eq!(openapi.status, 200);
    assert!(openapi.json()["paths"]["/api/vehicles/{id}/mission"]["put"].is_object());
    assert_eq!(
        http(fleet.http_port, "GET", "/api/vehicles/nobody", None, None)
            .expect("http")
            .status,
        404
    );
}

#[test]
fn run_refuses_a_bad_time_scale_naming_the_flag_before_connecting() {
    for bad in ["0", "500", "NaN"] {
        let out = std::process::Command::new(binary("vehicle-agent"))
            .args(run_args(
                "delta",
                "tls/127.0.0.1:9",
                std::path::Path::new("/nonexistent"),
                1,
                &["--time-scale", bad],
            ))
            .output()
            .expect("running vehicle-agent");
        assert!(!out.status.success(), "--time-scale {bad} was accepted");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("--time-scale"), "{bad}: {stderr}");
    }
}

#[test]
fn a_kinematic_vehicle_starts_at_once_on_its_demonstration_square() {
    let fleet = start_gateway();
    let credentials = vehicle_credentials(&fleet.ports.data_dir, "echo");
    let args = run_args(
        "echo",
        &fleet.ports.zenoh_endpoint,
        &credentials,
        4,
        &["--kinematic"],
    );
    let _vehicle = ChildGuard::spawn("echo", binary("vehicle-agent"), &args);
    let running = wait_for(Duration::from_secs(10), || {
        let v = vehicle(fleet.http_port, "echo")?;
        (v["mode"] == "executing" && v["mission"]["plan_id"] == "demo-square").then_some(v)
    });
    let start = running.expect("the kinematic vehicle runs its square within 10 s");
    let moved = wait_for(Duration::from_secs(10), || {
        let now = vehicle(fleet.http_port, "echo")?;
        (distance_m(&start, &now) >= 3.0).then_some(())
    });
    assert!(
        moved.is_some(),
        "the kinematic vehicle did not move 3 m: {start}"
    );
}
