//! One whole mission in simulation: build the world and brain, load the plan and start it, apply
//! scripted operator actions at their sim times, step until the mission ends, score it.
//! Wall time is measured only for the report's speed figure; results never depend on it.

use std::io::Write;

use protocol::{
    Command, CommandKind, InspectionPlan, MissionPlan, MissionPut, MissionState, PlanBody, Waypoint,
};

use crate::logbook::{LogConfig, MissionLog};
use crate::simulated::{SimulatedVehicle, CONTROL_STEP_S};
use autonomy::brain::AutonomyConfig;
use hardware::{ActuatorCommand, Hardware, SensorReading};
use protocol::mission::OperatingArea;
use sim::Scenario;

use super::report::{EmergencyReport, OperatorExchange, Outcome, Report};
use sim::evaluate::{score_buoys, score_buoys_aligned, Evaluator};

/// The inspection's line depth, m (1 m above the ropes at 2 m, as SAM's runs).
pub const LINE_DEPTH_M: f64 = 1.0;
/// Speed through the water, m/s (SAM's inspection speed, about 1 m/s).
pub const LINE_SPEED_MPS: f64 = 1.0;
/// Distance kept from the rope (SAM: a line offset 3 m from the rope).
pub const STANDOFF_M: f64 = 3.0;
/// The operating area the harness gives the vehicle: this far around the origin, m.
pub const AREA_RADIUS_M: f64 = 2000.0;
/// The vehicle counts as surfaced when its antenna was out of the water this recently, s
/// (a floating hull bobs, so the antenna is not dry at every instant).
const SURFACED_WINDOW_S: f64 = 10.0;
/// Longest wait for the vehicle to float up after the mission ends, s.
const MAX_FLOAT_UP_S: f64 = 120.0;
/// After an emergency the run goes on this long past surfacing, s.
const AFTER_SURFACE_S: f64 = 5.0;

/// What the operator does at a time.
#[derive(Debug, Clone, PartialEq)]
pub enum ScriptAction {
    Command(CommandKind),
    Put(MissionPlan),
}

/// A scripted operator action at sim time `at_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScriptItem {
    pub at_s: f64,
    pub action: ScriptAction,
}

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// The plan; the scenario's inspection when `None`.
    pub plan: Option<MissionPlan>,
    /// Operator actions besides the initial put and start.
    pub script: Vec<ScriptItem>,
    /// Override the brain's configuration.
    pub config: Option<AutonomyConfig>,
    /// Print progress to stderr.
    pub progress: bool,
    /// Write a CSV track here, if set.
    pub track_csv: Option<std::path::PathBuf>,
    /// Write the vehicle's IMC mission log (`Data.lsf.gz`, for Neptus MRA) into this directory.
    pub mission_log: Option<std::path::PathBuf>,
    /// Write the after-action scene (true farm, map, detections) as JSON here, if set.
    pub scene_json: Option<std::path::PathBuf>,
    /// Pause once the mission is `along_m` along line `line`, resume `hold_s` later.
    pub pause_on_line: Option<PauseOnLine>,
}

/// A pause in the middle of a line, then a resume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PauseOnLine {
    pub line: usize,
    pub along_m: f64,
    pub hold_s: f64,
}

/// The inspection plan for a scenario's farm prior.
pub fn inspection_plan(scenario: &Scenario) -> MissionPlan {
    MissionPlan {
        plan_id: format!("inspect-{}", scenario.name),
        body: PlanBody::Inspection(InspectionPlan {
            farm: scenario.operator_prior(),
            depth_m: LINE_DEPTH_M,
            speed_mps: LINE_SPEED_MPS,
            standoff_m: STANDOFF_M,
            lines: None,
            transit_depth_m: None,
        }),
    }
}

/// A waypoint plan through local points (north, east, depth) at 1 m/s.
pub fn waypoint_plan(scenario: &Scenario, id: &str, points: &[(f64, f64, f64)]) -> MissionPlan {
    let frame = scenario.frame();
    MissionPlan {
        plan_id: id.to_string(),
        body: PlanBody::Waypoints(
            points
                .iter()
                .map(|&(n, e, depth_m)| {
                    let (lat, lon) = frame.to_geo(n, e);
                    Waypoint {
                        lat,
                        lon,
                        depth_m,
                        speed_mps: LINE_SPEED_MPS,
                        sensors: vec![],
                        hold: None,
                    }
                })
                .collect(),
        ),
    }
}

/// The brain's configuration for a scenario: SAM defaults, an operating area round the origin.
pub fn default_config(scenario: &Scenario) -> AutonomyConfig {
    let mut cfg = AutonomyConfig::sam("sim-1");
    cfg.safety.area = OperatingArea::radius(scenario.frame(), AREA_RADIUS_M).ok();
    cfg
}

/// Append one control step to the mission log: pose, mission state, events and sonar pings.
fn log_step<W: std::io::Write>(
    log: &mut MissionLog<W>,
    t_s: f64,
    vehicle: &SimulatedVehicle,
    events: &[protocol::VehicleEvent],
) -> Result<(), crate::logbook::LogbookError> {
    log.log_pose(t_s, vehicle.autonomy.pose())?;
    log.log_mission(t_s, &vehicle.autonomy.mission_status())?;
    for event in events {
        log.log_event(t_s, event)?;
    }
    for reading in vehicle.last_readings() {
        if let SensorReading::Sonar(ping) = &reading.reading {
            log.log_sonar(reading.t_s, ping)?;
        }
    }
    Ok(())
}

/// Run one mission to its end (completed, emergency, aborted) or the scenario's time limit.
pub fn run_mission(scenario: &Scenario, seed: u64, options: RunOptions) -> Report {
    let wall = std::time::Instant::now();
    let cfg = options
        .config
        .clone()
        .unwrap_or_else(|| default_config(scenario));
    let mut vehicle = SimulatedVehicle::new(scenario, seed, cfg);
    let plan = options
        .plan
        .clone()
        .unwrap_or_else(|| inspection_plan(scenario));
    let (standoff, depth) = match &plan.body {
        PlanBody::Inspection(i) => (i.standoff_m, i.depth_m),
        PlanBody::Waypoints(w) => (STANDOFF_M, w.first().map_or(LINE_DEPTH_M, |w| w.depth_m)),
    };
    let mut eval = Evaluator::new(vehicle.world.truth(), standoff, depth);
    let mut operator = Vec::new();
    let mut script = vec![
        ScriptItem {
            at_s: 0.0,
            action: ScriptAction::Put(plan),
        },
        ScriptItem {
            at_s: 0.0,
            action: ScriptAction::Command(CommandKind::Start),
        },
    ];
    script.extend(options.script.iter().cloned());
    script.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    let mut next_item = 0;
    let mut emergencies: Vec<EmergencyReport> = Vec::new();
    let mut csv = options
        .track_csv
        .as_ref()
        .and_then(|p| std::fs::File::create(p).ok())
        .map(std::io::BufWriter::new);
    if let Some(w) = csv.as_mut() {
        let _ = writeln!(w, "t_s,true_north_m,true_east_m,true_depth_m,est_north_m,est_east_m,est_depth_m,rpm,mode,bt_tip,plan_point");
    }
    let mut log = options.mission_log.as_ref().and_then(|dir| {
        let epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        let config = LogConfig::new(
            &vehicle.autonomy.telemetry().vehicle_id,
            scenario.frame(),
            epoch,
        );
        match MissionLog::create(dir, config) {
            Ok(log) => Some(log),
            Err(e) => {
                eprintln!("mission log not written: {e}");
                None
            }
        }
    });
    let limit_s = scenario.duration_limit_s;
    let mut request = 0u64;
    let mut last_progress_s = 0.0;
    let mut finished_at: Option<f64> = None;
    let mut last_dry_s: Option<f64> = None;
    let mut pause_at: Option<f64> = None;
    let mut events: Vec<protocol::VehicleEvent> = Vec::new();
    let mut link_down_s = 0.0;
    let mut max_depth_m: f64 = 0.0;
    let mut max_crab_deg: f64 = 0.0;
    loop {
        let t_s = vehicle.world.now_s();
        // Without a link the operator's actions wait on shore until it returns.
        let link_up = vehicle.world.link_up();
        while link_up && next_item < script.len() && script[next_item].at_s <= t_s + 1e-9 {
            request += 1;
            let id = format!("script-{request}");
            operator.push(apply(&mut vehicle, &script[next_item].action, &id, t_s));
            next_item += 1;
        }
        if let Some(p) = options.pause_on_line {
            let on_line = matches!(
                vehicle.autonomy.mission_status().current,
                Some(protocol::PlanPoint::Line { line, along_m, .. }) if line == p.line && along_m >= p.along_m
            );
            if pause_at.is_none() && on_line && vehicle.autonomy.mission().is_running() {
                pause_at = Some(t_s);
                request += 1;
                let action = ScriptAction::Command(CommandKind::Pause);
                operator.push(apply(
                    &mut vehicle,
                    &action,
                    &format!("script-{request}"),
                    t_s,
                ));
                script.push(ScriptItem {
                    at_s: t_s + p.hold_s,
                    action: ScriptAction::Command(CommandKind::Resume),
                });
            }
        }
        let cmd = vehicle.step();
        let t_s = vehicle.world.now_s();
        let new_events = vehicle.autonomy.drain_events();
        if let Some(l) = log.as_mut() {
            if let Err(e) = log_step(l, t_s, &vehicle, &new_events) {
                eprintln!("mission log stopped: {e}");
                log = None;
            }
        }
        events.extend(new_events);
        if !link_up {
            link_down_s += CONTROL_STEP_S;
        }
        let truth = vehicle.world.truth();
        max_depth_m = max_depth_m.max(truth.pose.depth_m);
        let ground = (truth.pose.u_mps, truth.pose.v_mps);
        if cmd.sonar_on && ground.0.hypot(ground.1) >= 0.3 {
            max_crab_deg = max_crab_deg.max(ground.1.atan2(ground.0).abs().to_degrees());
        }
        if truth.at_surface {
            last_dry_s = Some(t_s);
        }
        let status = vehicle.autonomy.mission_status();
        eval.observe(
            truth,
            vehicle.autonomy.pose(),
            status.current.as_ref(),
            vehicle.autonomy.following_rope(),
            CONTROL_STEP_S,
        );
        for (t, reason) in vehicle
            .autonomy
            .emergencies()
            .iter()
            .skip(emergencies.len())
        {
            emergencies.push(EmergencyReport {
                t_s: *t,
                reason: reason.clone(),
                surfaced_t_s: None,
                first_surface_command_t_s: None,
            });
        }
        for e in emergencies.iter_mut() {
            if e.first_surface_command_t_s.is_none() && cmd == ActuatorCommand::SURFACE {
                e.first_surface_command_t_s = Some(t_s);
            }
            if e.surfaced_t_s.is_none() && truth.at_surface {
                e.surfaced_t_s = Some(t_s);
            }
        }
        if let Some(w) = csv.as_mut() {
            let est = vehicle.autonomy.pose();
            let tel = vehicle.autonomy.telemetry();
            let _ = writeln!(
                w,
                "{t_s:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.0},{:?},{},{}",
                truth.pose.north_m,
                truth.pose.east_m,
                truth.pose.depth_m,
                est.north_m,
                est.east_m,
                est.depth_m,
                cmd.rpm,
                tel.mode,
                tel.bt_tip.unwrap_or_default(),
                status
                    .current
                    .as_ref()
                    .map(autonomy::mission::describe)
                    .unwrap_or_default()
                    .replace(',', ";")
            );
        }
        if options.progress && t_s - last_progress_s >= 30.0 {
            last_progress_s = t_s;
            eprint!(
                "\r[{:>7.0} s] {:?} {:>5.1} % {}          ",
                t_s,
                status.state,
                100.0 * status.progress,
                status
                    .current
                    .as_ref()
                    .map(autonomy::mission::describe)
                    .unwrap_or_default()
            );
        }
        // Actions held on shore for a link that is down do not keep the run going.
        let script_done = next_item >= script.len() || !vehicle.world.link_up();
        let done = matches!(
            status.state,
            MissionState::Completed | MissionState::Stopped
        ) && script_done
            || emergencies.iter().any(|e| e.surfaced_t_s.is_some());
        if done {
            let at = *finished_at.get_or_insert(t_s);
            let up = last_dry_s.is_some_and(|d| d >= at);
            if (up && t_s - at >= AFTER_SURFACE_S) || t_s - at >= MAX_FLOAT_UP_S {
                break;
            }
        }
        if t_s >= limit_s {
            break;
        }
    }
    if options.progress {
        eprintln!();
    }
    if let Some(mut w) = csv {
        let _ = w.flush();
    }
    if let Some(l) = log {
        if let Err(e) = l.finish() {
            eprintln!("mission log not finished: {e}");
        }
    }
    let truth = vehicle.world.truth();
    if let Some(path) = &options.scene_json {
        let scene = super::scene::Scene::capture(&vehicle.autonomy, truth);
        let written = serde_json::to_vec(&scene)
            .map_err(std::io::Error::other)
            .and_then(|json| std::fs::write(path, json));
        if let Err(e) = written {
            eprintln!("scene not written to {}: {e}", path.display());
        }
    }
    let status = vehicle.autonomy.mission_status();
    let map = vehicle.autonomy.farm_map();
    let (buoys_total, buoys_mapped, buoy_rmse_m) = score_buoys(truth, map.as_ref());
    let aligned = score_buoys_aligned(truth, map.as_ref());
    let lines = eval.lines();
    let lines_inspected = lines
        .iter()
        .filter(|l| l.inspected_fraction >= sim::evaluate::INSPECTED_FRACTION)
        .count();
    let aborted = operator
        .iter()
        .any(|o: &OperatorExchange| o.what == "abort");
    let outcome = if !emergencies.is_empty() {
        if aborted {
            Outcome::Aborted
        } else {
            Outcome::Emergency
        }
    } else if status.state == MissionState::Completed {
        Outcome::Completed
    } else {
        Outcome::Timeout
    };
    let (pings, rope_detections, buoy_detections) = vehicle.autonomy.perception_counts();
    let sim_time_s = vehicle.world.now_s();
    let wall_time_s = wall.elapsed().as_secs_f64();
    Report {
        scenario: scenario.name.clone(),
        seed,
        outcome,
        mission_complete: status.state == MissionState::Completed,
        sim_time_s,
        wall_time_s,
        speedup: sim_time_s / wall_time_s.max(1e-9),
        lines_total: lines.len(),
        lines_inspected,
        xtrack_rms_m: eval.xtrack_rms_m(),
        depth_rms_m: eval.depth_rms_m(),
        lines,
        buoys_total,
        buoys_mapped,
        buoy_rmse_m,
        buoys_mapped_aligned: aligned.map_or(0, |a| a.matched),
        buoy_rmse_aligned_m: aligned.map(|a| a.rmse_m),
        map_offset_m: aligned.map(|a| a.offset_m),
        nav_error_max_m: eval.nav_error_max_m,
        nav_error_final_m: eval.nav_error_final_m,
        emergencies,
        surfaced: last_dry_s.is_some_and(|t| sim_time_s - t <= SURFACED_WINDOW_S),
        operator,
        rope_following_s: eval.rope_following_s,
        pings,
        rope_detections,
        buoy_detections,
        map_source: vehicle.autonomy.map_source(),
        map_buoys: map.as_ref().map_or(0, |m| m.buoys.len()),
        max_crab_deg,
        events,
        link_down_s,
        max_depth_m,
        coverage: map.as_ref().map(|m| m.coverage.clone()).unwrap_or_default(),
        farm_map: map,
    }
}

fn apply(
    vehicle: &mut SimulatedVehicle,
    action: &ScriptAction,
    request_id: &str,
    t_s: f64,
) -> OperatorExchange {
    match action {
        ScriptAction::Command(kind) => {
            let ack = vehicle.autonomy.command(&Command {
                command: *kind,
                issued_by: "harness".to_string(),
                request_id: request_id.to_string(),
            });
            OperatorExchange {
                t_s,
                what: kind.name().to_string(),
                accepted: ack.accepted,
                reason: ack.reason,
                revision: None,
                hash: None,
            }
        }
        ScriptAction::Put(plan) => {
            let reply = vehicle.autonomy.put_plan(&MissionPut {
                plan: plan.clone(),
                issued_by: "harness".to_string(),
                request_id: request_id.to_string(),
            });
            OperatorExchange {
                t_s,
                what: format!("put {}", plan.plan_id),
                accepted: reply.accepted,
                reason: reply.reason,
                revision: Some(reply.revision),
                hash: reply.hash,
            }
        }
    }
}
