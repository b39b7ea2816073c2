//! Behaviour-tree engine: actions, conditions, reactive and memory sequences and fallbacks,
//! decorators (inverter, timeout, retry, force success/failure, latch), snapshots and a tick clock.
//! Generic over the context `C`; it never reads a clock, sleeps, spawns or does IO: time is `t_s`.
//!
//! Build a tree from [`Node`] constructors, wrap it in a [`Tree`], and on every tick the
//! [`TickClock`] says is due call [`Tree::tick`]; publish [`Tree::snapshot_message`] and put
//! [`Tree::tip`] in telemetry. Halting rules are on [`Node`] and [`Action`].

mod clock;
mod node;
mod status;
mod tree;

pub use clock::{ClockError, TickClock};
pub use node::{Action, FnAction, Node};
pub use status::Status;
pub use tree::Tree;
