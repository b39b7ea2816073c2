//! The Kelpie behaviour tree: data integrity and safety first (a breach latches emergency
//! surfacing until the operator clears it), then the operator's stop or pause, then line
//! following over the plan's waypoints, else wait. Wiring only: the nodes call into [`Brain`].

use protocol::MissionState;

use crate::bt::{Node, Status};

use super::autonomy::Brain;
use super::steer::Steer;

/// The tree, built fresh for each brain.
pub fn kelpie_tree() -> Node<Brain> {
    let check = |name: &'static str, ok: fn(&Brain) -> bool| Node::condition(name, ok);
    Node::reactive_sequence(
        "Kelpie",
        vec![
            Node::reactive_fallback(
                "Safety",
                vec![
                    Node::latch_until(
                        "SafetyLatch",
                        |b: &Brain| !b.mission.emergency(),
                        Node::reactive_sequence(
                            "SafetyChecks",
                            vec![
                                check("NoAbort", |b| !b.mission.emergency()),
                                check("DataFlowing", |b| b.status.data.is_none()),
                                check("NoLeak", |b| b.status.leak.is_none()),
                                check("DepthOk", |b| b.status.depth.is_none()),
                                check("AltitudeOk", |b| b.status.altitude.is_none()),
                                check("BatteryOk", |b| b.status.battery.is_none()),
                                check("InsideArea", |b| b.status.area.is_none()),
                                check("NotEntangled", |b| b.status.entangled.is_none()),
                            ],
                        ),
                    ),
                    Node::action_fn("EmergencySurface", |b: &mut Brain, t_s| {
                        let reason = b
                            .status
                            .first_breach()
                            .map(str::to_string)
                            .or_else(|| b.mission.emergency_reason().map(str::to_string))
                            .unwrap_or_else(|| "safety latched".to_string());
                        if b.mission.raise_emergency(&reason, t_s) {
                            b.emergencies.push((t_s, reason));
                        }
                        b.steer = Steer::Surface;
                        Status::Running
                    }),
                ],
            ),
            Node::reactive_fallback(
                "Mission",
                vec![
                    Node::reactive_sequence(
                        "OperatorHold",
                        vec![
                            check("StoppedOrPaused", |b| {
                                matches!(
                                    b.mission.state(),
                                    MissionState::Paused | MissionState::Stopped
                                )
                            }),
                            Node::action_fn("Hold", |b: &mut Brain, _| {
                                b.hold();
                                Status::Running
                            }),
                        ],
                    ),
                    Node::reactive_sequence(
                        "Execute",
                        vec![
                            check("PlanIsGo", |b| b.mission.is_running()),
                            Node::reactive_fallback(
                                "Plan",
                                vec![
                                    Node::reactive_sequence(
                                        "LineFollowing",
                                        vec![
                                            check("RopeInSight", Brain::rope_in_sight),
                                            Node::action_fn("FollowRope", |b: &mut Brain, t_s| {
                                                b.follow_plan(t_s)
                                            }),
                                        ],
                                    ),
                                    Node::action_fn("FollowPlan", |b: &mut Brain, t_s| {
                                        b.follow_plan(t_s)
                                    }),
                                ],
                            ),
                        ],
                    ),
                    Node::action_fn("WaitForOperator", |b: &mut Brain, _| {
                        b.hold_depth_m = None;
                        b.steer = Steer::Surface;
                        Status::Running
                    }),
                ],
            ),
        ],
    )
}
