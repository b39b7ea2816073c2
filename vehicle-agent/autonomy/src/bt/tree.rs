//! A behaviour tree: the root node, ticking it, halting it, and showing it (snapshot for
//! publishing, indented text for people, the running "tip" for telemetry). No clock, no IO.

use std::fmt::Write as _;

use protocol::{BtNode, BtSnapshot, NodeStatus};

use super::node::Node;
use super::status::Status;

/// A behaviour tree over the context (blackboard) type `C`.
pub struct Tree<C> {
    root: Node<C>,
    ticks: u64,
    last_status: Option<Status>,
}

impl<C> Tree<C> {
    /// A tree with `root` at the top; nothing is ticked yet (every node `Idle`).
    pub fn new(root: Node<C>) -> Self {
        Self {
            root,
            ticks: 0,
            last_status: None,
        }
    }

    /// Tick the whole tree once at `t_s` and return the root's answer. A finished root starts
    /// afresh on the next tick.
    pub fn tick(&mut self, ctx: &mut C, t_s: f64) -> Status {
        let status = self.root.tick(ctx, t_s);
        self.ticks += 1;
        self.last_status = Some(status);
        status
    }

    /// Halt everything that is running (actions get [`super::Action::halt`]) and mark every node
    /// `Idle`; latches stay latched. Use when the tree is switched off.
    pub fn halt(&mut self, ctx: &mut C) {
        self.root.reset(ctx);
        self.last_status = None;
    }

    /// Clear every latch decorator named `name`; false when there is none.
    pub fn reset_latch(&mut self, name: &str) -> bool {
        let mut found = false;
        visit_mut(&mut self.root, &mut |node| {
            if node.name == name && node.clear_latch() {
                found = true;
            }
        });
        found
    }

    /// How many times the tree has been ticked.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// The root's answer to the latest tick, `None` before the first tick or after a halt.
    pub fn last_status(&self) -> Option<Status> {
        self.last_status
    }

    /// The root node, to walk the tree.
    pub fn root(&self) -> &Node<C> {
        &self.root
    }

    /// The latest status of the first node (depth-first) named `name`.
    pub fn status_of(&self, name: &str) -> Option<NodeStatus> {
        let mut found = None;
        visit(&self.root, 0, &mut |node, _| {
            if found.is_none() && node.name == name {
                found = Some(node.status);
            }
        });
        found
    }

    /// Names used by more than one node, sorted. Snapshot readers key nodes by name, so a
    /// tree meant for publishing should have none (check it in a test).
    pub fn duplicate_names(&self) -> Vec<String> {
        let mut seen = std::collections::BTreeMap::new();
        visit(&self.root, 0, &mut |node, _| {
            *seen.entry(node.name.clone()).or_insert(0usize) += 1
        });
        seen.into_iter()
            .filter(|(_, count)| *count > 1)
            .map(|(name, _)| name)
            .collect()
    }

    /// Every node in depth-first order with its depth (root 0) and latest status.
    pub fn snapshot(&self) -> Vec<BtNode> {
        let mut nodes = Vec::new();
        visit(&self.root, 0, &mut |node, depth| {
            nodes.push(BtNode {
                name: node.name.clone(),
                depth,
                status: node.status,
            });
        });
        nodes
    }

    /// The snapshot as the `kelpie/v/{id}/bt` message.
    pub fn snapshot_message(&self, vehicle_id: &str, time_unix_s: f64) -> BtSnapshot {
        BtSnapshot {
            vehicle_id: vehicle_id.to_string(),
            time_unix_s,
            nodes: self.snapshot(),
        }
    }

    /// The name of the deepest running node on the running path from the root, for telemetry's
    /// `bt_tip`; `None` when the root is not running.
    pub fn tip(&self) -> Option<&str> {
        let mut node = &self.root;
        if node.status != NodeStatus::Running {
            return None;
        }
        while let Some(child) = node
            .children()
            .into_iter()
            .find(|c| c.status == NodeStatus::Running)
        {
            node = child;
        }
        Some(&node.name)
    }

    /// The tree as indented text, one node a line: `name (kind): status`.
    pub fn render(&self) -> String {
        let mut text = String::new();
        visit(&self.root, 0, &mut |node, depth| {
            let status = match node.status {
                NodeStatus::Idle => "idle",
                NodeStatus::Running => "RUNNING",
                NodeStatus::Success => "success",
                NodeStatus::Failure => "FAILURE",
            };
            let _ = writeln!(
                text,
                "{:indent$}{} ({}): {}",
                "",
                node.name,
                node.kind_name(),
                status,
                indent = 2 * depth
            );
        });
        text
    }
}

fn visit<C>(node: &Node<C>, depth: usize, f: &mut impl FnMut(&Node<C>, usize)) {
    f(node, depth);
    for child in node.children() {
        visit(child, depth + 1, f);
    }
}

fn visit_mut<C>(node: &mut Node<C>, f: &mut impl FnMut(&mut Node<C>)) {
    f(node);
    for child in node.children_mut() {
        visit_mut(child, f);
    }
}
