//! Specification of one vehicle's bridge, driven without sockets: a console emulated with the
//! `imc` codec, the vehicle's answers given by hand, time as a number.

use std::net::SocketAddr;

use imc::*;
use protocol::{
    CommandAck, CommandKind, MissionReply, MissionState, MissionStatus, PlanPoint, VehicleMode,
};

use super::allow::AllowList;
use super::core::*;
use super::features::tests::farm;
use super::plan::tests::{goto, spec};
use crate::fleet::VehicleView;

pub(super) const VEHICLE: u16 = 0x2345;
pub(super) const CONSOLE: u16 = 0x4001;
pub(super) const T0: f64 = 1.8e9;

pub(super) fn console_addr() -> SocketAddr {
    "127.0.0.1:6001".parse().unwrap()
}

pub(super) fn bridge() -> VehicleBridge {
    let mut b = VehicleBridge::new(BridgeConfig {
        vehicle_id: "sim-1".into(),
        address: VEHICLE,
        service: "127.0.0.1:6002".parse().unwrap(),
        announce_to: (30100..=30104)
            .map(|p| SocketAddr::from(([127, 0, 0, 1], p)))
            .collect(),
        allow: AllowList::loopback(),
    });
    b.update_vehicle(Some(view(VehicleMode::Idle, None)), None);
    b
}

pub(super) fn view(mode: VehicleMode, mission: Option<MissionStatus>) -> VehicleView {
    VehicleView {
        id: "sim-1".into(),
        online: true,
        last_seen_unix_s: Some(T0),
        fix_time_unix_s: Some(T0),
        lat: Some(58.25),
        lon: Some(11.45),
        depth_m: Some(2.0),
        altitude_m: Some(10.0),
        heading_deg: Some(90.0),
        speed_mps: Some(1.0),
        position_std_m: Some(0.5),
        battery_fraction: Some(0.9),
        mode,
        bt_tip: None,
        depth_setpoint_m: None,
        heading_setpoint_deg: None,
        origin: None,
        mission,
    }
}

pub(super) fn running(plan_id: &str, leg: usize) -> MissionStatus {
    MissionStatus {
        vehicle_id: "sim-1".into(),
        time_unix_s: T0,
        plan_id: Some(plan_id.into()),
        revision: 1,
        hash: None,
        state: MissionState::Running,
        progress: 0.25,
        current: Some(PlanPoint::Waypoint { leg, along_m: 1.0 }),
        paused_at: None,
    }
}

pub(super) fn from_console(message: impl Into<Message>) -> Vec<u8> {
    let header = Header {
        timestamp: T0,
        src: CONSOLE,
        src_ent: 0xFF,
        dst: VEHICLE,
        dst_ent: 0xFF,
    };
    encode(&Packet::new(header, message)).unwrap()
}

/// Decoded datagrams sent to the console.
pub(super) fn sent(out: &[Output]) -> Vec<Packet> {
    out.iter()
        .filter_map(|o| match o {
            Output::Send { to, bytes } if *to == console_addr() => Some(decode(bytes).unwrap()),
            _ => None,
        })
        .collect()
}

pub(super) fn asks(out: &[Output]) -> Vec<(u64, VehicleRequest)> {
    out.iter()
        .filter_map(|o| match o {
            Output::Ask {
                ticket, request, ..
            } => Some((*ticket, request.clone())),
            _ => None,
        })
        .collect()
}

pub(super) fn ack(command: CommandKind, accepted: bool, reason: &str) -> VehicleAnswer {
    VehicleAnswer::Command(CommandAck {
        vehicle_id: "sim-1".into(),
        request_id: "r".into(),
        command,
        accepted,
        reason: Some(reason.into()),
        mode: VehicleMode::Idle,
    })
}

pub(super) fn plan_accepted(plan_id: &str) -> VehicleAnswer {
    VehicleAnswer::Plan(MissionReply {
        vehicle_id: "sim-1".into(),
        request_id: "r".into(),
        plan_id: plan_id.into(),
        accepted: true,
        revision: 1,
        hash: None,
        reason: None,
    })
}

pub(super) fn heartbeat(b: &mut VehicleBridge, t: f64) -> Vec<Output> {
    b.handle_datagram(&from_console(Heartbeat {}), console_addr(), t)
}

pub(super) fn two_gotos() -> PlanSpecification {
    spec(
        "two-gotos",
        vec![
            ("1", goto(58.2505, 11.45, 2.0)),
            ("2", goto(58.251, 11.451, 2.0)),
        ],
    )
}

pub(super) fn plan_db(
    op: PlanDbOp,
    request_id: u16,
    plan_id: &str,
    arg: Option<Message>,
) -> PlanDB {
    PlanDB {
        r#type: RequestType::REQUEST,
        op,
        request_id,
        plan_id: plan_id.into(),
        arg: arg.map(Box::new),
        info: String::new(),
    }
}

pub(super) fn plan_control(op: PlanControlOp, request_id: u16, plan_id: &str) -> PlanControl {
    PlanControl {
        r#type: RequestType::REQUEST,
        op,
        request_id,
        plan_id: plan_id.into(),
        flags: 0,
        arg: None,
        info: String::new(),
    }
}

pub(super) fn only_reply<T>(out: &[Output], pick: impl Fn(Message) -> Option<T>) -> T {
    let mut replies: Vec<T> = sent(out)
        .into_iter()
        .filter_map(|p| pick(p.message))
        .collect();
    assert_eq!(replies.len(), 1, "exactly one reply");
    replies.remove(0)
}

pub(super) fn db_reply(m: Message) -> Option<PlanDB> {
    match m {
        Message::PlanDB(d) => Some(d),
        _ => None,
    }
}

pub(super) fn pc_reply(m: Message) -> Option<PlanControl> {
    match m {
        Message::PlanControl(p) => Some(p),
        _ => None,
    }
}

#[test]
fn announces_every_10_s_to_the_five_ports_with_its_udp_service() {
    let mut b = bridge();
    let out = b.tick(T0);
    let announces: Vec<(SocketAddr, Packet)> = out
        .iter()
        .filter_map(|o| match o {
            Output::Send { to, bytes } => Some((*to, decode(bytes).unwrap())),
            _ => None,
        })
        .collect();
    assert_eq!(announces.len(), 5);
    for (to, p) in &announces {
        assert!(to.ip().is_loopback() && (30100..=30104).contains(&to.port()));
        assert_eq!((p.header.src, p.header.dst), (VEHICLE, ADDRESS_ANNOUNCE));
        let Message::Announce(a) = &p.message else {
            panic!("not an Announce")
        };
        assert_eq!(a.sys_name, "sim-1");
        assert_eq!(a.sys_type, SystemType::UUV);
        assert!(
            a.services.contains("imc+udp://127.0.0.1:6002/"),
            "{}",
            a.services
        );
        assert!((a.lat - 58.25_f64.to_radians()).abs() < 1e-9);
    }
    assert!(
        b.tick(T0 + 9.9).is_empty(),
        "nothing else before a console appears"
    );
    assert_eq!(b.tick(T0 + 10.0).len(), 5);
}

#[test]
fn a_heartbeating_console_gets_enough_to_count_the_vehicle_connected() {
    let mut b = bridge();
    b.tick(T0);
    let mut packets = Vec::new();
    let mut t = T0;
    while t < T0 + 3.0 {
        if ((t - T0) * 20.0).round() as i64 % 20 == 0 {
            heartbeat(&mut b, t);
        }
        packets.extend(sent(&b.tick(t)));
        t += 0.05;
    }
    let count = |name: &str| packets.iter().filter(|p| p.message.name() == name).count();
    assert!(count("Heartbeat") >= 3, "1 Hz heartbeat");
    let states = count("EstimatedState");
    assert!(
        (10..=15).contains(&states),
        "EstimatedState at 2-5 Hz: {states} in 3 s"
    );
    assert!(count("VehicleState") >= 3 && count("PlanControlState") >= 3);
    let state = packets
        .iter()
        .find_map(|p| match &p.message {
            Message::EstimatedState(s) => Some(s.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!((state.x, state.y, state.z), (0.0, 0.0, 0.0));
    assert!((state.lat - 58.25_f64.to_radians()).abs() < 1e-9);
    assert_eq!(state.depth, 2.0);
    assert!(packets
        .iter()
        .all(|p| p.header.dst == CONSOLE && p.header.src == VEHICLE));
}

#[test]
fn plan_db_set_get_info_state_delete_and_clear_echo_the_request() {
    let mut b = bridge();
    let spec = two_gotos();
    let out = b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            11,
            "two-gotos",
            Some(spec.clone().into()),
        )),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    assert_eq!(
        (
            reply.r#type,
            reply.op,
            reply.request_id,
            reply.plan_id.as_str()
        ),
        (RequestType::SUCCESS, PlanDbOp::SET, 11, "two-gotos")
    );
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::GET_INFO, 12, "two-gotos", None)),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    let Some(Message::PlanDBInformation(info)) = reply.arg.as_deref() else {
        panic!("{reply:?}")
    };
    assert_eq!(
        info.md5,
        plan_md5(&spec).unwrap().to_vec(),
        "the md5 Neptus checks"
    );
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::GET_STATE, 13, "", None)),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    let Some(Message::PlanDBState(state)) = reply.arg.as_deref() else {
        panic!("{reply:?}")
    };
    assert_eq!(state.plan_count, 1);
    assert_eq!(state.md5, plan_db_md5(&state.plans_info).to_vec());
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::GET, 14, "two-gotos", None)),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    assert_eq!(
        reply.arg.as_deref(),
        Some(&Message::PlanSpecification(spec.clone()))
    );
    // A mismatched id is refused with the reason.
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::SET, 15, "other", Some(spec.into()))),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    assert_eq!((reply.r#type, reply.request_id), (RequestType::FAILURE, 15));
    assert!(reply.info.contains("differs"), "{}", reply.info);
    let del = |b: &mut VehicleBridge, id: u16| {
        only_reply(
            &b.handle_datagram(
                &from_console(plan_db(PlanDbOp::DEL, id, "two-gotos", None)),
                console_addr(),
                T0,
            ),
            db_reply,
        )
    };
    assert_eq!(del(&mut b, 16).r#type, RequestType::SUCCESS);
    assert_eq!(del(&mut b, 17).r#type, RequestType::FAILURE, "already gone");
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::CLEAR, 18, "", None)),
        console_addr(),
        T0,
    );
    assert_eq!(only_reply(&out, db_reply).r#type, RequestType::SUCCESS);
    assert!(b.plans().is_empty());
}

pub(super) fn store_two_gotos(b: &mut VehicleBridge) {
    b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            1,
            "two-gotos",
            Some(two_gotos().into()),
        )),
        console_addr(),
        T0,
    );
}

#[test]
fn start_puts_the_plan_then_starts_it_and_answers_with_the_same_request_id() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 77, "two-gotos")),
        console_addr(),
        T0,
    );
    let ask = asks(&out);
    assert!(sent(&out).is_empty(), "no answer before the vehicle's");
    let (ticket, VehicleRequest::Plan(plan)) = &ask[0] else {
        panic!("{ask:?}")
    };
    assert_eq!(plan.plan_id, "two-gotos");
    let out = b.handle_answer(*ticket, plan_accepted("two-gotos"), T0 + 0.1);
    let ask = asks(&out);
    assert_eq!(ask.len(), 1);
    assert_eq!(ask[0].1, VehicleRequest::Command(CommandKind::Start));
    let out = b.handle_answer(ask[0].0, ack(CommandKind::Start, true, "started"), T0 + 0.2);
    let reply = only_reply(&out, pc_reply);
    assert_eq!(
        (
            reply.r#type,
            reply.op,
            reply.request_id,
            reply.plan_id.as_str()
        ),
        (RequestType::SUCCESS, PlanControlOp::START, 77, "two-gotos")
    );
    // While the vehicle runs leg 1, Neptus sees EXECUTING on maneuver "2".
    b.update_vehicle(
        Some(view(VehicleMode::Executing, Some(running("two-gotos", 1)))),
        None,
    );
    heartbeat(&mut b, T0 + 0.3);
    let state = sent(&b.tick(T0 + 0.3))
        .into_iter()
        .find_map(|p| match p.message {
            Message::PlanControlState(s) => Some(s),
            _ => None,
        })
        .unwrap();
    assert_eq!(state.state, PlanState::EXECUTING);
    assert_eq!((state.man_id.as_str(), state.man_type), ("2", 450));
    assert_eq!(state.plan_progress, 25.0);
}

#[test]
fn a_refused_start_is_a_failure_with_the_vehicle_s_reason() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 5, "two-gotos")),
        console_addr(),
        T0,
    );
    let ticket = asks(&out)[0].0;
    let out = b.handle_answer(
        ticket,
        VehicleAnswer::Failed("vehicle did not answer within 3 s".into()),
        T0,
    );
    let reply = only_reply(&out, pc_reply);
    assert_eq!((reply.r#type, reply.request_id), (RequestType::FAILURE, 5));
    assert!(reply.info.contains("did not answer"), "{}", reply.info);
    assert!(
        asks(&out).is_empty(),
        "the start command is not sent after a refused plan"
    );
    // Unknown plans fail at once.
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 6, "nope")),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, pc_reply);
    assert_eq!((reply.r#type, reply.request_id), (RequestType::FAILURE, 6));
}

#[test]
fn start_while_running_replaces_and_stop_stops() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    b.update_vehicle(
        Some(view(VehicleMode::Executing, Some(running("old", 0)))),
        None,
    );
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 8, "two-gotos")),
        console_addr(),
        T0,
    );
    let (t2, r2) = asks(&out)[0].clone();
    assert!(
        matches!(r2, VehicleRequest::Plan(_)),
        "the new plan replaces the running one"
    );
    let (t3, r3) = asks(&b.handle_answer(t2, plan_accepted("two-gotos"), T0))[0].clone();
    assert_eq!(r3, VehicleRequest::Command(CommandKind::Start));
    let reply = only_reply(
        &b.handle_answer(t3, ack(CommandKind::Start, true, "go"), T0),
        pc_reply,
    );
    assert_eq!(reply.r#type, RequestType::SUCCESS);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::STOP, 9, "")),
        console_addr(),
        T0,
    );
    let (t4, r4) = asks(&out)[0].clone();
    assert_eq!(r4, VehicleRequest::Command(CommandKind::Stop));
    let reply = only_reply(
        &b.handle_answer(t4, ack(CommandKind::Stop, true, "stopped"), T0),
        pc_reply,
    );
    assert_eq!(
        (reply.r#type, reply.op, reply.request_id),
        (RequestType::SUCCESS, PlanControlOp::STOP, 9)
    );
}

#[test]
fn requests_wait_their_turn_and_abort_jumps_the_queue() {
    let mut b = bridge();
    store_two_gotos(&mut b);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 1, "two-gotos")),
        console_addr(),
        T0,
    );
    let first = asks(&out)[0].0;
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::STOP, 2, "")),
        console_addr(),
        T0,
    );
    assert!(asks(&out).is_empty(), "the stop waits for the start");
    let out = b.handle_datagram(&from_console(Abort {}), console_addr(), T0);
    let ask = asks(&out);
    assert_eq!(ask.len(), 1);
    assert_eq!(
        ask[0].1,
        VehicleRequest::Command(CommandKind::Abort),
        "abort is sent at once"
    );
    let refused = only_reply(&out, pc_reply);
    assert_eq!(
        (refused.request_id, refused.r#type),
        (2, RequestType::FAILURE)
    );
    // The interrupted start ends at its current step, as a failure.
    let out = b.handle_answer(first, plan_accepted("two-gotos"), T0);
    let reply = only_reply(&out, pc_reply);
    assert_eq!((reply.request_id, reply.r#type), (1, RequestType::FAILURE));
    assert!(asks(&out).is_empty());
    // The vehicle is now in its emergency: BLOCKED, VehicleState ERROR.
    b.update_vehicle(Some(view(VehicleMode::Emergency, None)), None);
    heartbeat(&mut b, T0 + 1.0);
    let packets = sent(&b.tick(T0 + 1.0));
    let blocked = packets.iter().any(
        |p| matches!(&p.message, Message::PlanControlState(s) if s.state == PlanState::BLOCKED),
    );
    let error = packets
        .iter()
        .any(|p| matches!(&p.message, Message::VehicleState(s) if s.op_mode == OpMode::ERROR));
    assert!(blocked && error, "{packets:?}");
}

#[test]
fn pause_and_resume_are_text_commands_answered_in_text() {
    let mut b = bridge();
    let text = |t: &str| TextMessage {
        origin: "ccu".into(),
        text: t.into(),
    };
    let out = b.handle_datagram(&from_console(text("pause")), console_addr(), T0);
    let (ticket, request) = asks(&out)[0].clone();
    assert_eq!(request, VehicleRequest::Command(CommandKind::Pause));
    let out = b.handle_answer(
        ticket,
        ack(CommandKind::Pause, true, "holding position"),
        T0,
    );
    let reply = only_reply(&out, |m| match m {
        Message::TextMessage(t) => Some(t.text),
        _ => None,
    });
    assert!(reply.starts_with("pause: done"), "{reply}");
    let out = b.handle_datagram(
        &from_console(text("resume two-gotos 2")),
        console_addr(),
        T0,
    );
    assert_eq!(
        asks(&out)[0].1,
        VehicleRequest::Command(CommandKind::Resume)
    );
    let out = b.handle_datagram(&from_console(text("dance")), console_addr(), T0);
    assert!(asks(&out).is_empty());
}

#[test]
fn malformed_datagrams_are_counted_and_dropped_and_the_bridge_keeps_serving() {
    let mut b = bridge();
    let good = from_console(Heartbeat {});
    let mut bad_crc = good.clone();
    let last = bad_crc.len() - 1;
    bad_crc[last] ^= 0xFF;
    for junk in [&b"hello neptus"[..], &[], &bad_crc, &good[..10]] {
        assert!(sent(&b.handle_datagram(junk, console_addr(), T0)).is_empty());
    }
    assert_eq!(b.stats().malformed, 4);
    assert_eq!(b.stats().received, 0);
    // A PlanDB SET carrying a maneuver the codec does not know (Loiter, 453) is still refused
    // with its request id, so Neptus does not wait.
    let mut set = from_console(plan_db(
        PlanDbOp::SET,
        42,
        "loiter",
        Some(two_gotos().into()),
    ));
    let goto_id = 450u16.to_le_bytes();
    let at = set
        .windows(2)
        .position(|w| w == goto_id)
        .expect("a Goto inside");
    set[at..at + 2].copy_from_slice(&453u16.to_le_bytes());
    let body_end = set.len() - 2;
    let crc = crc16(&set[..body_end]).to_le_bytes();
    set[body_end..].copy_from_slice(&crc);
    let reply = only_reply(&b.handle_datagram(&set, console_addr(), T0), db_reply);
    assert_eq!(
        (reply.r#type, reply.request_id, reply.plan_id.as_str()),
        (RequestType::FAILURE, 42, "loiter")
    );
    assert_eq!(b.stats().malformed, 5);
    // Still serving.
    let out = b.handle_datagram(
        &from_console(EntityList {
            op: EntityListOp::QUERY,
            list: String::new(),
        }),
        console_addr(),
        T0,
    );
    let list = only_reply(&out, |m| match m {
        Message::EntityList(l) => Some(l),
        _ => None,
    });
    assert_eq!(list.op, EntityListOp::REPORT);
    assert!(list.list.contains("Navigation=2"));
}

/// Neptus's systems list draws a fuel gauge from FuelLevel: the vehicle's battery, each second.
#[test]
fn the_battery_reaches_the_console_as_its_fuel_level() {
    let mut b = bridge();
    heartbeat(&mut b, T0);
    let fuel = |out: &[Output]| {
        sent(out)
            .into_iter()
            .filter_map(|p| match p.message {
                Message::FuelLevel(f) => Some(f),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let first = fuel(&b.tick(T0 + 1.0));
    assert_eq!(first.len(), 1, "one FuelLevel with the vehicle state");
    assert!((first[0].value - 90.0).abs() < 1e-4, "{}", first[0].value);
    let mut low = view(VehicleMode::Executing, None);
    low.battery_fraction = Some(0.25);
    b.update_vehicle(Some(low), None);
    let later = fuel(&b.tick(T0 + 3.0));
    assert!((later[0].value - 25.0).abs() < 1e-4, "{}", later[0].value);
    // A vehicle that reports no battery sends no gauge.
    let mut none = view(VehicleMode::Executing, None);
    none.battery_fraction = None;
    b.update_vehicle(Some(none), None);
    assert!(fuel(&b.tick(T0 + 5.0)).is_empty());
}

/// Neptus asks each vehicle for its remote-control actions every 30 s: the answer is a REPORT of
/// none.
#[test]
fn a_console_asking_for_remote_actions_is_told_there_are_none() {
    let mut b = bridge();
    let ask = |op| {
        from_console(RemoteActionsRequest {
            op,
            actions: String::new(),
        })
    };
    let out = b.handle_datagram(&ask(RemoteActionsOp::QUERY), console_addr(), T0);
    let report = only_reply(&out, |m| match m {
        Message::RemoteActionsRequest(r) => Some(r),
        _ => None,
    });
    assert_eq!(
        (report.op, report.actions.as_str()),
        (RemoteActionsOp::REPORT, "")
    );
    // A console's own REPORT or REGISTER is not a question for the vehicle.
    let ignored = b.stats().ignored;
    let out = b.handle_datagram(&ask(RemoteActionsOp::REGISTER), console_addr(), T0);
    assert!(
        !out.iter().any(|o| matches!(o, Output::Send { .. })),
        "no answer to REGISTER"
    );
    assert_eq!(b.stats().ignored, ignored + 1);
}

#[test]
fn mapped_buoys_and_lines_reach_the_console_once_and_again_when_they_move() {
    let mut b = bridge();
    heartbeat(&mut b, T0);
    b.update_vehicle(
        Some(view(VehicleMode::Executing, None)),
        Some(farm("sim-1", 58.25)),
    );
    let features = |out: &[Output]| {
        sent(out)
            .into_iter()
            .filter(|p| matches!(&p.message, Message::CcuEvent(e) if e.r#type == CcuEventType::MAP_FEATURE_ADDED))
            .count()
    };
    assert_eq!(features(&b.tick(T0)), 2, "one buoy POI and one line");
    assert_eq!(
        features(&b.tick(T0 + 1.0)),
        0,
        "unchanged features are not repeated"
    );
    b.update_vehicle(
        Some(view(VehicleMode::Executing, None)),
        Some(farm("sim-1", 58.2501)),
    );
    heartbeat(&mut b, T0 + 2.0);
    assert_eq!(features(&b.tick(T0 + 2.0)), 1, "the buoy moved 11 m");
    heartbeat(&mut b, T0 + 31.0);
    assert_eq!(
        features(&b.tick(T0 + 31.0)),
        2,
        "everything again after 30 s"
    );
}

#[test]
fn an_offline_vehicle_falls_silent_and_packets_for_others_are_not_ours() {
    let mut b = bridge();
    heartbeat(&mut b, T0);
    let mut v = view(VehicleMode::Idle, None);
    v.online = false;
    b.update_vehicle(Some(v), None);
    assert!(b.tick(T0 + 1.0).is_empty());
    let mut other = decode(&from_console(Heartbeat {})).unwrap();
    other.header.dst = 0x2999;
    b.handle_datagram(&encode(&other).unwrap(), console_addr(), T0);
    assert_eq!(b.stats().misaddressed, 1);
}

/// Apply every Persist output to `store`, as the shell does; the other outputs are returned.
fn persist_all(store: &crate::store::Store, out: Vec<Output>) -> Vec<Output> {
    out.into_iter()
        .filter(|o| match o {
            Output::Persist(w) => {
                super::shell::persist(store, "sim-1", w).expect("stored");
                false
            }
            _ => true,
        })
        .collect()
}

fn restarted(store: &crate::store::Store) -> VehicleBridge {
    let config = bridge().config().clone();
    let mut b = super::shell::bridge_from_store(config, Some(store));
    b.update_vehicle(Some(view(VehicleMode::Idle, None)), None);
    b
}

#[test]
fn the_plan_database_survives_a_restart_with_the_same_md5s_and_del_clear_persist() {
    let dir = std::env::temp_dir().join(format!("kelpie-neptus-db-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join(crate::store::DB_FILE);
    let store = crate::store::Store::open(&path).expect("store");
    let mut b = bridge();
    heartbeat(&mut b, T0);
    let held = spec(
        "held",
        vec![
            ("go", goto(58.2505, 11.45, 2.0)),
            (
                "sk",
                Maneuver::StationKeeping(StationKeeping {
                    lat: 58.251_f64.to_radians(),
                    lon: 11.45_f64.to_radians(),
                    z: 0.0,
                    z_units: ZUnits::DEPTH,
                    radius: 10.0,
                    duration: 20,
                    speed: 1.0,
                    speed_units: SpeedUnits::METERS_PS,
                    custom: String::new(),
                }),
            ),
        ],
    );
    for (id, s) in [(21, two_gotos()), (22, held.clone())] {
        let out = b.handle_datagram(
            &from_console(plan_db(
                PlanDbOp::SET,
                id,
                &s.plan_id,
                Some(s.clone().into()),
            )),
            console_addr(),
            T0 + 1.0,
        );
        let rest = persist_all(&store, out);
        assert_eq!(only_reply(&rest, db_reply).r#type, RequestType::SUCCESS);
    }
    let state_before = b.plans().state();
    drop(b);
    drop(store);

    let store = crate::store::Store::open(&path).expect("reopened");
    let mut b = restarted(&store);
    heartbeat(&mut b, T0 + 100.0);
    let info = only_reply(
        &b.handle_datagram(
            &from_console(plan_db(PlanDbOp::GET_INFO, 23, "held", None)),
            console_addr(),
            T0 + 100.0,
        ),
        db_reply,
    );
    assert_eq!(info.r#type, RequestType::SUCCESS);
    let Some(Message::PlanDBInformation(i)) = info.arg.as_deref() else {
        panic!("no PlanDBInformation: {info:?}")
    };
    assert_eq!(
        i.md5,
        plan_md5(&held).unwrap().to_vec(),
        "Neptus sees it synchronized"
    );
    let state = only_reply(
        &b.handle_datagram(
            &from_console(plan_db(PlanDbOp::GET_STATE, 24, "", None)),
            console_addr(),
            T0 + 100.0,
        ),
        db_reply,
    );
    let Some(Message::PlanDBState(s)) = state.arg.as_deref() else {
        panic!("no PlanDBState")
    };
    assert_eq!(*s, state_before, "same plans, md5 and last change");
    let got = only_reply(
        &b.handle_datagram(
            &from_console(plan_db(PlanDbOp::GET, 25, "held", None)),
            console_addr(),
            T0 + 100.0,
        ),
        db_reply,
    );
    assert_eq!(got.arg.as_deref(), Some(&Message::PlanSpecification(held)));

    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::DEL, 26, "two-gotos", None)),
        console_addr(),
        T0 + 101.0,
    );
    persist_all(&store, out);
    assert_eq!(restarted(&store).plans().len(), 1, "DEL is stored");
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::CLEAR, 27, "", None)),
        console_addr(),
        T0 + 102.0,
    );
    persist_all(&store, out);
    let cleared = restarted(&store);
    assert!(cleared.plans().is_empty(), "CLEAR is stored");
    assert_eq!(cleared.plans().state().change_time, T0 + 102.0);
    let _ = std::fs::remove_dir_all(&dir);
}
