//! `/api/fleet-inspections` against an in-process gateway: a run previewed, created, listed,
//! started and stopped; every bad request refused naming what is wrong, with nothing already
//! stored changed. The vehicles are stand-ins that accept everything (the full stack flies a
//! fleet inspection in tests/tests/fleet_inspection.rs).

mod support;

use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use protocol::geo::LocalFrame;
use protocol::{Telemetry, VehicleMode};
use serde_json::{json, Value};
use support::{authed, with_body, FakeVehicle, Gateway};

/// Longest wait for the run's own task on a loaded machine.
const WAIT: Duration = Duration::from_secs(60);

/// Kristineberg-like farm: four lines of 60 m.
fn request(plan_id: &str, vehicles: &[&str]) -> Value {
    json!({
        "plan_id": plan_id,
        "inspection": {
            "farm": {
                "center_lat": 58.2505, "center_lon": 11.4470, "heading_deg": 30.0,
                "lines": 4, "line_length_m": 60.0, "spacing_m": 10.0,
                "buoys_per_line": 4, "rope_depth_m": 2.0
            },
            "depth_m": 1.5, "speed_mps": 1.0, "standoff_m": 3.0
        },
        "vehicles": vehicles,
    })
}

/// Vehicle `id` online at the surface `east_m` east of the farm's centre, battery full.
fn vehicle_at(gw: &Gateway, id: &str, east_m: f64) {
    let frame = LocalFrame::new(58.2505, 11.4470);
    let (lat, lon) = frame.to_geo(-80.0, east_m);
    gw.state.fleet.set_online(id, true);
    gw.state.fleet.apply_telemetry(
        id,
        Telemetry {
            vehicle_id: id.into(),
            time_unix_s: 1000.0,
            lat,
            lon,
            north_m: -80.0,
            east_m,
            depth_m: 0.0,
            altitude_m: Some(20.0),
            heading_deg: 0.0,
            pitch_deg: 0.0,
            speed_mps: 0.0,
            position_std_m: 1.0,
            mode: VehicleMode::Idle,
            battery_fraction: 1.0,
            bt_tip: None,
            depth_setpoint_m: None,
            heading_setpoint_deg: None,
        },
    );
}

async fn post(gw: &Gateway, path: &str, body: &Value) -> (StatusCode, Value) {
    let text = body.to_string();
    let (status, body, _) = gw
        .send(with_body(authed("POST", path, &text), text.clone()))
        .await;
    (status, body)
}

async fn get(gw: &Gateway, path: &str) -> (StatusCode, Value) {
    let (status, body, _) = gw.send(with_body(authed("GET", path, ""), "")).await;
    (status, body)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fleet_inspection_is_previewed_created_listed_and_read_back() {
    let gw = Gateway::in_memory().await;
    vehicle_at(&gw, "a", -30.0);
    vehicle_at(&gw, "b", 30.0);

    let (status, preview) = post(
        &gw,
        "/api/fleet-inspections/preview",
        &request("farm", &["a", "b"]),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{preview}");
    assert_eq!(preview["state"], "planned");
    let mut lines: Vec<u64> = preview["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .flat_map(|v| {
            v["assignments"][0]["lines"]
                .as_array()
                .expect("lines")
                .clone()
        })
        .map(|l| l.as_u64().expect("line"))
        .collect();
    lines.sort_unstable();
    assert_eq!(lines, vec![0, 1, 2, 3], "{preview}");
    // Both ways in end at the fix by the farm: the two are given transit depths a metre apart.
    let depths: Vec<f64> = preview["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| v["transit_depth_m"].as_f64().expect("a transit depth"))
        .collect();
    assert!(
        depths.len() == 2 && (depths[0] - depths[1]).abs() >= 1.0,
        "{preview}"
    );
    assert!(preview["makespan_s"].as_f64().expect("makespan") > 0.0);
    let (status, _) = get(&gw, "/api/fleet-inspections/farm").await;
    assert_eq!(status, StatusCode::NOT_FOUND, "a preview creates nothing");

    let (status, created) =
        post(&gw, "/api/fleet-inspections", &request("farm", &["a", "b"])).await;
    assert_eq!(status, StatusCode::CREATED, "{created}");
    assert_eq!(created["vehicles"], preview["vehicles"]);
    let (status, listed) = get(&gw, "/api/fleet-inspections").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(listed.as_array().map(Vec::len), Some(1), "{listed}");
    let (status, read) = get(&gw, "/api/fleet-inspections/farm").await;
    assert_eq!((status, &read), (StatusCode::OK, &created));
    // Kept in the store as well.
    let kept = gw.state.store.fleet_inspections().expect("kept");
    assert_eq!(kept.len(), 1);
    assert_eq!(kept[0].1["state"], "planned");
    assert!(gw
        .trail()
        .iter()
        .any(|e| e.action == "fleet_inspection:create" && e.outcome == "accepted"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_fleet_inspections_are_refused_naming_what_is_wrong() {
    let gw = Gateway::in_memory().await;
    vehicle_at(&gw, "a", -30.0);
    vehicle_at(&gw, "b", 30.0);
    vehicle_at(&gw, "gone", 0.0);
    gw.state.fleet.set_online("gone", false);
    let (status, first) = post(&gw, "/api/fleet-inspections", &request("farm", &["a", "b"])).await;
    assert_eq!(status, StatusCode::CREATED, "{first}");

    let with = |f: &dyn Fn(&mut Value)| {
        let mut r = request("other", &["a", "b"]);
        f(&mut r);
        r
    };
    let cases: Vec<(Value, StatusCode, &str, &str)> = vec![
        (
            request("other", &["a", "nobody"]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "vehicles[1]",
            "not known",
        ),
        (
            request("other", &["gone"]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "vehicles[0]",
            "offline",
        ),
        (
            request("other", &["a", "a"]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "vehicles[1]",
            "twice",
        ),
        (
            request("other", &[]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "vehicles",
            "at least one",
        ),
        (
            request("a/b", &["a"]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "plan_id",
            "not valid",
        ),
        (
            request("farm", &["a"]),
            StatusCode::CONFLICT,
            "plan_id",
            "exists",
        ),
        (
            with(&|r| r["inspection"]["depth_m"] = json!(-3.0)),
            StatusCode::UNPROCESSABLE_ENTITY,
            "depth_m",
            "depth",
        ),
        (
            with(&|r| r["inspection"]["lines"] = json!([0])),
            StatusCode::UNPROCESSABLE_ENTITY,
            "inspection.lines",
            "whole farm",
        ),
        (
            with(&|r| r["inspection"]["transit_depth_m"] = json!(3.0)),
            StatusCode::UNPROCESSABLE_ENTITY,
            "inspection.transit_depth_m",
            "leave transit_depth_m out",
        ),
        (
            with(&|r| r["inspection"]["farm"]["lines"] = json!("four")),
            StatusCode::UNPROCESSABLE_ENTITY,
            "",
            "request body",
        ),
    ];
    for (body, want, field, words) in cases {
        let (status, answer) = post(&gw, "/api/fleet-inspections", &body).await;
        assert_eq!(status, want, "{body}: {answer}");
        let error = answer["error"].as_str().unwrap_or_default();
        assert!(error.contains(words), "{body}: {answer}");
        if !field.is_empty() {
            assert!(
                answer["field"].as_str().is_some_and(|f| f.ends_with(field)),
                "{body}: {answer}"
            );
        }
    }
    // Without the token nothing is created or previewed.
    let text = request("other", &["a"]).to_string();
    for path in ["/api/fleet-inspections", "/api/fleet-inspections/preview"] {
        let unauthed = axum::http::Request::builder()
            .method("POST")
            .uri(path)
            .header("content-type", "application/json")
            .body(axum::body::Body::from(text.clone()))
            .expect("request");
        let (status, _, _) = gw.send(unauthed).await;
        assert_eq!(status, StatusCode::UNAUTHORIZED, "{path}");
    }
    // What was stored is as it was.
    let (_, listed) = get(&gw, "/api/fleet-inspections").await;
    assert_eq!(listed, json!([first]));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_started_run_sends_each_vehicle_its_share_and_a_stop_reaches_every_one() {
    let gw = Gateway::in_memory().await;
    let _watcher = gateway::fleet::watch(gw.state.session.clone(), gw.state.fleet.clone(), None)
        .await
        .expect("watch");
    let quiet: Arc<dyn Fn() + Send + Sync> = Arc::new(|| {});
    let a = FakeVehicle::start(&gw.state.session, "a", quiet.clone()).await;
    let b = FakeVehicle::start(&gw.state.session, "b", quiet).await;
    vehicle_at(&gw, "a", -30.0);
    vehicle_at(&gw, "b", 30.0);
    let (status, created) =
        post(&gw, "/api/fleet-inspections", &request("farm", &["a", "b"])).await;
    assert_eq!(status, StatusCode::CREATED, "{created}");

    let command = |c: &str| json!({ "command": c });
    let (status, answer) = post(
        &gw,
        "/api/fleet-inspections/farm/commands",
        &command("pause"),
    )
    .await;
    assert_eq!(
        status,
        StatusCode::CONFLICT,
        "a planned run does not pause: {answer}"
    );
    let (status, answer) = post(&gw, "/api/fleet-inspections/farm/commands", &command("fly")).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{answer}");
    let (status, answer) = post(
        &gw,
        "/api/fleet-inspections/nothing/commands",
        &command("start"),
    )
    .await;
    assert_eq!(status, StatusCode::NOT_FOUND, "{answer}");

    let (status, answer) = post(
        &gw,
        "/api/fleet-inspections/farm/commands",
        &command("start"),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["run"]["state"], "running");
    let (status, _) = post(
        &gw,
        "/api/fleet-inspections/farm/commands",
        &command("start"),
    )
    .await;
    assert_eq!(status, StatusCode::CONFLICT, "a run starts once");

    // The run's task uploads each share and starts it: both flying.
    let start = Instant::now();
    loop {
        let (_, run) = get(&gw, "/api/fleet-inspections/farm").await;
        let stages: Vec<&Value> = run["vehicles"]
            .as_array()
            .expect("vehicles")
            .iter()
            .map(|v| &v["assignments"][0]["stage"])
            .collect();
        if stages.iter().all(|s| *s == "flying") {
            break;
        }
        assert!(start.elapsed() < WAIT, "not flying: {run:#}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!((a.hits(), b.hits()), (2, 2), "a plan and a start each");
    let missions = gw.state.store.missions(None).expect("missions");
    let mut shares: Vec<(String, Value)> = missions
        .iter()
        .map(|m| (m.vehicle_id.clone(), m.plan["inspection"]["lines"].clone()))
        .collect();
    shares.sort_by(|x, y| x.0.cmp(&y.0));
    let mut given: Vec<u64> = shares
        .iter()
        .flat_map(|(_, l)| l.as_array().expect("lines").clone())
        .map(|l| l.as_u64().expect("line"))
        .collect();
    given.sort_unstable();
    assert_eq!(given, vec![0, 1, 2, 3], "{shares:?}");
    // Each plan sent carries the transit depth the run shows for its vehicle.
    for v in created["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle_id"].as_str().expect("id");
        let sent = missions
            .iter()
            .find(|m| m.vehicle_id == id)
            .expect("a plan sent");
        assert_eq!(
            sent.plan["inspection"]["transit_depth_m"], v["transit_depth_m"],
            "{id}"
        );
        assert!(v["transit_depth_m"].is_f64(), "{created}");
    }

    let (status, answer) = post(
        &gw,
        "/api/fleet-inspections/farm/commands",
        &command("stop"),
    )
    .await;
    assert_eq!(status, StatusCode::OK, "{answer}");
    assert_eq!(answer["run"]["state"], "stopped");
    let told: Vec<&Value> = answer["vehicles"]
        .as_array()
        .expect("answers")
        .iter()
        .map(|v| &v["vehicle_id"])
        .collect();
    assert_eq!(told.len(), 2, "{answer}");
    assert_eq!((a.hits(), b.hits()), (3, 3), "a stop each");
    let fleet_rows: Vec<_> = gw
        .trail()
        .into_iter()
        .filter(|e| e.who.contains("fleet inspection farm"))
        .map(|e| (e.vehicle_id, e.action, e.outcome))
        .collect();
    for v in ["a", "b"] {
        for action in ["mission:put", "command:start", "command:stop"] {
            assert!(
                fleet_rows
                    .iter()
                    .any(|(id, act, out)| id == v && act == action && out == "accepted"),
                "{v} {action}: {fleet_rows:?}"
            );
        }
    }
}
