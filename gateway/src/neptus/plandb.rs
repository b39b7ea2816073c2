//! One vehicle's plan database as Neptus sees it: PlanSpecifications by plan_id with the summaries
//! and MD5s Neptus checks (imc.md "Plan sync"). In memory, plain data; no IO.

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;

use imc::{plan_db_state, plan_info, PlanDBInformation, PlanDBState, PlanSpecification};

use super::plan::{convert, ConvertedPlan, PlanError};

/// Why a plan cannot be stored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoreError {
    #[error("plan_id is empty")]
    EmptyId,
    #[error("request plan_id {request:?} differs from the specification's {spec:?}")]
    IdMismatch { request: String, spec: String },
    #[error("plan too large for IMC: {0}")]
    TooLarge(String),
    #[error("{0}")]
    NotConvertible(#[from] PlanError),
}

/// A stored plan: what Neptus sent, its summary, and the Kelpie plan it becomes.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredPlan {
    pub spec: PlanSpecification,
    pub info: PlanDBInformation,
    pub converted: ConvertedPlan,
}

/// The plans of one vehicle.
#[derive(Debug, Clone, Default)]
pub struct PlanDb {
    plans: BTreeMap<String, StoredPlan>,
    change_time: f64,
    change_sid: u16,
    change_sname: String,
}

impl PlanDb {
    /// Store (or replace) `spec` as `plan_id`, sent by system `sid` named `sname` at `t_s`. A plan
    /// Kelpie cannot run is refused here, so a later START cannot fail on its content.
    pub fn set(
        &mut self,
        plan_id: &str,
        spec: PlanSpecification,
        t_s: f64,
        sid: u16,
        sname: &str,
    ) -> Result<&StoredPlan, StoreError> {
        if plan_id.is_empty() {
            return Err(StoreError::EmptyId);
        }
        if spec.plan_id != plan_id {
            return Err(StoreError::IdMismatch {
                request: plan_id.to_string(),
                spec: spec.plan_id.clone(),
            });
        }
        let converted = convert(&spec)?;
        let info =
            plan_info(&spec, t_s, sid, sname).map_err(|e| StoreError::TooLarge(e.to_string()))?;
        self.touch(t_s, sid, sname);
        let stored = StoredPlan {
            spec,
            info,
            converted,
        };
        Ok(match self.plans.entry(plan_id.to_string()) {
            Entry::Occupied(mut slot) => {
                slot.insert(stored);
                slot.into_mut()
            }
            Entry::Vacant(slot) => slot.insert(stored),
        })
    }

    fn touch(&mut self, t_s: f64, sid: u16, sname: &str) {
        self.change_time = t_s;
        self.change_sid = sid;
        self.change_sname = sname.to_string();
    }

    /// The plan stored as `plan_id`.
    pub fn get(&self, plan_id: &str) -> Option<&StoredPlan> {
        self.plans.get(plan_id)
    }

    /// Remove `plan_id`; whether it was there.
    pub fn delete(&mut self, plan_id: &str, t_s: f64, sid: u16, sname: &str) -> bool {
        let removed = self.plans.remove(plan_id).is_some();
        if removed {
            self.touch(t_s, sid, sname);
        }
        removed
    }

    /// Remove every plan.
    pub fn clear(&mut self, t_s: f64, sid: u16, sname: &str) {
        self.plans.clear();
        self.touch(t_s, sid, sname);
    }

    /// Number of plans.
    pub fn len(&self) -> usize {
        self.plans.len()
    }

    /// Whether there are no plans.
    pub fn is_empty(&self) -> bool {
        self.plans.is_empty()
    }

    /// The whole database as PlanDBState (every plan listed, md5 over the per-plan MD5s).
    pub fn state(&self) -> PlanDBState {
        let infos: Vec<PlanDBInformation> = self.plans.values().map(|p| p.info.clone()).collect();
        plan_db_state(
            &infos,
            self.change_time,
            self.change_sid,
            &self.change_sname,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::super::plan::tests::{goto, spec};
    use super::*;

    #[test]
    fn set_checks_ids_and_content_and_state_lists_every_plan() {
        let mut db = PlanDb::default();
        let a = spec("a", vec![("1", goto(58.0, 11.0, 2.0))]);
        assert_eq!(
            db.set("", a.clone(), 1.0, 0x4001, "ccu"),
            Err(StoreError::EmptyId)
        );
        assert!(matches!(
            db.set("b", a.clone(), 1.0, 0x4001, "ccu"),
            Err(StoreError::IdMismatch { .. })
        ));
        assert!(matches!(
            db.set("e", spec("e", vec![]), 1.0, 0x4001, "ccu"),
            Err(StoreError::NotConvertible(_))
        ));
        let info = db
            .set("a", a.clone(), 1.0, 0x4001, "ccu")
            .unwrap()
            .info
            .clone();
        assert_eq!(info.md5, imc::plan_md5(&a).unwrap().to_vec());
        db.set(
            "b",
            spec("b", vec![("1", goto(58.1, 11.0, 2.0))]),
            2.0,
            0x4001,
            "ccu",
        )
        .unwrap();
        let state = db.state();
        assert_eq!(state.plan_count, 2);
        assert_eq!(state.change_time, 2.0);
        assert_eq!(state.plans_info[0].plan_id, "a");
        assert!(db.delete("a", 3.0, 0x4001, "ccu"));
        assert!(!db.delete("a", 3.0, 0x4001, "ccu"));
        db.clear(4.0, 0x4001, "ccu");
        assert!(db.is_empty());
        assert_eq!(db.state().plan_count, 0);
    }
}
