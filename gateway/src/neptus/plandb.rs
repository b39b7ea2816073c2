//! One vehicle's plan database as Neptus sees it: PlanSpecifications by plan_id with the summaries
//! and MD5s Neptus checks (imc.md "Plan sync"). Plain data, no IO: every change is also queued
//! as a [`PlanDbWrite`] for the shell to make durable, and [`PlanDb::restore`] rebuilds it.

use std::collections::btree_map::Entry;
use std::collections::BTreeMap;

use imc::{
    decode_payload, payload_bytes, plan_db_state, plan_info, ByteOrder, Message, MessageType,
    PlanDBInformation, PlanDBState, PlanSpecification,
};

use super::plan::{convert, ConvertedPlan, PlanError};
use crate::store::{NeptusPlanDb, NeptusPlanRecord, PlanDbChange};

/// Most plans one vehicle's database holds.
pub const MAX_PLANS: usize = 64;
/// Most bytes of PlanSpecification one vehicle's database holds (their payloads together).
pub const MAX_PLAN_BYTES: usize = 1 << 20;

/// Why a plan cannot be stored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoreError {
    #[error("plan_id is empty")]
    EmptyId,
    #[error("request plan_id {request:?} differs from the specification's {spec:?}")]
    IdMismatch { request: String, spec: String },
    #[error("plan too large for IMC: {0}")]
    TooLarge(String),
    #[error("the plan database already holds {max} plans (its bound); delete one first")]
    TooManyPlans { max: usize },
    #[error("the plan database would hold {needed} bytes of plans, over its bound of {max} bytes; delete plans first")]
    Full { needed: usize, max: usize },
    #[error("{0}")]
    NotConvertible(#[from] PlanError),
}

/// Why a stored plan could not be restored (it is left out of the database).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RestoreError {
    #[error("stored plan {plan_id:?}: not a PlanSpecification ({why})")]
    Undecodable { plan_id: String, why: String },
    #[error("stored plan {plan_id:?}: the specification is plan {found:?}")]
    IdMismatch { plan_id: String, found: String },
    #[error("stored plan {plan_id:?}: its MD5 does not match its bytes")]
    Md5Mismatch { plan_id: String },
    #[error("stored plan {plan_id:?}: {why}")]
    Unusable { plan_id: String, why: String },
}

/// A change to make durable, in the order the database made them.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanDbWrite {
    /// Store or replace this plan.
    Set(NeptusPlanRecord),
    /// Remove `plan_id`.
    Delete {
        plan_id: String,
        change: PlanDbChange,
    },
    /// Remove every plan.
    Clear(PlanDbChange),
}

/// A stored plan: what Neptus sent, its summary, and the Kelpie plan it becomes.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredPlan {
    pub spec: PlanSpecification,
    pub info: PlanDBInformation,
    pub converted: ConvertedPlan,
    /// Bytes of the PlanSpecification's payload.
    pub size: usize,
}

/// The plans of one vehicle.
#[derive(Debug, Clone, Default)]
pub struct PlanDb {
    plans: BTreeMap<String, StoredPlan>,
    change_time: f64,
    change_sid: u16,
    change_sname: String,
    /// Changes not yet taken by the shell.
    writes: Vec<PlanDbWrite>,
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
        let bytes = payload_bytes(&Message::PlanSpecification(spec.clone()))
            .map_err(|e| StoreError::TooLarge(e.to_string()))?;
        let replaced = self.plans.get(plan_id).map(|p| p.size);
        if replaced.is_none() && self.plans.len() >= MAX_PLANS {
            return Err(StoreError::TooManyPlans { max: MAX_PLANS });
        }
        let needed = self.bytes() - replaced.unwrap_or(0) + bytes.len();
        if needed > MAX_PLAN_BYTES {
            return Err(StoreError::Full {
                needed,
                max: MAX_PLAN_BYTES,
            });
        }
        let size = bytes.len();
        self.touch(t_s, sid, sname);
        self.writes.push(PlanDbWrite::Set(NeptusPlanRecord {
            plan_id: plan_id.to_string(),
            spec: bytes,
            md5: info.md5.clone(),
            change: self.change(),
        }));
        let stored = StoredPlan {
            spec,
            info,
            converted,
            size,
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

    fn change(&self) -> PlanDbChange {
        PlanDbChange {
            time_unix_s: self.change_time,
            sid: self.change_sid,
            sname: self.change_sname.clone(),
        }
    }

    /// The changes made since the last call, oldest first, for the shell to store.
    pub fn take_writes(&mut self) -> Vec<PlanDbWrite> {
        std::mem::take(&mut self.writes)
    }

    /// The database as it was stored: every plan that still decodes, converts and matches its
    /// MD5 (the others are left out, each with the reason), and the last change.
    pub fn restore(stored: &NeptusPlanDb) -> (Self, Vec<RestoreError>) {
        let mut db = PlanDb::default();
        let mut errors = Vec::new();
        for record in &stored.plans {
            match restore_plan(record) {
                Ok(plan) => {
                    db.plans.insert(record.plan_id.clone(), plan);
                }
                Err(e) => errors.push(e),
            }
        }
        let latest = stored
            .plans
            .iter()
            .map(|p| &p.change)
            .max_by(|a, b| a.time_unix_s.total_cmp(&b.time_unix_s));
        if let Some(change) = stored.change.as_ref().or(latest) {
            db.touch(change.time_unix_s, change.sid, &change.sname);
        }
        (db, errors)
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
            self.writes.push(PlanDbWrite::Delete {
                plan_id: plan_id.to_string(),
                change: self.change(),
            });
        }
        removed
    }

    /// Remove every plan.
    pub fn clear(&mut self, t_s: f64, sid: u16, sname: &str) {
        self.plans.clear();
        self.touch(t_s, sid, sname);
        self.writes.push(PlanDbWrite::Clear(self.change()));
    }

    /// Bytes of all plans' PlanSpecification payloads.
    pub fn bytes(&self) -> usize {
        self.plans.values().map(|p| p.size).sum()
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

/// One stored plan back from its bytes, checked against its id and MD5.
fn restore_plan(record: &NeptusPlanRecord) -> Result<StoredPlan, RestoreError> {
    let plan_id = record.plan_id.clone();
    let spec = match decode_payload(PlanSpecification::ID, &record.spec, ByteOrder::Little) {
        Ok(Message::PlanSpecification(spec)) => spec,
        Ok(other) => {
            return Err(RestoreError::Undecodable {
                plan_id,
                why: format!("decoded as {}", other.name()),
            })
        }
        Err(e) => {
            return Err(RestoreError::Undecodable {
                plan_id,
                why: e.to_string(),
            })
        }
    };
    if spec.plan_id != plan_id {
        return Err(RestoreError::IdMismatch {
            plan_id,
            found: spec.plan_id,
        });
    }
    let c = &record.change;
    let info =
        plan_info(&spec, c.time_unix_s, c.sid, &c.sname).map_err(|e| RestoreError::Unusable {
            plan_id: plan_id.clone(),
            why: e.to_string(),
        })?;
    if info.md5 != record.md5 {
        return Err(RestoreError::Md5Mismatch { plan_id });
    }
    let converted = convert(&spec).map_err(|e| RestoreError::Unusable {
        plan_id: plan_id.clone(),
        why: e.to_string(),
    })?;
    Ok(StoredPlan {
        spec,
        info,
        converted,
        size: record.spec.len(),
    })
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

    /// What a store holding every write of `db` would give back.
    fn stored_after(writes: &[PlanDbWrite]) -> NeptusPlanDb {
        let mut plans: BTreeMap<String, NeptusPlanRecord> = BTreeMap::new();
        let mut change = None;
        for w in writes {
            match w {
                PlanDbWrite::Set(r) => {
                    change = Some(r.change.clone());
                    plans.insert(r.plan_id.clone(), r.clone());
                }
                PlanDbWrite::Delete { plan_id, change: c } => {
                    plans.remove(plan_id);
                    change = Some(c.clone());
                }
                PlanDbWrite::Clear(c) => {
                    plans.clear();
                    change = Some(c.clone());
                }
            }
        }
        NeptusPlanDb {
            plans: plans.into_values().collect(),
            change,
        }
    }

    #[test]
    fn every_change_is_queued_and_restoring_gives_the_same_state_and_md5s() {
        let mut db = PlanDb::default();
        let a = spec("a", vec![("1", goto(58.0, 11.0, 2.0))]);
        let b = spec("b", vec![("1", goto(58.1, 11.0, 2.0))]);
        db.set("a", a.clone(), 1.0, 0x4001, "ccu").unwrap();
        db.set("b", b, 2.0, 0x4002, "other").unwrap();
        db.set(
            "c",
            spec("c", vec![("1", goto(58.2, 11.0, 2.0))]),
            3.0,
            0x4001,
            "ccu",
        )
        .unwrap();
        assert!(db.delete("c", 4.0, 0x4002, "other"));
        let writes = db.take_writes();
        assert_eq!(writes.len(), 4);
        assert!(db.take_writes().is_empty(), "taken once");
        let (restored, errors) = PlanDb::restore(&stored_after(&writes));
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(
            restored.state(),
            db.state(),
            "same plans, md5s and last change"
        );
        assert_eq!(restored.get("a").unwrap().spec, a);
        assert_eq!(
            restored.get("a").unwrap().converted,
            db.get("a").unwrap().converted
        );
        db.clear(5.0, 0x4001, "ccu");
        let mut all = writes;
        all.extend(db.take_writes());
        let (cleared, _) = PlanDb::restore(&stored_after(&all));
        assert!(cleared.is_empty());
        assert_eq!(cleared.state().change_time, 5.0);
    }

    #[test]
    fn stored_plans_that_do_not_decode_or_match_their_md5_are_left_out_with_the_reason() {
        let mut db = PlanDb::default();
        db.set(
            "a",
            spec("a", vec![("1", goto(58.0, 11.0, 2.0))]),
            1.0,
            1,
            "ccu",
        )
        .unwrap();
        db.set(
            "b",
            spec("b", vec![("1", goto(58.1, 11.0, 2.0))]),
            2.0,
            1,
            "ccu",
        )
        .unwrap();
        let mut stored = stored_after(&db.take_writes());
        stored.plans[0].md5[0] ^= 0xFF;
        stored.plans[1].spec.truncate(5);
        let mut renamed = stored.plans[1].clone();
        renamed.plan_id = "c".into();
        stored.plans.push(renamed);
        let (restored, errors) = PlanDb::restore(&stored);
        assert!(restored.is_empty());
        assert!(
            matches!(errors[0], RestoreError::Md5Mismatch { .. }),
            "{errors:?}"
        );
        assert!(
            matches!(errors[1], RestoreError::Undecodable { .. }),
            "{errors:?}"
        );
        assert_eq!(errors.len(), 3);
        let mut good = stored_after(&[]);
        let mut other = PlanDb::default();
        other
            .set(
                "a",
                spec("a", vec![("1", goto(58.0, 11.0, 2.0))]),
                1.0,
                1,
                "ccu",
            )
            .unwrap();
        good.plans = stored_after(&other.take_writes()).plans;
        good.plans[0].plan_id = "z".into();
        assert!(matches!(
            PlanDb::restore(&good).1[..],
            [RestoreError::IdMismatch { .. }]
        ));
    }
}
