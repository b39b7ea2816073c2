//! Specification of the bridge's trust and bounds: consoles off the allow-list watch but do not
//! command (refused in IMC terms, audited in bounded form), and the request queue, the plan
//! database and the console table have bounds that refusals name.

use std::net::SocketAddr;

use imc::*;
use protocol::{CommandKind, VehicleMode};

use super::allow::AllowList;
use super::core::*;
use super::core_tests::*;
use super::plan::tests::{goto, spec};
use super::plandb::MAX_PLANS;

/// A console on another loopback address, off an allow-list of 127.0.0.1 alone.
fn stranger() -> SocketAddr {
    "127.0.0.2:7001".parse().unwrap()
}

fn strict_bridge() -> VehicleBridge {
    let mut config = bridge().config().clone();
    config.allow = AllowList::new(vec!["127.0.0.1".parse().unwrap()]);
    let mut b = VehicleBridge::new(config);
    b.update_vehicle(Some(view(VehicleMode::Idle, None)), None);
    b
}

fn replies_to(out: &[Output], to: SocketAddr) -> Vec<Packet> {
    out.iter()
        .filter_map(|o| match o {
            Output::Send { to: t, bytes } if *t == to => Some(decode(bytes).unwrap()),
            _ => None,
        })
        .collect()
}

fn audits(out: &[Output]) -> Vec<AuditRecord> {
    out.iter()
        .filter_map(|o| match o {
            Output::Audit(a) => Some(a.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_console_off_the_allow_list_watches_but_cannot_command_and_is_told_why() {
    let mut b = strict_bridge();
    store_two_gotos(&mut b);
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 31, "two-gotos")),
        stranger(),
        T0,
    );
    assert!(asks(&out).is_empty(), "nothing reaches the vehicle");
    let reply = replies_to(&out, stranger())
        .into_iter()
        .find_map(|p| match p.message {
            Message::PlanControl(pc) => Some(pc),
            _ => None,
        })
        .expect("a PlanControl FAILURE");
    assert_eq!((reply.r#type, reply.request_id), (RequestType::FAILURE, 31));
    assert!(
        reply.info.contains("127.0.0.2 may not command sim-1"),
        "{}",
        reply.info
    );
    let audit = audits(&out);
    assert_eq!(audit.len(), 1);
    assert_eq!(audit[0].outcome, "unauthorized");
    assert_eq!(audit[0].console.socket, stranger());
    assert_eq!(b.stats().refused, 1);

    // PlanDB SET and Abort are refused too; a second refusal inside the window is not audited.
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::SET, 32, "x", Some(two_gotos().into()))),
        stranger(),
        T0 + 1.0,
    );
    assert!(
        audits(&out).is_empty(),
        "bounded: one entry per address per window"
    );
    let db = replies_to(&out, stranger())
        .into_iter()
        .find_map(|p| match p.message {
            Message::PlanDB(d) => Some(d),
            _ => None,
        })
        .unwrap();
    assert_eq!((db.r#type, db.request_id), (RequestType::FAILURE, 32));
    let out = b.handle_datagram(&from_console(Abort {}), stranger(), T0 + 1.5);
    assert!(
        asks(&out).is_empty(),
        "an Abort from a stranger is not sent"
    );
    assert!(replies_to(&out, stranger()).iter().any(
        |p| matches!(&p.message, Message::TextMessage(t) if t.text.starts_with("Abort refused"))
    ));
    assert!(b.plans().get("x").is_none());

    // Reading and watching still work.
    let out = b.handle_datagram(
        &from_console(plan_db(PlanDbOp::GET_STATE, 33, "", None)),
        stranger(),
        T0 + 2.0,
    );
    assert!(replies_to(&out, stranger())
        .iter()
        .any(|p| matches!(&p.message, Message::PlanDB(d) if d.r#type == RequestType::SUCCESS)));
    let telemetry = replies_to(&b.tick(T0 + 2.0), stranger());
    assert!(telemetry
        .iter()
        .any(|p| matches!(p.message, Message::EstimatedState(_))));
    // A watcher that falls silent gets nothing after WATCHER_TIMEOUT_S (an allowed console would).
    assert!(replies_to(&b.tick(T0 + 2.0 + WATCHER_TIMEOUT_S + 0.5), stranger()).is_empty());

    // The next window's entry reports what was not audited.
    let out = b.handle_datagram(&from_console(Abort {}), stranger(), T0 + 20.0);
    let audit = audits(&out);
    assert!(
        audit[0]
            .effect
            .as_deref()
            .unwrap_or("")
            .contains("2 more refused"),
        "{audit:?}"
    );

    // The allowed console commands.
    let out = b.handle_datagram(
        &from_console(plan_control(PlanControlOp::START, 34, "two-gotos")),
        console_addr(),
        T0 + 21.0,
    );
    assert_eq!(asks(&out).len(), 1);
}

#[test]
fn the_request_queue_is_bounded_and_the_refusal_names_the_bound() {
    let mut b = bridge();
    let pause = || {
        from_console(TextMessage {
            origin: "ccu".into(),
            text: "pause".into(),
        })
    };
    for _ in 0..MAX_OPERATIONS {
        let out = b.handle_datagram(&pause(), console_addr(), T0);
        assert!(audits(&out).is_empty());
    }
    let out = b.handle_datagram(&pause(), console_addr(), T0);
    let text = only_reply(&out, |m| match m {
        Message::TextMessage(t) => Some(t.text),
        _ => None,
    });
    assert!(
        text.starts_with("pause: refused") && text.contains("16 requests are already waiting"),
        "{text}"
    );
    assert_eq!(audits(&out)[0].outcome, "rejected");
    assert_eq!(b.stats().refused, 1);
    // The first one still completes.
    let first = 1;
    let out = b.handle_answer(first, ack(CommandKind::Pause, true, "holding"), T0);
    assert_eq!(audits(&out)[0].action, "command:pause");
}

#[test]
fn the_plan_database_is_bounded_in_plans_and_consoles_in_number() {
    let mut b = bridge();
    for i in 0..MAX_PLANS {
        let id = format!("p{i}");
        let out = b.handle_datagram(
            &from_console(plan_db(
                PlanDbOp::SET,
                1,
                &id,
                Some(spec(&id, vec![("1", goto(58.25, 11.45, 1.0))]).into()),
            )),
            console_addr(),
            T0,
        );
        assert_eq!(only_reply(&out, db_reply).r#type, RequestType::SUCCESS);
    }
    let out = b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            2,
            "one-more",
            Some(spec("one-more", vec![("1", goto(58.25, 11.45, 1.0))]).into()),
        )),
        console_addr(),
        T0,
    );
    let reply = only_reply(&out, db_reply);
    assert_eq!(reply.r#type, RequestType::FAILURE);
    assert!(reply.info.contains("64 plans"), "{}", reply.info);
    assert_eq!(b.plans().len(), MAX_PLANS);
    // Replacing a stored plan is still allowed.
    let out = b.handle_datagram(
        &from_console(plan_db(
            PlanDbOp::SET,
            3,
            "p0",
            Some(spec("p0", vec![("1", goto(58.26, 11.45, 1.0))]).into()),
        )),
        console_addr(),
        T0,
    );
    assert_eq!(only_reply(&out, db_reply).r#type, RequestType::SUCCESS);

    for port in 0..(MAX_CONSOLES as u16 + 5) {
        let from = SocketAddr::from(([127, 0, 0, 1], 20000 + port));
        b.handle_datagram(&from_console(Heartbeat {}), from, T0);
    }
    assert_eq!(b.console_count(), MAX_CONSOLES);
}
