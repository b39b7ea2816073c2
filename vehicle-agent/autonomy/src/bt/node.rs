//! Behaviour-tree nodes (actions, conditions, sequences, fallbacks, decorators) and the rules by
//! which each is ticked and halted. Nodes see the world only through the context `C` and time only
//! as the `t_s` passed in; they never read a clock or do IO.

use protocol::NodeStatus;

use super::status::Status;

/// A leaf that does something over one or more ticks.
///
/// `tick` is called once per tree tick while the action is part of the active path. `halt` is
/// called when an action that last answered `Running` stops being ticked (preempted by a
/// higher-priority branch, its guard failed, a timeout fired, or the tree was halted): release
/// what the action holds. Note the order within one tick, the same as BehaviorTree.CPP: a branch
/// that takes over is ticked *before* the branch it replaces is halted, so `halt` must not write
/// commands that the new owner may already have written for this tick.
pub trait Action<C> {
    /// Advance the action at time `t_s`.
    fn tick(&mut self, ctx: &mut C, t_s: f64) -> Status;
    /// Stop a running action; it will start afresh if ticked again.
    fn halt(&mut self, _ctx: &mut C) {}
}

/// An [`Action`] made from a closure, for actions with no halt behaviour.
pub struct FnAction<F>(pub F);

impl<C, F: FnMut(&mut C, f64) -> Status> Action<C> for FnAction<F> {
    fn tick(&mut self, ctx: &mut C, t_s: f64) -> Status {
        (self.0)(ctx, t_s)
    }
}

/// Predicates and actions are `Send` so a tree can live in the shell's async task.
type Predicate<C> = Box<dyn Fn(&C) -> bool + Send + Sync>;

/// What a node is; the behaviour lives in [`Node::tick`].
pub(crate) enum Kind<C> {
    Action(Box<dyn Action<C> + Send>),
    Condition(Predicate<C>),
    Sequence {
        children: Vec<Node<C>>,
        memory: bool,
        current: usize,
    },
    Fallback {
        children: Vec<Node<C>>,
        memory: bool,
        current: usize,
    },
    Decorator {
        child: Box<Node<C>>,
        decorator: Decorator<C>,
    },
}

/// The decorators, with the state each keeps between ticks.
pub(crate) enum Decorator<C> {
    Inverter,
    ForceSuccess,
    ForceFailure,
    Timeout {
        limit_s: f64,
        started_s: Option<f64>,
    },
    Retry {
        attempts: u32,
        failures: u32,
    },
    Latch {
        latched: bool,
        reset_when: Option<Predicate<C>>,
    },
}

/// One node of a behaviour tree: a name (shown in snapshots and telemetry), what it is, and the
/// status it answered on its latest tick (`Idle` when it was not part of the latest evaluation).
///
/// Composite semantics (stated once, here):
/// - `reactive_sequence`: every tick starts again at the first child, so guards placed first are
///   re-checked every tick; the first child that does not succeed ends the tick, and any later
///   child that was running is halted. Put conditions first and at most one long action.
/// - `sequence` (with memory): resumes at the child that was running; children that already
///   succeeded are not re-ticked until the sequence finishes, fails or is halted.
/// - `reactive_fallback`: every tick starts again at the first (highest-priority) child; the first
///   child that does not fail ends the tick, and any lower-priority child that was running is
///   halted (preemption).
/// - `fallback` (with memory): resumes at the child that was running.
///
/// A node that its parent stops ticking is reset: if it was running it is halted (running actions
/// below it get [`Action::halt`]), decorator timers and counters clear, and its status is `Idle`.
pub struct Node<C> {
    pub(crate) name: String,
    pub(crate) kind: Kind<C>,
    pub(crate) status: NodeStatus,
}

impl<C> Node<C> {
    fn new(name: impl Into<String>, kind: Kind<C>) -> Self {
        Self {
            name: name.into(),
            kind,
            status: NodeStatus::Idle,
        }
    }

    /// A leaf running `action`.
    pub fn action(name: impl Into<String>, action: impl Action<C> + Send + 'static) -> Self {
        Self::new(name, Kind::Action(Box::new(action)))
    }

    /// A leaf running a closure as an action with no halt behaviour.
    pub fn action_fn(
        name: impl Into<String>,
        f: impl FnMut(&mut C, f64) -> Status + Send + 'static,
    ) -> Self {
        Self::action(name, FnAction(f))
    }

    /// A leaf that succeeds when `predicate` holds on the context, else fails; never running.
    pub fn condition(
        name: impl Into<String>,
        predicate: impl Fn(&C) -> bool + Send + Sync + 'static,
    ) -> Self {
        Self::new(name, Kind::Condition(Box::new(predicate)))
    }

    /// Sequence that re-checks every child from the first on every tick.
    pub fn reactive_sequence(name: impl Into<String>, children: Vec<Node<C>>) -> Self {
        Self::new(
            name,
            Kind::Sequence {
                children,
                memory: false,
                current: 0,
            },
        )
    }

    /// Sequence that remembers which child was running and resumes there.
    pub fn sequence(name: impl Into<String>, children: Vec<Node<C>>) -> Self {
        Self::new(
            name,
            Kind::Sequence {
                children,
                memory: true,
                current: 0,
            },
        )
    }

    /// Fallback (selector) that re-tries higher-priority children on every tick, preempting.
    pub fn reactive_fallback(name: impl Into<String>, children: Vec<Node<C>>) -> Self {
        Self::new(
            name,
            Kind::Fallback {
                children,
                memory: false,
                current: 0,
            },
        )
    }

    /// Fallback that remembers which child was running and resumes there.
    pub fn fallback(name: impl Into<String>, children: Vec<Node<C>>) -> Self {
        Self::new(
            name,
            Kind::Fallback {
                children,
                memory: true,
                current: 0,
            },
        )
    }

    fn decorate(name: impl Into<String>, child: Node<C>, decorator: Decorator<C>) -> Self {
        Self::new(
            name,
            Kind::Decorator {
                child: Box::new(child),
                decorator,
            },
        )
    }

    /// Swaps the child's success and failure; running passes through.
    pub fn inverter(name: impl Into<String>, child: Node<C>) -> Self {
        Self::decorate(name, child, Decorator::Inverter)
    }

    /// Turns the child's failure into success.
    pub fn force_success(name: impl Into<String>, child: Node<C>) -> Self {
        Self::decorate(name, child, Decorator::ForceSuccess)
    }

    /// Turns the child's success into failure.
    pub fn force_failure(name: impl Into<String>, child: Node<C>) -> Self {
        Self::decorate(name, child, Decorator::ForceFailure)
    }

    /// Fails and halts the child once it has been running for `limit_s` (measured from the
    /// decorator's first tick in this activation, with the `t_s` values passed in).
    /// A limit that is not finite never fires.
    pub fn timeout(name: impl Into<String>, limit_s: f64, child: Node<C>) -> Self {
        Self::decorate(
            name,
            child,
            Decorator::Timeout {
                limit_s,
                started_s: None,
            },
        )
    }

    /// Runs the child up to `attempts` times (at least once): after a failure it answers
    /// `Running` and restarts the child on the next tick; fails after the last failed attempt.
    pub fn retry(name: impl Into<String>, attempts: u32, child: Node<C>) -> Self {
        Self::decorate(
            name,
            child,
            Decorator::Retry {
                attempts: attempts.max(1),
                failures: 0,
            },
        )
    }

    /// Passes the child's answers through until the child fails; from then on answers `Failure`
    /// without ticking the child, until reset by [`super::Tree::reset_latch`]. Halting does not
    /// clear it. Used for the emergency latch.
    pub fn latch(name: impl Into<String>, child: Node<C>) -> Self {
        Self::decorate(
            name,
            child,
            Decorator::Latch {
                latched: false,
                reset_when: None,
            },
        )
    }

    /// A [`Node::latch`] that also clears itself on the first tick where `reset_when` holds
    /// (e.g. the operator's clear-emergency recorded in the context).
    pub fn latch_until(
        name: impl Into<String>,
        reset_when: impl Fn(&C) -> bool + Send + Sync + 'static,
        child: Node<C>,
    ) -> Self {
        Self::decorate(
            name,
            child,
            Decorator::Latch {
                latched: false,
                reset_when: Some(Box::new(reset_when)),
            },
        )
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The status answered on the latest tick, `Idle` if the node was not evaluated.
    pub fn status(&self) -> NodeStatus {
        self.status
    }

    /// A short word for the node's kind, for rendering.
    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            Kind::Action(_) => "action",
            Kind::Condition(_) => "condition",
            Kind::Sequence { memory: false, .. } => "reactive sequence",
            Kind::Sequence { memory: true, .. } => "sequence",
            Kind::Fallback { memory: false, .. } => "reactive fallback",
            Kind::Fallback { memory: true, .. } => "fallback",
            Kind::Decorator { decorator, .. } => match decorator {
                Decorator::Inverter => "inverter",
                Decorator::ForceSuccess => "force success",
                Decorator::ForceFailure => "force failure",
                Decorator::Timeout { .. } => "timeout",
                Decorator::Retry { .. } => "retry",
                Decorator::Latch { .. } => "latch",
            },
        }
    }

    /// The node's children, in order.
    pub fn children(&self) -> Vec<&Node<C>> {
        match &self.kind {
            Kind::Action(_) | Kind::Condition(_) => Vec::new(),
            Kind::Sequence { children, .. } | Kind::Fallback { children, .. } => {
                children.iter().collect()
            }
            Kind::Decorator { child, .. } => vec![child.as_ref()],
        }
    }

    pub(crate) fn children_mut(&mut self) -> Vec<&mut Node<C>> {
        match &mut self.kind {
            Kind::Action(_) | Kind::Condition(_) => Vec::new(),
            Kind::Sequence { children, .. } | Kind::Fallback { children, .. } => {
                children.iter_mut().collect()
            }
            Kind::Decorator { child, .. } => vec![child.as_mut()],
        }
    }

    /// Tick this node at `t_s`; records and returns its answer.
    pub(crate) fn tick(&mut self, ctx: &mut C, t_s: f64) -> Status {
        let was_running = self.status == NodeStatus::Running;
        let status = match &mut self.kind {
            Kind::Action(action) => action.tick(ctx, t_s),
            Kind::Condition(predicate) => Status::from_bool(predicate(&*ctx)),
            Kind::Sequence {
                children,
                memory,
                current,
            } => tick_composite(
                children,
                *memory,
                current,
                was_running,
                Status::Success,
                ctx,
                t_s,
            ),
            Kind::Fallback {
                children,
                memory,
                current,
            } => tick_composite(
                children,
                *memory,
                current,
                was_running,
                Status::Failure,
                ctx,
                t_s,
            ),
            Kind::Decorator { child, decorator } => {
                tick_decorator(child, decorator, was_running, ctx, t_s)
            }
        };
        self.status = status.into();
        status
    }

    /// Take the node out of the active path: halt it if running, clear timers, counters and
    /// memory (latches stay latched), and mark the whole subtree `Idle`.
    pub(crate) fn reset(&mut self, ctx: &mut C) {
        let was_running = self.status == NodeStatus::Running;
        match &mut self.kind {
            Kind::Action(action) => {
                if was_running {
                    action.halt(ctx);
                }
            }
            Kind::Condition(_) => {}
            Kind::Sequence {
                children, current, ..
            }
            | Kind::Fallback {
                children, current, ..
            } => {
                *current = 0;
                for child in children.iter_mut() {
                    child.reset(ctx);
                }
            }
            Kind::Decorator { child, decorator } => {
                match decorator {
                    Decorator::Timeout { started_s, .. } => *started_s = None,
                    Decorator::Retry { failures, .. } => *failures = 0,
                    Decorator::Inverter
                    | Decorator::ForceSuccess
                    | Decorator::ForceFailure
                    | Decorator::Latch { .. } => {}
                }
                child.reset(ctx);
            }
        }
        self.status = NodeStatus::Idle;
    }

    /// Clear a latch decorator; false if this node is not a latch.
    pub(crate) fn clear_latch(&mut self) -> bool {
        match &mut self.kind {
            Kind::Decorator {
                decorator: Decorator::Latch { latched, .. },
                ..
            } => {
                *latched = false;
                true
            }
            _ => false,
        }
    }
}

/// Sequence and fallback share one loop: a sequence continues past `Success`, a fallback past
/// `Failure` (`pass`); the first other answer ends the tick.
fn tick_composite<C>(
    children: &mut [Node<C>],
    memory: bool,
    current: &mut usize,
    was_running: bool,
    pass: Status,
    ctx: &mut C,
    t_s: f64,
) -> Status {
    let first = if memory && was_running {
        (*current).min(children.len())
    } else {
        0
    };
    if memory && !was_running {
        // A fresh activation: forget the statuses of the previous one.
        for child in children.iter_mut() {
            child.reset(ctx);
        }
    }
    for index in first..children.len() {
        let status = children[index].tick(ctx, t_s);
        if status != pass {
            for later in children[index + 1..].iter_mut() {
                later.reset(ctx);
            }
            *current = if status == Status::Running { index } else { 0 };
            return status;
        }
    }
    *current = 0;
    pass
}

fn tick_decorator<C>(
    child: &mut Node<C>,
    decorator: &mut Decorator<C>,
    was_running: bool,
    ctx: &mut C,
    t_s: f64,
) -> Status {
    match decorator {
        Decorator::Inverter => match child.tick(ctx, t_s) {
            Status::Success => Status::Failure,
            Status::Failure => Status::Success,
            Status::Running => Status::Running,
        },
        Decorator::ForceSuccess => match child.tick(ctx, t_s) {
            Status::Running => Status::Running,
            Status::Success | Status::Failure => Status::Success,
        },
        Decorator::ForceFailure => match child.tick(ctx, t_s) {
            Status::Running => Status::Running,
            Status::Success | Status::Failure => Status::Failure,
        },
        Decorator::Timeout { limit_s, started_s } => {
            let start_s = match (was_running, *started_s) {
                (true, Some(start_s)) => start_s,
                _ => t_s,
            };
            if t_s - start_s >= *limit_s {
                *started_s = None;
                child.reset(ctx);
                return Status::Failure;
            }
            let status = child.tick(ctx, t_s);
            *started_s = if status == Status::Running {
                Some(start_s)
            } else {
                None
            };
            status
        }
        Decorator::Retry { attempts, failures } => {
            if !was_running {
                *failures = 0;
            }
            match child.tick(ctx, t_s) {
                Status::Running => Status::Running,
                Status::Success => {
                    *failures = 0;
                    Status::Success
                }
                Status::Failure => {
                    *failures += 1;
                    if *failures >= *attempts {
                        *failures = 0;
                        Status::Failure
                    } else {
                        Status::Running
                    }
                }
            }
        }
        Decorator::Latch {
            latched,
            reset_when,
        } => {
            if *latched && reset_when.as_ref().is_some_and(|reset| reset(&*ctx)) {
                *latched = false;
            }
            if *latched {
                child.reset(ctx);
                return Status::Failure;
            }
            let status = child.tick(ctx, t_s);
            if status == Status::Failure {
                *latched = true;
            }
            status
        }
    }
}
