//! Specification of the mission state machine: the command/state table, pause and resume at the
//! same point, atomic replace with revisions and hashes, emergencies and progress reports.

use autonomy::mission::{MissionManager, ProgressError, INSPECTION_START_PHASE};
use protocol::{
    Command, CommandKind, MissionPlan, MissionPut, MissionState, PlanBody, PlanPoint, Side,
    VehicleMode,
};

mod support;

use support::{kristineberg, FarmLayout};

fn manager() -> MissionManager {
    support::manager(kristineberg())
}

fn plan(id: &str) -> MissionPlan {
    support::waypoint_plan(
        &kristineberg(),
        id,
        &[
            (100.0, 250.0),
            (130.0, 250.0),
            (130.0, 270.0),
            (100.0, 270.0),
        ],
    )
}

fn inspection_plan() -> MissionPlan {
    support::inspection_plan(
        &kristineberg(),
        "inspect-kristineberg",
        FarmLayout {
            center_north_m: 122.0,
            center_east_m: 254.0,
            lines: 2,
            line_length_m: 28.0,
            spacing_m: 28.0,
        },
    )
}

fn cmd(m: &mut MissionManager, kind: CommandKind) -> (bool, String) {
    let ack = m.command(kind, "r", 0.0);
    (ack.accepted, ack.reason.unwrap_or_default())
}

/// The states a manager can be in, each built through the public API.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Setup {
    NoPlan,
    Ready,
    Running,
    Paused,
    Stopped,
    Completed,
    AbortedLatched,
    AbortedCleared,
    EmergencyWithoutPlan,
}

const SETUPS: [Setup; 9] = [
    Setup::NoPlan,
    Setup::Ready,
    Setup::Running,
    Setup::Paused,
    Setup::Stopped,
    Setup::Completed,
    Setup::AbortedLatched,
    Setup::AbortedCleared,
    Setup::EmergencyWithoutPlan,
];

fn manager_in(setup: Setup) -> MissionManager {
    let mut m = manager();
    if setup == Setup::EmergencyWithoutPlan {
        assert!(cmd(&mut m, CommandKind::Abort).0);
        return m;
    }
    if setup == Setup::NoPlan {
        return m;
    }
    assert!(m.put_plan(plan("p1"), "put", 0.0).accepted);
    if setup == Setup::Ready {
        return m;
    }
    assert!(cmd(&mut m, CommandKind::Start).0);
    match setup {
        Setup::Running => {}
        Setup::Paused => assert!(cmd(&mut m, CommandKind::Pause).0),
        Setup::Stopped => assert!(cmd(&mut m, CommandKind::Stop).0),
        Setup::Completed => m.complete(1.0).expect("running"),
        Setup::AbortedLatched => assert!(cmd(&mut m, CommandKind::Abort).0),
        Setup::AbortedCleared => {
            assert!(cmd(&mut m, CommandKind::Abort).0);
            assert!(cmd(&mut m, CommandKind::ClearEmergency).0);
        }
        Setup::NoPlan | Setup::Ready | Setup::EmergencyWithoutPlan => unreachable!(),
    }
    m
}

/// (setup, command) -> (accepted, state after, emergency after), for every pair.
fn expected(setup: Setup, kind: CommandKind) -> (bool, MissionState, bool) {
    use MissionState as S;
    use Setup::*;
    let before = manager_in(setup);
    let (state, emergency) = (before.state(), before.emergency());
    match kind {
        CommandKind::Start => match setup {
            Ready | Running | Stopped | Completed | AbortedCleared => (true, S::Running, false),
            NoPlan | Paused | AbortedLatched | EmergencyWithoutPlan => (false, state, emergency),
        },
        CommandKind::Stop => match setup {
            Running | Paused => (true, S::Stopped, false),
            _ => (true, state, emergency),
        },
        CommandKind::Pause => match setup {
            Running | Paused => (true, S::Paused, false),
            _ => (false, state, emergency),
        },
        CommandKind::Resume => match setup {
            Running | Paused => (true, S::Running, false),
            _ => (false, state, emergency),
        },
        CommandKind::Abort => match setup {
            NoPlan | EmergencyWithoutPlan => (true, S::None, true),
            _ => (true, S::Aborted, true),
        },
        CommandKind::ClearEmergency => (true, state, false),
    }
}

#[test]
fn every_command_in_every_state_follows_the_table_and_is_acknowledged() {
    let commands = [
        CommandKind::Start,
        CommandKind::Stop,
        CommandKind::Pause,
        CommandKind::Resume,
        CommandKind::Abort,
        CommandKind::ClearEmergency,
    ];
    for setup in SETUPS {
        for kind in commands {
            let mut m = manager_in(setup);
            let ack = m.command(kind, "req-7", 5.0);
            let (accepted, state, emergency) = expected(setup, kind);
            let case = format!("{kind:?} in {setup:?}: {ack:?}");
            assert_eq!(ack.accepted, accepted, "{case}");
            assert_eq!(m.state(), state, "{case}");
            assert_eq!(m.emergency(), emergency, "{case}");
            assert_eq!(ack.request_id, "req-7", "{case}");
            assert_eq!(ack.vehicle_id, "sam-1", "{case}");
            assert_eq!(ack.command, kind, "{case}");
            assert!(
                ack.reason.as_deref().is_some_and(|r| !r.is_empty()),
                "{case}"
            );
            assert_eq!(ack.mode, m.mode(), "{case}");
            let mode = match (emergency, state) {
                (true, _) => VehicleMode::Emergency,
                (false, MissionState::Running) => VehicleMode::Executing,
                (false, MissionState::Paused) => VehicleMode::Paused,
                _ => VehicleMode::Idle,
            };
            assert_eq!(ack.mode, mode, "{case}");
        }
    }
}

#[test]
fn pause_while_not_running_is_refused_with_the_reason() {
    let mut m = manager_in(Setup::Ready);
    let (accepted, reason) = cmd(&mut m, CommandKind::Pause);
    assert!(!accepted);
    assert!(
        reason.contains("not running") && reason.contains("ready"),
        "{reason}"
    );
    let (accepted, reason) = cmd(&mut manager(), CommandKind::Start);
    assert!(!accepted);
    assert_eq!(reason, "no plan loaded");
}

#[test]
fn pause_mid_leg_then_resume_gives_back_the_same_leg_and_metres_along() {
    let mut m = manager_in(Setup::Running);
    let mid_leg = PlanPoint::Waypoint {
        leg: 2,
        along_m: 13.4,
    };
    m.report_progress(0.0, mid_leg.clone(), 0.55)
        .expect("running");
    let (accepted, reason) = cmd(&mut m, CommandKind::Pause);
    assert!(accepted);
    assert!(reason.contains("leg 2, 13.4 m along"), "{reason}");
    assert_eq!(m.paused_at(), Some(&mid_leg));
    assert_eq!(m.status(10.0).paused_at, Some(mid_leg.clone()));
    assert_eq!(m.mode(), VehicleMode::Paused);
    // The executor keeps reporting while the vehicle holds: the paused point must not move.
    let late = m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 3,
            along_m: 1.0,
        },
        0.7,
    );
    assert_eq!(late, Err(ProgressError::NotRunning(MissionState::Paused)));
    // A repeated pause (a retry over the link) keeps the original point.
    assert!(cmd(&mut m, CommandKind::Pause).0);
    assert_eq!(m.paused_at(), Some(&mid_leg));
    assert!(cmd(&mut m, CommandKind::Resume).0);
    assert_eq!(m.current(), Some(&mid_leg));
    assert_eq!(m.paused_at(), None);
    assert_eq!(m.progress(), 0.55);
    let status = m.status(11.0);
    assert_eq!(status.state, MissionState::Running);
    assert_eq!(status.current, Some(mid_leg));
}

#[test]
fn an_inspection_pauses_and_resumes_on_the_same_line_side_and_metres() {
    let mut m = manager();
    assert!(m.put_plan(inspection_plan(), "put", 0.0).accepted);
    assert!(cmd(&mut m, CommandKind::Start).0);
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Phase {
            name: INSPECTION_START_PHASE.into()
        })
    );
    let on_line = PlanPoint::Line {
        line: 1,
        side: Side::Starboard,
        along_m: 42.0,
    };
    m.report_progress(0.0, on_line.clone(), 0.6)
        .expect("running");
    assert!(cmd(&mut m, CommandKind::Pause).0);
    assert!(cmd(&mut m, CommandKind::Resume).0);
    assert_eq!(m.current(), Some(&on_line));
}

#[test]
fn stop_ends_the_mission_so_resume_is_refused_and_start_begins_again_at_leg_0() {
    let mut m = manager_in(Setup::Running);
    m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 2,
            along_m: 5.0,
        },
        0.5,
    )
    .expect("running");
    assert!(cmd(&mut m, CommandKind::Pause).0);
    assert!(cmd(&mut m, CommandKind::Stop).0);
    assert_eq!(m.state(), MissionState::Stopped);
    assert_eq!(m.paused_at(), None);
    assert!(!cmd(&mut m, CommandKind::Resume).0);
    assert!(cmd(&mut m, CommandKind::Start).0);
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 0,
            along_m: 0.0
        })
    );
    assert_eq!(m.progress(), 0.0);
}

#[test]
fn start_while_paused_is_refused_so_the_paused_point_is_not_lost() {
    let mut m = manager_in(Setup::Running);
    m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 1,
            along_m: 8.0,
        },
        0.2,
    )
    .expect("running");
    assert!(cmd(&mut m, CommandKind::Pause).0);
    let (accepted, reason) = cmd(&mut m, CommandKind::Start);
    assert!(!accepted);
    assert!(reason.contains("resume"), "{reason}");
    assert_eq!(
        m.paused_at(),
        Some(&PlanPoint::Waypoint {
            leg: 1,
            along_m: 8.0
        })
    );
}

fn with_depth(mut p: MissionPlan, index: usize, depth_m: f64) -> MissionPlan {
    if let PlanBody::Waypoints(w) = &mut p.body {
        w[index].depth_m = depth_m;
    }
    p
}

#[test]
fn replace_with_a_nan_depth_is_rejected_and_the_old_plan_keeps_its_revision_and_hash() {
    let mut m = manager_in(Setup::Running);
    m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 1,
            along_m: 3.0,
        },
        0.1,
    )
    .expect("running");
    let (revision, hash) = (m.revision(), m.hash().map(str::to_string));
    let bad = with_depth(plan("p2"), 1, f64::NAN);
    let reply = m.put_plan(bad, "put-2", 3.0);
    assert!(!reply.accepted);
    assert_eq!(
        reply.reason.as_deref(),
        Some("waypoints[1].depth_m: not a finite number")
    );
    assert_eq!(reply.revision, revision);
    assert_eq!(reply.hash, hash);
    assert_eq!(reply.plan_id, "p2");
    assert_eq!(reply.request_id, "put-2");
    assert_eq!(m.revision(), revision);
    assert_eq!(m.hash().map(str::to_string), hash);
    assert_eq!(m.state(), MissionState::Running);
    assert_eq!(m.plan().map(|p| p.plan_id()), Some("p1"));
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 1,
            along_m: 3.0
        })
    );
}

#[test]
fn replace_while_running_is_atomic_and_the_new_plan_runs_from_its_beginning() {
    let mut m = manager_in(Setup::Running);
    m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 3,
            along_m: 9.0,
        },
        0.9,
    )
    .expect("running");
    let new_plan = with_depth(plan("p2"), 0, 3.0);
    let new_hash = new_plan.content_hash();
    let reply = m.put_plan(new_plan, "put-2", 4.0);
    assert!(reply.accepted, "{reply:?}");
    assert_eq!(reply.revision, 2);
    assert_eq!(reply.hash.as_deref(), Some(new_hash.as_str()));
    assert_eq!(m.state(), MissionState::Running);
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 0,
            along_m: 0.0
        })
    );
    assert_eq!(m.progress(), 0.0);
    let status = m.status(4.0);
    assert_eq!(status.plan_id.as_deref(), Some("p2"));
    assert_eq!(status.revision, 2);
    assert_eq!(status.hash, Some(new_hash));
}

#[test]
fn replace_while_paused_loads_the_new_plan_ready_and_forgets_the_old_paused_point() {
    let mut m = manager_in(Setup::Paused);
    assert!(m.put_plan(plan("p2"), "put-2", 1.0).accepted);
    assert_eq!(m.state(), MissionState::Ready);
    assert_eq!(m.paused_at(), None);
    assert!(!cmd(&mut m, CommandKind::Resume).0);
    assert!(cmd(&mut m, CommandKind::Start).0);
}

#[test]
fn resending_the_loaded_plan_changes_nothing() {
    let mut m = manager_in(Setup::Running);
    m.report_progress(
        0.0,
        PlanPoint::Waypoint {
            leg: 2,
            along_m: 1.0,
        },
        0.4,
    )
    .expect("running");
    let reply = m.put_plan(plan("p1"), "retry", 2.0);
    assert!(reply.accepted);
    assert_eq!(reply.revision, 1);
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 2,
            along_m: 1.0
        })
    );
    assert_eq!(m.state(), MissionState::Running);
}

#[test]
fn every_accepted_plan_gets_the_next_revision() {
    let mut m = manager();
    assert_eq!(m.revision(), 0);
    let revisions: Vec<u64> = ["a", "b", "c"]
        .iter()
        .map(|id| m.put_plan(plan(id), "put", 0.0).revision)
        .collect();
    assert_eq!(revisions, [1, 2, 3]);
    let rejected = m.put_plan(plan(""), "put", 0.0);
    assert!(!rejected.accepted);
    assert_eq!(rejected.revision, 3);
}

#[test]
fn plans_are_refused_while_an_emergency_is_latched() {
    let mut m = manager_in(Setup::AbortedLatched);
    let reply = m.put_plan(plan("p2"), "put", 0.0);
    assert!(!reply.accepted);
    assert!(
        reply
            .reason
            .as_deref()
            .is_some_and(|r| r.contains("clear_emergency")),
        "{reply:?}"
    );
    assert_eq!(m.plan().map(|p| p.plan_id()), Some("p1"));
    assert!(cmd(&mut m, CommandKind::ClearEmergency).0);
    assert!(m.put_plan(plan("p2"), "put", 0.0).accepted);
    assert_eq!(m.state(), MissionState::Ready);
}

#[test]
fn an_emergency_raised_on_board_aborts_and_latches_until_cleared() {
    let mut m = manager_in(Setup::Running);
    assert!(m.raise_emergency("leak in the aft hull", 12.0));
    assert!(
        !m.raise_emergency("depth above max", 12.1),
        "already latched"
    );
    assert_eq!(m.state(), MissionState::Aborted);
    assert_eq!(m.mode(), VehicleMode::Emergency);
    assert_eq!(m.emergency_reason(), Some("leak in the aft hull"));
    assert_eq!(m.last_change_s(), 12.0);
    let (accepted, reason) = cmd(&mut m, CommandKind::Start);
    assert!(!accepted);
    assert!(reason.contains("leak"), "{reason}");
    assert!(cmd(&mut m, CommandKind::ClearEmergency).0);
    assert_eq!(m.mode(), VehicleMode::Idle);
    assert!(cmd(&mut m, CommandKind::Start).0);
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 0,
            along_m: 0.0
        })
    );
}

#[test]
fn progress_reports_that_do_not_fit_the_plan_are_refused() {
    let mut m = manager_in(Setup::Running);
    assert_eq!(
        m.report_progress(
            0.0,
            PlanPoint::Waypoint {
                leg: 1,
                along_m: 1.0
            },
            1.5
        ),
        Err(ProgressError::BadFraction(1.5))
    );
    assert!(matches!(
        m.report_progress(
            0.0,
            PlanPoint::Waypoint {
                leg: 4,
                along_m: 1.0
            },
            0.5
        ),
        Err(ProgressError::PointNotInPlan(_))
    ));
    assert!(matches!(
        m.report_progress(
            0.0,
            PlanPoint::Line {
                line: 0,
                side: Side::Port,
                along_m: 1.0
            },
            0.5
        ),
        Err(ProgressError::PointNotInPlan(_))
    ));
    assert!(m
        .report_progress(
            0.0,
            PlanPoint::Waypoint {
                leg: 3,
                along_m: f64::NAN
            },
            0.5
        )
        .is_err());
    assert_eq!(
        m.current(),
        Some(&PlanPoint::Waypoint {
            leg: 0,
            along_m: 0.0
        })
    );
}

#[test]
fn completion_is_taken_only_while_running() {
    let mut m = manager_in(Setup::Paused);
    assert_eq!(
        m.complete(1.0),
        Err(ProgressError::NotRunning(MissionState::Paused))
    );
    let mut m = manager_in(Setup::Running);
    m.complete(2.0).expect("running");
    assert_eq!(m.state(), MissionState::Completed);
    assert_eq!(m.progress(), 1.0);
    assert_eq!(m.mode(), VehicleMode::Idle);
}

#[test]
fn wire_messages_are_answered_with_their_request_ids() {
    let mut m = manager();
    let put = MissionPut {
        plan: plan("p1"),
        issued_by: "op".into(),
        request_id: "put-1".into(),
    };
    let reply = m.handle_put(&put, 0.0);
    assert!(reply.accepted);
    assert_eq!(reply.request_id, "put-1");
    assert_eq!(reply.hash, Some(plan("p1").content_hash()));
    let start = Command {
        command: CommandKind::Start,
        issued_by: "op".into(),
        request_id: "c-1".into(),
    };
    let ack = m.handle_command(&start, 1.0);
    assert!(ack.accepted);
    assert_eq!(ack.request_id, "c-1");
    assert_eq!(ack.mode, VehicleMode::Executing);
    let status = m.status(1.5);
    assert_eq!(status.vehicle_id, "sam-1");
    assert_eq!(status.time_unix_s, 1.5);
    assert_eq!(status.state, MissionState::Running);
    assert_eq!(m.last_change_s(), 1.0);
}

#[test]
fn plans_commands_transitions_and_emergencies_are_recorded_as_events() {
    use protocol::Severity;
    let mut m = manager();
    assert!(m.put_plan(plan("p1"), "put", 1.0).accepted);
    assert!(!m.put_plan(plan(""), "put", 1.5).accepted);
    assert!(cmd(&mut m, CommandKind::Start).0);
    assert!(m.raise_emergency("leak", 2.0));
    let events = m.take_events();
    let summary: Vec<(&str, Severity)> = events
        .iter()
        .map(|e| (e.category.as_str(), e.severity))
        .collect();
    assert_eq!(
        summary,
        [
            ("mission", Severity::Info),
            ("transition", Severity::Info),
            ("mission", Severity::Warning),
            ("command", Severity::Info),
            ("transition", Severity::Info),
            ("emergency", Severity::Critical),
            ("transition", Severity::Info),
        ]
    );
    assert_eq!(events[1].text, "mission no plan -> ready");
    assert!(
        events[2].text.contains("plan_id: empty"),
        "{}",
        events[2].text
    );
    assert_eq!(events[5].time_unix_s, 2.0);
    assert!(events.iter().all(|e| e.vehicle_id == "sam-1"));
    assert!(m.take_events().is_empty(), "taken once");
}

#[test]
fn events_that_nobody_takes_are_bounded() {
    let mut m = manager();
    for _ in 0..1000 {
        cmd(&mut m, CommandKind::Pause);
    }
    assert_eq!(m.take_events().len(), autonomy::mission::MAX_PENDING_EVENTS);
}

#[test]
fn each_new_stage_of_a_run_is_told_once_and_again_after_a_restart() {
    let mut m = manager_in(Setup::Running);
    let _ = m.take_events();
    let leg = |leg, along_m| PlanPoint::Waypoint { leg, along_m };
    for (t, point) in [(1.0, leg(0, 1.0)), (2.0, leg(0, 5.0)), (3.0, leg(1, 0.5))] {
        m.report_progress(t, point, 0.5).expect("running");
    }
    let told: Vec<(f64, String)> = m
        .take_events()
        .into_iter()
        .filter(|e| e.category == "progress")
        .map(|e| (e.time_unix_s, e.text))
        .collect();
    assert_eq!(
        told,
        [
            (1.0, "now on leg 0".to_string()),
            (3.0, "now on leg 1".to_string())
        ]
    );
    assert!(cmd(&mut m, CommandKind::Stop).0);
    assert!(m.report_progress(4.0, leg(1, 0.6), 0.6).is_err());
    assert!(
        m.take_events().iter().all(|e| e.category != "progress"),
        "stopped: nothing told"
    );
    assert!(cmd(&mut m, CommandKind::Start).0);
    m.report_progress(5.0, leg(1, 0.0), 0.0).expect("running");
    assert!(
        m.take_events().iter().any(|e| e.text == "now on leg 1"),
        "a restarted run tells its stage again"
    );
}
