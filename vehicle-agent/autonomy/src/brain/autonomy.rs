//! `Autonomy`, the whole on-board brain: readings in, actuator commands out, with operator
//! commands, plans and status in `protocol` types. It owns navigation, watchdogs, safety, the
//! Kelpie tree, the mission manager and the missions; it sees readings only, never sim truth.

use protocol::geo::LocalFrame;
use protocol::{
    BtSnapshot, BuoyEstimate, Command, CommandAck, CommandKind, Detections, FarmMap, LineEstimate,
    MapPoint, MissionPut, MissionReply, MissionState, MissionStatus, RawDetection, RopeFit,
    SonarFrame, Telemetry, VehicleEvent, VehicleMode,
};

use crate::bt::{TickClock, Tree};
use crate::control::LosGuidance;
use crate::mission::{LocalPlan, LocalPoint, MissionConfig, MissionManager};
use crate::nav::Ekf;
use hardware::pose::PoseEstimate;
use hardware::{ActuatorCommand, SensorKind, SensorReading, Stamped};

use super::config::AutonomyConfig;
use super::detection_log::{ChainCounts, DetectionLog};
use super::inspection::{Inspection, SURFACED_DEPTH_M};
use super::liveness::{reading_values, Liveness};
use super::perceive::Sidescan;
use super::safety::{SafetyInputs, SafetyMonitor, SafetyStatus};
use super::steer::{Helm, Steer};
use super::tree::kelpie_tree;
use super::watchdog::Watchdogs;
use super::waterfall_tap::WaterfallTap;
use super::waypoint_run::WaypointRun;

/// The DVL must deliver below this depth (above it, at the surface, it may lose lock in the waves).
pub const DVL_ARM_DEPTH_M: f64 = 0.8;
/// ... and within this pitch, rad (the DVL loses lock beyond about 0.5 rad).
pub const DVL_ARM_PITCH_RAD: f64 = 0.35;

pub use super::waypoint_run::WAYPOINT_ARRIVAL_M;
/// Propellers at this speed or more drive the vehicle (SAM cruises at about 600 rpm), rpm.
pub const PROPELLED_MIN_RPM: f64 = 100.0;

/// Crab angle (heading against the course over the ground) beyond which a sidescan that looks
/// square to the heading no longer looks square to the track, rad: at 30 deg a 3 m standoff is
/// seen 3.5 m out along a slant that leaves the rope's echo smeared along the pass (assumed,
/// from the swath geometry; SAM's runs crab a few degrees).
pub const MAX_CRAB_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// ... held this long with the sidescan on, s, before it is reported ...
pub const CRAB_FOR_S: f64 = 10.0;
/// ... and reported again at most this often, s.
pub const CRAB_REPORT_EVERY_S: f64 = 300.0;
/// Ground speeds below this give no meaningful course, m/s.
const CRAB_MIN_SPEED_MPS: f64 = 0.3;

/// The mission being flown.
pub(crate) enum Run {
    Waypoints(Box<WaypointRun>),
    Inspection(Box<Inspection>),
}

/// The tree's blackboard: everything the nodes read and write.
pub struct Brain {
    pub(crate) cfg: AutonomyConfig,
    pub(crate) frame: LocalFrame,
    pub(crate) mission: MissionManager,
    pub(crate) ekf: Ekf,
    pub(crate) helm: Helm,
    pub(crate) watchdogs: Watchdogs,
    pub(crate) liveness: Liveness,
    pub(crate) safety: SafetyMonitor,
    pub(crate) status: SafetyStatus,
    pub(crate) inputs: SafetyInputs,
    pub(crate) pose: PoseEstimate,
    pub(crate) sss: Sidescan,
    /// What the sidescan placed, for the shore.
    pub(crate) detections: DetectionLog,
    /// The newest ping of each side, for the shore's waterfall.
    pub(crate) waterfall: WaterfallTap,
    pub(crate) run: Option<(u64, Run)>,
    pub(crate) steer: Steer,
    pub(crate) hold_depth_m: Option<f64>,
    /// Emergencies raised on board or by abort: (t_s, reason).
    pub(crate) emergencies: Vec<(f64, String)>,
    pub(crate) t_s: f64,
    los: LosGuidance,
    /// Since when the vehicle has crabbed past [`MAX_CRAB_RAD`] with the sidescan on.
    crab_since_s: Option<f64>,
    /// When a crab was last reported.
    crab_reported_s: Option<f64>,
}

/// The whole on-board brain.
pub struct Autonomy {
    brain: Brain,
    tree: Tree<Brain>,
    clock: TickClock,
}

impl Autonomy {
    /// A brain for the local frame `frame` (the farm origin), idle at the surface with no plan.
    pub fn new(cfg: AutonomyConfig, frame: LocalFrame) -> Self {
        let mission = MissionManager::new(
            cfg.vehicle_id.clone(),
            MissionConfig {
                limits: cfg.limits.clone(),
                area: cfg.safety.area.clone(),
                frame,
            },
        );
        // A zero or bad rate falls back to SAM's 3 Hz, never to a panic.
        let clock = TickClock::new(cfg.bt_rate_hz)
            .or_else(|_| TickClock::new(3.0))
            .unwrap_or_else(|_| unreachable_clock());
        let ekf = Ekf::new(cfg.nav.clone(), frame, None);
        // The filter's own belief from the start: its initial uncertainty is large, so nothing
        // shows the vehicle sure of a position before a step has run (a default pose would
        // claim the farm origin with no uncertainty at all).
        let pose = ekf.estimate();
        let brain = Brain {
            ekf,
            helm: Helm::new(cfg.autopilot.clone()),
            watchdogs: Watchdogs::new(&cfg.watches),
            liveness: Liveness::new(&cfg.stuck),
            safety: SafetyMonitor::new(cfg.safety.clone()),
            status: SafetyStatus::default(),
            inputs: SafetyInputs::default(),
            pose,
            sss: Sidescan::with_detector(cfg.sidescan_detector),
            detections: DetectionLog::new(),
            waterfall: WaterfallTap::new(),
            run: None,
            steer: Steer::Surface,
            hold_depth_m: None,
            emergencies: Vec::new(),
            t_s: 0.0,
            crab_since_s: None,
            crab_reported_s: None,
            los: LosGuidance {
                lookahead_m: cfg.inspection.lookahead_m,
            },
            mission,
            frame,
            cfg,
        };
        Self {
            brain,
            tree: Tree::new(kelpie_tree()),
            clock,
        }
    }

    /// One control step at `t_s` with the readings that arrived since the last one.
    pub fn step(&mut self, t_s: f64, readings: &[Stamped<SensorReading>]) -> ActuatorCommand {
        let b = &mut self.brain;
        b.t_s = t_s;
        for r in readings {
            b.watchdogs.feed(r.reading.sensor(), r.t_s);
            if let Some((sensor, value)) = reading_values(&r.reading) {
                b.liveness.feed(sensor, r.t_s, value);
            }
            match &r.reading {
                SensorReading::Sonar(ping) => {
                    b.ekf.predict_to(r.t_s);
                    let pose = b.ekf.estimate();
                    let before = ChainCounts::of(&b.sss);
                    b.sss.ping(ping, &pose);
                    let found = b
                        .detections
                        .note_ping(r.t_s, ping.side, &pose, before, &b.sss);
                    b.waterfall.note(r.t_s, ping, &found);
                    continue;
                }
                SensorReading::Leak(l) => b.inputs.leak = l.leak,
                SensorReading::Battery(bat) => b.inputs.battery_fraction = Some(bat.fraction),
                SensorReading::Depth(d) => b.inputs.depth_m = Some(d.depth_m),
                SensorReading::Dvl(d) => b.inputs.altitude_m = Some(d.altitude_m),
                SensorReading::Altimeter(a) => b.inputs.altitude_m = Some(a.altitude_m),
                _ => {}
            }
            // A reading the filter refuses (gated, stale) is not used; the brain goes on.
            let _ = b.ekf.handle(r);
        }
        b.ekf.predict_to(t_s);
        b.pose = b.ekf.estimate();
        b.arm_watchdogs(t_s);
        b.watch_crab(t_s);
        let mut status = b.safety.check(t_s, &b.pose, &b.inputs);
        status.data = b
            .watchdogs
            .silence(t_s)
            .map(|s| s.describe())
            .or_else(|| b.liveness.stuck(t_s).map(|s| s.describe()));
        b.status = status;
        if self.clock.poll(t_s) {
            self.tree.tick(&mut self.brain, t_s);
        }
        let b = &mut self.brain;
        if let Some((_, Run::Inspection(insp))) = &b.run {
            let mapped: Vec<_> = insp
                .mapped_buoys()
                .unwrap_or(&[])
                .iter()
                .map(|(m, _)| *m)
                .collect();
            b.detections.refresh_last_seen(&mapped, b.sss.buoy_points());
        }
        let cmd = b.helm.command(t_s, &b.pose, b.steer);
        b.inputs.commanded_rpm = cmd.rpm;
        let propelled = cmd.rpm.abs() >= PROPELLED_MIN_RPM;
        b.ekf.set_propelled(propelled);
        b.liveness.set_under_way(propelled, t_s);
        cmd
    }

    /// Apply an operator command and acknowledge it.
    pub fn command(&mut self, command: &Command) -> CommandAck {
        let b = &mut self.brain;
        let before = b.mission.state();
        let ack = b.mission.handle_command(command, b.t_s);
        let now = b.mission.state();
        if command.command == CommandKind::Start
            && now == MissionState::Running
            && before != MissionState::Running
        {
            // A start runs the plan from its beginning.
            b.run = None;
        }
        if command.command == CommandKind::Abort {
            b.note_emergency("operator abort");
        }
        if command.command == CommandKind::ClearEmergency && !b.mission.emergency() {
            self.tree.reset_latch("SafetyLatch");
        }
        ack
    }

    /// Accept a plan whole or reject it with the reason, keeping the old one.
    pub fn put_plan(&mut self, put: &MissionPut) -> MissionReply {
        let b = &mut self.brain;
        b.mission.handle_put(put, b.t_s)
    }

    /// Telemetry from the estimate.
    pub fn telemetry(&self) -> Telemetry {
        let b = &self.brain;
        let p = &b.pose;
        let (lat, lon) = b.frame.to_geo(p.north_m, p.east_m);
        let (depth_setpoint_m, heading_setpoint_rad) = b.steer.setpoints();
        Telemetry {
            vehicle_id: b.cfg.vehicle_id.clone(),
            time_unix_s: b.t_s,
            lat,
            lon,
            north_m: p.north_m,
            east_m: p.east_m,
            depth_m: p.depth_m,
            altitude_m: p.altitude_m,
            heading_deg: p.heading_rad.to_degrees().rem_euclid(360.0),
            pitch_deg: p.pitch_rad.to_degrees(),
            speed_mps: p.speed_mps(),
            position_std_m: p.position_std_m(),
            mode: self.mode(),
            battery_fraction: b.inputs.battery_fraction.unwrap_or(0.0),
            bt_tip: self.tree.tip().map(str::to_string),
            depth_setpoint_m,
            heading_setpoint_deg: heading_setpoint_rad.map(|h| h.to_degrees().rem_euclid(360.0)),
        }
    }

    /// The vehicle mode (emergency over everything).
    pub fn mode(&self) -> VehicleMode {
        self.brain.mission.mode()
    }

    pub fn mission_status(&self) -> MissionStatus {
        self.brain.mission.status(self.brain.t_s)
    }

    /// What the plan preview needs of this vehicle now: its plan checks, how it flies and where
    /// it is. A copy, so a preview can be worked out away from the control loop.
    pub fn planner(&self) -> super::preview::Planner {
        let b = &self.brain;
        super::preview::Planner {
            mission: b.mission.config().clone(),
            tuning: b.cfg.inspection,
            tick_s: 1.0 / b.cfg.bt_rate_hz.max(1.0),
            start: b.pose,
        }
    }

    /// The frame's origin, the plan limits and the vehicle's id, as configured.
    pub fn config(&self) -> &AutonomyConfig {
        &self.brain.cfg
    }

    /// The local frame the estimate is in (its origin is the farm's).
    pub fn frame(&self) -> LocalFrame {
        self.brain.frame
    }

    /// The mission manager, for state queries.
    pub fn mission(&self) -> &MissionManager {
        &self.brain.mission
    }

    /// Where the running inspection's lines came from (prior, ropes or buoys), if one runs.
    pub fn map_source(&self) -> Option<super::inspection::MapSource> {
        match &self.brain.run {
            Some((_, Run::Inspection(insp))) => Some(insp.map_source()),
            _ => None,
        }
    }

    /// The farm as mapped by the running inspection, if any.
    pub fn farm_map(&self) -> Option<FarmMap> {
        let b = &self.brain;
        let Some((_, Run::Inspection(insp))) = &b.run else {
            return None;
        };
        let point = |p: [f64; 2]| {
            let (lat, lon) = b.frame.to_geo(p[0], p[1]);
            MapPoint {
                lat,
                lon,
                north_m: p[0],
                east_m: p[1],
            }
        };
        let buoys = insp
            .mapped_buoys()
            .unwrap_or(&[])
            .iter()
            .enumerate()
            .map(|(id, (m, count))| {
                let (lat, lon) = b.frame.to_geo(m.north_m, m.east_m);
                let var = m.std_m * m.std_m;
                BuoyEstimate {
                    id,
                    lat,
                    lon,
                    north_m: m.north_m,
                    east_m: m.east_m,
                    cov_ne_m2: [[var, 0.0], [0.0, var]],
                    count: *count,
                    last_seen_unix_s: b.detections.last_seen_s(id),
                }
            })
            .collect();
        let lines = insp
            .lines()
            .iter()
            .enumerate()
            .map(|(id, l)| LineEstimate {
                id,
                start: point(l.start),
                end: point(l.end),
                heading_deg: l.heading_rad().to_degrees().rem_euclid(360.0),
                lateral_std_m: 0.0,
                buoy_ids: Vec::new(),
            })
            .collect();
        let rope_fit = b.sss.rope_fit().map(|f| RopeFit {
            start: point(f.start),
            end: point(f.end),
            inlier_ratio: f.inlier_ratio,
            detections: b.sss.rope_detections(),
        });
        Some(FarmMap {
            vehicle_id: b.cfg.vehicle_id.clone(),
            time_unix_s: b.t_s,
            buoys,
            lines,
            rope_fit,
            coverage: insp.coverage(),
        })
    }

    /// The newest sidescan row of both sides, once per new ping (`time_unix_s` in vehicle
    /// seconds, for the shell to stamp); `None` when the sonar has not pinged since.
    pub fn sonar_frame(&mut self) -> Option<SonarFrame> {
        let row = self.brain.waterfall.take()?;
        Some(SonarFrame {
            vehicle_id: self.brain.cfg.vehicle_id.clone(),
            time_unix_s: row.t_s,
            range_m: row.range_m,
            port: row.port,
            starboard: row.starboard,
            detections: row.marks,
        })
    }

    /// Up to `max` of the detections placed since the last call, oldest first (times in vehicle
    /// seconds); `None` when there are none.
    pub fn drain_detections(&mut self, max: usize) -> Option<Detections> {
        let b = &mut self.brain;
        let found = b.detections.drain(max);
        let last = found.last()?.t_s;
        let detections = found
            .iter()
            .map(|s| {
                let (lat, lon) = b.frame.to_geo(s.north_m, s.east_m);
                RawDetection {
                    kind: s.kind,
                    side: s.side,
                    lat,
                    lon,
                    north_m: s.north_m,
                    east_m: s.east_m,
                    time_unix_s: s.t_s,
                }
            })
            .collect();
        Some(Detections {
            vehicle_id: b.cfg.vehicle_id.clone(),
            time_unix_s: last,
            detections,
        })
    }

    pub fn bt_snapshot(&self) -> BtSnapshot {
        self.tree
            .snapshot_message(&self.brain.cfg.vehicle_id, self.brain.t_s)
    }

    /// Events since the last call (mission, commands, emergencies).
    pub fn drain_events(&mut self) -> Vec<VehicleEvent> {
        self.brain.mission.take_events()
    }

    /// Every emergency raised so far: (t_s, reason).
    pub fn emergencies(&self) -> &[(f64, String)] {
        &self.brain.emergencies
    }

    /// The navigation estimate.
    pub fn pose(&self) -> &PoseEstimate {
        &self.brain.pose
    }

    /// Whether the inspection is following a detected rope now.
    pub fn following_rope(&self) -> bool {
        matches!(&self.brain.run, Some((_, Run::Inspection(i))) if i.on_rope())
    }

    /// Sidescan pings processed, rope detections accepted, buoy detections held.
    pub fn perception_counts(&self) -> (u64, u64, usize) {
        let (pings, ropes) = self.brain.sss.counts();
        (pings, ropes, self.brain.sss.buoy_points().len())
    }

    /// Every buoy detection held for the map, local frame (north, east).
    pub fn buoy_detections(&self) -> &[[f64; 2]] {
        self.brain.sss.buoy_points()
    }

    /// The signal-change ratio of each buoy detection, in the order of `buoy_detections`.
    pub fn buoy_detection_ratios(&self) -> &[f64] {
        self.brain.sss.buoy_ratios()
    }

    /// The lines as the inspection's circuit placed them, local frame (north, east).
    pub fn circuit_lines(&self) -> Vec<[[f64; 2]; 2]> {
        match &self.brain.run {
            Some((_, Run::Inspection(insp))) => insp
                .circuit_lines()
                .unwrap_or_default()
                .iter()
                .map(|l| [l.start, l.end])
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The circuit's rope detections (local frame).
    pub fn survey_rope_detections(&self) -> &[[f64; 2]] {
        self.brain.sss.survey_ropes()
    }

    /// The signal-change ratio of each of the circuit's rope detections.
    pub fn survey_rope_ratios(&self) -> &[f64] {
        self.brain.sss.survey_rope_ratios()
    }

    /// Every rope detection the tracker accepted (bounded), local frame (north, east).
    pub fn rope_detections_log(&self) -> &[[f64; 2]] {
        self.brain.sss.rope_log()
    }

    /// The tree rendered as text, for the terminal.
    pub fn render_tree(&self) -> String {
        self.tree.render()
    }
}

/// `TickClock::new(3.0)` cannot fail; this keeps `new` free of `expect`.
fn unreachable_clock() -> TickClock {
    match TickClock::new(1.0) {
        Ok(c) => c,
        Err(_) => unreachable!("a 1 Hz clock is valid"),
    }
}

impl Brain {
    fn arm_watchdogs(&mut self, t_s: f64) {
        let submerged =
            self.pose.depth_m > DVL_ARM_DEPTH_M && self.pose.pitch_rad.abs() < DVL_ARM_PITCH_RAD;
        let altitude_ok = self.inputs.altitude_m.is_none_or(|a| a > 1.0);
        for kind in [
            SensorKind::Imu,
            SensorKind::Compass,
            SensorKind::Depth,
            SensorKind::Leak,
            SensorKind::Battery,
        ] {
            self.watchdogs.arm(kind, true, t_s);
        }
        self.watchdogs
            .arm(SensorKind::Dvl, submerged && altitude_ok, t_s);
        self.watchdogs
            .arm(SensorKind::Sonar, self.helm.last().sonar_on, t_s);
    }

    /// A current across the track makes the vehicle crab; past [`MAX_CRAB_RAD`] with the
    /// sidescan on, the lines it flies are not seen square: say so (the operator must know the
    /// coverage is in doubt even if the plan completes).
    fn watch_crab(&mut self, t_s: f64) {
        let p = &self.pose;
        let moving = p.u_mps.hypot(p.v_mps) >= CRAB_MIN_SPEED_MPS;
        let crab_rad = p.v_mps.atan2(p.u_mps).abs();
        if !(self.helm.last().sonar_on && moving && crab_rad > MAX_CRAB_RAD) {
            self.crab_since_s = None;
            return;
        }
        let since = *self.crab_since_s.get_or_insert(t_s);
        let due = self
            .crab_reported_s
            .is_none_or(|r| t_s - r >= CRAB_REPORT_EVERY_S);
        if t_s - since >= CRAB_FOR_S && due {
            self.crab_reported_s = Some(t_s);
            self.mission.note_fault(
                t_s,
                format!(
                    "crabbing {:.0} deg for {:.0} s with the sidescan on (a current across the \
                     track): the sidescan does not look square to the lines; coverage in doubt",
                    crab_rad.to_degrees(),
                    t_s - since
                ),
            );
        }
    }

    /// Record an emergency once per latch.
    pub(crate) fn note_emergency(&mut self, reason: &str) {
        let fresh =
            self.emergencies.last().is_none_or(|(_, r)| r != reason) || !self.mission.emergency();
        if fresh {
            self.emergencies.push((self.t_s, reason.to_string()));
        }
    }

    /// Make sure the run matches the loaded plan's revision.
    fn ensure_run(&mut self) -> bool {
        let revision = self.mission.revision();
        if self.run.as_ref().is_some_and(|(r, _)| *r == revision) {
            return true;
        }
        self.sss = Sidescan::with_detector(self.cfg.sidescan_detector);
        let run = match self.mission.local_plan() {
            Some(LocalPlan::Waypoints(legs)) => {
                let plan = self.mission.plan().map(|p| p.plan());
                // The first leg is measured from where the vehicle is as the plan begins.
                let here = LocalPoint::new(self.pose.north_m, self.pose.east_m);
                match WaypointRun::for_legs(legs, plan, here) {
                    Ok(run) => Run::Waypoints(Box::new(run)),
                    Err(_) => return false,
                }
            }
            Some(LocalPlan::Inspection(i)) => {
                Run::Inspection(Box::new(Inspection::new(i.clone(), self.cfg.inspection)))
            }
            None => return false,
        };
        self.run = Some((revision, run));
        true
    }

    /// One tick of the plan: steer, report progress, complete. Failure when it cannot run.
    pub(crate) fn follow_plan(&mut self, t_s: f64) -> crate::bt::Status {
        use crate::bt::Status;
        self.hold_depth_m = None;
        if !self.ensure_run() {
            return Status::Failure;
        }
        let pose = self.pose;
        let Some(current) = self.mission.current().cloned() else {
            return Status::Failure;
        };
        let Some((_, run)) = self.run.as_mut() else {
            return Status::Failure;
        };
        let (point, progress, complete, steer) = match run {
            Run::Waypoints(run) => {
                let tuning = self.cfg.inspection;
                let Ok(step) = run.step(t_s, &pose, &current, &self.los, &tuning) else {
                    return Status::Failure;
                };
                let Some(point) = step.point else {
                    self.steer = step.steer;
                    return Status::Running;
                };
                (point, step.progress, step.complete, step.steer)
            }
            Run::Inspection(insp) => {
                let s = insp.step(t_s, &pose, &mut self.sss);
                for note in insp.take_notes() {
                    self.mission.note_fault(t_s, note);
                }
                (s.point, s.progress, s.complete, s.steer)
            }
        };
        self.steer = steer;
        if complete {
            let _ = self.mission.complete(t_s);
            return Status::Success;
        }
        // Refused only while not running (a stop or pause this tick): nothing to report then.
        let _ = self.mission.report_progress(t_s, point, progress);
        Status::Running
    }

    /// Hold where the vehicle is (stop, pause).
    pub(crate) fn hold(&mut self) {
        let depth = *self.hold_depth_m.get_or_insert(self.pose.depth_m.max(0.0));
        self.steer = if depth <= SURFACED_DEPTH_M {
            Steer::Surface
        } else {
            Steer::Hold { depth_m: depth }
        };
    }

    /// Whether the inspection follows a detected rope.
    pub(crate) fn rope_in_sight(&self) -> bool {
        matches!(&self.run, Some((_, Run::Inspection(i))) if i.on_rope())
    }
}
