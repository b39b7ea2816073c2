//! The plan preview: the path a plan would be flown along, worked out by the vehicle's own
//! planning code. An inspection is the inspection state machine itself stepped against an ideal
//! follower of its own steering with no sidescan detections (so it flies the prior's lines); a
//! waypoint plan is the brain's waypoint run flown the same way. Pure: no clock, no sensors.

mod follower;
mod recorder;

use protocol::geo::LocalFrame;
use protocol::mission::validate;
use protocol::{
    LatLon, MissionPlan, PathFix, PathPiece, PathSegmentKind, PlanPoint, PlanPreview,
    PreviewRefusal, RefusalKind,
};

use crate::control::LosGuidance;
use crate::mission::{LocalPlan, LocalPoint, MissionConfig};
use hardware::pose::PoseEstimate;

use super::config::InspectionTuning;
use super::inspection::Inspection;
use super::perceive::Sidescan;
use super::waypoint_run::WaypointRun;
pub use follower::IdealFollower;
use recorder::{PathRecorder, PieceKey};

/// Longest flight a preview follows, s of vehicle time (longer than a full battery lasts).
pub const MAX_PREVIEW_S: f64 = 24.0 * 3600.0;

/// What the preview needs of the vehicle: its plan checks and frame, how it flies, where it is.
#[derive(Debug, Clone)]
pub struct Planner {
    pub mission: MissionConfig,
    pub tuning: InspectionTuning,
    /// The mission's tick, s (the behaviour tree's period).
    pub tick_s: f64,
    /// Where the vehicle is (its estimate): the plan starts here.
    pub start: PoseEstimate,
}

impl Planner {
    /// The path `plan` would be flown along from the start, or why there is none.
    pub fn preview(&self, plan: &MissionPlan) -> Result<PlanPreview, PreviewRefusal> {
        let valid =
            validate(plan, &self.mission.limits, self.mission.area.as_ref()).map_err(|e| {
                PreviewRefusal {
                    kind: RefusalKind::Invalid,
                    field: Some(e.field.clone()),
                    reason: e.to_string(),
                }
            })?;
        let start = PoseEstimate {
            depth_m: self.start.depth_m.max(0.0),
            u_mps: 0.0,
            v_mps: 0.0,
            cov_ne_m2: [[0.0; 2]; 2],
            ..self.start
        };
        let flight = match LocalPlan::new(&valid, &self.mission.frame) {
            LocalPlan::Inspection(inspection) => {
                let mut run = Inspection::new(inspection, self.tuning);
                let mut sss = Sidescan::new();
                self.fly(start, |t_s, pose| {
                    let step = run.step(t_s, pose, &mut sss);
                    let line = match step.point {
                        PlanPoint::Line { line, side, .. } => Some((line, side)),
                        _ => None,
                    };
                    let segment = run.segment();
                    let key = PieceKey {
                        segment,
                        line: line.filter(|_| segment == PathSegmentKind::Line),
                        leg: None,
                    };
                    Ok(Tick {
                        key,
                        steer: step.steer,
                        done: step.complete,
                    })
                })
            }
            LocalPlan::Waypoints(legs) => {
                let mut run = WaypointRun::for_legs(
                    &legs,
                    Some(valid.plan()),
                    LocalPoint::new(start.north_m, start.east_m),
                )
                .map_err(|e| invalid("waypoints", e.to_string()))?;
                let los = LosGuidance {
                    lookahead_m: self.tuning.lookahead_m,
                };
                let mut current = PlanPoint::Waypoint {
                    leg: 0,
                    along_m: 0.0,
                };
                let tuning = self.tuning;
                self.fly(start, |t_s, pose| {
                    let step = run
                        .step(t_s, pose, &current, &los, &tuning)
                        .map_err(|e| invalid("waypoints", e.to_string()))?;
                    let key = match &step.point {
                        None => PieceKey {
                            segment: PathSegmentKind::GpsFix,
                            line: None,
                            leg: None,
                        },
                        Some(PlanPoint::Waypoint { leg, .. }) => PieceKey {
                            segment: PathSegmentKind::Transit,
                            line: None,
                            leg: Some(*leg),
                        },
                        Some(_) => PieceKey {
                            segment: PathSegmentKind::Transit,
                            line: None,
                            leg: None,
                        },
                    };
                    if let Some(point) = step.point {
                        current = point;
                    }
                    // A hold with no end lasts until the operator moves the vehicle on: the
                    // path ends at its station.
                    let held_for_ever = step.on_station
                        && run
                            .executor()
                            .holds()
                            .get(leg_of(&current))
                            .copied()
                            .flatten()
                            .is_some_and(|h| h.duration_s.is_none());
                    Ok(Tick {
                        key,
                        steer: step.steer,
                        done: step.complete || held_for_ever,
                    })
                })
            }
        }?;
        Ok(self.to_message(plan, flight))
    }

    /// Step the mission (`tick`) and the ideal follower from `start` until the mission is done.
    fn fly(
        &self,
        start: PoseEstimate,
        mut tick: impl FnMut(f64, &PoseEstimate) -> Result<Tick, PreviewRefusal>,
    ) -> Result<Flight, PreviewRefusal> {
        let follower = IdealFollower {
            min_turn_radius_m: self.tuning.min_turn_radius_m,
        };
        let dt = self.tick_s;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid(
                "tick_s",
                format!("a tick of {dt} s cannot be stepped"),
            ));
        }
        let mut recorder = PathRecorder::new();
        let mut pose = start;
        let mut t_s = 0.0;
        loop {
            let step = tick(t_s, &pose)?;
            recorder.note(step.key, [pose.north_m, pose.east_m], pose.heading_rad);
            if step.done {
                break;
            }
            if t_s >= MAX_PREVIEW_S {
                return Err(PreviewRefusal {
                    kind: RefusalKind::TooLong,
                    field: None,
                    reason: format!(
                        "the plan does not finish within {} h of flight",
                        MAX_PREVIEW_S / 3600.0
                    ),
                });
            }
            pose = follower.advance(&pose, step.steer, dt);
            t_s += dt;
        }
        let (pieces, fixes, length_m) = recorder.finish();
        Ok(Flight {
            pieces,
            fixes,
            length_m,
            duration_s: t_s,
        })
    }

    fn to_message(&self, plan: &MissionPlan, flight: Flight) -> PlanPreview {
        let frame: &LocalFrame = &self.mission.frame;
        let geo = |p: &[f64; 2]| {
            let (lat, lon) = frame.to_geo(p[0], p[1]);
            LatLon { lat, lon }
        };
        PlanPreview {
            plan_id: plan.plan_id.clone(),
            hash: plan.content_hash(),
            length_m: flight.length_m,
            estimated_duration_s: flight.duration_s,
            pieces: flight
                .pieces
                .iter()
                .filter(|p| p.points.len() >= 2)
                .map(|p| PathPiece {
                    segment: p.key.segment,
                    line: p.key.line.map(|(l, _)| l),
                    side: p.key.line.map(|(_, s)| s),
                    leg: p.key.leg,
                    points: p.points.iter().map(geo).collect(),
                })
                .collect(),
            fixes: flight
                .fixes
                .iter()
                .map(|(name, p)| {
                    let g = geo(p);
                    PathFix {
                        name: name.clone(),
                        lat: g.lat,
                        lon: g.lon,
                    }
                })
                .collect(),
        }
    }
}

/// One tick of the mission as the preview records it.
struct Tick {
    key: PieceKey,
    steer: super::steer::Steer,
    done: bool,
}

/// A whole previewed flight in the local frame.
struct Flight {
    pieces: Vec<recorder::LocalPiece>,
    fixes: Vec<(String, [f64; 2])>,
    length_m: f64,
    duration_s: f64,
}

fn invalid(field: &str, reason: String) -> PreviewRefusal {
    PreviewRefusal {
        kind: RefusalKind::Invalid,
        field: Some(field.to_string()),
        reason,
    }
}

fn leg_of(point: &PlanPoint) -> usize {
    match point {
        PlanPoint::Waypoint { leg, .. } => *leg,
        _ => usize::MAX,
    }
}
