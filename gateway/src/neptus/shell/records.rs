//! The bridge's records in the gateway's store: its plan databases (written through, restored at
//! start), the audit trail of what consoles do, the mission revisions they give vehicles, and the
//! plans the vehicles were given elsewhere (looked up by content hash).

use protocol::{MissionPlan, MissionReply};

use super::super::core::{AuditRecord, BridgeConfig, ConsoleRef, VehicleBridge};
use super::super::plandb::PlanDbWrite;
use super::now_unix_s;
use crate::store::{MissionRecord, NewAudit, Store, StoreError};

/// Write one change of `vehicle`'s plan database to the store.
pub(crate) fn persist(store: &Store, vehicle: &str, write: &PlanDbWrite) -> Result<(), StoreError> {
    match write {
        PlanDbWrite::Set(record) => store.put_neptus_plan(vehicle, record),
        PlanDbWrite::Delete { plan_id, change } => store
            .delete_neptus_plan(vehicle, plan_id, change)
            .map(|_| ()),
        PlanDbWrite::Clear(change) => store.clear_neptus_plans(vehicle, change),
    }
}

/// Write one entry of the bridge to the audit trail, beside the HTTP API's.
pub(crate) fn write_audit(
    store: &Store,
    gateway: &str,
    vehicle: &str,
    record: &AuditRecord,
) -> Result<i64, StoreError> {
    let who = record.console.who();
    store.audit(&NewAudit {
        time_unix_s: record.time_unix_s,
        gateway,
        who: &who,
        vehicle_id: vehicle,
        action: &record.action,
        request: &record.request,
        outcome: &record.outcome,
        answer: record.answer.as_ref(),
        effect: record.effect.as_deref(),
    })
}

/// Record a plan the vehicle accepted from a console, as the HTTP API records its own.
pub(crate) fn record_mission(
    store: &Store,
    gateway: &str,
    vehicle: &str,
    plan: &MissionPlan,
    reply: &MissionReply,
    by: &ConsoleRef,
) -> Result<(), StoreError> {
    store.record_mission(&MissionRecord {
        vehicle_id: vehicle.to_string(),
        plan_id: reply.plan_id.clone(),
        revision: reply.revision as i64,
        hash: reply.hash.clone().unwrap_or_default(),
        plan: serde_json::to_value(plan).unwrap_or(serde_json::Value::Null),
        accepted_unix_s: now_unix_s(),
        issued_by: format!("{}@{gateway}", by.who()),
    })
}

/// The Kelpie plan of `vehicle` with content hash `hash`, from its stored mission revisions.
pub(crate) fn stored_plan(store: &Store, vehicle: &str, hash: &str) -> Option<MissionPlan> {
    let missions = match store.missions(Some(vehicle)) {
        Ok(m) => m,
        Err(e) => {
            tracing::warn!(vehicle, "looking up the running plan: {e}");
            return None;
        }
    };
    missions
        .into_iter()
        .rev()
        .filter(|m| m.hash == hash)
        .find_map(|m| serde_json::from_value(m.plan).ok())
}

/// A vehicle's bridge with its plan database as `store` has it.
pub(crate) fn bridge_from_store(config: BridgeConfig, store: Option<&Store>) -> VehicleBridge {
    let mut bridge = VehicleBridge::new(config);
    let Some(store) = store else {
        return bridge;
    };
    let id = bridge.config().vehicle_id.clone();
    match store.neptus_plans(&id) {
        Ok(stored) => {
            for e in bridge.restore_plans(&stored) {
                tracing::warn!(vehicle = %id, "Neptus plan database: {e}");
            }
            if !bridge.plans().is_empty() {
                tracing::info!(vehicle = %id, plans = bridge.plans().len(), "Neptus plan database restored");
            }
        }
        Err(e) => tracing::error!(vehicle = %id, "loading the Neptus plan database: {e}"),
    }
    bridge
}
