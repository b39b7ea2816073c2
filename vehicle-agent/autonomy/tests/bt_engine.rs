//! Specification of the behaviour-tree engine: reactive and memory composites, halting and
//! preemption, decorators, snapshots, the running tip and rendering.

use autonomy::bt::{Action, Node, Status, Tree};
use protocol::NodeStatus;

/// The blackboard of these tests: flags the conditions read and a log the actions write.
#[derive(Default)]
struct Board {
    log: Vec<String>,
    guard_ok: bool,
    urgent: bool,
    leak: bool,
    cleared: bool,
}

impl Board {
    fn new() -> Self {
        Board {
            guard_ok: true,
            ..Board::default()
        }
    }

    fn take_log(&mut self) -> Vec<String> {
        std::mem::take(&mut self.log)
    }
}

/// An action that runs for `ticks_to_finish` ticks, then answers `result`, logging every tick
/// and halt as `tick NAME` / `halt NAME`.
struct Recorder {
    name: &'static str,
    ticks_to_finish: u32,
    result: Status,
    count: u32,
}

impl Recorder {
    fn node(name: &'static str, ticks_to_finish: u32, result: Status) -> Node<Board> {
        Node::action(
            name,
            Recorder {
                name,
                ticks_to_finish,
                result,
                count: 0,
            },
        )
    }

    /// Never finishes.
    fn forever(name: &'static str) -> Node<Board> {
        Self::node(name, u32::MAX, Status::Success)
    }
}

impl Action<Board> for Recorder {
    fn tick(&mut self, ctx: &mut Board, _t_s: f64) -> Status {
        ctx.log.push(format!("tick {}", self.name));
        self.count += 1;
        if self.count >= self.ticks_to_finish {
            self.count = 0;
            self.result
        } else {
            Status::Running
        }
    }

    fn halt(&mut self, ctx: &mut Board) {
        ctx.log.push(format!("halt {}", self.name));
        self.count = 0;
    }
}

fn log(items: &[&str]) -> Vec<String> {
    items.iter().map(|s| s.to_string()).collect()
}

#[test]
fn reactive_sequence_rechecks_its_guard_every_tick_and_halts_the_action_when_it_fails() {
    let mut tree = Tree::new(Node::reactive_sequence(
        "Guarded",
        vec![
            Node::condition("GuardOk", |b: &Board| b.guard_ok),
            Recorder::forever("Work"),
        ],
    ));
    let mut board = Board::new();
    for tick in 0..3 {
        assert_eq!(tree.tick(&mut board, tick as f64 * 0.1), Status::Running);
    }
    assert_eq!(
        board.take_log(),
        log(&["tick Work", "tick Work", "tick Work"])
    );
    board.guard_ok = false;
    assert_eq!(tree.tick(&mut board, 0.3), Status::Failure);
    assert_eq!(board.take_log(), log(&["halt Work"]));
    assert_eq!(tree.status_of("Work"), Some(NodeStatus::Idle));
    assert_eq!(tree.status_of("GuardOk"), Some(NodeStatus::Failure));
    // Not halted twice while the guard stays false.
    assert_eq!(tree.tick(&mut board, 0.4), Status::Failure);
    assert!(board.take_log().is_empty());
}

#[test]
fn reactive_fallback_preempts_the_running_lower_branch_and_halts_it_exactly_once() {
    let mut tree = Tree::new(Node::reactive_fallback(
        "Priorities",
        vec![
            Node::reactive_sequence(
                "Urgent",
                vec![
                    Node::condition("IsUrgent", |b: &Board| b.urgent),
                    Recorder::forever("HandleUrgent"),
                ],
            ),
            Recorder::forever("Routine"),
        ],
    ));
    let mut board = Board::new();
    tree.tick(&mut board, 0.0);
    tree.tick(&mut board, 0.1);
    assert_eq!(board.take_log(), log(&["tick Routine", "tick Routine"]));
    board.urgent = true;
    assert_eq!(tree.tick(&mut board, 0.2), Status::Running);
    // The branch taking over is ticked first, then the preempted one is halted (as in BT.CPP).
    assert_eq!(
        board.take_log(),
        log(&["tick HandleUrgent", "halt Routine"])
    );
    tree.tick(&mut board, 0.3);
    assert_eq!(board.take_log(), log(&["tick HandleUrgent"]));
    assert_eq!(tree.tip(), Some("HandleUrgent"));
    board.urgent = false;
    tree.tick(&mut board, 0.4);
    // The guard fails, so the urgent action is halted before the routine restarts afresh.
    assert_eq!(
        board.take_log(),
        log(&["halt HandleUrgent", "tick Routine"])
    );
    assert_eq!(tree.tip(), Some("Routine"));
}

#[test]
fn finished_actions_are_never_halted() {
    let mut tree = Tree::new(Node::reactive_fallback(
        "Root",
        vec![
            Node::reactive_sequence(
                "Urgent",
                vec![
                    Node::condition("IsUrgent", |b: &Board| b.urgent),
                    Recorder::forever("HandleUrgent"),
                ],
            ),
            Recorder::node("Quick", 1, Status::Success),
        ],
    ));
    let mut board = Board::new();
    assert_eq!(tree.tick(&mut board, 0.0), Status::Success);
    board.urgent = true;
    tree.tick(&mut board, 0.1);
    assert_eq!(board.take_log(), log(&["tick Quick", "tick HandleUrgent"]));
    assert_eq!(tree.status_of("Quick"), Some(NodeStatus::Idle));
}

#[test]
fn memory_sequence_resumes_at_the_running_child_without_reticking_earlier_ones() {
    let mut tree = Tree::new(Node::sequence(
        "Steps",
        vec![
            Recorder::node("First", 1, Status::Success),
            Recorder::node("Second", 3, Status::Success),
            Recorder::node("Third", 1, Status::Success),
        ],
    ));
    let mut board = Board::new();
    assert_eq!(tree.tick(&mut board, 0.0), Status::Running);
    assert_eq!(tree.tick(&mut board, 0.1), Status::Running);
    assert_eq!(tree.status_of("First"), Some(NodeStatus::Success));
    assert_eq!(tree.status_of("Second"), Some(NodeStatus::Running));
    assert_eq!(tree.tick(&mut board, 0.2), Status::Success);
    assert_eq!(
        board.take_log(),
        log(&[
            "tick First",
            "tick Second",
            "tick Second",
            "tick Second",
            "tick Third"
        ])
    );
    // A finished sequence starts again from its first child.
    tree.tick(&mut board, 0.3);
    assert_eq!(board.take_log(), log(&["tick First", "tick Second"]));
    assert_eq!(tree.status_of("Third"), Some(NodeStatus::Idle));
}

#[test]
fn memory_sequence_that_is_preempted_restarts_from_its_first_child() {
    let mut tree = Tree::new(Node::reactive_sequence(
        "Guarded",
        vec![
            Node::condition("GuardOk", |b: &Board| b.guard_ok),
            Node::sequence(
                "Steps",
                vec![
                    Recorder::node("First", 1, Status::Success),
                    Recorder::forever("Second"),
                ],
            ),
        ],
    ));
    let mut board = Board::new();
    tree.tick(&mut board, 0.0);
    tree.tick(&mut board, 0.1);
    board.guard_ok = false;
    tree.tick(&mut board, 0.2);
    board.guard_ok = true;
    tree.tick(&mut board, 0.3);
    assert_eq!(
        board.take_log(),
        log(&[
            "tick First",
            "tick Second",
            "tick Second",
            "halt Second",
            "tick First",
            "tick Second"
        ])
    );
}

#[test]
fn memory_sequence_failure_resets_it() {
    let mut tree = Tree::new(Node::sequence(
        "Steps",
        vec![
            Recorder::node("First", 1, Status::Success),
            Recorder::node("Fails", 2, Status::Failure),
        ],
    ));
    let mut board = Board::new();
    assert_eq!(tree.tick(&mut board, 0.0), Status::Running);
    assert_eq!(tree.tick(&mut board, 0.1), Status::Failure);
    assert_eq!(tree.tick(&mut board, 0.2), Status::Running);
    assert_eq!(
        board.take_log(),
        log(&[
            "tick First",
            "tick Fails",
            "tick Fails",
            "tick First",
            "tick Fails"
        ])
    );
}

#[test]
fn memory_fallback_keeps_trying_the_running_child_without_rechecking_earlier_ones() {
    let mut tree = Tree::new(Node::fallback(
        "Options",
        vec![
            Recorder::node("PlanA", 1, Status::Failure),
            Recorder::node("PlanB", 2, Status::Success),
        ],
    ));
    let mut board = Board::new();
    assert_eq!(tree.tick(&mut board, 0.0), Status::Running);
    assert_eq!(tree.tick(&mut board, 0.1), Status::Success);
    assert_eq!(
        board.take_log(),
        log(&["tick PlanA", "tick PlanB", "tick PlanB"])
    );
}

#[test]
fn reactive_fallback_fails_only_when_every_child_fails() {
    let mut board = Board::new();
    let mut tree = Tree::new(Node::reactive_fallback(
        "Any",
        vec![
            Node::condition("No", |_: &Board| false),
            Node::condition("AlsoNo", |_: &Board| false),
        ],
    ));
    assert_eq!(tree.tick(&mut board, 0.0), Status::Failure);
    let mut tree = Tree::new(Node::reactive_fallback(
        "Any",
        vec![
            Node::condition("No", |_: &Board| false),
            Node::condition("Yes", |_: &Board| true),
        ],
    ));
    assert_eq!(tree.tick(&mut board, 0.0), Status::Success);
}

#[test]
fn empty_composites_answer_their_neutral_status() {
    let mut board = Board::new();
    assert_eq!(
        Tree::new(Node::<Board>::sequence("S", vec![])).tick(&mut board, 0.0),
        Status::Success
    );
    assert_eq!(
        Tree::new(Node::<Board>::reactive_fallback("F", vec![])).tick(&mut board, 0.0),
        Status::Failure
    );
}

#[test]
fn inverter_and_force_decorators_map_finished_answers_and_pass_running() {
    let mut board = Board::new();
    let cases = [
        (
            Node::inverter("Not", Node::condition("T", |_: &Board| true)),
            Status::Failure,
        ),
        (
            Node::inverter("Not", Node::condition("F", |_: &Board| false)),
            Status::Success,
        ),
        (
            Node::inverter("Not", Recorder::forever("Long")),
            Status::Running,
        ),
        (
            Node::force_success("Ok", Node::condition("F", |_: &Board| false)),
            Status::Success,
        ),
        (
            Node::force_success("Ok", Recorder::forever("Long")),
            Status::Running,
        ),
        (
            Node::force_failure("Bad", Node::condition("T", |_: &Board| true)),
            Status::Failure,
        ),
        (
            Node::force_failure("Bad", Recorder::forever("Long")),
            Status::Running,
        ),
    ];
    for (node, expected) in cases {
        let mut tree = Tree::new(node);
        assert_eq!(tree.tick(&mut board, 0.0), expected, "{}", tree.render());
    }
}

#[test]
fn timeout_fails_and_halts_its_child_once_the_limit_has_elapsed() {
    let mut tree = Tree::new(Node::timeout("Within2s", 2.0, Recorder::forever("Slow")));
    let mut board = Board::new();
    let answers: Vec<Status> = (0..=4)
        .map(|i| tree.tick(&mut board, 10.0 + i as f64 * 0.5))
        .collect();
    assert_eq!(
        answers,
        [
            Status::Running,
            Status::Running,
            Status::Running,
            Status::Running,
            Status::Failure
        ]
    );
    assert_eq!(
        board.take_log().last().map(String::as_str),
        Some("halt Slow")
    );
    // The next activation gets a fresh 2 s.
    assert_eq!(tree.tick(&mut board, 12.5), Status::Running);
    assert_eq!(tree.tick(&mut board, 14.0), Status::Running);
    assert_eq!(tree.tick(&mut board, 14.5), Status::Failure);
}

#[test]
fn timeout_passes_a_child_that_finishes_in_time() {
    let mut tree = Tree::new(Node::timeout(
        "Within2s",
        2.0,
        Recorder::node("Quick", 3, Status::Success),
    ));
    let mut board = Board::new();
    let answers: Vec<Status> = (0..3)
        .map(|i| tree.tick(&mut board, i as f64 * 0.5))
        .collect();
    assert_eq!(answers, [Status::Running, Status::Running, Status::Success]);
    assert!(!board.take_log().contains(&"halt Quick".to_string()));
}

#[test]
fn timeout_that_is_preempted_restarts_its_timer() {
    let mut tree = Tree::new(Node::reactive_sequence(
        "Guarded",
        vec![
            Node::condition("GuardOk", |b: &Board| b.guard_ok),
            Node::timeout("Within1s", 1.0, Recorder::forever("Slow")),
        ],
    ));
    let mut board = Board::new();
    tree.tick(&mut board, 0.0);
    tree.tick(&mut board, 0.9);
    board.guard_ok = false;
    tree.tick(&mut board, 1.0);
    board.guard_ok = true;
    assert_eq!(tree.tick(&mut board, 1.5), Status::Running);
    assert_eq!(tree.tick(&mut board, 2.4), Status::Running);
    assert_eq!(tree.tick(&mut board, 2.5), Status::Failure);
}

#[test]
fn retry_restarts_a_failing_child_until_the_attempts_are_used_up() {
    let mut tree = Tree::new(Node::retry(
        "ThreeTimes",
        3,
        Recorder::node("Flaky", 1, Status::Failure),
    ));
    let mut board = Board::new();
    let answers: Vec<Status> = (0..4).map(|i| tree.tick(&mut board, i as f64)).collect();
    assert_eq!(
        answers,
        [
            Status::Running,
            Status::Running,
            Status::Failure,
            Status::Running
        ]
    );
    assert_eq!(board.take_log().len(), 4);
}

#[test]
fn retry_succeeds_as_soon_as_the_child_does_and_then_starts_counting_afresh() {
    let mut succeed_on = vec![false, true, false, false, true];
    succeed_on.reverse();
    let mut tree = Tree::new(Node::retry(
        "TwoTimes",
        2,
        Node::action_fn("Try", move |_: &mut Board, _| {
            Status::from_bool(succeed_on.pop().unwrap_or(false))
        }),
    ));
    let mut board = Board::new();
    let answers: Vec<Status> = (0..5).map(|i| tree.tick(&mut board, i as f64)).collect();
    assert_eq!(
        answers,
        [
            Status::Running,
            Status::Success,
            Status::Running,
            Status::Failure,
            Status::Success
        ]
    );
}

#[test]
fn retry_of_zero_attempts_still_runs_once() {
    let mut tree = Tree::new(Node::retry(
        "Zero",
        0,
        Node::condition("F", |_: &Board| false),
    ));
    assert_eq!(tree.tick(&mut Board::new(), 0.0), Status::Failure);
}

fn latched_leak_tree() -> Tree<Board> {
    Tree::new(Node::latch(
        "NoLeakLatch",
        Node::condition("NoLeak", |b: &Board| !b.leak),
    ))
}

#[test]
fn latch_stays_failed_after_the_fault_clears_until_reset() {
    let mut tree = latched_leak_tree();
    let mut board = Board::new();
    assert_eq!(tree.tick(&mut board, 0.0), Status::Success);
    board.leak = true;
    assert_eq!(tree.tick(&mut board, 0.1), Status::Failure);
    board.leak = false;
    for i in 2..10 {
        assert_eq!(tree.tick(&mut board, i as f64 * 0.1), Status::Failure);
    }
    assert_eq!(
        tree.status_of("NoLeak"),
        Some(NodeStatus::Idle),
        "the latched child is not ticked"
    );
    tree.halt(&mut board);
    assert_eq!(
        tree.tick(&mut board, 1.0),
        Status::Failure,
        "halting does not clear a latch"
    );
    assert!(tree.reset_latch("NoLeakLatch"));
    assert!(!tree.reset_latch("NoSuchLatch"));
    assert_eq!(tree.tick(&mut board, 1.1), Status::Success);
}

#[test]
fn latch_until_clears_itself_when_the_context_says_so() {
    let mut tree = Tree::new(Node::latch_until(
        "NoLeakLatch",
        |b: &Board| b.cleared,
        Node::condition("NoLeak", |b: &Board| !b.leak),
    ));
    let mut board = Board::new();
    board.leak = true;
    assert_eq!(tree.tick(&mut board, 0.0), Status::Failure);
    board.leak = false;
    assert_eq!(tree.tick(&mut board, 0.1), Status::Failure);
    board.cleared = true;
    assert_eq!(tree.tick(&mut board, 0.2), Status::Success);
}

/// SAM's shape: root sequence of a safety fallback (latched checks, else emergency surface) and
/// the run branch.
fn safety_tree() -> Tree<Board> {
    Tree::new(Node::reactive_sequence(
        "Root",
        vec![
            Node::reactive_fallback(
                "Safety",
                vec![
                    Node::latch(
                        "SafetyLatch",
                        Node::condition("NoLeak", |b: &Board| !b.leak),
                    ),
                    Recorder::forever("EmergencySurface"),
                ],
            ),
            Node::sequence(
                "Run",
                vec![
                    Recorder::node("Dive", 2, Status::Success),
                    Recorder::forever("FollowLine"),
                ],
            ),
        ],
    ))
}

#[test]
fn a_leak_preempts_the_running_mission_and_the_emergency_stays_until_the_latch_is_reset() {
    let mut tree = safety_tree();
    let mut board = Board::new();
    for i in 0..4 {
        tree.tick(&mut board, i as f64 * 0.1);
    }
    assert_eq!(tree.tip(), Some("FollowLine"));
    board.take_log();
    board.leak = true;
    assert_eq!(tree.tick(&mut board, 0.4), Status::Running);
    assert_eq!(
        board.take_log(),
        log(&["tick EmergencySurface", "halt FollowLine"])
    );
    assert_eq!(tree.tip(), Some("EmergencySurface"));
    assert_eq!(tree.status_of("Run"), Some(NodeStatus::Idle));
    board.leak = false;
    for i in 5..20 {
        tree.tick(&mut board, i as f64 * 0.1);
        assert_eq!(tree.tip(), Some("EmergencySurface"));
    }
    assert!(!board
        .take_log()
        .iter()
        .any(|l| l.contains("Dive") || l.contains("FollowLine")));
    tree.reset_latch("SafetyLatch");
    tree.tick(&mut board, 2.0);
    assert_eq!(
        board.take_log(),
        log(&["halt EmergencySurface", "tick Dive"])
    );
}

#[test]
fn snapshot_lists_every_node_depth_first_with_this_ticks_statuses() {
    let mut tree = safety_tree();
    let mut board = Board::new();
    let before: Vec<NodeStatus> = tree.snapshot().iter().map(|n| n.status).collect();
    assert!(before.iter().all(|s| *s == NodeStatus::Idle));
    tree.tick(&mut board, 0.0);
    let snapshot: Vec<(String, usize, NodeStatus)> = tree
        .snapshot()
        .into_iter()
        .map(|n| (n.name, n.depth, n.status))
        .collect();
    let expected = [
        ("Root", 0, NodeStatus::Running),
        ("Safety", 1, NodeStatus::Success),
        ("SafetyLatch", 2, NodeStatus::Success),
        ("NoLeak", 3, NodeStatus::Success),
        ("EmergencySurface", 2, NodeStatus::Idle),
        ("Run", 1, NodeStatus::Running),
        ("Dive", 2, NodeStatus::Running),
        ("FollowLine", 2, NodeStatus::Idle),
    ];
    let expected: Vec<(String, usize, NodeStatus)> = expected
        .iter()
        .map(|(n, d, s)| (n.to_string(), *d, *s))
        .collect();
    assert_eq!(snapshot, expected);
    let message = tree.snapshot_message("sam-1", 12.5);
    assert_eq!(message.vehicle_id, "sam-1");
    assert_eq!(message.nodes.len(), 8);
    assert_eq!(message.time_unix_s, 12.5);
}

#[test]
fn render_indents_children_under_their_parent() {
    let mut tree = safety_tree();
    tree.tick(&mut Board::new(), 0.0);
    let text = tree.render();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "Root (reactive sequence): RUNNING");
    assert_eq!(lines[3], "      NoLeak (condition): success");
    assert_eq!(lines[6], "    Dive (action): RUNNING");
    assert_eq!(lines.len(), 8);
}

#[test]
fn tip_is_none_when_the_root_is_not_running() {
    let mut tree = Tree::new(Node::condition("Yes", |_: &Board| true));
    assert_eq!(tree.tip(), None);
    tree.tick(&mut Board::new(), 0.0);
    assert_eq!(tree.tip(), None);
    assert_eq!(tree.last_status(), Some(Status::Success));
    assert_eq!(tree.ticks(), 1);
}

#[test]
fn halting_the_tree_halts_the_running_actions_and_idles_every_node() {
    let mut tree = safety_tree();
    let mut board = Board::new();
    tree.tick(&mut board, 0.0);
    board.take_log();
    tree.halt(&mut board);
    assert_eq!(board.take_log(), log(&["halt Dive"]));
    assert!(tree.snapshot().iter().all(|n| n.status == NodeStatus::Idle));
    assert_eq!(tree.last_status(), None);
}

#[test]
fn the_same_inputs_give_the_same_snapshots() {
    let run = || {
        let mut tree = safety_tree();
        let mut board = Board::new();
        let mut snapshots = Vec::new();
        for i in 0..30 {
            board.leak = i == 17;
            if i == 25 {
                tree.reset_latch("SafetyLatch");
            }
            tree.tick(&mut board, i as f64 * 0.1);
            snapshots.push(tree.snapshot());
        }
        (snapshots, board.log)
    };
    assert_eq!(run(), run());
}

#[test]
fn a_tree_can_move_into_the_shells_async_task() {
    fn assert_send<T: Send>(_: &T) {}
    assert_send(&safety_tree());
}

#[test]
fn duplicate_names_are_reported_so_published_snapshots_stay_unambiguous() {
    assert!(safety_tree().duplicate_names().is_empty());
    let tree = Tree::new(Node::reactive_sequence(
        "Root",
        vec![
            Recorder::forever("Work"),
            Node::inverter("Not", Recorder::forever("Work")),
        ],
    ));
    assert_eq!(tree.duplicate_names(), vec!["Work".to_string()]);
}
