//! Fleet inspections: one farm inspected by several vehicles, each flying a block of its lines
//! as an ordinary inspection plan (`InspectionPlan::lines`).
//!
//! - `offer`: a vehicle as the allocator sees it, from what it last said (pure);
//! - `depth_separation`: different transit depths for vehicles whose ways in and out cross
//!   (pure);
//! - `run`: one fleet inspection as it runs, sans-IO: what to send next, what each vehicle has
//!   flown, re-allocation of a given-up vehicle's lines (pure);
//! - this module: the gateway's registry of them.
//!
//! The allocation itself is `farm::allocation`; the HTTP resource and the task that drives a
//! started run are in `http::fleet_inspections`.

pub mod depth_separation;
pub mod offer;
pub mod run;

use std::collections::BTreeMap;
use std::sync::Mutex;

pub use offer::{farm_frame, farm_lines, offer, OfferError};
pub use run::{Action, FleetRun, Observation, RunError, RunState};

/// Longest fleet inspection id: its vehicles' plan ids append `/N`.
pub const MAX_ID_CHARS: usize = 60;

/// A fleet inspection and the operator who created it (its plans and commands are theirs in the
/// audit trail).
#[derive(Debug, Clone)]
pub struct Entry {
    pub run: FleetRun,
    pub operator: String,
}

/// Every fleet inspection of this gateway's lifetime, by id.
#[derive(Debug, Default)]
pub struct FleetInspections {
    runs: Mutex<BTreeMap<String, Entry>>,
}

impl FleetInspections {
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, BTreeMap<String, Entry>> {
        self.runs
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Add `entry`; `false` (nothing changed) when its id is taken.
    pub fn insert(&self, entry: Entry) -> bool {
        let mut runs = self.lock();
        if runs.contains_key(&entry.run.id) {
            return false;
        }
        runs.insert(entry.run.id.clone(), entry);
        true
    }

    /// A copy of fleet inspection `id`.
    pub fn get(&self, id: &str) -> Option<Entry> {
        self.lock().get(id).cloned()
    }

    /// Every run, by id.
    pub fn all(&self) -> Vec<FleetRun> {
        self.lock().values().map(|e| e.run.clone()).collect()
    }

    /// Change fleet inspection `id` with `f`; `None` when there is none.
    pub fn update<T>(&self, id: &str, f: impl FnOnce(&mut FleetRun) -> T) -> Option<T> {
        self.lock().get_mut(id).map(|e| f(&mut e.run))
    }
}
