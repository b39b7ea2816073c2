//! A waypoint plan as the brain flies it: a GPS fix at the surface first, then each leg on
//! line-of-sight guidance (straight for the waypoint on the transit leg, after a waypoint and
//! when returning to a station), holding station where the plan says. Shared by the brain and
//! the plan preview so both fly the same; pure: pose, time and plan point in, never a clock.

use protocol::{MissionPlan, PlanPoint};

use crate::control::LosGuidance;
use crate::mission::{
    ArrivalTolerance, ExecutorError, Leg, LocalPoint, NedPosition, WaypointExecutor,
};
use hardware::pose::PoseEstimate;

use super::config::InspectionTuning;
use super::inspection::SURFACED_DEPTH_M;
use super::steer::Steer;

/// Waypoint arrival radius, m: SAM's configured 1.5 m is smaller than this vehicle's turning
/// circle (about 3.3 m radius at 1 m/s, more in a current), which makes it orbit a missed
/// waypoint; SAM's default tolerance, 5 m, does not.
pub const WAYPOINT_ARRIVAL_M: f64 = 5.0;

/// One waypoint plan being flown.
#[derive(Debug, Clone)]
pub struct WaypointRun {
    exec: WaypointExecutor,
    /// The plan dives only once the estimate has a good GPS fix.
    nav_ready: bool,
    surface_since_s: Option<f64>,
}

/// What the run asks for this tick.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointStep {
    pub steer: Steer,
    /// Where on the plan the vehicle is; `None` while it waits at the surface for its fix.
    pub point: Option<PlanPoint>,
    pub progress: f64,
    pub complete: bool,
    /// On station at a waypoint with a hold (not on the way back to it).
    pub on_station: bool,
}

impl WaypointRun {
    /// A run of `exec`'s legs from the start, the fix first.
    pub fn new(exec: WaypointExecutor) -> Self {
        Self {
            exec,
            nav_ready: false,
            surface_since_s: None,
        }
    }

    /// A run of `legs` with the holds of `plan` (the plan they came from), arriving within
    /// [`WAYPOINT_ARRIVAL_M`], the first leg measured from `start` (where the vehicle is as the
    /// plan begins).
    pub fn for_legs(
        legs: &[Leg],
        plan: Option<&MissionPlan>,
        start: LocalPoint,
    ) -> Result<Self, ExecutorError> {
        let tolerance = ArrivalTolerance {
            horizontal_m: WAYPOINT_ARRIVAL_M,
            ..ArrivalTolerance::default()
        };
        let exec = WaypointExecutor::new(legs.to_vec(), tolerance)?.with_transit_start(start);
        let exec = match plan {
            Some(plan) => exec.with_holds_from(plan)?,
            None => exec,
        };
        Ok(Self::new(exec))
    }

    /// The plan's legs and holds.
    pub fn executor(&self) -> &WaypointExecutor {
        &self.exec
    }

    /// One tick at `t_s` from the estimate `pose`, the manager's `current` point telling the leg.
    pub fn step(
        &mut self,
        t_s: f64,
        pose: &PoseEstimate,
        current: &PlanPoint,
        los: &LosGuidance,
        tuning: &InspectionTuning,
    ) -> Result<WaypointStep, ExecutorError> {
        if !self.nav_ready {
            // GPS fix at the surface first (dead reckoning from a bad start never recovers).
            let since = *self.surface_since_s.get_or_insert(t_s);
            self.nav_ready = pose.position_std_m() <= tuning.gps_good_std_m
                && t_s - since >= tuning.gps_min_wait_s;
            return Ok(WaypointStep {
                steer: Steer::Surface,
                point: None,
                progress: 0.0,
                complete: false,
                on_station: false,
            });
        }
        let step = self.exec.step_at(t_s, &NedPosition::from(pose), current)?;
        let leg = &self.exec.legs()[step.leg];
        let heading = match leg.from {
            Some(from) if step.leg == leg_of(current) && step.hold.is_none() => {
                let los = los.segment(
                    (from.north_m, from.east_m),
                    (leg.to.north_m, leg.to.east_m),
                    pose.north_m,
                    pose.east_m,
                );
                los.heading_setpoint_rad
            }
            _ => (leg.to.east_m - pose.east_m).atan2(leg.to.north_m - pose.north_m),
        };
        let on_station = step.hold.is_some_and(|h| !h.returning);
        let steer = if step.complete || (on_station && leg.depth_m <= SURFACED_DEPTH_M) {
            Steer::Surface
        } else if on_station {
            Steer::Hold {
                depth_m: leg.depth_m,
            }
        } else {
            Steer::Go {
                heading_rad: heading,
                depth_m: leg.depth_m,
                speed_mps: leg.speed_mps,
                sonar_on: leg.sensors.iter().any(|s| s == "sidescan"),
                turn_rate_radps: 0.0,
            }
        };
        Ok(WaypointStep {
            steer,
            point: Some(step.point),
            progress: step.progress,
            complete: step.complete,
            on_station,
        })
    }
}

fn leg_of(point: &PlanPoint) -> usize {
    match point {
        PlanPoint::Waypoint { leg, .. } => *leg,
        _ => usize::MAX,
    }
}
