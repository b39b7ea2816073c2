//! Plan progress and ETAs as Neptus shows them (PlanControlState `plan_progress`, `plan_eta`,
//! `man_eta`), from the plan's waypoints, the vehicle's mission status and its position.
//!
//! The vehicle reports how far along each leg it is, but leg 0 (the transit from wherever it was
//! to the first waypoint) has no start point on board, so it reports 0 m along it and leaves leg 0
//! out of its progress (a single-Goto plan stays at 0 % until it completes). The bridge knows
//! where the vehicle was when leg 0 began, so it measures leg 0 itself: the distance closed
//! toward the first waypoint. The other legs use the vehicle's own metres along. Progress only
//! grows within one run of a plan and is never below the vehicle's own figure. Pure; time and
//! positions are values passed in.

use std::collections::BTreeMap;

use protocol::geo::LocalFrame;
use protocol::{MissionState, MissionStatus, PlanBody, PlanPoint, Waypoint};

use super::plan::ConvertedPlan;

/// Within this of a held waypoint the vehicle is taken to be holding (its arrival tolerance).
const ARRIVED_M: f64 = 5.0;
/// Speeds below this are not used for an ETA.
const MIN_SPEED_MPS: f64 = 0.05;

/// What PlanControlState reports about progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Percent of the plan done, 0-100.
    pub plan_percent: f32,
    /// Seconds to the end of the plan (-1 unknown, e.g. a hold with no end).
    pub plan_eta_s: i32,
    /// Seconds to the end of the current maneuver (-1 unknown).
    pub maneuver_eta_s: i32,
}

/// One run of one plan (plan id and revision), from its start to its end.
#[derive(Debug, Clone, PartialEq)]
struct Run {
    plan_id: String,
    revision: u64,
    /// Where the vehicle was when leg 0 began.
    start: Option<(f64, f64)>,
    best_percent: f32,
    /// When the vehicle reached each held waypoint.
    hold_started_s: BTreeMap<usize, f64>,
}

/// Follows the runs of plans and measures their progress.
#[derive(Debug, Clone, Default)]
pub struct Tracker {
    run: Option<Run>,
}

fn waypoints_of(plan: &ConvertedPlan) -> Option<&[Waypoint]> {
    match &plan.plan.body {
        PlanBody::Waypoints(w) if !w.is_empty() => Some(w),
        _ => None,
    }
}

/// Metres between two WGS-84 points (local flat frame; legs are short).
fn distance_m(a: (f64, f64), b: (f64, f64)) -> f64 {
    let (n, e) = LocalFrame::new(a.0, a.1).to_local(b.0, b.1);
    n.hypot(e)
}

fn eta_s(metres: f64, speed_mps: f64) -> f64 {
    metres / speed_mps.max(MIN_SPEED_MPS)
}

fn clamp_eta(s: Option<f64>) -> i32 {
    match s {
        Some(s) if s.is_finite() && s >= 0.0 => s.min(f64::from(i32::MAX)).round() as i32,
        _ => -1,
    }
}

impl Tracker {
    /// A tracker that has seen no plan run.
    pub fn new() -> Self {
        Self::default()
    }

    /// Progress of the plan the vehicle runs now, if it is `plan` and the status says where
    /// along it the vehicle is; `None` leaves the vehicle's own figures. `position` is the
    /// vehicle's (lat, lon) in degrees.
    pub fn update(
        &mut self,
        plan: Option<&ConvertedPlan>,
        status: &MissionStatus,
        position: Option<(f64, f64)>,
        t_s: f64,
    ) -> Option<Progress> {
        let running = matches!(status.state, MissionState::Running | MissionState::Paused);
        let plan_id = status.plan_id.clone().unwrap_or_default();
        if !running {
            self.run = None;
            return None;
        }
        let same_run = self
            .run
            .as_ref()
            .is_some_and(|r| r.plan_id == plan_id && r.revision == status.revision);
        if !same_run {
            self.run = Some(Run {
                plan_id,
                revision: status.revision,
                start: None,
                best_percent: 0.0,
                hold_started_s: BTreeMap::new(),
            });
        }
        let run = self.run.as_mut()?;
        let waypoints = plan.and_then(waypoints_of)?;
        let point = status.current.as_ref().or(status.paused_at.as_ref())?;
        let &PlanPoint::Waypoint { leg, along_m } = point else {
            return None;
        };
        let leg = leg.min(waypoints.len() - 1);
        if leg == 0 && run.start.is_none() {
            run.start = position;
        }
        let at = |i: usize| (waypoints[i].lat, waypoints[i].lon);
        let lengths: Vec<f64> = (0..waypoints.len())
            .map(|i| match i {
                0 => run.start.map_or(0.0, |s| distance_m(s, at(0))),
                _ => distance_m(at(i - 1), at(i)),
            })
            .collect();
        let to_go_here = position.map(|p| distance_m(p, at(leg)));
        let along = match (leg, to_go_here) {
            (0, Some(to_go)) => (lengths[0] - to_go).clamp(0.0, lengths[0]),
            (0, None) => 0.0,
            _ => along_m.clamp(0.0, lengths[leg]),
        };
        if waypoints[leg].hold.is_some() && to_go_here.is_some_and(|d| d <= ARRIVED_M) {
            run.hold_started_s.entry(leg).or_insert(t_s);
        }
        let total: f64 = lengths.iter().sum();
        let done: f64 = lengths[..leg].iter().sum::<f64>() + along;
        let percent = if total > 0.0 {
            (100.0 * done / total) as f32
        } else {
            (100.0 * leg as f64 / waypoints.len() as f64) as f32
        };
        // Never below the vehicle's own figure (it leaves leg 0 out, so it is lower when the
        // bridge saw the plan begin, and the only figure when it did not).
        let vehicle = (status.progress * 100.0) as f32;
        let vehicle = if vehicle.is_finite() { vehicle } else { 0.0 };
        run.best_percent = run
            .best_percent
            .max(percent.clamp(0.0, 100.0))
            .max(vehicle.clamp(0.0, 100.0));

        // Time left on leg k: its metres to go at its speed, then its hold (None: no end).
        let hold_left = |k: usize| -> Option<f64> {
            match waypoints[k].hold {
                None => Some(0.0),
                Some(h) => {
                    let d = h.duration_s?;
                    let held = run.hold_started_s.get(&k).map_or(0.0, |s| t_s - s);
                    Some((d - held).max(0.0))
                }
            }
        };
        let leg_left = |k: usize| -> Option<f64> {
            let metres = if k == leg {
                to_go_here.unwrap_or(lengths[k] - along)
            } else {
                lengths[k]
            };
            Some(eta_s(metres.max(0.0), waypoints[k].speed_mps) + hold_left(k)?)
        };
        let maneuver = plan.and_then(|p| p.maneuver_of_leg(leg)).map(|m| &m.0);
        let maneuver_legs = (leg..waypoints.len()).take_while(|&k| {
            k == leg || plan.and_then(|p| p.maneuver_of_leg(k)).map(|m| &m.0) == maneuver
        });
        let maneuver_eta: Option<f64> = maneuver_legs.map(leg_left).sum();
        let plan_eta: Option<f64> = (leg..waypoints.len()).map(leg_left).sum();
        Some(Progress {
            plan_percent: run.best_percent,
            plan_eta_s: clamp_eta(plan_eta),
            maneuver_eta_s: clamp_eta(maneuver_eta),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{MissionPlan, StationHold};

    fn plan(points: &[(f64, f64, Option<StationHold>)]) -> ConvertedPlan {
        ConvertedPlan {
            plan: MissionPlan {
                plan_id: "p".into(),
                body: PlanBody::Waypoints(
                    points
                        .iter()
                        .map(|&(lat, lon, hold)| Waypoint {
                            lat,
                            lon,
                            depth_m: 1.0,
                            speed_mps: 1.0,
                            sensors: vec![],
                            hold,
                        })
                        .collect(),
                ),
            },
            maneuver_of_waypoint: (0..points.len()).map(|i| (format!("m{i}"), 450)).collect(),
            notes: vec![],
        }
    }

    fn status(leg: usize, along_m: f64) -> MissionStatus {
        MissionStatus {
            vehicle_id: "v".into(),
            time_unix_s: 0.0,
            plan_id: Some("p".into()),
            revision: 1,
            hash: None,
            state: MissionState::Running,
            progress: 0.0,
            current: Some(PlanPoint::Waypoint { leg, along_m }),
            paused_at: None,
        }
    }

    /// `m` metres north of 58.25 N, 11.45 E.
    fn north(m: f64) -> (f64, f64) {
        LocalFrame::new(58.25, 11.45).to_geo(m, 0.0)
    }

    #[test]
    fn a_single_goto_grows_from_the_start_and_its_eta_shrinks() {
        let (lat, lon) = north(100.0);
        let p = plan(&[(lat, lon, None)]);
        let mut t = Tracker::new();
        let first = t
            .update(Some(&p), &status(0, 0.0), Some(north(0.0)), 0.0)
            .unwrap();
        assert_eq!(first.plan_percent, 0.0);
        assert_eq!(first.maneuver_eta_s, 100);
        let later = t
            .update(Some(&p), &status(0, 0.0), Some(north(25.0)), 25.0)
            .unwrap();
        assert!((later.plan_percent - 25.0).abs() < 0.1, "{later:?}");
        assert_eq!((later.plan_eta_s, later.maneuver_eta_s), (75, 75));
        // Drifting back does not make progress shrink within the run.
        let back = t
            .update(Some(&p), &status(0, 0.0), Some(north(20.0)), 26.0)
            .unwrap();
        assert!((back.plan_percent - 25.0).abs() < 0.1);
    }

    #[test]
    fn later_legs_use_the_vehicle_s_metres_and_a_timed_hold_counts_down() {
        let a = north(100.0);
        let b = north(200.0);
        let hold = StationHold {
            duration_s: Some(30.0),
            radius_m: 10.0,
        };
        let p = plan(&[(a.0, a.1, None), (b.0, b.1, Some(hold))]);
        let mut t = Tracker::new();
        t.update(Some(&p), &status(0, 0.0), Some(north(0.0)), 0.0);
        let on_leg_1 = t
            .update(Some(&p), &status(1, 50.0), Some(north(150.0)), 150.0)
            .unwrap();
        assert!((on_leg_1.plan_percent - 75.0).abs() < 0.1, "{on_leg_1:?}");
        assert_eq!(on_leg_1.plan_eta_s, 50 + 30);
        t.update(Some(&p), &status(1, 100.0), Some(north(198.0)), 200.0);
        let holding = t
            .update(Some(&p), &status(1, 100.0), Some(north(199.0)), 210.0)
            .unwrap();
        assert_eq!(holding.maneuver_eta_s, 1 + 20);
        // A new run (stopped, started again) begins at 0 again.
        let mut stopped = status(1, 0.0);
        stopped.state = MissionState::Stopped;
        assert!(t.update(Some(&p), &stopped, None, 300.0).is_none());
        let again = t
            .update(Some(&p), &status(0, 0.0), Some(north(0.0)), 301.0)
            .unwrap();
        assert_eq!(again.plan_percent, 0.0);
    }

    #[test]
    fn an_unknown_plan_or_an_inspection_leaves_the_vehicle_s_figures() {
        let mut t = Tracker::new();
        assert!(t
            .update(None, &status(0, 0.0), Some(north(0.0)), 0.0)
            .is_none());
        let mut line = status(0, 0.0);
        line.current = Some(PlanPoint::Phase {
            name: "transit".into(),
        });
        let (lat, lon) = north(10.0);
        assert!(t
            .update(Some(&plan(&[(lat, lon, None)])), &line, None, 0.0)
            .is_none());
    }
}
