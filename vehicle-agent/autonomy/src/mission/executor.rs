//! The waypoint-plan executor: from the pose and the manager's current point, which leg is
//! active, how far along it the vehicle is, when a waypoint is reached, and the progress; and,
//! for waypoints with a station-keeping hold, how long the vehicle has held there.
//! No clock of its own (time is the `t_s` passed to [`WaypointExecutor::step_at`]); its only state
//! is the hold in progress. It never steers (guidance and control do that).

use protocol::{MissionPlan, PlanBody, PlanPoint, StationHold};
use thiserror::Error;

use super::local::{Leg, LocalPlan, LocalPoint};
use hardware::pose::PoseEstimate;

/// SAM's configured waypoint tolerance (smarc LOS guidance: 5 m default, 1.5 m in config).
pub const SAM_WAYPOINT_TOLERANCE_M: f64 = 1.5;

/// When a waypoint counts as reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArrivalTolerance {
    /// Within this horizontal distance of the waypoint (SAM used 1.5-5 m).
    pub horizontal_m: f64,
    /// Also within this of the waypoint's depth, when set (SAM: 1 m). Does not apply to
    /// passing the end of a leg, so a vehicle that cannot reach depth still moves on.
    pub depth_m: Option<f64>,
    /// Crossing the line through the waypoint square to the leg also counts as arrival when
    /// within this distance of it, so a vehicle that just misses the circle does not loop back;
    /// farther off it turns back to the waypoint.
    pub pass_radius_m: f64,
}

/// SAM's default waypoint tolerance (5 m), used as the pass radius.
pub const SAM_PASS_RADIUS_M: f64 = 5.0;

/// A gap between two steps longer than this means the plan was not being flown (paused, or the
/// vehicle's loop stalled), so it does not count toward a hold. Both vehicles step at 10 Hz or
/// faster, so a running plan never leaves such a gap.
pub const MAX_HOLD_STEP_S: f64 = 1.0;

impl Default for ArrivalTolerance {
    fn default() -> Self {
        Self {
            horizontal_m: SAM_WAYPOINT_TOLERANCE_M,
            depth_m: None,
            pass_radius_m: SAM_PASS_RADIUS_M,
        }
    }
}

/// The vehicle's position as the executor needs it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NedPosition {
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
}

impl From<&PoseEstimate> for NedPosition {
    fn from(pose: &PoseEstimate) -> Self {
        Self {
            north_m: pose.north_m,
            east_m: pose.east_m,
            depth_m: pose.depth_m,
        }
    }
}

/// An executor that cannot be built or a step that cannot be taken.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExecutorError {
    #[error("the plan has no legs")]
    NoLegs,
    #[error("the plan is an inspection, not a waypoint plan")]
    NotWaypointPlan,
    #[error("arrival tolerance {0:?} m is not a usable finite number")]
    BadTolerance(f64),
    #[error("current point is not a waypoint leg")]
    NotWaypointPoint,
    #[error("current leg {leg} is beyond the plan's {legs} legs")]
    LegOutOfRange { leg: usize, legs: usize },
    #[error("position is not finite")]
    BadPosition,
    #[error("time {0:?} s is not finite")]
    BadTime(f64),
    #[error("hold of leg {leg}: {what} {value:?} is not usable")]
    BadHold {
        leg: usize,
        what: &'static str,
        value: f64,
    },
}

/// Where a station-keeping hold stands after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldStep {
    /// Seconds held so far, counted from arrival while the plan is stepped.
    pub held_s: f64,
    /// Seconds still to hold; `None` when holding until the operator stops the plan.
    pub remaining_s: Option<f64>,
    /// The radius in use: the hold's, but never below the arrival tolerance.
    pub radius_m: f64,
    /// True while going back to the station after drifting out of the radius (steer straight
    /// to the leg's waypoint); false while on station, where the vehicle may stop and keep depth.
    pub returning: bool,
}

/// What one step of the executor found.
#[derive(Debug, Clone, PartialEq)]
pub struct ExecStep {
    /// The leg to follow now (the next one once a waypoint is reached, the last when complete).
    pub leg: usize,
    /// Metres along that leg from its start, clamped to the leg (0 on the transit leg 0).
    pub along_m: f64,
    /// Signed distance from the leg's line, positive to starboard of its direction (0 on leg 0).
    pub cross_track_m: f64,
    /// Horizontal distance to the leg's waypoint.
    pub to_go_m: f64,
    /// The waypoint done in this step (reached, and its hold over when it has one), if any.
    pub reached: Option<usize>,
    /// True once the last waypoint is reached.
    pub complete: bool,
    /// The point to report to the manager.
    pub point: PlanPoint,
    /// Fraction of the plan done, 0-1, by length of the legs after the transit.
    pub progress: f64,
    /// Set while the vehicle holds station at the leg's waypoint (only from
    /// [`WaypointExecutor::step_at`]); the leg then stays active until the hold is over.
    pub hold: Option<HoldStep>,
}

/// The hold in progress: at the waypoint of `leg`, since the executor was last stepped there.
#[derive(Debug, Clone, Copy, PartialEq)]
struct HoldState {
    leg: usize,
    held_s: f64,
    last_t_s: f64,
    returning: bool,
}

/// Follows a waypoint plan's legs. Resuming from `PlanPoint::Waypoint { leg, .. }` continues on
/// that leg (guidance rejoins it at [`Leg::point_at`]), never from leg 0; a hold interrupted by a
/// pause goes on with the time it had already held.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointExecutor {
    legs: Vec<Leg>,
    tolerance: ArrivalTolerance,
    /// Plan length before each leg's start (leg 0 counts from [`Self::with_transit_start`]'s
    /// point when there is one, else it has no length).
    length_before_m: Vec<f64>,
    total_m: f64,
    /// Where the vehicle was when the plan began: the start of the transit leg, for progress only.
    transit_start: Option<LocalPoint>,
    /// The station-keeping hold at each leg's waypoint, indexed like `legs`.
    holds: Vec<Option<StationHold>>,
    hold_state: Option<HoldState>,
}

impl WaypointExecutor {
    /// An executor for `legs` with `tolerance`.
    pub fn new(legs: Vec<Leg>, tolerance: ArrivalTolerance) -> Result<Self, ExecutorError> {
        if legs.is_empty() {
            return Err(ExecutorError::NoLegs);
        }
        if !(tolerance.horizontal_m.is_finite() && tolerance.horizontal_m > 0.0) {
            return Err(ExecutorError::BadTolerance(tolerance.horizontal_m));
        }
        if let Some(depth_m) = tolerance.depth_m.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(ExecutorError::BadTolerance(depth_m));
        }
        if !(tolerance.pass_radius_m.is_finite() && tolerance.pass_radius_m >= 0.0) {
            return Err(ExecutorError::BadTolerance(tolerance.pass_radius_m));
        }
        let mut length_before_m = Vec::with_capacity(legs.len());
        let mut total_m = 0.0;
        for leg in &legs {
            length_before_m.push(total_m);
            total_m += leg.length_m();
        }
        let holds = vec![None; legs.len()];
        Ok(Self {
            legs,
            tolerance,
            length_before_m,
            total_m,
            transit_start: None,
            holds,
            hold_state: None,
        })
    }

    /// The same executor measuring leg 0, the transit from wherever the vehicle is to the first
    /// waypoint, from `start` (where it was when the plan began), so progress and `along_m`
    /// grow on the first leg too: a single-waypoint plan would otherwise sit at 0 % until it is
    /// done. Guidance is unchanged: the transit still makes straight for its waypoint.
    pub fn with_transit_start(mut self, start: LocalPoint) -> Self {
        let transit_m = start.distance_m(&self.legs[0].to);
        if !transit_m.is_finite() {
            return self;
        }
        if let Some(old) = self.transit_start.replace(start) {
            let old_m = old.distance_m(&self.legs[0].to);
            self.total_m -= old_m;
            for before in self.length_before_m.iter_mut().skip(1) {
                *before -= old_m;
            }
        }
        self.total_m += transit_m;
        for before in self.length_before_m.iter_mut().skip(1) {
            *before += transit_m;
        }
        self
    }

    /// The same executor with the station-keeping holds of `plan`'s waypoints (the plan the
    /// legs were made from: leg `k` ends at waypoint `Leg::index`). Without this, or through
    /// [`Self::step`], every waypoint is a plain one.
    pub fn with_holds_from(mut self, plan: &MissionPlan) -> Result<Self, ExecutorError> {
        let PlanBody::Waypoints(waypoints) = &plan.body else {
            return Err(ExecutorError::NotWaypointPlan);
        };
        let mut holds = Vec::with_capacity(self.legs.len());
        for (leg, l) in self.legs.iter().enumerate() {
            let hold = waypoints.get(l.index).and_then(|w| w.hold);
            if let Some(h) = &hold {
                if !(h.radius_m.is_finite() && h.radius_m >= 0.0) {
                    return Err(ExecutorError::BadHold {
                        leg,
                        what: "radius_m",
                        value: h.radius_m,
                    });
                }
                if let Some(d) = h.duration_s.filter(|d| !(d.is_finite() && *d >= 0.0)) {
                    return Err(ExecutorError::BadHold {
                        leg,
                        what: "duration_s",
                        value: d,
                    });
                }
            }
            holds.push(hold);
        }
        self.holds = holds;
        self.hold_state = None;
        Ok(self)
    }

    /// The hold at the waypoint of each leg.
    pub fn holds(&self) -> &[Option<StationHold>] {
        &self.holds
    }

    /// An executor for a local waypoint plan.
    pub fn from_plan(plan: &LocalPlan, tolerance: ArrivalTolerance) -> Result<Self, ExecutorError> {
        let legs = plan.legs().ok_or(ExecutorError::NotWaypointPlan)?;
        Self::new(legs.to_vec(), tolerance)
    }

    /// The legs.
    pub fn legs(&self) -> &[Leg] {
        &self.legs
    }

    /// The tolerance in use.
    pub fn tolerance(&self) -> ArrivalTolerance {
        self.tolerance
    }

    /// One step without time: where the vehicle at `position` is on the plan, given the
    /// manager's `current` point. Advances at most one waypoint per step. Holds are ignored
    /// (every waypoint is passed on arrival); a vehicle that flies holds calls [`Self::step_at`].
    pub fn step(
        &self,
        position: &NedPosition,
        current: &PlanPoint,
    ) -> Result<ExecStep, ExecutorError> {
        let leg = self.current_leg(position, current)?;
        let here = LocalPoint::new(position.north_m, position.east_m);
        let on_leg = self.locate(leg, &here);
        if !self.arrived(leg, &on_leg, position) {
            return Ok(self.report(leg, on_leg, None, false));
        }
        Ok(self.move_on(leg, &here))
    }

    /// One step at time `t_s`, flying station-keeping holds: on arriving at a waypoint with a
    /// hold the leg stays active, the vehicle holding station, until it has held for the hold's
    /// `duration_s` (forever without one); drifting out of the radius sends it back to the
    /// waypoint until it arrives again. The hold's time counts from the first arrival, returns
    /// included, over the steps of a running plan (gaps over [`MAX_HOLD_STEP_S`] do not count).
    pub fn step_at(
        &mut self,
        t_s: f64,
        position: &NedPosition,
        current: &PlanPoint,
    ) -> Result<ExecStep, ExecutorError> {
        if !t_s.is_finite() {
            return Err(ExecutorError::BadTime(t_s));
        }
        let leg = self.current_leg(position, current)?;
        let Some(hold) = self.holds[leg] else {
            self.hold_state = None;
            return self.step(position, current);
        };
        let here = LocalPoint::new(position.north_m, position.east_m);
        let on_leg = self.locate(leg, &here);
        let mut state = match self.hold_state {
            Some(state) if state.leg == leg => state,
            _ if self.arrived(leg, &on_leg, position) => HoldState {
                leg,
                held_s: 0.0,
                last_t_s: t_s,
                returning: false,
            },
            _ => {
                self.hold_state = None;
                return Ok(self.report(leg, on_leg, None, false));
            }
        };
        let dt_s = t_s - state.last_t_s;
        if (0.0..=MAX_HOLD_STEP_S).contains(&dt_s) {
            state.held_s += dt_s;
        }
        state.last_t_s = t_s;
        let radius_m = hold.radius_m.max(self.tolerance.horizontal_m);
        if state.returning {
            state.returning = !self.in_circle(leg, on_leg.to_go_m, position);
        } else if on_leg.to_go_m > radius_m {
            state.returning = true;
        }
        if hold.duration_s.is_some_and(|d| state.held_s >= d) {
            self.hold_state = None;
            return Ok(self.move_on(leg, &here));
        }
        self.hold_state = Some(state);
        let at_station = OnLeg {
            along_m: self.legs[leg].length_m(),
            ..on_leg
        };
        let mut step = self.report(leg, at_station, None, false);
        step.hold = Some(HoldStep {
            held_s: state.held_s,
            remaining_s: hold.duration_s.map(|d| (d - state.held_s).max(0.0)),
            radius_m,
            returning: state.returning,
        });
        Ok(step)
    }

    /// The leg `current` names, once `position` and `current` are known to be usable.
    fn current_leg(
        &self,
        position: &NedPosition,
        current: &PlanPoint,
    ) -> Result<usize, ExecutorError> {
        let PlanPoint::Waypoint { leg, .. } = current else {
            return Err(ExecutorError::NotWaypointPoint);
        };
        let leg = *leg;
        if leg >= self.legs.len() {
            return Err(ExecutorError::LegOutOfRange {
                leg,
                legs: self.legs.len(),
            });
        }
        if !(position.north_m.is_finite()
            && position.east_m.is_finite()
            && position.depth_m.is_finite())
        {
            return Err(ExecutorError::BadPosition);
        }
        Ok(leg)
    }

    /// The waypoint of `leg` is done: the next leg becomes active, or the plan is complete.
    fn move_on(&self, leg: usize, here: &LocalPoint) -> ExecStep {
        if leg + 1 == self.legs.len() {
            let at_end = OnLeg {
                along_m: self.legs[leg].length_m(),
                ..self.locate(leg, here)
            };
            return self.report(leg, at_end, Some(leg), true);
        }
        let next = self.locate(leg + 1, here);
        self.report(leg + 1, next, Some(leg), false)
    }

    fn locate(&self, leg: usize, here: &LocalPoint) -> OnLeg {
        let target = &self.legs[leg];
        let to_go_m = here.distance_m(&target.to);
        let length_m = target.length_m();
        match target.from {
            Some(from) if length_m > 0.0 => {
                let (dn, de) = (
                    (target.to.north_m - from.north_m) / length_m,
                    (target.to.east_m - from.east_m) / length_m,
                );
                let (rn, re) = (here.north_m - from.north_m, here.east_m - from.east_m);
                let raw_along_m = rn * dn + re * de;
                OnLeg {
                    along_m: raw_along_m.clamp(0.0, length_m),
                    raw_along_m,
                    cross_track_m: -rn * de + re * dn,
                    to_go_m,
                }
            }
            _ => OnLeg {
                along_m: 0.0,
                raw_along_m: 0.0,
                cross_track_m: 0.0,
                to_go_m,
            },
        }
    }

    /// Within the arrival circle of the leg's waypoint (and at its depth, when that counts).
    fn in_circle(&self, leg: usize, to_go_m: f64, position: &NedPosition) -> bool {
        let depth_ok = self
            .tolerance
            .depth_m
            .is_none_or(|tol| (position.depth_m - self.legs[leg].depth_m).abs() <= tol);
        to_go_m <= self.tolerance.horizontal_m && depth_ok
    }

    fn arrived(&self, leg: usize, on_leg: &OnLeg, position: &NedPosition) -> bool {
        let target = &self.legs[leg];
        let in_circle = self.in_circle(leg, on_leg.to_go_m, position);
        let passed_end = target.length_m() > 0.0
            && on_leg.raw_along_m >= target.length_m()
            && on_leg.to_go_m <= self.tolerance.pass_radius_m;
        in_circle || passed_end
    }

    fn report(
        &self,
        leg: usize,
        mut on_leg: OnLeg,
        reached: Option<usize>,
        complete: bool,
    ) -> ExecStep {
        if let (0, Some(start)) = (leg, self.transit_start) {
            // Metres made good toward the first waypoint since the plan began; the cross-track
            // stays 0 (the transit has no track to keep to).
            let transit_m = start.distance_m(&self.legs[0].to);
            on_leg.along_m = if complete {
                transit_m
            } else {
                (transit_m - on_leg.to_go_m).clamp(0.0, transit_m)
            };
        }
        let progress = if complete {
            1.0
        } else if self.total_m > 0.0 {
            ((self.length_before_m[leg] + on_leg.along_m) / self.total_m).clamp(0.0, 1.0)
        } else {
            leg as f64 / self.legs.len() as f64
        };
        ExecStep {
            leg,
            along_m: on_leg.along_m,
            cross_track_m: on_leg.cross_track_m,
            to_go_m: on_leg.to_go_m,
            reached,
            complete,
            point: PlanPoint::Waypoint {
                leg,
                along_m: on_leg.along_m,
            },
            progress,
            hold: None,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct OnLeg {
    along_m: f64,
    raw_along_m: f64,
    cross_track_m: f64,
    to_go_m: f64,
}
