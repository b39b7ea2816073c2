//! Kelpie's protocol in IMC terms: the IMC address a vehicle id maps to ([`address`]), a mission
//! status as Neptus's PlanControlState, and the label of a plan point as a maneuver id.
//!
//! Shared by the vehicle's mission log (`vehicle-agent`'s logbook) and the shore's Neptus bridge
//! (`gateway`), so the two say the same thing in IMC. It knows `protocol` and `imc` and nothing of
//! either side's insides: pure functions, no IO.

pub mod address;

use imc::{PlanControlState, PlanOutcome, PlanState};
use protocol::{MissionState, MissionStatus, PlanPoint, Side};

/// The label of a point in a plan, used as PlanControlState's `man_id` when the plan has no IMC
/// maneuver ids of its own: `wp-3`, `line-2-port`, or the phase's name.
pub fn plan_point_label(point: &PlanPoint) -> String {
    match point {
        PlanPoint::Waypoint { leg, .. } => format!("wp-{leg}"),
        PlanPoint::Line { line, side, .. } => format!(
            "line-{line}-{}",
            match side {
                Side::Port => "port",
                Side::Starboard => "starboard",
            }
        ),
        PlanPoint::Phase { name } => name.clone(),
    }
}

/// PlanControlState of a mission status; `previous` is the outcome last reported, kept until a
/// plan ends again.
pub fn plan_control_state(status: &MissionStatus, previous: PlanOutcome) -> PlanControlState {
    let (state, last_outcome) = match status.state {
        MissionState::Running | MissionState::Paused => (PlanState::EXECUTING, previous),
        MissionState::Aborted => (PlanState::BLOCKED, PlanOutcome::FAILURE),
        MissionState::Stopped => (PlanState::READY, PlanOutcome::FAILURE),
        MissionState::Completed => (PlanState::READY, PlanOutcome::SUCCESS),
        MissionState::None | MissionState::Ready => (PlanState::READY, previous),
    };
    let executing = state == PlanState::EXECUTING;
    PlanControlState {
        state,
        plan_id: status.plan_id.clone().unwrap_or_default(),
        plan_eta: -1,
        plan_progress: if executing {
            (status.progress * 100.0) as f32
        } else {
            -1.0
        },
        man_id: match (&status.current, executing) {
            (Some(point), true) => plan_point_label(point),
            _ => String::new(),
        },
        man_type: 0,
        man_eta: -1,
        last_outcome,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(state: MissionState, progress: f64) -> MissionStatus {
        MissionStatus {
            vehicle_id: "sim-1".into(),
            time_unix_s: 0.0,
            plan_id: Some("survey".into()),
            revision: 1,
            hash: None,
            state,
            progress,
            current: Some(PlanPoint::Waypoint {
                leg: 1,
                along_m: 3.0,
            }),
            paused_at: None,
        }
    }

    #[test]
    fn a_running_plan_is_executing_with_its_progress_and_maneuver() {
        let s = plan_control_state(&status(MissionState::Running, 0.5), PlanOutcome::NONE);
        assert_eq!(s.state, PlanState::EXECUTING);
        assert_eq!(s.plan_id, "survey");
        assert_eq!(s.plan_progress, 50.0);
        assert_eq!(s.man_id, "wp-1");
    }

    #[test]
    fn an_ended_plan_is_ready_or_blocked_with_its_outcome() {
        let done = plan_control_state(&status(MissionState::Completed, 1.0), PlanOutcome::NONE);
        assert_eq!(
            (done.state, done.last_outcome),
            (PlanState::READY, PlanOutcome::SUCCESS)
        );
        assert_eq!((done.plan_progress, done.man_id.as_str()), (-1.0, ""));
        let aborted = plan_control_state(&status(MissionState::Aborted, 0.3), PlanOutcome::NONE);
        assert_eq!(
            (aborted.state, aborted.last_outcome),
            (PlanState::BLOCKED, PlanOutcome::FAILURE)
        );
    }

    #[test]
    fn plan_points_are_labelled_as_maneuvers() {
        let line = PlanPoint::Line {
            line: 2,
            side: Side::Port,
            along_m: 1.0,
        };
        assert_eq!(plan_point_label(&line), "line-2-port");
        let phase = PlanPoint::Phase {
            name: "survey".into(),
        };
        assert_eq!(plan_point_label(&phase), "survey");
    }
}
