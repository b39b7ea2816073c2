//! One farm, three vehicles: `gateway --sim 3` on the commercial farm (8 lines of 200 m) runs
//! one fleet inspection through `/api/fleet-inspections`: the gateway shares the lines, sends
//! each vehicle its share, and the run completes with every line flown on both sides by exactly
//! one vehicle and no two vehicles in one corridor between lines at once (from the vehicles'
//! progress events), and the visit's report lists no uncovered stretch. Then the same with one vehicle
//! aborted mid-way: its unflown lines are proposed to the others, the operator confirms, and the
//! others fly them. And two visits to Kristineberg from one station, the second after a buoy
//! moved 3 m and another was lost: the second visit's report names both.

use std::collections::BTreeMap;
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

use gateway::simulated::scenario_for;
use kelpie_tests::{wait_for, GatewayPorts, TempDir};
use protocol::{BuoyEstimate, FarmMap};
use serde_json::{json, Value};
use sim::evaluate::{score_buoys, BUOY_MATCH_M};
use sim::{Scenario, SimWorld};
use vehicle_agent::harness::{inspection_plan, score_buoy_estimates};

/// The vehicles' clocks run this much faster than the wall clock.
const TIME_SCALE: &str = "40";
/// Longest wall time for a fleet inspection (about 2500 s of vehicle time each, a minute of
/// wall time when the machine keeps up; generous for a loaded one).
const RUN_LIMIT: Duration = Duration::from_secs(900);
const VEHICLES: [&str; 3] = ["sim-1", "sim-2", "sim-3"];
/// The size of fleet a station runs.
const SIX: [&str; 6] = ["sim-1", "sim-2", "sim-3", "sim-4", "sim-5", "sim-6"];

/// The fleet inspection's request for the commercial farm's prior, shared by the three.
fn request(plan_id: &str) -> String {
    request_for(plan_id, &VEHICLES)
}

/// The fleet inspection's request for the commercial farm's prior, shared by `vehicles`.
fn request_for(plan_id: &str, vehicles: &[&str]) -> String {
    let scenario = Scenario::builtin("commercial").expect("built-in scenario");
    let plan = serde_json::to_value(inspection_plan(&scenario)).expect("plan JSON");
    json!({
        "plan_id": plan_id,
        "inspection": plan["inspection"],
        "vehicles": vehicles,
    })
    .to_string()
}

/// A gateway with three simulated vehicles on the commercial farm, each online with a position.
fn station(label: &str) -> (TempDir, GatewayPorts, kelpie_tests::ChildGuard) {
    station_of(label, &VEHICLES)
}

/// A gateway with `vehicles` simulated on the commercial farm, each online with a position.
fn station_of(label: &str, vehicles: &[&str]) -> (TempDir, GatewayPorts, kelpie_tests::ChildGuard) {
    let count = vehicles.len().to_string();
    let data = TempDir::new(label);
    let gw = GatewayPorts::new(&data.0, "shore-fleet");
    let gateway = gw.start(&[
        "--sim",
        &count,
        "--sim-time-scale",
        TIME_SCALE,
        "--sim-scenario",
        "commercial",
        "--no-neptus",
    ]);
    for &id in vehicles {
        assert!(gw.wait_online(id, Duration::from_secs(30)), "{id} online");
        // Its position, and its battery read (telemetry says 0 before the first reading).
        wait_for(Duration::from_secs(30), || {
            let v = gw.vehicle(id)?;
            (v["lat"].is_f64() && v["battery_fraction"].as_f64()? > 0.5).then_some(())
        })
        .unwrap_or_else(|| panic!("{id}: a position and a battery reading"));
    }
    (data, gw, gateway)
}

fn run_of(gw: &GatewayPorts, id: &str) -> Value {
    let reply = gw.send("GET", &format!("/api/fleet-inspections/{id}"), "");
    assert_eq!(reply.status, 200, "{}", reply.body);
    reply.json()
}

fn command(gw: &GatewayPorts, id: &str, command: &str) -> Value {
    let reply = gw.send(
        "POST",
        &format!("/api/fleet-inspections/{id}/commands"),
        &json!({ "command": command }).to_string(),
    );
    assert_eq!(reply.status, 200, "{command}: {}", reply.body);
    reply.json()
}

/// Wait until run `id` is in `state` (or `limit` passes), returning it.
fn wait_state(gw: &GatewayPorts, id: &str, state: &str, limit: Duration) -> Value {
    let mut last = Value::Null;
    let done = wait_for(limit, || {
        last = run_of(gw, id);
        (last["state"] == state).then(|| last.clone())
    });
    done.unwrap_or_else(|| panic!("fleet inspection {id} not {state} within {limit:?}: {last:#}"))
}

/// Which vehicles flew each side of each line: line -> [port, starboard].
fn flown_by(run: &Value) -> BTreeMap<u64, [Vec<String>; 2]> {
    let mut by: BTreeMap<u64, [Vec<String>; 2]> = BTreeMap::new();
    for v in run["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle_id"].as_str().expect("id").to_string();
        for (line, sides) in v["done"].as_object().expect("done") {
            let line: u64 = line.parse().expect("line index");
            for k in 0..2 {
                if sides[k] == true {
                    by.entry(line).or_default()[k].push(id.clone());
                }
            }
        }
    }
    by
}

/// Each vehicle's time in each corridor, from its own progress events ("now on line L port
/// side"): a line side's window runs from its event to the vehicle's next progress event (so it
/// includes the turn after it). Corridor `L` is port of line `L`, `L + 1` starboard of it.
fn corridor_windows(gw: &GatewayPorts, vehicles: &[&str]) -> Vec<(String, usize, f64, f64)> {
    let mut windows = Vec::new();
    for &id in vehicles {
        let events = gw.send("GET", &format!("/api/vehicles/{id}/events"), "");
        assert_eq!(events.status, 200, "{}", events.body);
        let progress: Vec<(f64, String)> = events
            .json()
            .as_array()
            .expect("events")
            .iter()
            .filter(|e| e["category"] == "progress")
            .map(|e| {
                (
                    e["time_unix_s"].as_f64().expect("time"),
                    e["text"].as_str().expect("text").to_string(),
                )
            })
            .collect();
        eprintln!(
            "{id}: {:?}",
            progress
                .iter()
                .map(|(t, s)| format!("{t:.1} {s}"))
                .collect::<Vec<_>>()
        );
        for (k, (t, text)) in progress.iter().enumerate() {
            let words: Vec<&str> = text.split_whitespace().collect();
            let ["now", "on", "line", line, side, "side"] = words[..] else {
                continue;
            };
            let line: usize = line.parse().expect("line index");
            let corridor = if side == "port" { line } else { line + 1 };
            let end = progress.get(k + 1).map_or(f64::INFINITY, |(t, _)| *t);
            windows.push((id.to_string(), corridor, *t, end));
        }
    }
    windows
}

/// Pairs of windows of two vehicles in one corridor that overlap.
fn corridor_clashes(windows: &[(String, usize, f64, f64)]) -> Vec<String> {
    let mut clashes = Vec::new();
    for (i, a) in windows.iter().enumerate() {
        for b in &windows[i + 1..] {
            if a.0 != b.0 && a.1 == b.1 && a.2 < b.3 && b.2 < a.3 {
                clashes.push(format!(
                    "{} ({:.1}-{:.1} s) and {} ({:.1}-{:.1} s) in corridor {}",
                    a.0, a.2, a.3, b.0, b.2, b.3, a.1
                ));
            }
        }
    }
    clashes
}

/// One station at a time: each runs its simulated vehicles at 40x wall time, and three at once
/// on a 2-core machine slowed the vehicles' ticks enough to change the runs (a clean-clone CI
/// run of 2026-12-18 failed the three-vehicle test, whose report then laid the prior rotated 5
/// degrees on a fused map of 118 buoys; the test alone passed on every run).
static ONE_STATION: Mutex<()> = Mutex::new(());

/// Hold the machine for one station's test (a test that failed before still frees it).
fn one_station() -> MutexGuard<'static, ()> {
    ONE_STATION
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

#[test]
fn three_vehicles_share_the_commercial_farm_and_fly_every_line_once() {
    let _station = one_station();
    share_the_commercial_farm("fleet-inspection", &VEHICLES, Corridors::Apart);
}

/// Whether a run's corridors are asserted apart or only reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Corridors {
    Apart,
    /// Six vehicles share corridors for minutes at times: the holds are worked out once, from
    /// the model, at the start, and the vehicles drift from it (run-time corridor keeping is
    /// not built yet).
    Reported,
}

/// `gateway --sim 6`, the size of fleet a station runs, on the commercial farm: the same checks
/// but the corridors, which are printed. A minute of wall time here, but six vehicles at 40x
/// load a 2-core machine for it, so not in the test command:
/// `cargo test -p kelpie-tests --test fleet_inspection -- --ignored six --nocapture`.
#[test]
#[ignore = "six vehicles at 40x load a 2-core machine for a minute; run with --ignored"]
fn six_vehicles_share_the_commercial_farm_and_fly_every_line_once() {
    let _station = one_station();
    share_the_commercial_farm("fleet-inspection-six", &SIX, Corridors::Reported);
}

/// One fleet inspection of the commercial farm by `vehicles`: every line flown on both sides by
/// exactly one of them, no two in a corridor at once, the fused map at least as good as the best
/// vehicle's, the kept report without an uncovered stretch, every plan and start audited.
fn share_the_commercial_farm(label: &str, vehicles: &[&str], corridors: Corridors) {
    let (_data, gw, _gateway) = station_of(label, vehicles);

    let preview = gw.send(
        "POST",
        "/api/fleet-inspections/preview",
        &request_for("farm-a", vehicles),
    );
    assert_eq!(preview.status, 200, "{}", preview.body);
    let preview = preview.json();
    let mut given: Vec<u64> = preview["vehicles"]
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
    given.sort_unstable();
    assert_eq!(
        given,
        (0..8).collect::<Vec<_>>(),
        "every line once: {preview:#}"
    );
    let given_to = preview["vehicles"].as_array().map_or(0, Vec::len);
    assert!(
        given_to == vehicles.len() || (given_to > 1 && vehicles.len() > 3),
        "every vehicle of three has lines (of more, the allocator may leave some idle): {preview:#}"
    );
    // A preview creates nothing.
    assert_eq!(
        gw.send("GET", "/api/fleet-inspections/farm-a", "").status,
        404
    );

    let created = gw.send(
        "POST",
        "/api/fleet-inspections",
        &request_for("farm-a", vehicles),
    );
    assert_eq!(created.status, 201, "{}", created.body);
    assert_eq!(created.json()["state"], "planned");
    let again = gw.send(
        "POST",
        "/api/fleet-inspections",
        &request_for("farm-a", vehicles),
    );
    assert_eq!(again.status, 409, "{}", again.body);

    command(&gw, "farm-a", "start");
    let run = wait_state(&gw, "farm-a", "completed", RUN_LIMIT);
    eprintln!("notes: {:#}", run["notes"]);
    for v in run["vehicles"].as_array().expect("vehicles") {
        eprintln!("{}: {}", v["vehicle_id"], v["assignments"]);
    }

    let by = flown_by(&run);
    for line in 0..8u64 {
        let sides = by
            .get(&line)
            .unwrap_or_else(|| panic!("line {line} never flown: {run:#}"));
        for (k, who) in sides.iter().enumerate() {
            assert_eq!(who.len(), 1, "line {line} side {k} flown by {who:?}");
        }
        assert_eq!(
            sides[0], sides[1],
            "line {line}: both sides by its one vehicle"
        );
    }
    for v in run["vehicles"].as_array().expect("vehicles") {
        assert!(v["lost"].is_null(), "{v:#}");
        let stages: Vec<&Value> = v["assignments"]
            .as_array()
            .expect("a")
            .iter()
            .map(|a| &a["stage"])
            .collect();
        assert!(stages.iter().all(|s| *s == "completed"), "{v:#}");
        // The vehicle ran the plan the run gave it: its mission is the share's.
        let id = v["vehicle_id"].as_str().expect("id");
        let mission = gw.vehicle(id).expect("vehicle")["mission"].clone();
        assert_eq!(mission["plan_id"], v["assignments"][0]["plan_id"], "{id}");
        assert_eq!(mission["state"], "completed", "{id}");
    }
    let windows = corridor_windows(&gw, vehicles);
    assert!(windows.len() >= 16, "a window per line side: {windows:?}");
    let clashes = corridor_clashes(&windows);
    if corridors == Corridors::Apart {
        assert!(
            clashes.is_empty(),
            "two vehicles in one corridor: {clashes:#?}"
        );
    } else {
        eprintln!("corridors shared (the holds are worked out once): {clashes:#?}");
    }

    // One map of the farm from the three, at least as good as the best vehicle's own.
    let fused = gw.send("GET", "/api/fleet-inspections/farm-a/map", "");
    assert_eq!(fused.status, 200, "{}", fused.body);
    let fused = fused.json();
    assert!(
        !fused["vehicles"].as_array().is_none_or(Vec::is_empty),
        "{fused:#}"
    );
    let scenario = Scenario::builtin("commercial").expect("built-in scenario");
    let mut best_single = 0;
    // The vehicles given lines (of six, the allocator may leave one idle).
    for v in run["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle_id"].as_str().expect("id");
        let k: usize = id
            .strip_prefix("sim-")
            .and_then(|k| k.parse().ok())
            .expect("sim-K");
        let farm = gw.send("GET", &format!("/api/vehicles/{id}/farm"), "");
        assert_eq!(farm.status, 200, "{}", farm.body);
        let map: FarmMap = serde_json::from_str(&farm.body).expect("a farm map");
        // The world the gateway built for this vehicle: its start offset, its seed (index).
        let world = SimWorld::new(&scenario_for(&scenario, k), k as u64);
        let (present, matched, rmse) = score_buoys(world.truth(), Some(&map));
        eprintln!("{id}: {matched}/{present} buoys within {BUOY_MATCH_M} m, rmse {rmse:?}");
        best_single = best_single.max(matched);
    }
    let buoys: Vec<BuoyEstimate> = fused["buoys"]
        .as_array()
        .expect("buoys")
        .iter()
        .map(|b| serde_json::from_value(b["estimate"].clone()).expect("a buoy estimate"))
        .collect();
    let two_sourced = fused["buoys"]
        .as_array()
        .expect("buoys")
        .iter()
        .filter(|b| b["sources"].as_array().is_some_and(|s| s.len() > 1))
        .count();
    // The gateway's simulated vehicles share one sea (`scenario_for` gives them one farm seed),
    // so sim-1's world holds the farm they all mapped.
    let (present, matched, rmse) = score_buoy_estimates(&scenario_for(&scenario, 1), 1, &buoys);
    eprintln!(
        "fused: {matched}/{present} buoys within {BUOY_MATCH_M} m, rmse {rmse:?}, \
         {two_sourced} seen by more than one vehicle"
    );
    assert!(
        matched >= best_single,
        "the fused map matches {matched} buoys, the best vehicle's {best_single}"
    );

    // The visit's report, kept as the run ended: every line inspected on both sides by the
    // vehicles' own sidescan, no uncovered stretch, no rope missing, each vehicle's plan.
    let report = kept_report(&gw, "farm-a");
    print_report(&report);
    assert_eq!(report["lines_inspected"], 8, "{:#}", report["lines"]);
    for line in report["lines"].as_array().expect("lines") {
        for side in line["sides"].as_array().expect("sides") {
            assert_eq!(
                side["uncovered_m"],
                json!([]),
                "line {} {}: {side:#}",
                line["line"],
                side["side"]
            );
            assert_eq!(side["passed"], true, "{side:#}");
        }
        assert_eq!(line["rope_not_seen_m"], json!([]), "{line:#}");
    }
    let reported: Vec<&Value> = report["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .map(|v| &v["vehicle_id"])
        .collect();
    assert_eq!(
        reported,
        run["vehicles"]
            .as_array()
            .expect("vehicles")
            .iter()
            .map(|v| &v["vehicle_id"])
            .collect::<Vec<_>>()
    );
    for v in report["vehicles"].as_array().expect("vehicles") {
        assert_eq!(v["plans"][0]["plan_id"], format!("{}/1", "farm-a"), "{v:#}");
    }
    // The prior's buoy 17 is not in the water (the scenario's); every other one is found.
    let missing: Vec<(u64, u64)> = report["buoys"]["prior"]
        .as_array()
        .expect("prior buoys")
        .iter()
        .filter(|f| f["found"].is_null())
        .map(|f| {
            (
                f["line"].as_u64().unwrap_or(99),
                f["index"].as_u64().unwrap_or(99),
            )
        })
        .collect();
    eprintln!("prior buoys not found: {missing:?}");
    eprintln!(
        "fused buoys: {}",
        report["map"]["buoys"].as_array().map_or(0, Vec::len)
    );
    // Against the prior (3.4 m across the lines and 2 degrees off the farm), the report finds
    // at least every buoy the fused map has within 3 m of a true one. (Which are missing depends
    // on the map: the scenario's lost buoy 17 was named on one run here, and on another a
    // single vehicle's six detections near where it was were taken for it.)
    let found = report["buoys"]["found"].as_u64().unwrap_or(0);
    assert!(
        found >= matched as u64,
        "{found} prior buoys found, the fused map has {matched}: {:#}",
        report["buoys"]
    );
    let listed = gw.send("GET", "/api/inspection-reports", "");
    assert_eq!(listed.status, 200, "{}", listed.body);
    assert_eq!(listed.json()[0]["id"], "farm-a", "{}", listed.body);
    let geo = gw.send("GET", "/api/fleet-inspections/farm-a/report.geojson", "");
    assert_eq!(geo.status, 200, "{}", geo.body);
    assert_eq!(geo.json()["type"], "FeatureCollection");

    // Every plan and start is in the audit trail, in the operator's name through the run.
    let events = gw.events();
    let fleet_entries: Vec<&Value> = events
        .iter()
        .filter(|e| {
            e["who"]
                .as_str()
                .is_some_and(|w| w.contains("fleet inspection farm-a"))
        })
        .collect();
    for v in run["vehicles"].as_array().expect("vehicles") {
        let id = v["vehicle_id"].as_str().expect("id");
        for action in ["mission:put", "command:start"] {
            assert!(
                fleet_entries.iter().any(|e| e["vehicle_id"] == id
                    && e["action"] == action
                    && e["outcome"] == "accepted"),
                "{id} {action} audited: {fleet_entries:#?}"
            );
        }
    }
}

/// The report of visit `id` once the gateway has kept it.
fn kept_report(gw: &GatewayPorts, id: &str) -> Value {
    let mut last = String::new();
    wait_for(Duration::from_secs(30), || {
        let reply = gw.send("GET", &format!("/api/fleet-inspections/{id}/report"), "");
        last = reply.body.clone();
        (reply.status == 200 && reply.json()["kept"] == true).then(|| reply.json())
    })
    .unwrap_or_else(|| panic!("no kept report of {id}: {last}"))
}

/// The report's figures on the test's output.
fn print_report(report: &Value) {
    for line in report["lines"].as_array().into_iter().flatten() {
        let sides: Vec<String> = line["sides"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|s| {
                format!(
                    "{} {:.3} (seen {:.3}) by {} gaps {}",
                    s["side"],
                    s["inspected_share"],
                    s["seen_share"],
                    s["vehicles"],
                    s["uncovered_m"]
                )
            })
            .collect();
        eprintln!(
            "line {} {:.1} m bow {}: {}",
            line["line"],
            line["length_m"].as_f64().unwrap_or(0.0),
            line["bow_m"],
            sides.join("; ")
        );
    }
    eprintln!(
        "buoys: found {} missing {} alignment {}; since previous: {}",
        report["buoys"]["found"],
        report["buoys"]["missing"],
        report["buoys"]["prior_alignment"],
        report["buoys"]["since_previous"]
    );
}

/// Kristineberg as it is on a later visit: its middle buoy of line 0 moved 3 m north (along the
/// line, the rope with it), and line 1's last buoy gone. (Moved 3 m across the line, the rope
/// kinks at the buoy and the vehicle loses it there: the report shows the gaps, and the buoy is
/// not mapped.)
fn kristineberg_later() -> String {
    let laid = include_str!("../../vehicle-agent/sim/scenarios/kristineberg.toml");
    let later = laid
        .replace("name = \"kristineberg\"", "name = \"kristineberg-later\"")
        .replace("missing_buoys = []", "missing_buoys = [5]");
    assert!(
        later.contains("missing_buoys = [5]"),
        "the scenario's prior changed"
    );
    format!("{later}\n[[farm.moved_buoys]]\nbuoy = 1\nnorth_m = 3.0\neast_m = 0.0\n")
}

/// One vehicle inspecting Kristineberg as one fleet inspection, on a gateway over `data`.
fn visit(data: &TempDir, scenario: &str, id: &str) -> Value {
    let gw = GatewayPorts::new(&data.0, "shore-visits");
    let _gateway = gw.start(&[
        "--sim",
        "1",
        "--sim-time-scale",
        TIME_SCALE,
        "--sim-scenario",
        scenario,
        "--no-neptus",
    ]);
    assert!(
        gw.wait_online("sim-1", Duration::from_secs(30)),
        "sim-1 online"
    );
    wait_for(Duration::from_secs(30), || {
        let v = gw.vehicle("sim-1")?;
        (v["lat"].is_f64() && v["battery_fraction"].as_f64()? > 0.5).then_some(())
    })
    .expect("sim-1: a position and a battery reading");
    let laid = Scenario::builtin("kristineberg").expect("built-in scenario");
    let plan = serde_json::to_value(inspection_plan(&laid)).expect("plan JSON");
    let body = json!({"plan_id": id, "inspection": plan["inspection"], "vehicles": ["sim-1"]});
    let created = gw.send("POST", "/api/fleet-inspections", &body.to_string());
    assert_eq!(created.status, 201, "{}", created.body);
    command(&gw, id, "start");
    wait_state(&gw, id, "completed", RUN_LIMIT);
    let report = kept_report(&gw, id);
    print_report(&report);
    report
}

#[test]
fn a_second_visit_reports_the_buoy_moved_3_m_and_the_one_removed() {
    let _station = one_station();
    let data = TempDir::new("fleet-visits");
    let first = visit(&data, "kristineberg", "visit-1");
    assert_eq!(first["previous_visit"], Value::Null);
    assert_eq!(first["buoys"]["found"], 6, "{:#}", first["buoys"]);
    assert_eq!(first["lines_inspected"], 2, "{:#}", first["lines"]);

    // Days later, the same farm from the same station (the store kept the first visit).
    let later = data.0.join("kristineberg-later.toml");
    std::fs::write(&later, kristineberg_later()).expect("scenario written");
    let second = visit(&data, later.to_str().expect("a path"), "visit-2");
    assert_eq!(second["previous_visit"], "visit-1");
    let changes = second["buoys"]["since_previous"]
        .as_array()
        .expect("changes");
    let moved: Vec<&Value> = changes
        .iter()
        .filter(|c| c["status"] == "seen" && c["moved"] == true)
        .collect();
    assert_eq!(moved.len(), 1, "one buoy moved: {changes:#?}");
    let moved_m = moved[0]["moved_m"].as_f64().expect("moved_m");
    let moved_std_m = moved[0]["moved_std_m"].as_f64().expect("moved_std_m");
    eprintln!("moved {moved_m:.2} +- {moved_std_m:.2} m");
    assert!(
        (moved_m - 3.0).abs() < 1.0,
        "moved {moved_m} m, not about 3"
    );
    let removed: Vec<&Value> = changes
        .iter()
        .filter(|c| c["status"] == "removed")
        .collect();
    assert_eq!(removed.len(), 1, "one buoy removed: {changes:#?}");
    // Which buoys they are, by the prior each visit was laid on: the moved one is line 0's
    // middle buoy in both visits, the removed one the first visit's last buoy of line 1, which
    // the second visit misses against the prior.
    let found = |report: &Value, line: u64, index: u64| {
        report["buoys"]["prior"]
            .as_array()
            .expect("prior buoys")
            .iter()
            .find(|f| f["line"] == line && f["index"] == index)
            .map(|f| f["found"].clone())
            .expect("a prior buoy")
    };
    assert_eq!(found(&second, 0, 1), moved[0]["buoy"], "{changes:#?}");
    assert_eq!(
        found(&first, 0, 1),
        moved[0]["previous_buoy"],
        "{changes:#?}"
    );
    assert_eq!(
        found(&first, 1, 2),
        removed[0]["previous_buoy"],
        "{changes:#?}"
    );
    assert!(found(&second, 1, 2).is_null(), "{:#}", second["buoys"]);
    assert_eq!(
        (
            second["buoys"]["found"].as_u64(),
            second["buoys"]["missing"].as_u64()
        ),
        (Some(5), Some(1))
    );
    // The list has both visits, newest first.
    let gw = GatewayPorts::new(&data.0, "shore-visits");
    let _gateway = gw.start(&["--no-neptus"]);
    let listed = wait_for(Duration::from_secs(30), || {
        let r = gw.send("GET", "/api/inspection-reports", "");
        (r.status == 200).then(|| r.json())
    })
    .expect("the kept visits");
    let ids: Vec<&Value> = listed
        .as_array()
        .expect("list")
        .iter()
        .map(|r| &r["id"])
        .collect();
    assert_eq!(ids, [&json!("visit-2"), &json!("visit-1")]);
    assert_eq!(listed[0]["buoys_moved"], 1);
    assert_eq!(listed[0]["buoys_removed"], 1);
}

#[test]
fn an_aborted_vehicles_lines_go_to_the_others_once_the_operator_confirms() {
    let _station = one_station();
    let (_data, gw, _gateway) = station("fleet-inspection-abort");
    let created = gw.send("POST", "/api/fleet-inspections", &request("farm-b"));
    assert_eq!(created.status, 201, "{}", created.body);
    command(&gw, "farm-b", "start");

    // Abort sim-2 once it has begun its lines.
    let on_lines = wait_for(RUN_LIMIT, || {
        let v = gw.vehicle("sim-2")?;
        (v["mission"]["current"]["type"] == "line").then_some(v)
    });
    assert!(
        on_lines.is_some(),
        "sim-2 never reached its lines: {:#}",
        run_of(&gw, "farm-b")
    );
    let abort = gw.send(
        "POST",
        "/api/vehicles/sim-2/commands",
        &json!({"command": "abort"}).to_string(),
    );
    assert_eq!(abort.status, 200, "{}", abort.body);

    // The run gives sim-2 up and proposes its lines to the others; nothing moves until confirmed.
    let proposed = wait_for(Duration::from_secs(120), || {
        let run = run_of(&gw, "farm-b");
        run["reallocation"].is_object().then_some(run)
    })
    .unwrap_or_else(|| panic!("no re-allocation proposed: {:#}", run_of(&gw, "farm-b")));
    let sim2 = proposed["vehicles"]
        .as_array()
        .expect("vehicles")
        .iter()
        .find(|v| v["vehicle_id"] == "sim-2")
        .expect("sim-2 in the run")
        .clone();
    assert!(sim2["lost"].is_string(), "{sim2:#}");
    let moved: Vec<u64> = proposed["reallocation"]["lines"]
        .as_array()
        .expect("lines")
        .iter()
        .map(|l| l.as_u64().expect("line"))
        .collect();
    assert!(!moved.is_empty(), "{proposed:#}");
    for share in proposed["reallocation"]["shares"]
        .as_array()
        .expect("shares")
    {
        assert_ne!(share["vehicle_id"], "sim-2", "{proposed:#}");
    }
    command(&gw, "farm-b", "reallocate");

    let run = wait_state(&gw, "farm-b", "completed", RUN_LIMIT);
    eprintln!("notes: {:#}", run["notes"]);
    let by = flown_by(&run);
    for line in 0..8u64 {
        let sides = by
            .get(&line)
            .unwrap_or_else(|| panic!("line {line} never flown: {run:#}"));
        for (k, who) in sides.iter().enumerate() {
            assert!(!who.is_empty(), "line {line} side {k} not flown: {run:#}");
        }
    }
    for line in &moved {
        let sides = &by[line];
        assert!(
            sides.iter().all(|who| who.iter().any(|w| w != "sim-2")),
            "moved line {line} flown by another: {sides:?}"
        );
    }
}
