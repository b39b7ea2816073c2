//! The run's decisions, step by step, with the vehicles' answers made up.

use super::*;
use crate::farm::VehicleShare;
use protocol::FarmPrior;

fn plan() -> InspectionPlan {
    InspectionPlan {
        farm: FarmPrior {
            center_lat: 58.25,
            center_lon: 11.45,
            heading_deg: 0.0,
            lines: 4,
            line_length_m: 100.0,
            spacing_m: 10.0,
            buoys_per_line: 2,
            rope_depth_m: 2.0,
        },
        depth_m: 1.5,
        speed_mps: 1.0,
        standoff_m: 3.0,
        lines: None,
        transit_depth_m: None,
    }
}

fn share(id: &str, lines: &[usize], hold_s: f64) -> VehicleShare {
    VehicleShare {
        vehicle_id: id.into(),
        lines: lines.to_vec(),
        hold_s,
        first_line_s: 0.0,
        finish_s: 1000.0,
        energy_wh: 10.0,
        windows: Vec::new(),
    }
}

/// A run of two vehicles: `a` lines 0-1, `b` lines 2-3 held back `hold_b_s`.
fn run(hold_b_s: f64) -> FleetRun {
    let allocation = Allocation {
        shares: vec![share("a", &[0, 1], 0.0), share("b", &[2, 3], hold_b_s)],
        idle: vec!["c".into()],
        makespan_s: 1000.0,
    };
    FleetRun::new("farm", &plan(), &allocation, &[])
}

/// The vehicles as they last spoke: clock, and the mission status each runs.
#[derive(Default)]
struct Sea {
    seen: BTreeMap<String, Observation>,
    /// Vehicle seconds per stamp second (1 when `None`).
    clock_rate: Option<f64>,
}

impl Sea {
    fn say(&mut self, id: &str, clock: f64, mission: Option<MissionStatus>) {
        self.seen.insert(
            id.into(),
            Observation {
                online: true,
                time_unix_s: Some(clock),
                clock_rate: self.clock_rate.unwrap_or(1.0),
                battery_fraction: Some(0.9),
                mission,
            },
        );
    }

    fn step(&self, run: &mut FleetRun, now: f64) -> Vec<Action> {
        run.step(|id| self.seen.get(id).cloned(), now)
    }
}

fn status(
    run: &FleetRun,
    id: &str,
    clock: f64,
    state: MissionState,
    at: Option<(usize, Side)>,
) -> MissionStatus {
    let v = run
        .vehicles
        .iter()
        .find(|v| v.vehicle_id == id)
        .expect("vehicle");
    let a = v.active().or(v.assignments.last()).expect("assignment");
    MissionStatus {
        vehicle_id: id.into(),
        time_unix_s: clock,
        plan_id: Some(a.plan_id.clone()),
        revision: 1,
        hash: Some(a.hash.clone()),
        state,
        progress: 0.5,
        current: at.map(|(line, side)| PlanPoint::Line {
            line,
            side,
            along_m: 10.0,
        }),
        paused_at: None,
    }
}

/// Start the run and answer every upload and start with yes, at vehicle clock `clock`.
fn started(run: &mut FleetRun, sea: &mut Sea, clock: f64) {
    run.start().expect("start");
    sea.say("a", clock, None);
    sea.say("b", clock, None);
    for action in sea.step(run, 0.0) {
        run.sent(&action, Ok(()), Some(clock));
    }
    for action in sea.step(run, 0.0) {
        run.sent(&action, Ok(()), Some(clock));
    }
}

#[test]
fn a_started_run_sends_each_share_and_starts_a_held_vehicle_only_after_its_hold() {
    let mut run = run(100.0);
    let mut sea = Sea::default();
    assert!(
        sea.step(&mut run, 0.0).is_empty(),
        "nothing is sent before the start"
    );
    run.start().expect("start");
    sea.say("a", 1000.0, None);
    sea.say("b", 1000.0, None);
    let uploads = sea.step(&mut run, 0.0);
    let plans: Vec<(String, Option<Vec<usize>>)> = uploads
        .iter()
        .map(|a| match a {
            Action::Upload { vehicle_id, plan } => match &plan.body {
                PlanBody::Inspection(i) => (vehicle_id.clone(), i.lines.clone()),
                PlanBody::Waypoints(_) => panic!("an inspection plan"),
            },
            Action::Command { .. } => panic!("uploads first: {uploads:?}"),
        })
        .collect();
    assert_eq!(
        plans,
        vec![
            ("a".into(), Some(vec![0, 1])),
            ("b".into(), Some(vec![2, 3]))
        ]
    );
    // While the uploads are out, nothing more is sent.
    assert!(sea.step(&mut run, 0.0).is_empty());
    for action in &uploads {
        run.sent(action, Ok(()), Some(1000.0));
    }
    let starts = sea.step(&mut run, 0.0);
    assert_eq!(
        starts,
        vec![Action::Command {
            vehicle_id: "a".into(),
            command: CommandKind::Start
        }]
    );
    sea.say("b", 1099.0, None);
    assert!(sea.step(&mut run, 0.0).is_empty(), "b is held 100 s");
    sea.say("b", 1100.0, None);
    assert_eq!(
        sea.step(&mut run, 0.0),
        vec![Action::Command {
            vehicle_id: "b".into(),
            command: CommandKind::Start
        }]
    );
    assert!(run.start().is_err(), "a run starts once");
}

#[test]
fn a_hold_is_vehicle_time_whatever_the_rate_of_its_stamps() {
    // A simulated vehicle 40 times faster than its wall-clock stamps: 100 s held in 2.5 s.
    let mut run = run(100.0);
    let mut sea = Sea {
        clock_rate: Some(40.0),
        ..Sea::default()
    };
    run.start().expect("start");
    sea.say("a", 1000.0, None);
    sea.say("b", 1000.0, None);
    for action in sea.step(&mut run, 0.0) {
        run.sent(&action, Ok(()), Some(1000.0));
    }
    sea.say("b", 1002.0, None);
    assert_eq!(
        sea.step(&mut run, 0.0).len(),
        1,
        "a starts; b is held 80 of its 100 s"
    );
    sea.say("b", 1002.5, None);
    assert_eq!(
        sea.step(&mut run, 0.0),
        vec![Action::Command {
            vehicle_id: "b".into(),
            command: CommandKind::Start
        }]
    );
}

#[test]
fn each_line_side_left_is_flown_and_the_run_completes_when_every_vehicle_has() {
    let mut run = run(0.0);
    let mut sea = Sea::default();
    started(&mut run, &mut sea, 1000.0);
    let flying = |run: &FleetRun| {
        run.vehicles
            .iter()
            .all(|v| v.assignments[0].stage == Stage::Flying)
    };
    assert!(flying(&run), "{run:#?}");
    let s = status(
        &run,
        "a",
        1010.0,
        MissionState::Running,
        Some((0, Side::Port)),
    );
    sea.say("a", 1010.0, Some(s));
    sea.step(&mut run, 0.0);
    let s = status(
        &run,
        "a",
        1020.0,
        MissionState::Running,
        Some((0, Side::Starboard)),
    );
    sea.say("a", 1020.0, Some(s));
    sea.step(&mut run, 0.0);
    assert_eq!(run.vehicles[0].done.get(&0), Some(&[true, false]));
    let s = status(&run, "a", 1030.0, MissionState::Completed, None);
    sea.say("a", 1030.0, Some(s));
    sea.step(&mut run, 0.0);
    assert_eq!(run.vehicles[0].assignments[0].stage, Stage::Completed);
    assert_eq!(run.vehicles[0].done.get(&1), Some(&[true, true]));
    assert_eq!(run.state, RunState::Running, "b still flies");
    let s = status(&run, "b", 1040.0, MissionState::Completed, None);
    sea.say("b", 1040.0, Some(s));
    sea.step(&mut run, 0.0);
    assert_eq!(run.state, RunState::Completed);
    let by = run.flown_by();
    assert!(
        (0..4).all(|l| by[&l][0].len() == 1 && by[&l][1].len() == 1),
        "{by:?}"
    );
}

#[test]
fn an_aborted_vehicles_unflown_lines_go_to_another_only_when_the_operator_confirms() {
    let mut run = run(0.0);
    let mut sea = Sea::default();
    started(&mut run, &mut sea, 1000.0);
    // b flies line 2 to its end on both sides, then aborts on line 3.
    for (clock, side) in [(1010.0, Side::Port), (1020.0, Side::Starboard)] {
        let s = status(&run, "b", clock, MissionState::Running, Some((2, side)));
        sea.say("b", clock, Some(s));
        sea.step(&mut run, 0.0);
    }
    let s = status(
        &run,
        "b",
        1030.0,
        MissionState::Running,
        Some((3, Side::Port)),
    );
    sea.say("b", 1030.0, Some(s));
    sea.step(&mut run, 0.0);
    let s = status(
        &run,
        "b",
        1040.0,
        MissionState::Aborted,
        Some((3, Side::Port)),
    );
    sea.say("b", 1040.0, Some(s));
    assert!(sea.step(&mut run, 0.0).is_empty());
    assert_eq!(run.vehicles[1].lost.as_deref(), Some("it aborted its plan"));
    assert_eq!(run.unowned_lines(), vec![3], "line 2 was flown");
    assert!(run.wants_reallocation());
    assert_eq!(run.confirm_reallocation(), Err(RunError::NothingToConfirm));

    let allocation = Allocation {
        shares: vec![share("a", &[3], 0.0)],
        idle: Vec::new(),
        makespan_s: 300.0,
    };
    run.propose(&allocation);
    assert!(!run.wants_reallocation());
    // a completes its own lines; nothing more is sent until the operator says yes.
    let s = status(&run, "a", 1050.0, MissionState::Completed, None);
    sea.say("a", 1050.0, Some(s));
    assert!(sea.step(&mut run, 0.0).is_empty());
    assert_eq!(run.state, RunState::Running, "line 3 is not flown");
    run.confirm_reallocation().expect("confirm");
    let next = sea.step(&mut run, 0.0);
    let [Action::Upload { vehicle_id, plan }] = &next[..] else {
        panic!("one upload: {next:?}");
    };
    assert_eq!(
        (vehicle_id.as_str(), plan.plan_id.as_str()),
        ("a", "farm/2")
    );
    run.sent(&next[0], Ok(()), Some(1060.0));
    sea.say("a", 1061.0, None);
    for action in sea.step(&mut run, 0.0) {
        run.sent(&action, Ok(()), Some(1060.0));
    }
    let s = status(&run, "a", 1070.0, MissionState::Completed, None);
    sea.say("a", 1070.0, Some(s));
    sea.step(&mut run, 0.0);
    assert_eq!(run.state, RunState::Completed, "{run:#?}");
    assert_eq!(
        run.flown_by()[&3],
        [vec!["a".to_string()], vec!["a".to_string()]]
    );
}

#[test]
fn a_status_from_before_the_plan_was_loaded_does_not_give_a_vehicle_up() {
    let mut run = run(0.0);
    let mut sea = Sea::default();
    started(&mut run, &mut sea, 1000.0);
    // The registry still holds the status of the vehicle's previous plan, stamped before.
    let mut old = status(&run, "a", 999.0, MissionState::Completed, None);
    old.hash = Some("an earlier plan".into());
    sea.say("a", 1000.5, Some(old.clone()));
    sea.step(&mut run, 0.0);
    assert!(run.vehicles[0].lost.is_none(), "{:?}", run.vehicles[0].lost);
    // The same, stamped well after the plan was loaded: someone replaced the plan.
    old.time_unix_s = 1010.0;
    sea.say("a", 1010.0, Some(old));
    sea.step(&mut run, 0.0);
    assert!(
        run.vehicles[0]
            .lost
            .as_deref()
            .is_some_and(|why| why.starts_with("its plan was replaced")),
        "{:?}",
        run.vehicles[0].lost
    );
}

#[test]
fn a_vehicle_silent_for_a_minute_is_given_up_and_a_failed_upload_at_once() {
    let mut run = run(0.0);
    let mut sea = Sea::default();
    run.start().expect("start");
    sea.say("a", 1000.0, None);
    let uploads = sea.step(&mut run, 100.0);
    assert_eq!(uploads.len(), 1, "b has not spoken: {uploads:?}");
    run.sent(&uploads[0], Err("vehicle \"a\" is offline".into()), None);
    assert_eq!(
        run.vehicles[0].lost.as_deref(),
        Some("vehicle \"a\" is offline")
    );
    // b never speaks: given up once it has been silent for OFFLINE_GIVE_UP_S.
    sea.step(&mut run, 100.0);
    assert!(run.vehicles[1].lost.is_none());
    sea.step(&mut run, 100.0 + OFFLINE_GIVE_UP_S);
    assert!(run.vehicles[1].lost.is_some());
    assert_eq!(run.unowned_lines(), vec![0, 1, 2, 3]);
}

#[test]
fn a_stop_stops_every_vehicle_holding_its_plan_and_nothing_more_is_sent() {
    let mut run = run(500.0);
    let mut sea = Sea::default();
    started(&mut run, &mut sea, 1000.0);
    assert!(run.resume().is_err(), "a running run does not resume");
    let paused = run.pause().expect("pause");
    assert_eq!(paused.len(), 1, "only a flies (b is held): {paused:?}");
    let stops = run.resume().and_then(|_| run.stop()).expect("stop");
    let mut stopped: Vec<&str> = stops.iter().map(Action::vehicle_id).collect();
    stopped.sort_unstable();
    assert_eq!(stopped, vec!["a", "b"], "b holds its plan: {stops:?}");
    sea.say("b", 2000.0, None);
    assert!(sea.step(&mut run, 0.0).is_empty());
    assert_eq!(run.state, RunState::Stopped);
    assert!(run.start().is_err() && run.pause().is_err());
}

/// Two vehicles offered from two sides of the farm (their ways in cross on the way to the fix
/// by the farm) and one whose share is alone: the plans sent carry the depths the separation
/// gave, and the run's vehicles show them.
#[test]
fn the_plans_of_vehicles_whose_ways_cross_carry_their_separated_transit_depths() {
    use crate::farm::{allocate, FleetVehicle, LineModel};
    use crate::fleet_inspection::depth_separation::separate;
    use crate::fleet_inspection::farm_lines;

    let plan = plan();
    let lines = farm_lines(&plan);
    let vehicle = |id: &str, north_m: f64, east_m: f64| FleetVehicle {
        vehicle_id: id.into(),
        north_m,
        east_m,
        speed_mps: 1.0,
        usable_energy_wh: 0.0,
        power_w: 0.0,
        ready_s: 0.0,
        inspection: protocol::InspectionGeometry::SAM,
    };
    // South-west and south-east of the farm: their straight ways in to the fix south of the
    // farm's first corner meet there.
    let offers = [vehicle("a", -200.0, -100.0), vehicle("b", -200.0, 100.0)];
    let allocation =
        allocate(&lines, &offers, &LineModel::sam(plan.standoff_m)).expect("allocation");
    assert_eq!(allocation.shares.len(), 2, "{allocation:?}");
    let depths = separate(&lines, plan.standoff_m, &offers, &allocation).expect("separated");
    let mut run = FleetRun::new("farm", &plan, &allocation, &depths);
    let shown: Vec<Option<f64>> = run.vehicles.iter().map(|v| v.transit_depth_m).collect();
    let (Some(da), Some(db)) = (shown[0], shown[1]) else {
        panic!("both separated: {shown:?}");
    };
    assert!((da - db).abs() >= 1.0, "{shown:?}");
    let json = serde_json::to_value(&run).expect("json");
    assert_eq!(
        json["vehicles"][0]["transit_depth_m"],
        serde_json::json!(da)
    );

    run.start().expect("start");
    let mut sea = Sea::default();
    sea.say("a", 10.0, None);
    sea.say("b", 10.0, None);
    let actions = sea.step(&mut run, 0.0);
    let mut sent = Vec::new();
    for action in &actions {
        if let Action::Upload { vehicle_id, plan } = action {
            let PlanBody::Inspection(i) = &plan.body else {
                panic!("an inspection");
            };
            let v = run
                .vehicles
                .iter()
                .find(|v| v.vehicle_id == *vehicle_id)
                .expect("vehicle");
            assert_eq!(i.transit_depth_m, v.transit_depth_m, "{vehicle_id}");
            // The hash the run follows is the plan's, depth included.
            assert_eq!(v.assignments[0].hash, plan.content_hash());
            sent.push(vehicle_id.clone());
        }
    }
    assert_eq!(sent.len(), 2, "{actions:?}");

    // A vehicle alone crosses nothing and is given no depth.
    let alone = allocate(&lines, &offers[..1], &LineModel::sam(plan.standoff_m)).expect("one");
    let depths = separate(&lines, plan.standoff_m, &offers[..1], &alone).expect("alone");
    assert_eq!(depths, vec![("a".to_string(), None)]);
    let run = FleetRun::new("farm", &plan, &alone, &depths);
    let json = serde_json::to_value(&run).expect("json");
    assert!(
        json["vehicles"][0].get("transit_depth_m").is_none(),
        "{json}"
    );
}
