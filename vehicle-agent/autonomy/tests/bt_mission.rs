//! The engine and the mission model wired together the way the vehicle will use them: a
//! SAM-shaped tree (latched safety, then run the plan or hold) over a context holding the
//! `MissionManager` and `WaypointExecutor`, driven at 10 Hz by `TickClock` with scripted motion.

use autonomy::bt::{Action, Node, Status, TickClock, Tree};
use autonomy::mission::{
    ArrivalTolerance, LocalPoint, MissionManager, NedPosition, WaypointExecutor,
};
use protocol::{CommandKind, MissionPlan, MissionState, PlanPoint, VehicleMode};

mod support;

use support::{kristineberg as frame, move_toward};

fn plan(id: &str, points: &[(f64, f64)]) -> MissionPlan {
    support::waypoint_plan(&frame(), id, points)
}

fn square() -> MissionPlan {
    plan(
        "square",
        &[(0.0, 0.0), (40.0, 0.0), (40.0, 30.0), (0.0, 30.0)],
    )
}

/// What guidance would be told to do.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Setpoint {
    Go { to: LocalPoint, speed_mps: f64 },
    Hold,
    Surface,
}

/// The blackboard: the mission model, the pose, a leak sensor and the guidance setpoint.
struct Vehicle {
    mission: MissionManager,
    executor: Option<(u64, WaypointExecutor)>,
    position: NedPosition,
    leak: bool,
    setpoint: Setpoint,
    steps: Vec<PlanPoint>,
    halts: usize,
}

impl Vehicle {
    fn new() -> Self {
        Vehicle {
            mission: support::manager(frame()),
            executor: None,
            position: NedPosition {
                north_m: -10.0,
                east_m: -10.0,
                depth_m: 0.0,
            },
            leak: false,
            setpoint: Setpoint::Hold,
            steps: Vec::new(),
            halts: 0,
        }
    }
}

struct FollowPlan;

impl Action<Vehicle> for FollowPlan {
    fn tick(&mut self, v: &mut Vehicle, t_s: f64) -> Status {
        let revision = v.mission.revision();
        if v.executor.as_ref().is_none_or(|(r, _)| *r != revision) {
            let Some(local) = v.mission.local_plan() else {
                return Status::Failure;
            };
            match WaypointExecutor::from_plan(local, ArrivalTolerance::default()) {
                Ok(executor) => v.executor = Some((revision, executor)),
                Err(_) => return Status::Failure,
            }
        }
        let (Some((_, executor)), Some(current)) = (&v.executor, v.mission.current().cloned())
        else {
            return Status::Failure;
        };
        let Ok(step) = executor.step(&v.position, &current) else {
            return Status::Failure;
        };
        v.steps.push(step.point.clone());
        if step.complete {
            return match v.mission.complete(t_s) {
                Ok(()) => Status::Success,
                Err(_) => Status::Failure,
            };
        }
        let leg = &executor.legs()[step.leg];
        v.setpoint = Setpoint::Go {
            to: leg.to,
            speed_mps: leg.speed_mps,
        };
        match v.mission.report_progress(0.0, step.point, step.progress) {
            Ok(()) => Status::Running,
            Err(_) => Status::Failure,
        }
    }

    fn halt(&mut self, v: &mut Vehicle) {
        v.halts += 1;
    }
}

fn kelpie_like_tree() -> Tree<Vehicle> {
    Tree::new(Node::reactive_sequence(
        "Root",
        vec![
            Node::reactive_fallback(
                "Safety",
                vec![
                    Node::latch_until(
                        "SafetyLatch",
                        |v: &Vehicle| !v.mission.emergency(),
                        Node::reactive_sequence(
                            "SafetyChecks",
                            vec![
                                Node::condition("NoEmergency", |v: &Vehicle| {
                                    !v.mission.emergency()
                                }),
                                Node::condition("NoLeak", |v: &Vehicle| !v.leak),
                            ],
                        ),
                    ),
                    Node::action_fn("EmergencySurface", |v: &mut Vehicle, t_s| {
                        v.mission.raise_emergency("leak", t_s);
                        v.setpoint = Setpoint::Surface;
                        Status::Running
                    }),
                ],
            ),
            Node::reactive_fallback(
                "Run",
                vec![
                    Node::reactive_sequence(
                        "Execute",
                        vec![
                            Node::condition("PlanIsGo", |v: &Vehicle| v.mission.is_running()),
                            Node::action("FollowPlan", FollowPlan),
                        ],
                    ),
                    Node::action_fn("Hold", |v: &mut Vehicle, _| {
                        v.setpoint = Setpoint::Hold;
                        Status::Running
                    }),
                ],
            ),
        ],
    ))
}

/// Scripted motion standing in for guidance, control and the vehicle.
fn advance(v: &mut Vehicle, dt_s: f64) {
    match v.setpoint {
        Setpoint::Go { to, speed_mps } => {
            move_toward(&mut v.position, to, speed_mps, dt_s);
            v.position.depth_m = 2.0;
        }
        Setpoint::Hold => {}
        Setpoint::Surface => v.position.depth_m = (v.position.depth_m - 0.2 * dt_s).max(0.0),
    }
}

/// Run the simulated loop from `t0_s` for `duration_s` at a 1 ms step, ticking when due.
fn run(
    tree: &mut Tree<Vehicle>,
    clock: &mut TickClock,
    v: &mut Vehicle,
    t0_s: f64,
    duration_s: f64,
) -> f64 {
    let steps = (duration_s * 1000.0).round() as u64;
    let mut t_s = t0_s;
    for i in 0..steps {
        t_s = t0_s + i as f64 * 0.001;
        if clock.poll(t_s) {
            tree.tick(v, t_s);
        }
        advance(v, 0.001);
    }
    t_s
}

fn started(v: &mut Vehicle, p: MissionPlan) {
    assert!(v.mission.put_plan(p, "put", 0.0).accepted);
    assert!(v.mission.command(CommandKind::Start, "start", 0.0).accepted);
}

#[test]
fn the_tree_holds_until_start_then_flies_the_plan_to_completion() {
    let mut tree = kelpie_like_tree();
    assert!(tree.duplicate_names().is_empty());
    let mut clock = TickClock::default();
    let mut v = Vehicle::new();
    assert!(v.mission.put_plan(square(), "put", 0.0).accepted);
    let t_s = run(&mut tree, &mut clock, &mut v, 0.0, 5.0);
    assert_eq!(
        tree.tip(),
        Some("Hold"),
        "a loaded plan does not run before start"
    );
    assert_eq!(v.position.north_m, -10.0);
    assert!(v.mission.command(CommandKind::Start, "start", t_s).accepted);
    run(&mut tree, &mut clock, &mut v, t_s, 200.0);
    assert_eq!(v.mission.state(), MissionState::Completed);
    assert_eq!(tree.tip(), Some("Hold"));
    let legs: Vec<usize> = v
        .steps
        .iter()
        .filter_map(|p| {
            if let PlanPoint::Waypoint { leg, .. } = p {
                Some(*leg)
            } else {
                None
            }
        })
        .collect();
    assert!(
        legs.windows(2).all(|w| w[1] >= w[0]),
        "legs are taken in order"
    );
    assert_eq!(legs.last(), Some(&3));
    assert!(
        v.position.north_m.abs() < 1.5 && (v.position.east_m - 30.0).abs() < 1.5,
        "{:?}",
        v.position
    );
}

#[test]
fn pause_holds_in_place_and_resume_continues_on_the_same_leg_from_the_same_metres() {
    for pause_at_s in [30.0, 61.3, 95.0] {
        let mut tree = kelpie_like_tree();
        let mut clock = TickClock::default();
        let mut v = Vehicle::new();
        started(&mut v, square());
        let t_s = run(&mut tree, &mut clock, &mut v, 0.0, pause_at_s);
        assert_eq!(tree.tip(), Some("FollowPlan"));
        assert!(v.mission.command(CommandKind::Pause, "pause", t_s).accepted);
        let paused_at = v.mission.paused_at().cloned().expect("paused point");
        let t_s = run(&mut tree, &mut clock, &mut v, t_s, 0.2);
        assert_eq!(v.halts, 1, "the running FollowPlan was halted once");
        assert_eq!(tree.tip(), Some("Hold"));
        let held = v.position;
        let t_s = run(&mut tree, &mut clock, &mut v, t_s, 30.0);
        assert_eq!(v.position, held, "holds while paused");
        assert_eq!(v.mission.status(t_s).paused_at.as_ref(), Some(&paused_at));
        v.steps.clear();
        assert!(
            v.mission
                .command(CommandKind::Resume, "resume", t_s)
                .accepted
        );
        run(&mut tree, &mut clock, &mut v, t_s, 0.15);
        let PlanPoint::Waypoint {
            leg: paused_leg,
            along_m: paused_along_m,
        } = paused_at
        else {
            panic!("waypoint point expected")
        };
        match v.steps.first() {
            Some(PlanPoint::Waypoint { leg, along_m }) => {
                assert_eq!(*leg, paused_leg, "pause at {pause_at_s} s");
                assert!(
                    (along_m - paused_along_m).abs() < 0.2,
                    "{along_m} vs {paused_along_m}"
                );
            }
            other => panic!("no step after resume: {other:?}"),
        }
        assert!(paused_leg > 0 || pause_at_s < 15.0);
    }
}

#[test]
fn a_leak_preempts_the_plan_surfaces_and_stays_latched_until_the_operator_clears_it() {
    let mut tree = kelpie_like_tree();
    let mut clock = TickClock::default();
    let mut v = Vehicle::new();
    started(&mut v, square());
    let t_s = run(&mut tree, &mut clock, &mut v, 0.0, 40.0);
    v.leak = true;
    let t_s = run(&mut tree, &mut clock, &mut v, t_s, 0.2);
    assert_eq!(tree.tip(), Some("EmergencySurface"));
    assert_eq!(v.halts, 1);
    assert_eq!(v.mission.state(), MissionState::Aborted);
    assert_eq!(v.mission.mode(), VehicleMode::Emergency);
    v.leak = false;
    let t_s = run(&mut tree, &mut clock, &mut v, t_s, 20.0);
    assert_eq!(
        tree.tip(),
        Some("EmergencySurface"),
        "latched after the leak stops"
    );
    assert_eq!(v.position.depth_m, 0.0, "surfaced");
    assert!(!v.mission.command(CommandKind::Start, "start", t_s).accepted);
    assert!(
        v.mission
            .command(CommandKind::ClearEmergency, "clear", t_s)
            .accepted
    );
    let t_s = run(&mut tree, &mut clock, &mut v, t_s, 0.2);
    assert_eq!(
        tree.tip(),
        Some("Hold"),
        "cleared, the aborted plan does not restart by itself"
    );
    assert!(v.mission.command(CommandKind::Start, "start", t_s).accepted);
    v.steps.clear();
    run(&mut tree, &mut clock, &mut v, t_s, 0.2);
    assert_eq!(tree.tip(), Some("FollowPlan"));
    assert!(matches!(
        v.steps.first(),
        Some(PlanPoint::Waypoint { leg: 0, .. })
    ));
}

#[test]
fn a_plan_replaced_while_running_is_flown_from_its_first_leg_on_the_next_tick() {
    let mut tree = kelpie_like_tree();
    let mut clock = TickClock::default();
    let mut v = Vehicle::new();
    started(&mut v, square());
    let t_s = run(&mut tree, &mut clock, &mut v, 0.0, 50.0);
    let reply = v
        .mission
        .put_plan(plan("line", &[(60.0, 0.0), (60.0, 80.0)]), "put-2", t_s);
    assert!(reply.accepted && reply.revision == 2, "{reply:?}");
    v.steps.clear();
    let t_s = run(&mut tree, &mut clock, &mut v, t_s, 0.15);
    assert!(
        matches!(v.steps.first(), Some(PlanPoint::Waypoint { leg: 0, .. })),
        "{:?}",
        v.steps
    );
    assert!(
        matches!(v.setpoint, Setpoint::Go { to, .. } if (to.north_m - 60.0).abs() < 1e-6 && to.east_m.abs() < 1e-6)
    );
    run(&mut tree, &mut clock, &mut v, t_s, 200.0);
    assert_eq!(v.mission.state(), MissionState::Completed);
    assert!((v.position.east_m - 80.0).abs() < 1.5);
}

#[test]
fn the_same_commands_give_the_same_run_bit_for_bit() {
    let once = || {
        let mut tree = kelpie_like_tree();
        let mut clock = TickClock::default();
        let mut v = Vehicle::new();
        started(&mut v, square());
        let t_s = run(&mut tree, &mut clock, &mut v, 0.0, 33.3);
        v.mission.command(CommandKind::Pause, "p", t_s);
        let t_s = run(&mut tree, &mut clock, &mut v, t_s, 5.0);
        v.mission.command(CommandKind::Resume, "r", t_s);
        let t_s = run(&mut tree, &mut clock, &mut v, t_s, 40.0);
        (v.steps, v.position, tree.snapshot(), v.mission.status(t_s))
    };
    assert_eq!(once(), once());
}

/// A measurement, not a check: `cargo test -p vehicle-agent --test bt_mission -- --ignored
/// --nocapture` prints the cost of one tick (with executor step and snapshot) in the dev profile.
#[test]
#[ignore = "measurement; prints figures"]
fn measure_tick_and_snapshot_cost() {
    let mut tree = kelpie_like_tree();
    let mut v = Vehicle::new();
    started(&mut v, square());
    let ticks = 200_000u32;
    let start = std::time::Instant::now();
    for i in 0..ticks {
        tree.tick(&mut v, i as f64 * 0.1);
        advance(&mut v, 0.1);
        if v.mission.state() == MissionState::Completed {
            assert!(v.mission.command(CommandKind::Start, "again", 0.0).accepted);
        }
    }
    let tick_ns = start.elapsed().as_nanos() as f64 / f64::from(ticks);
    let start = std::time::Instant::now();
    let mut nodes = 0;
    for _ in 0..ticks {
        nodes += tree.snapshot().len();
    }
    let snapshot_ns = start.elapsed().as_nanos() as f64 / f64::from(ticks);
    println!(
        "tick {tick_ns:.0} ns, snapshot {snapshot_ns:.0} ns ({} nodes)",
        nodes / ticks as usize
    );
}
