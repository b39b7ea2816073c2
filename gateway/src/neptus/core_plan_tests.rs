//! Specification of the bridge with plans as Neptus users make them: payloads in start actions,
//! replies that name their plan, progress on every leg, the audit trail, clearing an emergency
//! and the running plan sent back (PlanControl GET). Driven without sockets, as `core_tests`.

use imc::*;
use protocol::{
    CommandKind, MissionPlan, MissionReply, MissionState, MissionStatus, PlanBody, PlanPoint,
    VehicleMode, Waypoint,
};
use serde_json::Value;

use super::core::*;
use super::core_tests::*;
use super::plan::tests::{goto, lauv_payloads, spec};

fn audits(out: &[Output]) -> Vec<AuditRecord> {
    out.iter()
        .filter_map(|o| match o {
            Output::Audit(a) => Some(a.clone()),
            _ => None,
        })
        .collect()
}

fn plan_of(request: &VehicleRequest) -> &MissionPlan {
    match request {
        VehicleRequest::Plan(p) => p,
        other => panic!("not a plan: {other:?}"),
    }
}

fn waypoints(plan: &MissionPlan) -> &[Waypoint] {
    match &plan.body {
        PlanBody::Waypoints(w) => w,
        PlanBody::Inspection(_) => panic!("not waypoints"),
    }
}

/// A two-Goto plan as Neptus makes it for a LAUV: every maneuver's start actions set every
/// payload; the sidescan runs on the first leg.
fn lauv_plan() -> PlanSpecification {
    let mut s = spec(
        "survey",
        vec![
            ("1", goto(58.2505, 11.45, 2.0)),
            ("2", goto(58.251, 11.451, 2.0)),
        ],
    );
    s.maneuvers[0].start_actions = lauv_payloads(true);
    s.maneuvers[1].start_actions = lauv_payloads(false);
    s
}

fn accepted(plan: &MissionPlan) -> VehicleAnswer {
    VehicleAnswer::Plan(MissionReply {
        vehicle_id: "sim-1".into(),
        request_id: "r".into(),
        plan_id: plan.plan_id.clone(),
        accepted: true,
        revision: 3,
        hash: Some(plan.content_hash()),
        reason: None,
    })
}

fn status_of(plan: &MissionPlan, leg: usize, along_m: f64) -> MissionStatus {
    MissionStatus {
        hash: Some(plan.content_hash()),
        progress: 0.0,
        current: Some(PlanPoint::Waypoint { leg, along_m }),
        ..running(&plan.plan_id, leg)
    }
}

fn plan_state(out: &[Output]) -> Option<PlanControlState> {
    sent(out).into_iter().find_map(|p| match p.message {
        Message::PlanControlState(s) => Some(s),
        _ => None,
    })
}

#[test]
fn a_lauv_plan_with_payloads_is_stored_started_flown_with_the_sidescan_and_stopped_by_name() {
    let mut b = bridge();
    heartbeat(&mut b, T0);
    let spec = lauv_plan();
    let out = b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            1,
            "survey",
            Some(spec.clone().into()),
        )),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    assert_eq!(reply.r#type, RequestType::SUCCESS, "{}", reply.info);
    assert!(reply.info.contains("not applied"), "{}", reply.info);
    let Some(Message::PlanDBInformation(info)) = reply.arg.as_deref() else {
        panic!("no PlanDBInformation")
    };
    assert_eq!(info.md5, plan_md5(&spec).unwrap().to_vec(), "in sync");
    let set = audits(&out);
    assert_eq!(set.len(), 1);
    assert_eq!(
        (set[0].action.as_str(), set[0].outcome.as_str()),
        ("neptus_plan:set", "accepted")
    );
    assert_eq!(set[0].console.who(), "neptus:0x4001@127.0.0.1:6001");

    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 2, "survey")),
        console_addr(),
        T0,
    );
    let (ticket, request) = asks(&out)[0].clone();
    let plan = plan_of(&request).clone();
    let w = waypoints(&plan);
    assert_eq!(
        w[0].sensors,
        vec!["sidescan", "camera"],
        "leg 0 runs the sidescan"
    );
    assert_eq!(w[1].sensors, vec!["camera"]);
    let out = b.handle_answer(ticket, accepted(&plan), T0 + 0.1);
    let put = audits(&out);
    assert_eq!(
        (put[0].action.as_str(), put[0].outcome.as_str()),
        ("mission:put", "accepted")
    );
    assert_eq!(put[0].request["console"]["address"], "127.0.0.1:6001");
    assert_eq!(put[0].request["imc"]["op"], "START");
    assert!(
        put[0].request["imc"]["plan"].is_object(),
        "the plan sent is recorded"
    );
    assert!(
        out.iter()
            .any(|o| matches!(o, Output::RecordMission { reply, .. } if reply.revision == 3)),
        "the accepted revision is recorded as the HTTP API records its own"
    );
    let (ticket, _) = asks(&out)[0].clone();
    let out = b.handle_answer(ticket, ack(CommandKind::Start, true, "started"), T0 + 0.2);
    let reply = only_reply(&out, pc_reply);
    assert_eq!(
        (reply.r#type, reply.plan_id.as_str()),
        (RequestType::SUCCESS, "survey")
    );
    assert_eq!(audits(&out)[0].action, "command:start");

    // Flying leg 0: the sidescan entity reports itself active.
    b.update_vehicle(
        Some(view(VehicleMode::Executing, Some(status_of(&plan, 0, 0.0)))),
        None,
    );
    heartbeat(&mut b, T0 + 1.0);
    let packets = sent(&b.tick(T0 + 1.0));
    let sidescan = packets.iter().find_map(|p| match &p.message {
        Message::EntityActivationState(s) if p.header.src_ent == ENTITY_SIDESCAN => Some(s.state),
        _ => None,
    });
    assert_eq!(sidescan, Some(ActivationState::ACTIVE));

    // Neptus's Stop Plan names no plan; the reply names the one stopped.
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::STOP, 3, "")),
        console_addr(),
        T0 + 2.0,
    );
    let (ticket, request) = asks(&out)[0].clone();
    assert_eq!(request, VehicleRequest::Command(CommandKind::Stop));
    let out = b.handle_answer(ticket, ack(CommandKind::Stop, true, "stopped"), T0 + 2.1);
    let reply = only_reply(&out, pc_reply);
    assert_eq!(
        (reply.r#type, reply.op, reply.plan_id.as_str()),
        (RequestType::SUCCESS, PlanControlOp::STOP, "survey")
    );
    let stop = audits(&out);
    assert_eq!(stop[0].action, "command:stop");
    assert_eq!(
        stop[0].answer.as_ref().map(|a| a["accepted"].clone()),
        Some(Value::Bool(true))
    );
}

#[test]
fn a_single_goto_reports_progress_above_zero_growing_and_its_eta_shrinking() {
    let mut b = bridge();
    heartbeat(&mut b, T0);
    // 100 m north of the vehicle (at 58.25 N 11.45 E in `view`).
    let target = protocol::geo::LocalFrame::new(58.25, 11.45).to_geo(100.0, 0.0);
    let single = spec("one", vec![("go", goto(target.0, target.1, 2.0))]);
    let pc = PlanControl {
        arg: Some(Box::new(single.into())),
        ..plan_control(PlanControlOp::START, 9, "one")
    };
    let out = b.handle_datagram(&from_console(pc), console_addr(), T0);
    let (t1, request) = asks(&out)[0].clone();
    let plan = plan_of(&request).clone();
    let out = b.handle_answer(t1, accepted(&plan), T0);
    let (t2, _) = asks(&out)[0].clone();
    b.handle_answer(t2, ack(CommandKind::Start, true, "go"), T0);
    let mut last = (-1.0f32, i32::MAX);
    for (i, north_m) in [0.0, 20.0, 45.0, 70.0].into_iter().enumerate() {
        let (lat, lon) = protocol::geo::LocalFrame::new(58.25, 11.45).to_geo(north_m, 0.0);
        let mut v = view(VehicleMode::Executing, Some(status_of(&plan, 0, 0.0)));
        v.lat = Some(lat);
        v.lon = Some(lon);
        b.update_vehicle(Some(v), None);
        let t = T0 + 2.0 * (i as f64 + 1.0);
        heartbeat(&mut b, t);
        let state = plan_state(&b.tick(t)).expect("a PlanControlState each second");
        assert_eq!(state.state, PlanState::EXECUTING);
        assert_eq!(state.man_id, "go");
        if i > 0 {
            assert!(
                state.plan_progress > last.0 && state.plan_progress > 0.0,
                "progress grows on leg 0: {} after {}",
                state.plan_progress,
                last.0
            );
            assert!(state.man_eta < last.1, "maneuver ETA shrinks");
        }
        last = (state.plan_progress, state.man_eta);
    }
    assert!((last.0 - 70.0).abs() < 1.0, "70 m of 100: {}", last.0);
}

#[test]
fn after_an_abort_start_is_refused_naming_stop_plan_which_clears_the_emergency() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    let mut aborted = running("two-gotos", 0);
    aborted.state = MissionState::Aborted;
    b.update_vehicle(Some(view(VehicleMode::Emergency, Some(aborted))), None);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 4, "two-gotos")),
        console_addr(),
        T0,
    );
    assert!(asks(&out).is_empty(), "nothing reaches the vehicle");
    let reply = only_reply(&out, pc_reply);
    assert_eq!(
        (reply.r#type, reply.plan_id.as_str()),
        (RequestType::FAILURE, "two-gotos")
    );
    assert!(
        reply.info.contains("Stop Plan (PlanControl STOP)"),
        "{}",
        reply.info
    );
    assert_eq!(audits(&out)[0].outcome, "rejected");
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::STOP, 5, "")),
        console_addr(),
        T0,
    );
    let (ticket, request) = asks(&out)[0].clone();
    assert_eq!(
        request,
        VehicleRequest::Command(CommandKind::ClearEmergency)
    );
    let out = b.handle_answer(
        ticket,
        ack(
            CommandKind::ClearEmergency,
            true,
            "emergency (operator abort) cleared",
        ),
        T0,
    );
    let reply = only_reply(&out, pc_reply);
    assert_eq!(
        (reply.r#type, reply.plan_id.as_str()),
        (RequestType::SUCCESS, "two-gotos")
    );
    assert!(reply.info.contains("cleared"), "{}", reply.info);
    assert_eq!(audits(&out)[0].action, "command:clear_emergency");
    // Cleared: the aborted plan shows as READY with its FAILURE, no longer BLOCKED.
    let mut aborted = running("two-gotos", 0);
    aborted.state = MissionState::Aborted;
    b.update_vehicle(Some(view(VehicleMode::Idle, Some(aborted))), None);
    heartbeat(&mut b, T0 + 1.0);
    let state = plan_state(&b.tick(T0 + 1.0)).unwrap();
    assert_eq!(
        (state.state, state.last_outcome),
        (PlanState::READY, PlanOutcome::FAILURE)
    );
}

#[test]
fn the_running_plan_is_sent_back_with_its_payloads_whether_from_neptus_or_the_http_api() {
    let mut b = bridge();
    let spec = lauv_plan();
    b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            1,
            "survey",
            Some(spec.clone().into()),
        )),
        console_addr(),
        T0,
    );
    let stored = b.plans().get("survey").unwrap().converted.plan.clone();
    b.update_vehicle(
        Some(view(
            VehicleMode::Executing,
            Some(status_of(&stored, 1, 3.0)),
        )),
        None,
    );
    let get = |b: &mut VehicleBridge, id| {
        only_reply(
            &b.handle_datagram(
                &from_console(plan_control(PlanControlOp::GET, id, "")),
                console_addr(),
                T0,
            ),
            pc_reply,
        )
    };
    let reply = get(&mut b, 6);
    assert_eq!(
        (reply.r#type, reply.plan_id.as_str()),
        (RequestType::SUCCESS, "survey")
    );
    assert_eq!(
        reply.arg.as_deref(),
        Some(&Message::PlanSpecification(spec))
    );

    // A plan given through the HTTP API: the shell looks it up by hash when asked.
    let http = MissionPlan {
        plan_id: "from-http".into(),
        body: PlanBody::Waypoints(vec![Waypoint {
            lat: 58.2502,
            lon: 11.4502,
            depth_m: 1.0,
            speed_mps: 1.0,
            sensors: vec!["sidescan".into()],
            hold: None,
        }]),
    };
    b.update_vehicle(
        Some(view(VehicleMode::Executing, Some(status_of(&http, 0, 0.0)))),
        None,
    );
    assert_eq!(get(&mut b, 7).r#type, RequestType::FAILURE, "not known yet");
    let hash = b.plan_wanted().expect("the bridge asks for it");
    assert_eq!(hash, http.content_hash());
    b.learn_plan(&hash, Some(http.clone()));
    assert_eq!(b.plan_wanted(), None);
    let reply = get(&mut b, 8);
    let Some(Message::PlanSpecification(exported)) = reply.arg.as_deref() else {
        panic!("{reply:?}")
    };
    assert_eq!(exported.maneuvers[0].maneuver_id, "wp-0");
    assert!(
        exported.maneuvers[0]
            .start_actions
            .iter()
            .any(|a| matches!(a,
            Message::SetEntityParameters(s) if s.name == "Sidescan"
                && s.params.iter().any(|p| p.name == "Active" && p.value == "true"))),
        "the sidescan's activation is in the start actions"
    );
    // Looked up once, found or not.
    let other = MissionPlan {
        plan_id: "elsewhere".into(),
        ..http
    };
    b.update_vehicle(
        Some(view(
            VehicleMode::Executing,
            Some(status_of(&other, 0, 0.0)),
        )),
        None,
    );
    let hash = b.plan_wanted().unwrap();
    b.learn_plan(&hash, None);
    assert_eq!(b.plan_wanted(), None);
}

#[test]
fn a_plan_is_named_from_the_hash_the_vehicle_gave_it_even_a_last_digit_apart() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 40, "two-gotos")),
        console_addr(),
        T0,
    );
    let (ticket, request) = asks(&out)[0].clone();
    let plan = plan_of(&request).clone();
    // The vehicle's JSON copy of the plan hashes differently from the bridge's.
    let reply = MissionReply {
        vehicle_id: "sim-1".into(),
        request_id: "r".into(),
        plan_id: plan.plan_id.clone(),
        accepted: true,
        revision: 1,
        hash: Some("the-vehicle-s-own-hash".into()),
        reason: None,
    };
    b.handle_answer(ticket, VehicleAnswer::Plan(reply), T0);
    // Running before the start's acknowledgement arrives.
    let mut status = status_of(&plan, 1, 2.0);
    status.hash = Some("the-vehicle-s-own-hash".into());
    b.update_vehicle(Some(view(VehicleMode::Executing, Some(status))), None);
    assert_eq!(b.plan_wanted(), None, "known: nothing to look up");
    heartbeat(&mut b, T0 + 1.0);
    let state = plan_state(&b.tick(T0 + 1.0)).unwrap();
    assert_eq!(state.man_id, "2", "Neptus's maneuver id");
}
