//! The mission state machine: which plan is loaded (revision, hash), its state, progress and the
//! point it is at, and the operator's commands with an acknowledgement for each.
//! No clock and no IO: time is the `t_s` passed in; the executor reports progress into it.

use protocol::geo::LocalFrame;
use protocol::{
    Command, CommandAck, CommandKind, MissionPlan, MissionPut, MissionReply, MissionState,
    MissionStatus, PlanBody, PlanPoint, Severity, Side, VehicleEvent, VehicleMode,
};
use thiserror::Error;

use super::local::LocalPlan;
use protocol::mission::{validate, OperatingArea, ValidPlan, VehicleLimits};

/// The phase an inspection plan starts in; the inspection mission reports its own points after.
pub const INSPECTION_START_PHASE: &str = "transit";

/// Most events kept for the shell to take; older ones are dropped so an undrained manager
/// cannot grow without bound.
pub const MAX_PENDING_EVENTS: usize = 256;

/// What the manager validates plans against and converts them with.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionConfig {
    pub limits: VehicleLimits,
    pub area: Option<OperatingArea>,
    /// The local frame plans are converted into (the farm origin).
    pub frame: LocalFrame,
}

/// A progress report the manager did not take.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProgressError {
    #[error("progress ignored: the mission is {0:?}, not running")]
    NotRunning(MissionState),
    #[error("progress fraction {0:?} is not a number in 0..1")]
    BadFraction(f64),
    #[error("progress point {0} is not in the current plan")]
    PointNotInPlan(String),
}

struct Loaded {
    plan: ValidPlan,
    local: LocalPlan,
    revision: u64,
}

/// The vehicle's mission state machine.
///
/// Command rules (every command is acknowledged; repeats are harmless no-ops so a retry over a
/// lossy link never changes the outcome):
///
/// | command | accepted when | effect |
/// |---|---|---|
/// | start | a plan is loaded, not paused, no emergency | runs the plan from its beginning (a stopped, completed or aborted plan starts again); no-op while running |
/// | stop | always | running or paused → stopped, the vehicle holds; otherwise a no-op |
/// | pause | running (no-op while paused) | paused, remembering the current point |
/// | resume | paused (no-op while running) | running again from the paused point |
/// | abort | always | aborted, emergency raised and latched |
/// | clear_emergency | always | lowers the latched emergency; the plan stays aborted until started |
///
/// Plans (`put_plan`): a plan is validated whole; on rejection nothing changes. An accepted plan
/// gets the next revision and replaces the old one atomically: if the old plan was running the
/// new one runs from its beginning at once; otherwise (paused included: its paused point means
/// nothing in the new plan) it is ready and waits for start. Re-sending the plan that is already
/// loaded (same hash) is acknowledged with the same revision and changes nothing. While an
/// emergency is latched plans are refused.
pub struct MissionManager {
    vehicle_id: String,
    config: MissionConfig,
    loaded: Option<Loaded>,
    revision: u64,
    state: MissionState,
    progress: f64,
    current: Option<PlanPoint>,
    paused_at: Option<PlanPoint>,
    emergency: Option<String>,
    last_change_s: f64,
    events: Vec<VehicleEvent>,
    /// The point whose stage (leg, line side or phase) was last told in an event.
    told_stage: Option<PlanPoint>,
}

impl MissionManager {
    /// A manager with no plan, for vehicle `vehicle_id`.
    pub fn new(vehicle_id: impl Into<String>, config: MissionConfig) -> Self {
        Self {
            vehicle_id: vehicle_id.into(),
            config,
            loaded: None,
            revision: 0,
            state: MissionState::None,
            progress: 0.0,
            current: None,
            paused_at: None,
            emergency: None,
            last_change_s: 0.0,
            events: Vec::new(),
            told_stage: None,
        }
    }

    /// Answer a `kelpie/v/{id}/mission` query.
    pub fn handle_put(&mut self, put: &MissionPut, t_s: f64) -> MissionReply {
        self.put_plan(put.plan.clone(), &put.request_id, t_s)
    }

    /// Validate `plan` and load it whole, or reject it and keep the old plan untouched.
    pub fn put_plan(&mut self, plan: MissionPlan, request_id: &str, t_s: f64) -> MissionReply {
        let state_before = self.state;
        let reply = self.load(plan, request_id, t_s);
        let verdict = if reply.accepted {
            "accepted"
        } else {
            "rejected"
        };
        let text = format!(
            "plan {} {verdict} (revision {}): {}",
            reply.plan_id,
            reply.revision,
            reply.reason.as_deref().unwrap_or("")
        );
        let severity = if reply.accepted {
            Severity::Info
        } else {
            Severity::Warning
        };
        self.record(t_s, severity, "mission", text);
        self.note_transition(state_before, t_s);
        reply
    }

    fn load(&mut self, plan: MissionPlan, request_id: &str, t_s: f64) -> MissionReply {
        let plan_id = plan.plan_id.clone();
        if let Some(reason) = &self.emergency {
            let reason =
                format!("emergency latched ({reason}): send clear_emergency before a new plan");
            return self.plan_reply(request_id, plan_id, false, Some(reason));
        }
        let valid = match validate(&plan, &self.config.limits, self.config.area.as_ref()) {
            Ok(valid) => valid,
            Err(error) => {
                return self.plan_reply(request_id, plan_id, false, Some(error.to_string()))
            }
        };
        if self.hash() == Some(valid.hash()) {
            let reason = format!(
                "identical to the loaded plan (revision {}); nothing changed",
                self.revision
            );
            return self.plan_reply(request_id, plan_id, true, Some(reason));
        }
        self.revision += 1;
        let local = LocalPlan::new(&valid, &self.config.frame);
        self.loaded = Some(Loaded {
            plan: valid,
            local,
            revision: self.revision,
        });
        self.paused_at = None;
        self.progress = 0.0;
        self.told_stage = None;
        let reason = if self.state == MissionState::Running {
            self.current = self.first_point();
            format!(
                "replaced the running plan; revision {} runs from its beginning",
                self.revision
            )
        } else {
            self.state = MissionState::Ready;
            self.current = None;
            format!("loaded as revision {}; waiting for start", self.revision)
        };
        self.last_change_s = t_s;
        self.plan_reply(request_id, plan_id, true, Some(reason))
    }

    fn plan_reply(
        &self,
        request_id: &str,
        plan_id: String,
        accepted: bool,
        reason: Option<String>,
    ) -> MissionReply {
        MissionReply {
            vehicle_id: self.vehicle_id.clone(),
            request_id: request_id.to_string(),
            plan_id,
            accepted,
            revision: self.revision,
            hash: self.hash().map(str::to_string),
            reason,
        }
    }

    /// Answer a `kelpie/v/{id}/cmd` query.
    pub fn handle_command(&mut self, command: &Command, t_s: f64) -> CommandAck {
        self.command(command.command, &command.request_id, t_s)
    }

    /// Apply an operator command (rules in the type's docs) and acknowledge it.
    pub fn command(&mut self, kind: CommandKind, request_id: &str, t_s: f64) -> CommandAck {
        let state_before = self.state;
        let outcome = match kind {
            CommandKind::Start => self.start(),
            CommandKind::Stop => self.stop(),
            CommandKind::Pause => self.pause(),
            CommandKind::Resume => self.resume(),
            CommandKind::Abort => Ok(self.latch_emergency("operator abort")),
            CommandKind::ClearEmergency => Ok(self.clear_emergency()),
        };
        if self.state != state_before
            || kind == CommandKind::Abort
            || kind == CommandKind::ClearEmergency
        {
            self.last_change_s = t_s;
        }
        let (accepted, reason) = match outcome {
            Ok(done) => (true, done),
            Err(refused) => (false, refused),
        };
        let verdict = if accepted { "done" } else { "refused" };
        let severity = match (kind, accepted) {
            (CommandKind::Abort, _) => Severity::Critical,
            (_, false) => Severity::Warning,
            (_, true) => Severity::Info,
        };
        let text = format!("{} {verdict}: {reason}", kind.name());
        self.record(t_s, severity, "command", text);
        self.note_transition(state_before, t_s);
        CommandAck {
            vehicle_id: self.vehicle_id.clone(),
            request_id: request_id.to_string(),
            command: kind,
            accepted,
            reason: Some(reason),
            mode: self.mode(),
        }
    }

    fn start(&mut self) -> Result<String, String> {
        if let Some(reason) = &self.emergency {
            return Err(format!(
                "emergency latched ({reason}): send clear_emergency first"
            ));
        }
        let Some(loaded) = &self.loaded else {
            return Err("no plan loaded".to_string());
        };
        match self.state {
            MissionState::Running => Ok("already running".to_string()),
            MissionState::Paused => Err(format!(
                "paused at {}: send resume to continue, or stop and then start to begin again",
                describe_opt(self.paused_at.as_ref())
            )),
            MissionState::None
            | MissionState::Ready
            | MissionState::Stopped
            | MissionState::Completed
            | MissionState::Aborted => {
                let message = format!(
                    "started plan {} revision {} from its beginning",
                    loaded.plan.plan_id(),
                    loaded.revision
                );
                self.told_stage = None;
                self.state = MissionState::Running;
                self.progress = 0.0;
                self.paused_at = None;
                self.current = self.first_point();
                Ok(message)
            }
        }
    }

    fn stop(&mut self) -> Result<String, String> {
        match self.state {
            MissionState::Running | MissionState::Paused => {
                self.state = MissionState::Stopped;
                self.paused_at = None;
                Ok("stopped; the plan has ended and the vehicle holds".to_string())
            }
            other => Ok(format!(
                "nothing running (state {}); the vehicle holds",
                state_name(other)
            )),
        }
    }

    fn pause(&mut self) -> Result<String, String> {
        match self.state {
            MissionState::Running => {
                self.state = MissionState::Paused;
                self.paused_at = self.current.clone().or_else(|| self.first_point());
                Ok(format!(
                    "paused at {}; the vehicle holds",
                    describe_opt(self.paused_at.as_ref())
                ))
            }
            MissionState::Paused => Ok(format!(
                "already paused at {}",
                describe_opt(self.paused_at.as_ref())
            )),
            other => Err(format!(
                "cannot pause: the mission is not running (state {})",
                state_name(other)
            )),
        }
    }

    fn resume(&mut self) -> Result<String, String> {
        match self.state {
            MissionState::Paused => {
                self.state = MissionState::Running;
                self.current = self.paused_at.take().or_else(|| self.first_point());
                Ok(format!(
                    "resumed at {}",
                    describe_opt(self.current.as_ref())
                ))
            }
            MissionState::Running => Ok("already running".to_string()),
            other => Err(format!(
                "cannot resume: the mission is not paused (state {})",
                state_name(other)
            )),
        }
    }

    fn latch_emergency(&mut self, reason: &str) -> String {
        if let Some(existing) = &self.emergency {
            return format!("emergency already latched ({existing}); surfacing");
        }
        self.emergency = Some(reason.to_string());
        self.paused_at = None;
        if self.loaded.is_some() {
            self.state = MissionState::Aborted;
        }
        format!("{reason}: emergency surface; latched until clear_emergency")
    }

    fn clear_emergency(&mut self) -> String {
        match self.emergency.take() {
            Some(reason) => format!(
                "emergency ({reason}) cleared; start runs the plan again from its beginning"
            ),
            None => "no emergency latched".to_string(),
        }
    }

    /// Raise and latch an emergency found on board (leak, depth, lost data...): the plan is
    /// aborted. True when this raised it, false when one was already latched.
    pub fn raise_emergency(&mut self, reason: &str, t_s: f64) -> bool {
        let newly = self.emergency.is_none();
        let state_before = self.state;
        let text = self.latch_emergency(reason);
        if newly {
            self.last_change_s = t_s;
            self.record(t_s, Severity::Critical, "emergency", text);
            self.note_transition(state_before, t_s);
        }
        newly
    }

    /// Report a fault the vehicle handles on its own (a fix waited out, ...) as a warning event.
    pub fn note_fault(&mut self, t_s: f64, text: String) {
        self.record(t_s, Severity::Warning, "fault", text);
    }

    /// Tell, in an event, that the running plan has moved on to another stage: a waypoint leg,
    /// a line side or a phase of the inspection (of the point last reported by
    /// [`Self::report_progress`]). The shore's event log then reads as the story of the run,
    /// and a vehicle out of touch still has that story to replay when it is back.
    fn note_stage(&mut self, t_s: f64) {
        if self.state != MissionState::Running {
            return;
        }
        let Some(current) = &self.current else {
            return;
        };
        if self
            .told_stage
            .as_ref()
            .is_some_and(|told| same_stage(told, current))
        {
            return;
        }
        let text = format!("now on {}", stage_name(current));
        self.told_stage = Some(current.clone());
        self.record(t_s, Severity::Info, "progress", text);
    }

    /// The events since the last call (plans accepted or rejected, command outcomes, state
    /// transitions, emergencies), oldest first, for `kelpie/v/{id}/events`.
    pub fn take_events(&mut self) -> Vec<VehicleEvent> {
        std::mem::take(&mut self.events)
    }

    fn record(&mut self, t_s: f64, severity: Severity, category: &str, text: String) {
        if self.events.len() >= MAX_PENDING_EVENTS {
            self.events.remove(0);
        }
        self.events.push(VehicleEvent {
            vehicle_id: self.vehicle_id.clone(),
            time_unix_s: t_s,
            severity,
            category: category.to_string(),
            text,
        });
    }

    fn note_transition(&mut self, before: MissionState, t_s: f64) {
        if self.state != before {
            let text = format!(
                "mission {} -> {}",
                state_name(before),
                state_name(self.state)
            );
            self.record(t_s, Severity::Info, "transition", text);
        }
    }

    /// The executor's report, at `t_s`, of where the running plan is and the fraction done
    /// (0-1). Taken only while running, so a late report can never move a paused point; a new
    /// stage it reaches is told in an event ([`Self::note_stage`]).
    pub fn report_progress(
        &mut self,
        t_s: f64,
        point: PlanPoint,
        fraction: f64,
    ) -> Result<(), ProgressError> {
        if self.state != MissionState::Running {
            return Err(ProgressError::NotRunning(self.state));
        }
        if !(0.0..=1.0).contains(&fraction) {
            return Err(ProgressError::BadFraction(fraction));
        }
        if !self.point_in_plan(&point) {
            return Err(ProgressError::PointNotInPlan(describe(&point)));
        }
        self.current = Some(point);
        self.progress = fraction;
        self.note_stage(t_s);
        Ok(())
    }

    /// The executor's report that the plan is done: running → completed.
    pub fn complete(&mut self, t_s: f64) -> Result<(), ProgressError> {
        if self.state != MissionState::Running {
            return Err(ProgressError::NotRunning(self.state));
        }
        self.state = MissionState::Completed;
        self.progress = 1.0;
        self.last_change_s = t_s;
        self.note_transition(MissionState::Running, t_s);
        Ok(())
    }

    fn point_in_plan(&self, point: &PlanPoint) -> bool {
        let Some(loaded) = &self.loaded else {
            return false;
        };
        match (&loaded.local, point) {
            (LocalPlan::Waypoints(legs), PlanPoint::Waypoint { leg, along_m }) => {
                *leg < legs.len() && along_m.is_finite()
            }
            (LocalPlan::Inspection(inspection), PlanPoint::Line { line, along_m, .. }) => {
                *line < inspection.lines.len() && along_m.is_finite()
            }
            (LocalPlan::Inspection(_), PlanPoint::Phase { .. }) => true,
            _ => false,
        }
    }

    fn first_point(&self) -> Option<PlanPoint> {
        self.loaded
            .as_ref()
            .map(|loaded| match loaded.plan.plan().body {
                PlanBody::Waypoints(_) => PlanPoint::Waypoint {
                    leg: 0,
                    along_m: 0.0,
                },
                PlanBody::Inspection(_) => PlanPoint::Phase {
                    name: INSPECTION_START_PHASE.to_string(),
                },
            })
    }

    /// The status message for `kelpie/v/{id}/mission/status` at `t_s`.
    pub fn status(&self, t_s: f64) -> MissionStatus {
        MissionStatus {
            vehicle_id: self.vehicle_id.clone(),
            time_unix_s: t_s,
            plan_id: self.loaded.as_ref().map(|l| l.plan.plan_id().to_string()),
            revision: self.revision,
            hash: self.hash().map(str::to_string),
            state: self.state,
            progress: self.progress,
            current: self.current.clone(),
            paused_at: self.paused_at.clone(),
        }
    }

    /// The mission state.
    pub fn state(&self) -> MissionState {
        self.state
    }

    /// True while the plan should be executed (the "plan is go" flag of SAM's tree).
    pub fn is_running(&self) -> bool {
        self.state == MissionState::Running
    }

    /// The vehicle mode implied by the mission (for telemetry and acks).
    pub fn mode(&self) -> VehicleMode {
        if self.emergency.is_some() {
            return VehicleMode::Emergency;
        }
        match self.state {
            MissionState::Running => VehicleMode::Executing,
            MissionState::Paused => VehicleMode::Paused,
            _ => VehicleMode::Idle,
        }
    }

    /// True while an emergency is latched.
    pub fn emergency(&self) -> bool {
        self.emergency.is_some()
    }

    /// Why the latched emergency was raised.
    pub fn emergency_reason(&self) -> Option<&str> {
        self.emergency.as_deref()
    }

    /// Revision of the latest accepted plan (0 before any).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Hash of the loaded plan.
    pub fn hash(&self) -> Option<&str> {
        self.loaded.as_ref().map(|l| l.plan.hash())
    }

    /// The loaded plan.
    pub fn plan(&self) -> Option<&ValidPlan> {
        self.loaded.as_ref().map(|l| &l.plan)
    }

    /// The loaded plan in the local frame.
    pub fn local_plan(&self) -> Option<&LocalPlan> {
        self.loaded.as_ref().map(|l| &l.local)
    }

    /// Where the plan is (set from start on; kept after it ends).
    pub fn current(&self) -> Option<&PlanPoint> {
        self.current.as_ref()
    }

    /// Where the plan paused; set only while paused.
    pub fn paused_at(&self) -> Option<&PlanPoint> {
        self.paused_at.as_ref()
    }

    /// Fraction of the plan done, 0-1.
    pub fn progress(&self) -> f64 {
        self.progress
    }

    /// `t_s` of the latest change of plan, state or emergency (for publishing on change).
    pub fn last_change_s(&self) -> f64 {
        self.last_change_s
    }

    /// The configuration plans are checked against.
    pub fn config(&self) -> &MissionConfig {
        &self.config
    }
}

fn state_name(state: MissionState) -> &'static str {
    match state {
        MissionState::None => "no plan",
        MissionState::Ready => "ready",
        MissionState::Running => "running",
        MissionState::Paused => "paused",
        MissionState::Stopped => "stopped",
        MissionState::Completed => "completed",
        MissionState::Aborted => "aborted",
    }
}

/// A plan point in words, for acks.
pub fn describe(point: &PlanPoint) -> String {
    match point {
        PlanPoint::Waypoint { leg, along_m } => format!("leg {leg}, {along_m:.1} m along"),
        PlanPoint::Line {
            line,
            side,
            along_m,
        } => {
            let side = match side {
                Side::Port => "port",
                Side::Starboard => "starboard",
            };
            format!("line {line} {side} side, {along_m:.1} m along")
        }
        PlanPoint::Phase { name } => format!("phase {name}"),
    }
}

/// Whether two plan points are on the same stage (how far along aside).
fn same_stage(a: &PlanPoint, b: &PlanPoint) -> bool {
    match (a, b) {
        (PlanPoint::Waypoint { leg: a, .. }, PlanPoint::Waypoint { leg: b, .. }) => a == b,
        (
            PlanPoint::Line {
                line: a, side: sa, ..
            },
            PlanPoint::Line {
                line: b, side: sb, ..
            },
        ) => a == b && sa == sb,
        (PlanPoint::Phase { name: a }, PlanPoint::Phase { name: b }) => a == b,
        _ => false,
    }
}

/// The stage a plan point belongs to, without how far along it is.
fn stage_name(point: &PlanPoint) -> String {
    match point {
        PlanPoint::Waypoint { leg, .. } => format!("leg {leg}"),
        PlanPoint::Line { line, side, .. } => {
            let side = match side {
                Side::Port => "port",
                Side::Starboard => "starboard",
            };
            format!("line {line} {side} side")
        }
        PlanPoint::Phase { name } => format!("phase {name}"),
    }
}

fn describe_opt(point: Option<&PlanPoint>) -> String {
    point.map_or_else(|| "the beginning".to_string(), describe)
}
