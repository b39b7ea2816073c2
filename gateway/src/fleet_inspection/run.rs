//! One fleet inspection as it runs: which vehicle flies which lines, what each has done, and
//! what the gateway must send next.
//!
//! Sans-IO: [`FleetRun::step`] reads what the vehicles last said and returns the plans and
//! commands to send; the shell sends each through the audited path and reports how it went with
//! [`FleetRun::sent`]. No clock of its own: a hold is counted in the vehicle's time, from its
//! stamps and their rate ([`Observation::clock_rate`]: the gateway's `--sim` vehicles stamp with
//! the wall clock while their clocks run faster); the wall time passed in only times a vehicle
//! out when it goes silent.

use std::collections::BTreeMap;

use protocol::{
    CommandKind, InspectionPlan, MissionPlan, MissionState, MissionStatus, PlanBody, PlanPoint,
    Side,
};
use serde::Serialize;

use crate::farm::Allocation;

/// A vehicle silent this long (wall clock) while it has lines is given up, s.
pub const OFFLINE_GIVE_UP_S: f64 = 60.0;
/// A vehicle whose battery falls below this while it has lines is given up (its own safety
/// brings it home; its lines go to the others).
pub const LOW_BATTERY_FRACTION: f64 = 0.15;
/// A mission status within this of the plan's loading (vehicle clock) may predate it, s.
const STATUS_SETTLE_S: f64 = 2.0;

/// Where the fleet inspection as a whole stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Allocated, nothing sent yet.
    Planned,
    Running,
    Paused,
    /// Ended by the operator.
    Stopped,
    /// Every line flown on both sides.
    Completed,
}

/// Where one of a vehicle's assignments stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Waiting for its turn (the vehicle's earlier assignment, or the run's start).
    Queued,
    /// Its plan is being sent.
    Uploading,
    /// The vehicle holds the plan; it is started once its hold has passed.
    Loaded,
    /// The start is being sent.
    Starting,
    /// The vehicle flies it.
    Flying,
    /// The vehicle completed it.
    Completed,
    /// It ended before completing (see the vehicle's `lost`).
    Ended,
}

/// Lines given to one vehicle as one inspection plan.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Assignment {
    /// Its place among the vehicle's assignments, from 1.
    pub number: usize,
    /// The plan's id on the vehicle: the fleet inspection's id and the assignment's number.
    pub plan_id: String,
    /// The plan's content hash: the vehicle's mission status names it while it flies this.
    pub hash: String,
    /// Layout indices of the lines, flown on both sides.
    pub lines: Vec<usize>,
    /// How long after its upload the vehicle is started (vehicle clock), s: vehicles are held
    /// back so that no two are in one corridor at once.
    pub hold_s: f64,
    pub stage: Stage,
    /// The vehicle's clock when the plan was loaded, s.
    pub loaded_at_s: Option<f64>,
    /// The model's estimate of when the vehicle ends its lines, s after the run's start (0 for
    /// lines given after a re-allocation).
    pub estimated_finish_s: f64,
}

/// What one vehicle of the fleet inspection has been given and done.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct VehicleRun {
    pub vehicle_id: String,
    /// Its plans in the order they are flown.
    pub assignments: Vec<Assignment>,
    /// Lines flown to their end, per side: `[port, starboard]`.
    pub done: BTreeMap<usize, [bool; 2]>,
    /// The line side it is on now.
    pub current: Option<(usize, Side)>,
    /// Why it was given up (its remaining lines go to the others), once it is.
    pub lost: Option<String>,
    /// Depth of its way in to the farm and its way home, m, in every plan it is given: set
    /// where its ways cross another vehicle's (`depth_separation`); absent, its own.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transit_depth_m: Option<f64>,
    /// Wall time it was first seen offline while it had lines, s since the epoch.
    #[serde(skip)]
    offline_since_unix_s: Option<f64>,
}

impl VehicleRun {
    fn new(vehicle_id: &str, transit_depth_m: Option<f64>) -> Self {
        Self {
            vehicle_id: vehicle_id.to_string(),
            assignments: Vec::new(),
            done: BTreeMap::new(),
            current: None,
            lost: None,
            transit_depth_m,
            offline_since_unix_s: None,
        }
    }

    /// The assignment it is on or will be on next.
    fn active_mut(&mut self) -> Option<&mut Assignment> {
        self.assignments.iter_mut().find(|a| a.is_open())
    }

    fn active(&self) -> Option<&Assignment> {
        self.assignments.iter().find(|a| a.is_open())
    }

    /// End every assignment not yet completed (the one it is on and those queued after it).
    fn end_open(&mut self) {
        for a in self.assignments.iter_mut().filter(|a| a.is_open()) {
            a.stage = Stage::Ended;
        }
    }

    fn mark_done(&mut self, line: usize, side: Side) {
        let sides = self.done.entry(line).or_insert([false; 2]);
        sides[side_index(side)] = true;
    }

    /// Lines of its assignments it has not flown on both sides.
    fn unflown(&self) -> Vec<usize> {
        let mut lines: Vec<usize> = self
            .assignments
            .iter()
            .flat_map(|a| a.lines.iter().copied())
            .filter(|l| self.done.get(l) != Some(&[true, true]))
            .collect();
        lines.sort_unstable();
        lines.dedup();
        lines
    }
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Port => 0,
        Side::Starboard => 1,
    }
}

/// Lines of a vehicle that was given up, proposed to the others; the operator confirms.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Reallocation {
    /// The lines left unflown, and the vehicles they came from.
    pub lines: Vec<usize>,
    pub from: Vec<String>,
    /// Who would fly which of them.
    pub shares: Vec<ProposedShare>,
    /// The model's estimate of the extra time, s.
    pub makespan_s: f64,
}

/// One vehicle's part of a re-allocation.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct ProposedShare {
    pub vehicle_id: String,
    pub lines: Vec<usize>,
}

/// What the shell must send for the run.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Upload {
        vehicle_id: String,
        plan: MissionPlan,
    },
    Command {
        vehicle_id: String,
        command: CommandKind,
    },
}

impl Action {
    pub fn vehicle_id(&self) -> &str {
        match self {
            Action::Upload { vehicle_id, .. } | Action::Command { vehicle_id, .. } => vehicle_id,
        }
    }
}

/// What a vehicle last said, for [`FleetRun::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub online: bool,
    /// Its stamps (telemetry time), s.
    pub time_unix_s: Option<f64>,
    /// Vehicle seconds per second of its stamps: 1 for a vehicle at sea; the gateway's own
    /// `--sim` vehicles stamp with the wall clock while their clocks run `--sim-time-scale`
    /// times faster, and a hold is vehicle time.
    pub clock_rate: f64,
    pub battery_fraction: Option<f64>,
    pub mission: Option<MissionStatus>,
}

/// Why an operator's request of the run was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error("the fleet inspection is {0:?}; {1}")]
    WrongState(RunState, &'static str),
    #[error("there is no re-allocation to confirm")]
    NothingToConfirm,
}

/// One fleet inspection.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct FleetRun {
    /// The fleet inspection's id (the operator's plan id).
    pub id: String,
    /// The whole farm's plan; each vehicle flies it with its `lines`.
    pub plan: InspectionPlan,
    pub state: RunState,
    /// The model's estimate of when the last vehicle ends its lines, s after the start.
    pub makespan_s: f64,
    pub vehicles: Vec<VehicleRun>,
    /// Vehicles offered that were given no line.
    pub idle: Vec<String>,
    /// Lines of given-up vehicles proposed to the others, awaiting the operator.
    pub reallocation: Option<Reallocation>,
    /// What happened, in words, oldest first.
    pub notes: Vec<String>,
}

impl FleetRun {
    /// A run of `plan` as `allocation` shares it, each vehicle at its transit depth in
    /// `transit_depths` (by id; a vehicle not named keeps its own).
    pub fn new(
        id: &str,
        plan: &InspectionPlan,
        allocation: &Allocation,
        transit_depths: &[(String, Option<f64>)],
    ) -> Self {
        let vehicles = allocation
            .shares
            .iter()
            .map(|share| {
                let depth = transit_depths
                    .iter()
                    .find(|(v, _)| *v == share.vehicle_id)
                    .and_then(|(_, d)| *d);
                let mut run = VehicleRun::new(&share.vehicle_id, depth);
                let plan = share_plan(id, 1, plan, &share.lines, depth);
                run.assignments.push(Assignment {
                    number: 1,
                    plan_id: plan.plan_id.clone(),
                    hash: plan.content_hash(),
                    lines: share.lines.clone(),
                    hold_s: share.hold_s,
                    stage: Stage::Queued,
                    loaded_at_s: None,
                    estimated_finish_s: share.finish_s,
                });
                run
            })
            .collect();
        Self {
            id: id.to_string(),
            plan: plan.clone(),
            state: RunState::Planned,
            makespan_s: allocation.makespan_s,
            vehicles,
            idle: allocation.idle.clone(),
            reallocation: None,
            notes: Vec::new(),
        }
    }

    /// Every vehicle with lines in this run.
    pub fn vehicle_ids(&self) -> Vec<String> {
        self.vehicles.iter().map(|v| v.vehicle_id.clone()).collect()
    }

    /// Start: the plans go out at the next step.
    pub fn start(&mut self) -> Result<(), RunError> {
        if self.state != RunState::Planned {
            return Err(RunError::WrongState(
                self.state,
                "only a planned fleet inspection starts (create a new one to fly it again)",
            ));
        }
        self.state = RunState::Running;
        self.notes.push("started".into());
        Ok(())
    }

    /// Pause every flying vehicle; no held vehicle is started until resumed.
    pub fn pause(&mut self) -> Result<Vec<Action>, RunError> {
        if self.state != RunState::Running {
            return Err(RunError::WrongState(
                self.state,
                "only a running one pauses",
            ));
        }
        self.state = RunState::Paused;
        self.notes.push("paused".into());
        Ok(self.to_flying(CommandKind::Pause))
    }

    /// Resume every paused vehicle.
    pub fn resume(&mut self) -> Result<Vec<Action>, RunError> {
        if self.state != RunState::Paused {
            return Err(RunError::WrongState(
                self.state,
                "only a paused one resumes",
            ));
        }
        self.state = RunState::Running;
        self.notes.push("resumed".into());
        Ok(self.to_flying(CommandKind::Resume))
    }

    /// Stop every vehicle that flies or holds its plan; nothing more is sent.
    pub fn stop(&mut self) -> Result<Vec<Action>, RunError> {
        if !matches!(self.state, RunState::Running | RunState::Paused) {
            return Err(RunError::WrongState(
                self.state,
                "only a running or paused one stops",
            ));
        }
        self.state = RunState::Stopped;
        self.notes.push("stopped by the operator".into());
        let mut actions = Vec::new();
        for v in &mut self.vehicles {
            let holds_plan = v.active().is_some_and(|a| {
                matches!(a.stage, Stage::Flying | Stage::Loaded | Stage::Starting)
            });
            if holds_plan {
                actions.push(Action::Command {
                    vehicle_id: v.vehicle_id.clone(),
                    command: CommandKind::Stop,
                });
            }
            v.end_open();
        }
        Ok(actions)
    }

    fn to_flying(&self, command: CommandKind) -> Vec<Action> {
        self.vehicles
            .iter()
            .filter(|v| v.lost.is_none() && v.active().is_some_and(|a| a.stage == Stage::Flying))
            .map(|v| Action::Command {
                vehicle_id: v.vehicle_id.clone(),
                command,
            })
            .collect()
    }

    /// Read what each vehicle last said (`observe` by id) and return what to send now.
    pub fn step(
        &mut self,
        observe: impl Fn(&str) -> Option<Observation>,
        now_unix_s: f64,
    ) -> Vec<Action> {
        if !matches!(self.state, RunState::Running | RunState::Paused) {
            return Vec::new();
        }
        let running = self.state == RunState::Running;
        let id = self.id.clone();
        let plan = self.plan.clone();
        let mut actions = Vec::new();
        let mut notes = Vec::new();
        for v in &mut self.vehicles {
            if v.lost.is_some() {
                continue;
            }
            let seen = observe(&v.vehicle_id);
            if let Some(why) = give_up(v, seen.as_ref(), now_unix_s) {
                notes.push(format!("{}: given up ({why})", v.vehicle_id));
                v.end_open();
                v.current = None;
                v.lost = Some(why);
                continue;
            }
            let Some(seen) = seen else { continue };
            follow(v, &seen, &mut notes);
            let vehicle_id = v.vehicle_id.clone();
            let transit_depth_m = v.transit_depth_m;
            let Some(a) = v.active_mut() else { continue };
            match a.stage {
                Stage::Queued if running => {
                    a.stage = Stage::Uploading;
                    actions.push(Action::Upload {
                        vehicle_id,
                        plan: share_plan(&id, a.number, &plan, &a.lines, transit_depth_m),
                    });
                }
                Stage::Loaded if running => {
                    let clock = seen.time_unix_s.unwrap_or(f64::NEG_INFINITY);
                    let held_s = (clock - a.loaded_at_s.unwrap_or(clock)) * seen.clock_rate;
                    if held_s >= a.hold_s {
                        a.stage = Stage::Starting;
                        actions.push(Action::Command {
                            vehicle_id,
                            command: CommandKind::Start,
                        });
                    }
                }
                _ => {}
            }
        }
        self.notes.extend(notes);
        if self.reallocation.is_none() && self.finished() && self.unowned_lines().is_empty() {
            self.state = RunState::Completed;
            self.notes
                .push("completed: every line flown on both sides".into());
        }
        actions
    }

    /// How a sent action went: `clock` is the vehicle's clock when it answered, `Err` the
    /// refusal or failure in words (the vehicle is then given up).
    pub fn sent(&mut self, action: &Action, outcome: Result<(), String>, clock: Option<f64>) {
        let Some(v) = self
            .vehicles
            .iter_mut()
            .find(|v| v.vehicle_id == action.vehicle_id())
        else {
            return;
        };
        let vehicle_id = v.vehicle_id.clone();
        let Some(a) = v.active_mut() else { return };
        let note = match (action, outcome) {
            (Action::Upload { .. }, Ok(())) if a.stage == Stage::Uploading => {
                a.stage = Stage::Loaded;
                a.loaded_at_s = clock;
                None
            }
            (Action::Command { command, .. }, Ok(()))
                if *command == CommandKind::Start && a.stage == Stage::Starting =>
            {
                a.stage = Stage::Flying;
                None
            }
            (Action::Upload { .. }, Err(why)) | (Action::Command { .. }, Err(why))
                if matches!(a.stage, Stage::Uploading | Stage::Starting) =>
            {
                a.stage = Stage::Ended;
                v.lost = Some(why.clone());
                Some(format!("{vehicle_id}: given up ({why})"))
            }
            (Action::Command { command, .. }, Err(why)) => Some(format!(
                "{vehicle_id}: {} not carried out ({why})",
                command.name()
            )),
            _ => None,
        };
        self.notes.extend(note);
    }

    /// Lines no vehicle that is still in the run will fly: given-up vehicles' unflown lines
    /// not yet given to another.
    pub fn unowned_lines(&self) -> Vec<usize> {
        let owned: Vec<usize> = self
            .vehicles
            .iter()
            .filter(|v| v.lost.is_none())
            .flat_map(|v| {
                v.assignments
                    .iter()
                    .filter(|a| a.stage != Stage::Ended)
                    .flat_map(|a| a.lines.iter().copied())
            })
            .collect();
        let flown = |line: usize| {
            self.vehicles
                .iter()
                .any(|v| v.done.get(&line) == Some(&[true, true]))
        };
        let mut lines: Vec<usize> = self
            .vehicles
            .iter()
            .filter(|v| v.lost.is_some())
            .flat_map(VehicleRun::unflown)
            .filter(|l| !owned.contains(l) && !flown(*l))
            .collect();
        lines.sort_unstable();
        lines.dedup();
        lines
    }

    /// Vehicles still in the run (not given up).
    pub fn active_vehicle_ids(&self) -> Vec<String> {
        self.vehicles
            .iter()
            .filter(|v| v.lost.is_none())
            .map(|v| v.vehicle_id.clone())
            .collect()
    }

    /// Whether a re-allocation should be worked out: lines are unowned and none is proposed.
    pub fn wants_reallocation(&self) -> bool {
        matches!(self.state, RunState::Running | RunState::Paused)
            && self.reallocation.is_none()
            && !self.unowned_lines().is_empty()
    }

    /// Propose `allocation` (of [`FleetRun::unowned_lines`]) to the operator.
    pub fn propose(&mut self, allocation: &Allocation) {
        let lines = self.unowned_lines();
        let from = self
            .vehicles
            .iter()
            .filter(|v| v.lost.is_some() && v.unflown().iter().any(|l| lines.contains(l)))
            .map(|v| v.vehicle_id.clone())
            .collect();
        self.notes.push(format!(
            "lines {lines:?} proposed to {}; the operator confirms",
            allocation
                .shares
                .iter()
                .map(|s| format!("{} {:?}", s.vehicle_id, s.lines))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        self.reallocation = Some(Reallocation {
            lines,
            from,
            shares: allocation
                .shares
                .iter()
                .map(|s| ProposedShare {
                    vehicle_id: s.vehicle_id.clone(),
                    lines: s.lines.clone(),
                })
                .collect(),
            makespan_s: allocation.makespan_s,
        });
    }

    /// The operator's yes to the proposed re-allocation: each share is queued after what its
    /// vehicle flies now.
    pub fn confirm_reallocation(&mut self) -> Result<(), RunError> {
        if !matches!(self.state, RunState::Running | RunState::Paused) {
            return Err(RunError::WrongState(
                self.state,
                "re-allocation is for a running or paused one",
            ));
        }
        let proposal = self.reallocation.take().ok_or(RunError::NothingToConfirm)?;
        for share in &proposal.shares {
            let Some(v) = self
                .vehicles
                .iter_mut()
                .find(|v| v.vehicle_id == share.vehicle_id && v.lost.is_none())
            else {
                continue;
            };
            let number = v.assignments.len() + 1;
            // At the depth it was given at the start: it leaves from home again, and the
            // others are on their lines or on their way home.
            let plan = share_plan(
                &self.id,
                number,
                &self.plan,
                &share.lines,
                v.transit_depth_m,
            );
            v.assignments.push(Assignment {
                number,
                plan_id: plan.plan_id.clone(),
                hash: plan.content_hash(),
                lines: share.lines.clone(),
                hold_s: 0.0,
                stage: Stage::Queued,
                loaded_at_s: None,
                estimated_finish_s: 0.0,
            });
        }
        self.notes.push(format!(
            "re-allocation of lines {:?} confirmed",
            proposal.lines
        ));
        Ok(())
    }

    /// Every vehicle still in the run has completed all it was given.
    fn finished(&self) -> bool {
        self.vehicles
            .iter()
            .filter(|v| v.lost.is_none())
            .all(|v| v.active().is_none())
    }

    /// Which vehicle flew each side of each line to its end: `[port, starboard]`.
    pub fn flown_by(&self) -> BTreeMap<usize, [Vec<String>; 2]> {
        let mut by: BTreeMap<usize, [Vec<String>; 2]> = BTreeMap::new();
        for v in &self.vehicles {
            for (line, sides) in &v.done {
                for (k, done) in sides.iter().enumerate() {
                    if *done {
                        by.entry(*line).or_default()[k].push(v.vehicle_id.clone());
                    }
                }
            }
        }
        by
    }
}

impl Assignment {
    /// Not yet completed or ended: the vehicle is on it or will be.
    pub fn is_open(&self) -> bool {
        !matches!(self.stage, Stage::Completed | Stage::Ended)
    }
}

/// The plan of a vehicle's `number`-th assignment: the farm's plan with its `lines` and its
/// transit depth.
pub fn share_plan(
    id: &str,
    number: usize,
    plan: &InspectionPlan,
    lines: &[usize],
    transit_depth_m: Option<f64>,
) -> MissionPlan {
    MissionPlan {
        plan_id: format!("{id}/{number}"),
        body: PlanBody::Inspection(InspectionPlan {
            lines: Some(lines.to_vec()),
            transit_depth_m,
            ..plan.clone()
        }),
    }
}

/// Why vehicle `v` is to be given up now, if it is.
fn give_up(v: &mut VehicleRun, seen: Option<&Observation>, now_unix_s: f64) -> Option<String> {
    let active = v.active()?;
    let (stage, hash, loaded_at_s) = (active.stage, active.hash.clone(), active.loaded_at_s);
    let flying = matches!(stage, Stage::Flying | Stage::Loaded | Stage::Starting);
    let online = seen.is_some_and(|s| s.online);
    if !online {
        let since = *v.offline_since_unix_s.get_or_insert(now_unix_s);
        if now_unix_s - since >= OFFLINE_GIVE_UP_S {
            return Some(format!("offline for {:.0} s", now_unix_s - since));
        }
        return None;
    }
    v.offline_since_unix_s = None;
    let seen = seen?;
    if flying {
        if let Some(b) = seen.battery_fraction {
            if b < LOW_BATTERY_FRACTION {
                return Some(format!("battery at {:.0} %", b * 100.0));
            }
        }
    }
    if stage != Stage::Flying {
        return None;
    }
    let mission = seen.mission.as_ref()?;
    // A status from before the plan was loaded still names the vehicle's previous plan.
    if mission.time_unix_s <= loaded_at_s.unwrap_or(f64::NEG_INFINITY) + STATUS_SETTLE_S {
        return None;
    }
    if mission.hash.as_deref() != Some(hash.as_str()) {
        return Some(format!(
            "its plan was replaced (it runs {})",
            mission.plan_id.as_deref().unwrap_or("no plan")
        ));
    }
    match mission.state {
        MissionState::Aborted => Some("it aborted its plan".into()),
        MissionState::Stopped => Some("its plan was stopped".into()),
        MissionState::None => Some("it holds no plan".into()),
        _ => None,
    }
}

/// Follow vehicle `v`'s mission status: each line side it leaves is flown, all of them when it
/// completes.
fn follow(v: &mut VehicleRun, seen: &Observation, notes: &mut Vec<String>) {
    let Some(mission) = seen.mission.as_ref() else {
        return;
    };
    let Some(active) = v.active() else { return };
    if active.stage != Stage::Flying || mission.hash.as_deref() != Some(active.hash.as_str()) {
        return;
    }
    let (lines, plan_id) = (active.lines.clone(), active.plan_id.clone());
    let now = match &mission.current {
        Some(PlanPoint::Line { line, side, .. }) => Some((*line, *side)),
        _ => None,
    };
    if let Some(before) = v.current {
        if now != Some(before) {
            v.mark_done(before.0, before.1);
        }
    }
    v.current = now;
    if mission.state == MissionState::Completed {
        for line in lines {
            v.mark_done(line, Side::Port);
            v.mark_done(line, Side::Starboard);
        }
        v.current = None;
        if let Some(a) = v.active_mut() {
            a.stage = Stage::Completed;
        }
        notes.push(format!("{}: completed {plan_id}", v.vehicle_id));
    }
}

#[cfg(test)]
#[path = "run_tests.rs"]
mod tests;
