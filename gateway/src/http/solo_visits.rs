//! Reports of inspections a vehicle flies on its own: an inspection plan sent to one vehicle
//! (from the page, the API or Neptus), not a share of a fleet inspection. Once the vehicle's
//! mission of such a plan has ended (completed, stopped or aborted) for [`SETTLE_S`], the visit's
//! report is made from the store like a fleet inspection's and kept under [`report_id`], so it
//! is listed, compared with the farm's previous visit and opened like any other.

use std::collections::HashSet;
use std::time::Duration;

use protocol::{FarmMap, MissionPlan, MissionState, MissionStatus, PlanBody};

use super::audit::unix_now_s;
use super::visit_reports::{keep, report_of_visit, Visit};
use super::AppState;
use crate::farm::{PlanRevision, VehicleVisit};
use crate::fleet_inspection::MAX_ID_CHARS;
use crate::store::StoreError;

/// How long an ended mission waits before its report is made, s: the vehicle's last farm map
/// follows its mission status by up to a publishing period.
pub const SETTLE_S: f64 = 5.0;
/// How often the vehicles' missions are looked at.
const WATCH_PERIOD: Duration = Duration::from_secs(1);

/// The id of the report of `vehicle`'s visit with revision `revision` of plan `plan_id`:
/// `{vehicle}-{plan}-r{revision}`, the plan id's characters other than letters, digits, `-` and
/// `_` as `_`, cut to fit the ids' length.
pub fn report_id(vehicle: &str, plan_id: &str, revision: u64) -> String {
    let tail = format!("-r{revision}");
    let room = MAX_ID_CHARS.saturating_sub(vehicle.chars().count() + 1 + tail.len());
    let plan: String = plan_id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(room)
        .collect();
    format!("{vehicle}-{plan}{tail}")
}

/// Whether `status` is a mission that has ended.
fn ended(status: &MissionStatus) -> bool {
    matches!(
        status.state,
        MissionState::Completed | MissionState::Stopped | MissionState::Aborted
    )
}

/// Whether `plan_id` is a share of a fleet inspection (`{run}/{number}`), whose run keeps
/// the visit's report itself.
fn fleet_share(state: &AppState, plan_id: &str) -> Result<bool, StoreError> {
    let Some((run, number)) = plan_id.rsplit_once('/') else {
        return Ok(false);
    };
    if number.is_empty() || !number.chars().all(|c| c.is_ascii_digit()) {
        return Ok(false);
    }
    if state.fleet_inspections.get(run).is_some() {
        return Ok(true);
    }
    Ok(state
        .store
        .fleet_inspections()?
        .iter()
        .any(|(id, _)| id == run))
}

/// The report of `vehicle`'s ended mission `status`, when its plan is an inspection it flew on
/// its own and the store holds the plan.
fn solo_report(
    state: &AppState,
    vehicle: &str,
    status: &MissionStatus,
    id: &str,
) -> Result<Option<crate::farm::InspectionReport>, StoreError> {
    let Some(plan_id) = status.plan_id.as_deref() else {
        return Ok(None);
    };
    if fleet_share(state, plan_id)? {
        return Ok(None);
    }
    let revision = status.revision as i64;
    let Some(record) = state
        .store
        .missions(Some(vehicle))?
        .into_iter()
        .rfind(|m| m.plan_id == plan_id && m.revision == revision)
    else {
        return Ok(None);
    };
    let Ok(MissionPlan {
        body: PlanBody::Inspection(plan),
        ..
    }) = serde_json::from_value::<MissionPlan>(record.plan.clone())
    else {
        return Ok(None);
    };
    let maps: Vec<FarmMap> = state
        .store
        .farm_maps(vehicle)?
        .into_iter()
        .filter(|v| v.plan_id.as_deref() == Some(plan_id) && v.revision == Some(revision))
        .filter_map(|v| serde_json::from_value::<FarmMap>(v.map).ok())
        .collect();
    let newest: Vec<FarmMap> = maps.last().cloned().into_iter().collect();
    let lines = plan
        .lines
        .clone()
        .unwrap_or_else(|| (0..plan.farm.lines).collect());
    let words = serde_json::to_value(status.state)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    let vehicles = vec![VehicleVisit {
        vehicle_id: vehicle.to_string(),
        from_unix_s: Some(record.accepted_unix_s),
        to_unix_s: maps.iter().map(|m| m.time_unix_s).reduce(f64::max),
        plans: vec![PlanRevision {
            plan_id: record.plan_id,
            revision: record.revision,
            hash: record.hash,
            accepted_unix_s: record.accepted_unix_s,
            issued_by: record.issued_by,
            lines,
        }],
        lost: (status.state == MissionState::Aborted).then(|| "its mission aborted".to_string()),
    }];
    report_of_visit(
        state,
        Visit {
            id,
            plan: &plan,
            state: &words,
            kept: true,
            vehicles,
            maps,
            newest,
        },
    )
    .map(Some)
}

/// Look at every vehicle's mission each [`WATCH_PERIOD`] and keep the report of each solo
/// inspection that has ended, once (also across restarts: a kept report is not made again).
pub async fn watch(state: AppState) {
    let mut done: HashSet<String> = HashSet::new();
    let mut ended_since: std::collections::HashMap<String, f64> = Default::default();
    loop {
        let now = unix_now_s();
        for view in state.fleet.views() {
            let Some(status) = view.mission.as_ref().filter(|m| ended(m)) else {
                continue;
            };
            let Some(plan_id) = status.plan_id.as_deref() else {
                continue;
            };
            let id = report_id(&view.id, plan_id, status.revision);
            if done.contains(&id) {
                continue;
            }
            let since = *ended_since.entry(id.clone()).or_insert(now);
            if now - since < SETTLE_S {
                continue;
            }
            let kept = match state.store.inspection_report(&id) {
                Ok(kept) => kept.is_some(),
                Err(e) => {
                    tracing::warn!("solo inspection report {id}: the store failed: {e}");
                    continue;
                }
            };
            if !kept {
                match solo_report(&state, &view.id, status, &id) {
                    Ok(Some(report)) => match keep(&state, &report) {
                        Ok(()) => tracing::info!("kept the inspection report {id}"),
                        Err(e) => {
                            tracing::warn!("inspection report {id}: the store failed: {e}");
                            continue;
                        }
                    },
                    Ok(None) => {}
                    Err(e) => {
                        tracing::warn!("inspection report {id}: the store failed: {e}");
                        continue;
                    }
                }
            }
            done.insert(id.clone());
            ended_since.remove(&id);
        }
        tokio::time::sleep(WATCH_PERIOD).await;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solo_reports_id_names_the_vehicle_the_plan_and_its_revision() {
        assert_eq!(
            report_id("sim-1", "kristineberg", 3),
            "sim-1-kristineberg-r3"
        );
        // Characters an id cannot hold become '_'.
        assert_eq!(report_id("auv-2", "farm a/b.c", 1), "auv-2-farm_a_b_c-r1");
        // Long plan ids are cut so the id fits.
        let long = report_id("sim-1", &"x".repeat(200), 12);
        assert_eq!(long.chars().count(), MAX_ID_CHARS);
        assert!(
            long.starts_with("sim-1-xxx") && long.ends_with("-r12"),
            "{long}"
        );
        assert!(protocol::keys::validate_vehicle_id(&long).is_ok());
    }
}
