//! Property: whatever the guards do, every action that was running and is no longer ticked is
//! halted exactly once in that same tick, no finished action is ever halted, and no action is
//! both ticked and halted in one tick. Checked over random guard schedules on a tree that mixes
//! every composite and decorator.

use std::collections::BTreeSet;

use autonomy::bt::{Action, Node, Status, Tree};
use proptest::prelude::*;
use protocol::NodeStatus;

#[derive(Debug, Clone, PartialEq)]
enum Event {
    Tick(&'static str, Status),
    Halt(&'static str),
}

#[derive(Default)]
struct Flags {
    guards: [bool; 4],
    events: Vec<Event>,
}

struct Probe {
    name: &'static str,
    ticks_to_finish: u32,
    result: Status,
    count: u32,
}

impl Action<Flags> for Probe {
    fn tick(&mut self, ctx: &mut Flags, _t_s: f64) -> Status {
        self.count += 1;
        let status = if self.count >= self.ticks_to_finish {
            self.count = 0;
            self.result
        } else {
            Status::Running
        };
        ctx.events.push(Event::Tick(self.name, status));
        status
    }

    fn halt(&mut self, ctx: &mut Flags) {
        self.count = 0;
        ctx.events.push(Event::Halt(self.name));
    }
}

const ACTIONS: [&str; 6] = ["a1", "b1", "b2", "b3", "c1", "c2"];

fn probe(index: usize, durations: &[u32; 6], successes: &[bool; 6]) -> Node<Flags> {
    let name = ACTIONS[index];
    let result = Status::from_bool(successes[index]);
    Node::action(
        name,
        Probe {
            name,
            ticks_to_finish: durations[index],
            result,
            count: 0,
        },
    )
}

fn mixed_tree(durations: &[u32; 6], successes: &[bool; 6]) -> Tree<Flags> {
    let p = |i| probe(i, durations, successes);
    Tree::new(Node::reactive_fallback(
        "Root",
        vec![
            Node::reactive_sequence(
                "A",
                vec![
                    Node::condition("g0", |f: &Flags| f.guards[0]),
                    Node::timeout("TA", 0.7, p(0)),
                ],
            ),
            Node::reactive_sequence(
                "B",
                vec![
                    Node::condition("g1", |f: &Flags| f.guards[1]),
                    Node::sequence(
                        "BS",
                        vec![
                            p(1),
                            Node::inverter("NotB2", p(2)),
                            Node::retry("RetryB3", 2, p(3)),
                        ],
                    ),
                ],
            ),
            Node::fallback(
                "C",
                vec![
                    Node::reactive_sequence(
                        "CS",
                        vec![Node::condition("g2", |f: &Flags| f.guards[2]), p(4)],
                    ),
                    Node::latch("L", Node::condition("g3", |f: &Flags| f.guards[3])),
                    p(5),
                ],
            ),
        ],
    ))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn running_actions_that_stop_being_ticked_are_halted_exactly_once(
        durations in prop::array::uniform6(1u32..5),
        successes in prop::array::uniform6(any::<bool>()),
        schedule in prop::collection::vec(prop::array::uniform4(prop::bool::weighted(0.6)), 1..80),
    ) {
        let mut tree = mixed_tree(&durations, &successes);
        let mut flags = Flags::default();
        let mut running: BTreeSet<&'static str> = BTreeSet::new();
        for (tick, guards) in schedule.iter().enumerate() {
            flags.guards = *guards;
            tree.tick(&mut flags, tick as f64 * 0.1);
            let events = std::mem::take(&mut flags.events);
            let mut ticked = BTreeSet::new();
            let mut halted = BTreeSet::new();
            let mut now_running = BTreeSet::new();
            for event in &events {
                match event {
                    Event::Tick(name, status) => {
                        prop_assert!(ticked.insert(*name), "{} ticked twice in tick {}", name, tick);
                        if *status == Status::Running {
                            now_running.insert(*name);
                        }
                    }
                    Event::Halt(name) => {
                        prop_assert!(halted.insert(*name), "{} halted twice in tick {}", name, tick);
                    }
                }
            }
            prop_assert!(ticked.is_disjoint(&halted), "tick {}: {:?}", tick, events);
            let expected_halts: BTreeSet<&'static str> = running.difference(&ticked).copied().collect();
            prop_assert_eq!(&halted, &expected_halts, "tick {}: {:?}", tick, events);
            let snapshot_running: BTreeSet<String> = tree
                .snapshot()
                .into_iter()
                .filter(|n| n.status == NodeStatus::Running && ACTIONS.contains(&n.name.as_str()))
                .map(|n| n.name)
                .collect();
            let expected: BTreeSet<String> = now_running.iter().map(|s| s.to_string()).collect();
            prop_assert_eq!(snapshot_running, expected);
            running = now_running;
        }
        let mut flags_after = Flags::default();
        tree.halt(&mut flags_after);
        let halted: BTreeSet<&'static str> = flags_after
            .events
            .iter()
            .map(|e| match e { Event::Halt(n) | Event::Tick(n, _) => *n })
            .collect();
        prop_assert_eq!(halted, running, "halting the tree halts exactly the running actions");
    }
}
