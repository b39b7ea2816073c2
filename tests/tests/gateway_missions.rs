//! The shore gateway end to end (gateway and two vehicles as processes): plans and commands
//! with the vehicle's answers in the audit trail, auth, and surviving a kill -9.

use std::time::Duration;

use kelpie_tests::{wait_for, waypoint_plan as plan, GatewayPorts, TempDir};
use serde_json::{json, Value};

fn command(gw: &GatewayPorts, id: &str, name: &str) -> Value {
    let r = gw.send(
        "POST",
        &format!("/api/vehicles/{id}/commands"),
        &json!({"command": name}).to_string(),
    );
    assert_eq!(r.status, 200, "{name}: {}", r.body);
    let ack = r.json();
    assert_eq!(ack["accepted"], true, "{name}: {ack}");
    ack
}

fn mode_becomes(gw: &GatewayPorts, id: &str, mode: &str, limit: Duration) -> bool {
    wait_for(limit, || (gw.vehicle(id)?["mode"] == mode).then_some(())).is_some()
}

#[test]
fn plan_commands_and_audit_trail_survive_a_gateway_kill() {
    let data = TempDir::new("gateway-missions");
    let gw = GatewayPorts::new(&data.0, "shore-a").with_vehicles(&["v1", "v2"]);
    let mut gateway = gw.start(&[]);
    let _v1 = gw.start_vehicle("v1", 1);
    let _v2 = gw.start_vehicle("v2", 2);
    assert!(gw.wait_online("v1", Duration::from_secs(10)), "v1 online");
    assert!(gw.wait_online("v2", Duration::from_secs(10)), "v2 online");

    // Upload: the vehicle accepts it whole with a revision and a hash.
    let first = gw.send(
        "PUT",
        "/api/vehicles/v1/mission",
        &plan("survey-1", 2.0, &[(60.0, 0.0), (60.0, 40.0)]),
    );
    assert_eq!(first.status, 200, "{}", first.body);
    let first = first.json();
    assert_eq!(first["accepted"], true, "{first}");
    let rev1 = first["revision"].as_u64().expect("revision");
    assert_eq!(first["hash"].as_str().map(str::len), Some(64));

    command(&gw, "v1", "start");
    assert!(mode_becomes(&gw, "v1", "executing", Duration::from_secs(2)));
    command(&gw, "v1", "pause");
    assert!(
        mode_becomes(&gw, "v1", "paused", Duration::from_secs(2)),
        "paused within 2 s"
    );
    let status = gw.vehicle("v1").expect("v1")["mission"].clone();
    assert_eq!(status["plan_id"], "survey-1", "{status}");
    assert!(status["paused_at"].is_object(), "{status}");
    command(&gw, "v1", "resume");
    assert!(mode_becomes(&gw, "v1", "executing", Duration::from_secs(2)));

    // A plan deeper than the vehicle can go never reaches it: 422 naming the field.
    let bad = gw.send(
        "PUT",
        "/api/vehicles/v1/mission",
        &plan("bad", 250.0, &[(10.0, 10.0)]),
    );
    assert_eq!(bad.status, 422, "{}", bad.body);
    assert_eq!(bad.json()["field"], "waypoints[0].depth_m", "{}", bad.body);

    // Replace while running: accepted whole with the next revision; the vehicle runs it.
    let second = gw
        .send(
            "PUT",
            "/api/vehicles/v1/mission",
            &plan("survey-2", 3.0, &[(-40.0, 20.0)]),
        )
        .json();
    assert_eq!(second["accepted"], true, "{second}");
    assert!(second["revision"].as_u64().expect("revision") > rev1);
    let replaced = wait_for(Duration::from_secs(3), || {
        let v = gw.vehicle("v1")?;
        (v["mission"]["plan_id"] == "survey-2" && v["mode"] == "executing").then_some(())
    });
    assert!(replaced.is_some(), "survey-2 running after replace");

    // A wrong token changes nothing and is refused.
    let before = gw.vehicle("v1").expect("v1")["mission"]["revision"].clone();
    let wrong = kelpie_tests::http(
        gw.http_port,
        "POST",
        "/api/vehicles/v1/commands",
        Some("nope"),
        Some(r#"{"command":"stop"}"#),
    )
    .expect("http");
    assert_eq!(wrong.status, 401);
    let wrong_plan = kelpie_tests::http(
        gw.http_port,
        "PUT",
        "/api/vehicles/v1/mission",
        None,
        Some(&plan("x", 2.0, &[(1.0, 1.0)])),
    )
    .expect("http");
    assert_eq!(wrong_plan.status, 401);
    std::thread::sleep(Duration::from_millis(300));
    let after = gw.vehicle("v1").expect("v1");
    assert_eq!(after["mode"], "executing");
    assert_eq!(after["mission"]["revision"], before);

    command(&gw, "v1", "stop");
    assert!(mode_becomes(&gw, "v1", "idle", Duration::from_secs(2)));
    // The other vehicle was never touched: still waiting at the surface with no plan.
    let v2 = gw.vehicle("v2").expect("v2");
    assert_eq!(v2["mission"]["plan_id"], Value::Null, "{v2}");
    assert_eq!(v2["mission"]["state"], "none", "{v2}");
    assert_eq!(v2["mode"], "idle", "{v2}");

    let trail = gw.events();
    let actions: Vec<(String, String)> = trail
        .iter()
        .filter(|e| e["vehicle_id"] == "v1")
        .map(|e| {
            (
                e["action"].as_str().unwrap_or("").to_string(),
                e["outcome"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    let expected = [
        ("mission:put", "accepted"),
        ("command:start", "accepted"),
        ("command:pause", "accepted"),
        ("command:resume", "accepted"),
        ("mission:put", "invalid"),
        ("mission:put", "accepted"),
        ("unauthorized", "unauthorized"),
        ("unauthorized", "unauthorized"),
        ("command:stop", "accepted"),
    ];
    let expected: Vec<(String, String)> = expected
        .iter()
        .map(|(a, o)| (a.to_string(), o.to_string()))
        .collect();
    assert_eq!(actions, expected);
    for entry in trail.iter().filter(|e| e["outcome"] == "accepted") {
        assert!(
            entry["answer"].is_object(),
            "the vehicle's answer is kept: {entry}"
        );
        assert_eq!(entry["gateway"], "shore-a");
    }

    // kill -9 and start again on the same ports and data: everything is still there.
    gateway.kill();
    let _gateway = gw.start(&[]);
    let trail_after = gw.events();
    assert_eq!(trail_after, trail, "the audit trail survives a kill -9");
    let missions = kelpie_tests::http(gw.http_port, "GET", "/api/vehicles/v1/missions", None, None)
        .expect("http")
        .json();
    let plan_ids: Vec<&str> = missions
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|m| m["plan_id"].as_str())
        .collect();
    assert_eq!(plan_ids, ["survey-1", "survey-2"]);
    assert!(
        gw.wait_online("v1", Duration::from_secs(10)),
        "v1 back online within 10 s"
    );
    assert!(
        gw.wait_online("v2", Duration::from_secs(10)),
        "v2 back online within 10 s"
    );
}

#[test]
fn a_second_gateway_sees_the_fleet_and_commands_it_under_its_own_name() {
    let data_a = TempDir::new("gateway-a");
    let data_b = TempDir::new("gateway-b");
    let a = GatewayPorts::new(&data_a.0, "shore-a").with_vehicles(&["v3"]);
    let mut b = GatewayPorts::new(&data_b.0, "shore-b");
    // B's certificate from A's CA; each admits the other.
    a.join(&mut b);
    let _ga = a.start(&[]);
    let _gb = b.start(&[]);
    let _v = a.start_vehicle("v3", 3);
    assert!(
        a.wait_online("v3", Duration::from_secs(10)),
        "v3 online at A"
    );
    assert!(
        b.wait_online("v3", Duration::from_secs(10)),
        "v3 online at B, through A"
    );
    // A starts a plan; B pauses it.
    let put = a.send(
        "PUT",
        "/api/vehicles/v3/mission",
        &plan("survey-3", 2.0, &[(60.0, 0.0)]),
    );
    assert_eq!(put.json()["accepted"], true, "{}", put.body);
    command(&a, "v3", "start");
    let ack = command(&b, "v3", "pause");
    assert_eq!(ack["mode"], "paused");
    assert!(
        mode_becomes(&a, "v3", "paused", Duration::from_secs(2)),
        "A sees B's pause"
    );
    let entry = b
        .events()
        .into_iter()
        .find(|e| e["action"] == "command:pause")
        .expect("audited at B");
    assert_eq!(entry["gateway"], "shore-b");
    assert!(entry["answer"]["accepted"] == true);
}
