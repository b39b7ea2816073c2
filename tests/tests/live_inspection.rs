//! The full stack live: `gateway --sim 2 --sim-time-scale 20` on loopback; an operator uploads an
//! inspection of the Kristineberg farm through the HTTP API and starts it; each vehicle reports
//! its way through the inspection's phases (GPS fix, transit, the circuit, every line on both
//! sides, return) and ends with a completed mission and a farm map whose buoys lie on the
//! simulator's true buoys. Two vehicles, so two hardware seeds.

use std::collections::BTreeSet;
use std::time::Duration;

use gateway::simulated::scenario_for;
use kelpie_tests::{wait_for, GatewayPorts, TempDir};
use protocol::FarmMap;
use serde_json::{json, Value};
use sim::evaluate::{score_buoys, BUOY_MATCH_M};
use sim::{Scenario, SimWorld};
use vehicle_agent::harness::inspection_plan;

/// The vehicles' clocks run this much faster than the wall clock.
const TIME_SCALE: &str = "20";
/// Longest wall time for the whole inspection (about 800 s of vehicle time, 40 s of wall time
/// when the machine keeps up; generous for a loaded one).
const MISSION_LIMIT: Duration = Duration::from_secs(600);
/// Mapped buoys within BUOY_MATCH_M of a true one that each vehicle must have (of 6;
/// `vehicle-agent simulate` maps all 6).
const MIN_BUOYS_MATCHED: usize = 4;

/// How far a stamp may be from the wall clock when read, s (loaded machine; a vehicle clock
/// stamped 20x would be hundreds of seconds ahead by the end).
const STAMP_SLACK_S: f64 = 30.0;

/// One poll of a vehicle's mission: where in the plan it is, its state, its progress.
#[derive(Debug, Clone, PartialEq)]
struct Seen {
    stage: String,
    state: String,
    progress: f64,
}

fn stage_of(mission: &Value) -> String {
    let current = &mission["current"];
    match current["type"].as_str() {
        Some("phase") => current["name"].as_str().unwrap_or("?").to_string(),
        Some("line") => format!(
            "line {} {}",
            current["line"],
            current["side"].as_str().unwrap_or("?")
        ),
        Some(other) => other.to_string(),
        None => "none".to_string(),
    }
}

#[test]
fn an_inspection_sent_through_the_gateway_runs_every_phase_and_maps_the_farm() {
    let scenario = Scenario::builtin("kristineberg").expect("built-in scenario");
    let data = TempDir::new("live-inspection");
    let gw = GatewayPorts::new(&data.0, "shore-live");
    let _gateway = gw.start(&[
        "--sim",
        "2",
        "--sim-time-scale",
        TIME_SCALE,
        "--sim-scenario",
        "kristineberg",
        "--no-neptus",
    ]);
    let ids = ["sim-1", "sim-2"];
    for id in ids {
        assert!(gw.wait_online(id, Duration::from_secs(30)), "{id} online");
    }

    // At start a full-stack vehicle waits at the surface, idle, with no plan.
    for id in ids {
        let idle = wait_for(Duration::from_secs(20), || {
            let v = gw.vehicle(id)?;
            (v["lat"].is_f64() && v["mission"].is_object()).then_some(v)
        })
        .unwrap_or_else(|| panic!("{id}: telemetry and mission status arrive"));
        assert_eq!(idle["mode"], "idle", "{idle}");
        assert_eq!(idle["mission"]["state"], "none", "{idle}");
        assert!(idle["depth_m"].as_f64().expect("depth") < 0.5, "{idle}");
    }

    let plan = serde_json::to_string(&inspection_plan(&scenario)).expect("plan JSON");
    for id in ids {
        let reply = gw.send("PUT", &format!("/api/vehicles/{id}/mission"), &plan);
        assert_eq!(reply.status, 200, "{id}: {}", reply.body);
        assert_eq!(reply.json()["accepted"], true, "{id}: {}", reply.body);
        let ack = gw.send(
            "POST",
            &format!("/api/vehicles/{id}/commands"),
            &json!({"command": "start"}).to_string(),
        );
        assert_eq!(ack.status, 200, "{id}: {}", ack.body);
        assert_eq!(ack.json()["accepted"], true, "{id}: {}", ack.body);
    }

    // Follow both missions over HTTP until they end.
    let started = std::time::Instant::now();
    let mut seen: Vec<Vec<Seen>> = vec![Vec::new(); ids.len()];
    let ended = wait_for(MISSION_LIMIT, || {
        for (k, id) in ids.iter().enumerate() {
            let Some(mission) = gw.vehicle(id).map(|v| v["mission"].clone()) else {
                continue;
            };
            let now = Seen {
                stage: stage_of(&mission),
                state: mission["state"].as_str().unwrap_or("?").to_string(),
                progress: mission["progress"].as_f64().unwrap_or(f64::NAN),
            };
            if seen[k].last().map(|s| (&s.stage, &s.state)) != Some((&now.stage, &now.state)) {
                seen[k].push(now);
            }
        }
        let over = |s: &Vec<Seen>| {
            s.last()
                .is_some_and(|s| ["completed", "aborted", "stopped"].contains(&s.state.as_str()))
        };
        seen.iter().all(over).then_some(())
    });
    assert!(
        ended.is_some(),
        "the missions did not end within {MISSION_LIMIT:?}: {seen:#?}"
    );
    eprintln!(
        "both inspections ended {:.1} s (wall) after the start",
        started.elapsed().as_secs_f64()
    );

    for (k, id) in ids.iter().enumerate() {
        let trail = &seen[k];
        let stages: Vec<&str> = trail.iter().map(|s| s.stage.as_str()).collect();
        eprintln!(
            "{id}: {:?}",
            trail
                .iter()
                .map(|s| format!("{} {} {:.3}", s.stage, s.state, s.progress))
                .collect::<Vec<_>>()
        );
        assert_eq!(
            trail.last().map(|s| s.state.as_str()),
            Some("completed"),
            "{id}: {trail:#?}"
        );
        // The phases in the inspection's order, each line on both sides between survey and return.
        let first = |name: &str| {
            stages
                .iter()
                .position(|s| *s == name)
                .unwrap_or_else(|| panic!("{id} never reported {name}: {stages:?}"))
        };
        let (transit, survey, ret) = (first("transit"), first("survey"), first("return"));
        assert!(transit < survey && survey < ret, "{id}: {stages:?}");
        let lines: BTreeSet<&str> = stages[survey..ret]
            .iter()
            .copied()
            .filter(|s| s.starts_with("line "))
            .collect();
        let expected: BTreeSet<&str> = [
            "line 0 port",
            "line 0 starboard",
            "line 1 port",
            "line 1 starboard",
        ]
        .into_iter()
        .collect();
        assert_eq!(lines, expected, "{id}: {stages:?}");
        // Progress only grows, from the first fix to the end.
        assert!(
            trail
                .windows(2)
                .all(|w| w[1].progress >= w[0].progress - 1e-9),
            "{id}: progress went back: {trail:#?}"
        );
        assert_eq!(trail.last().map(|s| s.progress), Some(1.0), "{id}");

        // Stamps stay on the wall clock under the time scale (not 20x ahead of it).
        let now_unix_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .expect("clock")
            .as_secs_f64();
        let view = gw.vehicle(id).expect("vehicle");
        let fix_s = view["fix_time_unix_s"].as_f64().expect("fix time");
        assert!(
            (now_unix_s - fix_s).abs() < STAMP_SLACK_S,
            "{id}: telemetry stamped {fix_s}, now {now_unix_s}"
        );
        let mission_s = view["mission"]["time_unix_s"]
            .as_f64()
            .expect("status time");
        assert!(
            (now_unix_s - mission_s).abs() < STAMP_SLACK_S,
            "{id}: status stamped {mission_s}, now {now_unix_s}"
        );

        // The map the shore holds: both lines, the buoys where the simulator put them.
        let farm = kelpie_tests::http(
            gw.http_port,
            "GET",
            &format!("/api/vehicles/{id}/farm"),
            None,
            None,
        )
        .expect("http");
        assert_eq!(farm.status, 200, "{}", farm.body);
        let map: FarmMap = serde_json::from_str(&farm.body).expect("a farm map");
        assert_eq!(map.lines.len(), 2, "{id}: {}", farm.body);
        // The world the gateway built for this vehicle: its start offset, its seed (index).
        let world = SimWorld::new(&scenario_for(&scenario, k + 1), k as u64 + 1);
        let (present, matched, rmse) = score_buoys(world.truth(), Some(&map));
        eprintln!(
            "{id}: {matched}/{present} buoys within {BUOY_MATCH_M} m, rmse {rmse:?}, {} mapped",
            map.buoys.len()
        );
        assert!(
            matched >= MIN_BUOYS_MATCHED,
            "{id}: only {matched} of {present} buoys mapped within {BUOY_MATCH_M} m: {}",
            farm.body
        );
        let geo = kelpie_tests::http(
            gw.http_port,
            "GET",
            &format!("/api/vehicles/{id}/farm?format=geojson"),
            None,
            None,
        )
        .expect("http")
        .json();
        let kinds: BTreeSet<&str> = geo["features"]
            .as_array()
            .expect("features")
            .iter()
            .filter_map(|f| f["geometry"]["type"].as_str())
            .collect();
        assert!(
            kinds.contains("Point") && kinds.contains("LineString"),
            "{id}: {geo}"
        );
    }

    // Each vehicle flew the farm alone: the station keeps a report of each visit, as it does
    // of a fleet inspection's, and lists them.
    let plan_id = inspection_plan(&scenario).plan_id;
    let listed = wait_for(Duration::from_secs(60), || {
        let r = gw.send("GET", "/api/inspection-reports", "");
        let list = r.json();
        (list.as_array()?.len() == ids.len()).then_some(list)
    })
    .unwrap_or_else(|| {
        panic!(
            "two solo visits kept: {}",
            gw.send("GET", "/api/inspection-reports", "").body
        )
    });
    eprintln!("kept visits: {listed}");
    for id in ids {
        let report_id = format!("{id}-{plan_id}-r1");
        let summary = listed
            .as_array()
            .and_then(|l| l.iter().find(|r| r["id"] == report_id.as_str()))
            .unwrap_or_else(|| panic!("{report_id} listed: {listed:#}"));
        assert_eq!(summary["vehicles"], json!([id]), "{summary:#}");
        assert_eq!(summary["state"], "completed", "{summary:#}");
        assert_eq!(summary["lines"], 2, "{summary:#}");
        let report = gw
            .send(
                "GET",
                &format!("/api/fleet-inspections/{report_id}/report"),
                "",
            )
            .json();
        assert_eq!(report["kept"], true, "{report:#}");
        assert_eq!(
            report["vehicles"][0]["plans"][0]["plan_id"],
            plan_id.as_str(),
            "{report:#}"
        );
        assert_eq!(report["vehicles"][0]["plans"][0]["lines"], json!([0, 1]));
        let inspected = report["lines_inspected"].as_u64().expect("lines_inspected");
        let found = report["buoys"]["found"].as_u64().expect("buoys found");
        eprintln!("{report_id}: {inspected} lines inspected, {found} of 6 prior buoys found");
        assert_eq!(inspected, 2, "{:#}", report["lines"]);
        assert!(found >= MIN_BUOYS_MATCHED as u64, "{:#}", report["buoys"]);
    }
    // The later of the two visits is compared with the earlier: the same farm.
    let newest = &listed[0];
    assert_eq!(newest["previous_visit"], listed[1]["id"], "{listed:#}");
}
