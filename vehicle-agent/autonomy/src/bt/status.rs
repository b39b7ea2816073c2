//! The three answers a behaviour-tree node gives when ticked.
//! Pure data: no node logic lives here.

use protocol::NodeStatus;

/// What a node answers to one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// Not finished: tick again.
    Running,
    Success,
    Failure,
}

impl Status {
    /// True for `Success` and `Failure`: the node has finished this activation.
    pub fn is_done(self) -> bool {
        !matches!(self, Status::Running)
    }

    /// `Success` when `ok`, else `Failure`.
    pub fn from_bool(ok: bool) -> Self {
        if ok {
            Status::Success
        } else {
            Status::Failure
        }
    }
}

impl From<Status> for NodeStatus {
    fn from(status: Status) -> Self {
        match status {
            Status::Running => NodeStatus::Running,
            Status::Success => NodeStatus::Success,
            Status::Failure => NodeStatus::Failure,
        }
    }
}
