//! Which Kelpie plan the vehicle runs, to name its maneuvers, measure its progress and report its
//! payloads: a plan started from Neptus, one of the plan database, or one the vehicle was given
//! elsewhere (the HTTP API), which the shell looks up by content hash when asked
//! ([`VehicleBridge::plan_wanted`], [`VehicleBridge::learn_plan`]).

use std::collections::{BTreeMap, VecDeque};

use protocol::{MissionPlan, MissionStatus};

use super::super::plan::ConvertedPlan;
use super::super::plandb::PlanDb;
use super::VehicleBridge;

/// Most plans from elsewhere remembered (each looked up once, found or not).
pub const MAX_KNOWN_PLANS: usize = 8;
/// Most plans sent from Neptus remembered.
pub const MAX_SENT_PLANS: usize = 8;
/// Waypoints this close (degrees, about a millimetre) are the same point: a plan's numbers may
/// come back from the vehicle's JSON a last digit apart.
const SAME_DEG: f64 = 1e-8;

/// A plan the vehicle accepted from Neptus, and the content hash the vehicle gave it (its JSON
/// copy's, which may differ in a last digit from the bridge's own).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct SentPlan {
    pub(super) plan: ConvertedPlan,
    pub(super) vehicle_hash: Option<String>,
}

/// Whether two Kelpie plans are the same up to the last digits of their numbers.
fn same_plan(a: &MissionPlan, b: &MissionPlan) -> bool {
    use protocol::PlanBody::Waypoints;
    match (&a.body, &b.body) {
        (Waypoints(x), Waypoints(y)) => {
            a.plan_id == b.plan_id
                && x.len() == y.len()
                && x.iter().zip(y).all(|(p, q)| {
                    (p.lat - q.lat).abs() < SAME_DEG
                        && (p.lon - q.lon).abs() < SAME_DEG
                        && (p.depth_m - q.depth_m).abs() < 1e-6
                        && (p.speed_mps - q.speed_mps).abs() < 1e-6
                        && p.sensors == q.sensors
                        && p.hold.is_some() == q.hold.is_some()
                })
        }
        _ => a == b,
    }
}

/// Plans from elsewhere by content hash; `None`: looked up and not found.
#[derive(Debug, Clone, Default)]
pub(super) struct KnownPlans {
    by_hash: VecDeque<(String, Option<ConvertedPlan>)>,
}

impl KnownPlans {
    fn get(&self, hash: &str) -> Option<&ConvertedPlan> {
        self.by_hash
            .iter()
            .find(|(h, _)| h == hash)
            .and_then(|(_, p)| p.as_ref())
    }

    fn asked(&self, hash: &str) -> bool {
        self.by_hash.iter().any(|(h, _)| h == hash)
    }

    fn insert(&mut self, hash: &str, plan: Option<ConvertedPlan>) {
        self.by_hash.retain(|(h, _)| h != hash);
        if self.by_hash.len() >= MAX_KNOWN_PLANS {
            self.by_hash.pop_front();
        }
        self.by_hash.push_back((hash.to_string(), plan));
    }
}

/// The plan `status` says the vehicle runs, if the bridge knows it.
pub(super) fn running_plan<'a>(
    started: &'a BTreeMap<String, SentPlan>,
    plans: &'a PlanDb,
    known: &'a KnownPlans,
    status: &MissionStatus,
) -> Option<&'a ConvertedPlan> {
    let plan_id = status.plan_id.as_deref()?;
    let hash = status.hash.as_deref();
    let matches = |s: &&SentPlan| {
        hash.is_none_or(|h| s.vehicle_hash.as_deref() == Some(h) || h == s.plan.plan.content_hash())
    };
    started
        .get(plan_id)
        .filter(matches)
        .map(|s| &s.plan)
        // A plan started before a gateway restart is named from the stored plan it matches.
        .or_else(|| {
            plans
                .get(plan_id)
                .map(|p| &p.converted)
                .filter(|c| hash == Some(c.plan.content_hash().as_str()))
        })
        .or_else(|| known.get(hash?))
}

impl VehicleBridge {
    /// The content hash of the plan the vehicle runs when the bridge does not know that plan and
    /// has not asked for it yet: the shell looks it up (the store's mission revisions) and
    /// answers with [`VehicleBridge::learn_plan`].
    pub fn plan_wanted(&self) -> Option<String> {
        let status = self.view.as_ref()?.mission.as_ref()?;
        let hash = status.hash.as_deref()?;
        if self.known.asked(hash)
            || running_plan(&self.started, &self.plans, &self.known, status).is_some()
        {
            return None;
        }
        Some(hash.to_string())
    }

    /// The plan with content hash `hash`, as the shell found it (`None`: not found; not asked
    /// again).
    pub fn learn_plan(&mut self, hash: &str, plan: Option<MissionPlan>) {
        let plan = plan.filter(|p| p.content_hash() == hash).map(|p| {
            // A plan of the plan database (sent before a gateway restart) keeps Neptus's names.
            match self.plans.get(&p.plan_id) {
                Some(stored) if same_plan(&stored.converted.plan, &p) => stored.converted.clone(),
                _ => ConvertedPlan::from_kelpie(p),
            }
        });
        self.known.insert(hash, plan);
    }

    /// The vehicle accepted `plan` from Neptus and gave it `vehicle_hash`.
    pub(super) fn remember_sent(&mut self, plan: ConvertedPlan, vehicle_hash: Option<String>) {
        let id = plan.plan.plan_id.clone();
        if !self.started.contains_key(&id) && self.started.len() >= MAX_SENT_PLANS {
            self.started.pop_first();
        }
        self.started.insert(id, SentPlan { plan, vehicle_hash });
    }

    /// The plan the vehicle runs now, if known.
    pub(super) fn running(&self) -> Option<&ConvertedPlan> {
        let status = self.view.as_ref()?.mission.as_ref()?;
        running_plan(&self.started, &self.plans, &self.known, status)
    }
}
