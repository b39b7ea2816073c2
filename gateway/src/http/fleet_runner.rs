//! The task that drives a started fleet inspection: each period it steps the run
//! (`fleet_inspection::FleetRun`) with what the fleet registry holds, sends the plans and
//! commands the run asks for through the same audited path as an operator's own (in the name of
//! the operator who created the run), works out a re-allocation when a vehicle was given up,
//! keeps the run in the store when it changed, and keeps the visit's report when it ends.

use std::time::Duration;

use protocol::{CommandAck, MissionReply};
use serde_json::Value;

use super::audit::{unix_now_s, Audit};
use super::commands::{send_command, send_plan};
use super::dispatch::answer_of;
use super::visit_reports::{keep_report, visit_ended};
use super::AppState;
use crate::farm::{allocate, Allocation, LineModel};
use crate::fleet_inspection::offer::ready_s;
use crate::fleet_inspection::run::FleetRun;
use crate::fleet_inspection::{farm_lines, offer, Action, Entry, Observation};

/// How often a started fleet inspection looks at its vehicles.
pub const DRIVE_PERIOD: Duration = Duration::from_secs(1);

/// Keep `run` in the store as it stands (logged when the store fails: the run goes on).
pub(super) fn save(state: &AppState, run: &FleetRun) {
    let json = serde_json::to_value(run).unwrap_or(Value::Null);
    let run_state = serde_json::to_value(run.state)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    if let Err(e) = state
        .store
        .save_fleet_inspection(&run.id, &run_state, &json, unix_now_s())
    {
        tracing::error!("could not keep fleet inspection {}: {e}", run.id);
    }
}

/// What vehicle `id` last said, for the run.
fn observe(state: &AppState, id: &str) -> Option<Observation> {
    let view = state.fleet.view(id)?;
    Some(Observation {
        online: view.online,
        time_unix_s: view.fix_time_unix_s,
        clock_rate: state.sim_clock_rates.get(id).copied().unwrap_or(1.0),
        battery_fraction: view.battery_fraction,
        mission: view.mission,
    })
}

/// Send `action` through the audited path as the run's operator; `Ok` when the vehicle
/// accepted. Also the vehicle's clock after its answer.
pub(super) async fn execute(
    state: &AppState,
    entry: &Entry,
    action: &Action,
) -> (Result<(), String>, Option<f64>) {
    let audit = |name: &str, request: Value| Audit {
        state,
        who: format!("{} (fleet inspection {})", entry.operator, entry.run.id),
        vehicle_id: action.vehicle_id().to_string(),
        action: name.to_string(),
        request,
    };
    let result = match action {
        Action::Upload { plan, .. } => {
            let request = serde_json::to_value(plan).unwrap_or(Value::Null);
            let audit = audit("mission:put", request);
            match send_plan(&audit, None, plan.clone()).await {
                Ok(response) => match answer_of::<MissionReply>(response).await {
                    Ok(reply) if reply.accepted => Ok(()),
                    Ok(reply) => Err(format!(
                        "plan {} rejected: {}",
                        plan.plan_id,
                        reply.reason.unwrap_or_default()
                    )),
                    Err(e) => Err(e.message),
                },
                Err(e) => Err(e.message),
            }
        }
        Action::Command { command, .. } => {
            let request = serde_json::json!({ "command": command.name() });
            let audit = audit(&format!("command:{}", command.name()), request);
            match send_command(&audit, None, *command).await {
                Ok(response) => match answer_of::<CommandAck>(response).await {
                    Ok(ack) if ack.accepted => Ok(()),
                    Ok(ack) => Err(format!(
                        "{} refused: {}",
                        command.name(),
                        ack.reason.unwrap_or_default()
                    )),
                    Err(e) => Err(e.message),
                },
                Err(e) => Err(e.message),
            }
        }
    };
    let clock = state
        .fleet
        .view(action.vehicle_id())
        .and_then(|v| v.fix_time_unix_s);
    (result, clock)
}

/// Drive started fleet inspection `id` until it ends: each period, step the run, send what it
/// asks, propose re-allocations, keep it in the store when it changed.
pub(super) async fn drive(state: AppState, id: String) {
    let mut kept: Option<FleetRun> = None;
    loop {
        let Some(entry) = state.fleet_inspections.get(&id) else {
            return;
        };
        let actions = state
            .fleet_inspections
            .update(&id, |run| run.step(|v| observe(&state, v), unix_now_s()))
            .unwrap_or_default();
        for action in &actions {
            let (result, clock) = execute(&state, &entry, action).await;
            if let Err(why) = &result {
                tracing::warn!("fleet inspection {id}: {}: {why}", action.vehicle_id());
            }
            state
                .fleet_inspections
                .update(&id, |run| run.sent(action, result, clock));
        }
        propose_reallocation(&state, &id);
        let Some(run) = state.fleet_inspections.get(&id).map(|e| e.run) else {
            return;
        };
        if kept.as_ref() != Some(&run) {
            save(&state, &run);
            kept = Some(run.clone());
        }
        if visit_ended(run.state) {
            tracing::info!("fleet inspection {id}: {:?}", run.state);
            keep_report(&state, &run);
            return;
        }
        tokio::time::sleep(DRIVE_PERIOD).await;
    }
}

/// When the run has lines no vehicle will fly, work out who of the vehicles still in it should
/// (each as it is now: after the lines it still has) and propose that.
fn propose_reallocation(state: &AppState, id: &str) {
    let Some(entry) = state.fleet_inspections.get(id) else {
        return;
    };
    let run = entry.run;
    if !run.wants_reallocation() {
        return;
    }
    let unowned = run.unowned_lines();
    let all_lines = farm_lines(&run.plan);
    let lines: Vec<_> = all_lines
        .iter()
        .filter(|l| unowned.contains(&l.index))
        .cloned()
        .collect();
    let pass_s = run.plan.farm.line_length_m / run.plan.speed_mps.max(0.1);
    let offers: Vec<_> = run
        .vehicles
        .iter()
        .filter(|v| v.lost.is_none())
        .filter_map(|v| {
            let view = state.fleet.view(&v.vehicle_id)?;
            let profile = state.fleet.profile(&v.vehicle_id);
            let mut o = offer(&view, profile.as_ref(), &run.plan, &all_lines).ok()?;
            // It flies what it has first: each side of its unflown lines, then its new plan's
            // fix and circuit.
            let sides = v
                .assignments
                .iter()
                .filter(|a| a.is_open())
                .flat_map(|a| a.lines.iter())
                .map(|l| {
                    2 - v
                        .done
                        .get(l)
                        .map_or(0, |s| s.iter().filter(|d| **d).count())
                })
                .sum::<usize>();
            o.ready_s = sides as f64 * pass_s
                + ready_s(&all_lines, o.north_m, o.east_m, o.speed_mps, &o.inspection);
            Some(o)
        })
        .collect();
    if offers.is_empty() {
        return;
    }
    match allocate(&lines, &offers, &LineModel::sam(run.plan.standoff_m)) {
        Ok(allocation) => {
            let allocation = Allocation {
                shares: allocation
                    .shares
                    .into_iter()
                    .map(|mut s| {
                        s.lines = s
                            .lines
                            .iter()
                            .filter_map(|k| lines.get(*k).map(|l| l.index))
                            .collect();
                        s
                    })
                    .collect(),
                ..allocation
            };
            state
                .fleet_inspections
                .update(id, |run| run.propose(&allocation));
        }
        Err(e) => {
            state.fleet_inspections.update(id, |run| {
                let note = format!("lines {unowned:?} cannot be re-allocated: {e}");
                if run.notes.last() != Some(&note) {
                    run.notes.push(note);
                }
            });
        }
    }
}
