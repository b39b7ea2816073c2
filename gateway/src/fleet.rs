//! The fleet registry: every vehicle ever seen, whether its liveliness token is present, and its
//! state merged from what it publishes. Vehicles are discovered, never configured.
//!
//! `Fleet` is plain state behind a mutex; `watch` is the shell that feeds it from Zenoh and fans
//! changes out to WebSocket clients.

use std::collections::{BTreeMap, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::anyhow;
use protocol::geo::LocalFrame;
use protocol::keys::{parse_vehicle_key, vehicle_key, Topic, ALIVE_ALL, VEHICLE_ALL};
use protocol::replay::{parse_attachment, AFTER_PARAMETER};
use protocol::{
    decode, Detections, FarmMap, MissionStatus, RawDetection, SonarFrame, Telemetry, VehicleEvent,
    VehicleMode, VehicleProfile,
};
use serde::Serialize;
use tokio::sync::broadcast;
use zenoh::query::ConsolidationMode;
use zenoh::sample::SampleKind;
use zenoh::Session;

use crate::event_replay::{Arrival, Cursors};
use crate::store::Store;

/// Points of each vehicle's track kept for the browser.
const TRACK_POINTS: usize = 600;
/// Minimum distance between kept track points, m.
const TRACK_SPACING_M: f64 = 1.0;
/// A position less certain than this is not drawn or stored as track, m (before its first fix a
/// vehicle's estimate sits at the farm origin with a sigma of about 100 m).
pub const TRACK_MAX_STD_M: f64 = 20.0;
/// Longest gap between points of the durable (SQLite) track, s of vehicle time.
pub const STORED_TRACK_PERIOD_S: f64 = 5.0;
/// A vehicle that moved this far since its last durable track point gets a new one, m: the
/// track is the record of where an inspection looked, dense enough to say which stretch of a
/// line was passed and which vehicles shared a corridor, whatever the vehicle's speed or the
/// simulation's time scale.
pub const STORED_TRACK_SPACING_M: f64 = 2.0;
/// Events of each vehicle kept for `GET /api/vehicles/{id}/events`.
pub const EVENTS_KEPT: usize = 1000;
/// How long a replay of a vehicle's events may take before the rest is asked for again later.
const REPLAY_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);
/// Replayed events waiting to be applied.
const REPLAY_QUEUE: usize = 1024;
/// Messages buffered for each WebSocket client before it is made to skip.
const FANOUT_CAPACITY: usize = 1024;
/// Waterfall rows buffered for each sonar client before it is made to skip (a few seconds).
const SONAR_FANOUT_CAPACITY: usize = 16;
/// Raw detections kept per vehicle for `GET /api/vehicles/{id}/detections` (the newest; a
/// whole inspection of a small farm has a few thousand).
pub const DETECTION_HISTORY: usize = 5_000;

/// What the shore knows of one vehicle.
#[derive(Debug, Clone, Default)]
pub struct VehicleRecord {
    pub online: bool,
    pub last_seen_unix_s: Option<f64>,
    pub telemetry: Option<Telemetry>,
    pub mission: Option<MissionStatus>,
    pub map: Option<FarmMap>,
    /// Recent positions, (lat, lon), oldest first.
    pub track: VecDeque<[f64; 2]>,
    /// Vehicle time and (lat, lon) of the last track point written to the store.
    pub last_stored_track: Option<(f64, [f64; 2])>,
    /// Its latest events, oldest first (at most [`EVENTS_KEPT`]).
    pub events: VecDeque<VehicleEvent>,
    /// What the vehicle says it is (origin, limits, energy figures), once it has said so.
    pub profile: Option<VehicleProfile>,
    /// The newest raw sidescan detections, oldest first, at most [`DETECTION_HISTORY`].
    pub detections: VecDeque<RawDetection>,
}

/// A vehicle as the HTTP API shows it.
#[derive(Debug, Clone, Serialize, PartialEq, utoipa::ToSchema)]
pub struct VehicleView {
    pub id: String,
    pub online: bool,
    pub last_seen_unix_s: Option<f64>,
    /// Vehicle-clock time of the telemetry shown.
    pub fix_time_unix_s: Option<f64>,
    pub lat: Option<f64>,
    pub lon: Option<f64>,
    pub depth_m: Option<f64>,
    pub altitude_m: Option<f64>,
    pub heading_deg: Option<f64>,
    pub speed_mps: Option<f64>,
    pub position_std_m: Option<f64>,
    pub battery_fraction: Option<f64>,
    pub mode: VehicleMode,
    pub bt_tip: Option<String>,
    /// The depth the autopilot holds or makes for; `None` with the controllers off.
    pub depth_setpoint_m: Option<f64>,
    /// The heading the autopilot steers, 0-360; `None` when it steers none.
    pub heading_setpoint_deg: Option<f64>,
    /// The origin of the vehicle's local frame (the farm's), once it has said.
    pub origin: Option<LocalFrame>,
    pub mission: Option<MissionStatus>,
}

/// A change pushed to WebSocket clients, as JSON text.
#[derive(Debug, Clone, Serialize, utoipa::ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum FleetUpdate {
    Vehicle {
        vehicle: Box<VehicleView>,
    },
    Map {
        map: FarmMap,
    },
    Event {
        event: VehicleEvent,
    },
    /// New raw sidescan detections of one vehicle.
    Detections {
        vehicle_id: String,
        detections: Vec<RawDetection>,
    },
    /// An audit entry written or completed (the same id again when its outcome is known).
    Audit {
        entry: crate::store::AuditEntry,
    },
}

/// The registry of all vehicles.
pub struct Fleet {
    vehicles: Mutex<BTreeMap<String, VehicleRecord>>,
    updates: broadcast::Sender<Arc<str>>,
    /// Waterfall rows as JSON text, with the vehicle they are of.
    sonar: broadcast::Sender<(Arc<str>, Arc<str>)>,
    /// Messages dropped because the vehicle id inside differed from the key's.
    mismatched: AtomicU64,
}

/// Why a vehicle's message was not applied.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ApplyError {
    #[error(transparent)]
    Decode(#[from] protocol::DecodeError),
    /// A vehicle may only speak for itself: a message naming another vehicle than its key does
    /// is dropped.
    #[error("the message names vehicle {inside:?}, its key vehicle {key:?}")]
    WrongVehicle { key: String, inside: String },
}

impl Default for Fleet {
    fn default() -> Self {
        Self::new()
    }
}

impl Fleet {
    /// An empty registry.
    pub fn new() -> Self {
        Self {
            vehicles: Mutex::new(BTreeMap::new()),
            updates: broadcast::channel(FANOUT_CAPACITY).0,
            sonar: broadcast::channel(SONAR_FANOUT_CAPACITY).0,
            mismatched: AtomicU64::new(0),
        }
    }

    /// Messages dropped so far because their vehicle id differed from their key's.
    pub fn mismatched_messages(&self) -> u64 {
        self.mismatched.load(Ordering::Relaxed)
    }

    fn lock(&self) -> MutexGuard<'_, BTreeMap<String, VehicleRecord>> {
        // A panic while holding the lock cannot leave a record half-written in a way that matters
        // more than losing the whole registry, so keep serving.
        self.vehicles
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Receive every change from now on.
    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.updates.subscribe()
    }

    /// Receive every waterfall row from now on: (vehicle id, the row as JSON text).
    pub fn subscribe_sonar(&self) -> broadcast::Receiver<(Arc<str>, Arc<str>)> {
        self.sonar.subscribe()
    }

    /// Fan `update` out to the WebSocket clients.
    pub fn publish(&self, update: &FleetUpdate) {
        if let Ok(text) = serde_json::to_string(update) {
            let _ = self.updates.send(text.into());
        }
    }

    /// Every vehicle, sorted by id.
    pub fn views(&self) -> Vec<VehicleView> {
        self.lock().iter().map(|(id, r)| view(id, r)).collect()
    }

    /// One vehicle.
    pub fn view(&self, id: &str) -> Option<VehicleView> {
        self.lock().get(id).map(|r| view(id, r))
    }

    /// Whether the registry has ever seen `id`.
    pub fn knows(&self, id: &str) -> bool {
        self.lock().contains_key(id)
    }

    /// Whether `id` is online now.
    pub fn is_online(&self, id: &str) -> bool {
        self.lock().get(id).is_some_and(|r| r.online)
    }

    /// The vehicle's latest farm map.
    pub fn map(&self, id: &str) -> Option<FarmMap> {
        self.lock().get(id).and_then(|r| r.map.clone())
    }

    /// What the vehicle said it is, if it has.
    pub fn profile(&self, id: &str) -> Option<VehicleProfile> {
        self.lock().get(id).and_then(|r| r.profile.clone())
    }

    /// The vehicle's newest raw detections, oldest first, at most `max`.
    pub fn detections(&self, id: &str, max: usize) -> Vec<RawDetection> {
        self.lock().get(id).map_or_else(Vec::new, |r| {
            let skip = r.detections.len().saturating_sub(max);
            r.detections.iter().skip(skip).copied().collect()
        })
    }

    /// Every vehicle's track, (lat, lon) points oldest first.
    pub fn tracks(&self) -> BTreeMap<String, Vec<[f64; 2]>> {
        self.lock()
            .iter()
            .map(|(id, r)| (id.clone(), r.track.iter().copied().collect()))
            .collect()
    }

    /// The liveliness token of `id` appeared (`true`) or went away.
    pub fn set_online(&self, id: &str, online: bool) {
        let view = {
            let mut vehicles = self.lock();
            let record = vehicles.entry(id.to_string()).or_default();
            record.online = online;
            record.last_seen_unix_s = Some(unix_now_s());
            view(id, record)
        };
        self.publish(&FleetUpdate::Vehicle {
            vehicle: Box::new(view),
        });
    }

    /// Merge a telemetry message.
    pub fn apply_telemetry(&self, id: &str, telemetry: Telemetry) {
        let view = {
            let mut vehicles = self.lock();
            let record = vehicles.entry(id.to_string()).or_default();
            record.last_seen_unix_s = Some(unix_now_s());
            let point = [telemetry.lat, telemetry.lon];
            let far_enough = record
                .track
                .back()
                .is_none_or(|last| approx_distance_m(*last, point) >= TRACK_SPACING_M);
            if far_enough && position_known(&telemetry) {
                record.track.push_back(point);
                if record.track.len() > TRACK_POINTS {
                    record.track.pop_front();
                }
            }
            record.telemetry = Some(telemetry);
            view(id, record)
        };
        self.publish(&FleetUpdate::Vehicle {
            vehicle: Box::new(view),
        });
    }

    /// Whether a telemetry sample at vehicle time `t_s` and `(lat, lon)` should go to the
    /// durable track (a point every [`STORED_TRACK_SPACING_M`] moved, at least one every
    /// [`STORED_TRACK_PERIOD_S`]); marks it stored when so.
    pub fn take_track_sample(&self, id: &str, t_s: f64, point: [f64; 2]) -> bool {
        let mut vehicles = self.lock();
        let record = vehicles.entry(id.to_string()).or_default();
        let due = record.last_stored_track.is_none_or(|(last_s, last)| {
            t_s - last_s >= STORED_TRACK_PERIOD_S
                || t_s < last_s
                || approx_distance_m(last, point) >= STORED_TRACK_SPACING_M
        });
        if due {
            record.last_stored_track = Some((t_s, point));
        }
        due
    }

    /// The plan id and revision the vehicle last reported.
    pub fn plan_of(&self, id: &str) -> (Option<String>, Option<i64>) {
        let vehicles = self.lock();
        let mission = vehicles.get(id).and_then(|r| r.mission.as_ref());
        (
            mission.and_then(|m| m.plan_id.clone()),
            mission.map(|m| m.revision as i64),
        )
    }

    /// Make vehicles known from an earlier run appear (offline) before they reconnect.
    pub fn remember(&self, ids: &[String]) {
        let mut vehicles = self.lock();
        for id in ids {
            vehicles.entry(id.clone()).or_default();
        }
    }

    /// Merge a mission status.
    pub fn apply_mission(&self, id: &str, status: MissionStatus) {
        let view = {
            let mut vehicles = self.lock();
            let record = vehicles.entry(id.to_string()).or_default();
            record.last_seen_unix_s = Some(unix_now_s());
            record.mission = Some(status);
            view(id, record)
        };
        self.publish(&FleetUpdate::Vehicle {
            vehicle: Box::new(view),
        });
    }

    /// Merge a farm map.
    pub fn apply_map(&self, id: &str, map: FarmMap) {
        self.lock().entry(id.to_string()).or_default().map = Some(map.clone());
        self.publish(&FleetUpdate::Map { map });
    }

    /// Keep a vehicle event and pass it on to clients.
    pub fn apply_event(&self, event: VehicleEvent) {
        {
            let mut vehicles = self.lock();
            let events = &mut vehicles.entry(event.vehicle_id.clone()).or_default().events;
            if events.len() == EVENTS_KEPT {
                events.pop_front();
            }
            events.push_back(event.clone());
        }
        self.publish(&FleetUpdate::Event { event });
    }

    /// Vehicle `id`'s latest events, oldest first; `None` for a vehicle never seen.
    pub fn events(&self, id: &str) -> Option<Vec<VehicleEvent>> {
        self.lock()
            .get(id)
            .map(|r| r.events.iter().cloned().collect())
    }

    /// Merge the vehicle's description of itself; clients hear of it when its origin is new.
    pub fn apply_profile(&self, id: &str, profile: VehicleProfile) {
        let changed = {
            let mut vehicles = self.lock();
            let record = vehicles.entry(id.to_string()).or_default();
            let changed = record.profile.as_ref() != Some(&profile);
            record.profile = Some(profile);
            changed.then(|| view(id, record))
        };
        if let Some(view) = changed {
            self.publish(&FleetUpdate::Vehicle {
                vehicle: Box::new(view),
            });
        }
    }

    /// Keep a batch of raw detections (the newest [`DETECTION_HISTORY`]) and pass it on.
    pub fn apply_detections(&self, id: &str, mut batch: Detections) {
        // A vehicle sends at most this many at once; more is cut to the newest.
        let over = batch
            .detections
            .len()
            .saturating_sub(protocol::MAX_DETECTIONS_PER_BATCH);
        batch.detections.drain(..over);
        {
            let mut vehicles = self.lock();
            let record = vehicles.entry(id.to_string()).or_default();
            record.detections.extend(batch.detections.iter().copied());
            let excess = record.detections.len().saturating_sub(DETECTION_HISTORY);
            record.detections.drain(..excess);
        }
        self.publish(&FleetUpdate::Detections {
            vehicle_id: batch.vehicle_id,
            detections: batch.detections,
        });
    }

    /// Pass a waterfall row on to the vehicle's sonar clients (nothing is kept).
    pub fn apply_sonar(&self, id: &str, frame: &SonarFrame) {
        if self.sonar.receiver_count() == 0 {
            return;
        }
        if let Ok(text) = serde_json::to_string(frame) {
            let _ = self.sonar.send((id.into(), text.into()));
        }
    }
}

fn view(id: &str, record: &VehicleRecord) -> VehicleView {
    let t = record.telemetry.as_ref();
    VehicleView {
        id: id.to_string(),
        online: record.online,
        last_seen_unix_s: record.last_seen_unix_s,
        fix_time_unix_s: t.map(|t| t.time_unix_s),
        lat: t.map(|t| t.lat),
        lon: t.map(|t| t.lon),
        depth_m: t.map(|t| t.depth_m),
        altitude_m: t.and_then(|t| t.altitude_m),
        heading_deg: t.map(|t| t.heading_deg),
        speed_mps: t.map(|t| t.speed_mps),
        position_std_m: t.map(|t| t.position_std_m),
        battery_fraction: t.map(|t| t.battery_fraction),
        mode: t.map(|t| t.mode).unwrap_or_default(),
        bt_tip: t.and_then(|t| t.bt_tip.clone()),
        depth_setpoint_m: t.and_then(|t| t.depth_setpoint_m),
        heading_setpoint_deg: t.and_then(|t| t.heading_setpoint_deg),
        origin: record.profile.as_ref().map(|p| p.origin),
        mission: record.mission.clone(),
    }
}

fn approx_distance_m(a: [f64; 2], b: [f64; 2]) -> f64 {
    let frame = protocol::geo::LocalFrame::new(a[0], a[1]);
    let (n, e) = frame.to_local(b[0], b[1]);
    n.hypot(e)
}

fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Feed `fleet` from the Zenoh session: liveliness tokens for presence, and every vehicle topic.
pub async fn watch(
    session: Session,
    fleet: Arc<Fleet>,
    store: Option<Arc<Store>>,
) -> anyhow::Result<tokio::task::JoinHandle<()>> {
    let alive = session
        .liveliness()
        .declare_subscriber(ALIVE_ALL)
        .history(true)
        .await
        .map_err(|e| anyhow!("subscribing to liveliness: {e}"))?;
    let data = session
        .declare_subscriber(VEHICLE_ALL)
        .await
        .map_err(|e| anyhow!("subscribing to vehicles: {e}"))?;
    let (replayed_tx, mut replayed) = tokio::sync::mpsc::channel(REPLAY_QUEUE);
    let mut cursors = Cursors::default();
    Ok(tokio::spawn(async move {
        loop {
            tokio::select! {
                sample = alive.recv_async() => {
                    let Ok(sample) = sample else { break };
                    if let Some((id, Topic::Alive)) = parse_vehicle_key(sample.key_expr().as_str()) {
                        let online = sample.kind() == SampleKind::Put;
                        fleet.set_online(id, online);
                        if online {
                            // Back (or first seen): ask for what the shore has not got.
                            for topic in NUMBERED_TOPICS {
                                spawn_replay(&session, id, topic, cursors.replay_from(id, topic), &replayed_tx);
                            }
                        }
                    }
                }
                Some(message) = replayed.recv() => {
                    numbered(&fleet, store.as_deref(), &session, &mut cursors, &replayed_tx, message);
                }
                sample = data.recv_async() => {
                    let Ok(sample) = sample else { break };
                    let Some((id, topic)) = parse_vehicle_key(sample.key_expr().as_str()) else { continue };
                    let bytes = sample.payload().to_bytes();
                    if NUMBERED_TOPICS.contains(&topic) {
                        let message = Numbered::of(id, topic, &sample);
                        numbered(&fleet, store.as_deref(), &session, &mut cursors, &replayed_tx, message);
                        continue;
                    }
                    if let Err(e) = apply(&fleet, id, topic, &bytes) {
                        let count = matches!(e, ApplyError::WrongVehicle { .. })
                            .then(|| fleet.mismatched_messages());
                        // A vehicle that keeps naming another is logged at its 1st, 100th, ...
                        if count.is_none_or(|n| n == 1 || n % 100 == 0) {
                            tracing::warn!(vehicle = id, "dropped a message on {}: {e}{}", topic.suffix(),
                                count.map(|n| format!(" ({n} such messages so far)")).unwrap_or_default());
                        }
                    } else if let Some(store) = &store {
                        if let Err(e) = record(&fleet, store, id, topic, &bytes) {
                            tracing::warn!(vehicle = id, "could not store a message: {e}");
                        }
                    }
                }
            }
        }
    }))
}

/// The streams a vehicle numbers and replays (`protocol::replay`): none of theirs is lost.
const NUMBERED_TOPICS: [Topic; 2] = [Topic::Events, Topic::Detections];

/// A numbered message (event, detection batch) as it arrived, live or replayed, with its
/// number when it has one.
struct Numbered {
    id: String,
    topic: Topic,
    number: Option<(String, u64)>,
    bytes: Vec<u8>,
}

impl Numbered {
    fn of(id: &str, topic: Topic, sample: &zenoh::sample::Sample) -> Self {
        let number = sample
            .attachment()
            .and_then(|a| a.try_to_string().ok())
            .and_then(|a| parse_attachment(&a).map(|(epoch, seq)| (epoch.to_string(), seq)));
        Self {
            id: id.to_string(),
            topic,
            number,
            bytes: sample.payload().to_bytes().to_vec(),
        }
    }
}

/// Apply a numbered message once, in order: a repeat is dropped, a gap asked for again.
fn numbered(
    fleet: &Fleet,
    store: Option<&Store>,
    session: &Session,
    cursors: &mut Cursors,
    replayed: &tokio::sync::mpsc::Sender<Numbered>,
    message: Numbered,
) {
    let Numbered {
        id,
        topic,
        number,
        bytes,
    } = message;
    if let Some((epoch, seq)) = &number {
        match cursors.arrive(&id, topic, epoch, *seq) {
            Arrival::Apply => {}
            Arrival::Repeat => return,
            Arrival::Gap { after } => {
                spawn_replay(session, &id, topic, after, replayed);
                return;
            }
        }
    }
    if let Err(e) = apply(fleet, &id, topic, &bytes) {
        tracing::warn!(vehicle = id, "dropped a message on {}: {e}", topic.suffix());
    } else if let Some(store) = store {
        if let Err(e) = record(fleet, store, &id, topic, &bytes) {
            tracing::warn!(vehicle = id, "could not store a message: {e}");
        }
    }
}

/// Ask vehicle `id` for its messages of `topic` after `after`; the replies come back through
/// `replayed`.
fn spawn_replay(
    session: &Session,
    id: &str,
    topic: Topic,
    after: u64,
    replayed: &tokio::sync::mpsc::Sender<Numbered>,
) {
    let Ok(key) = vehicle_key(id, topic) else {
        return;
    };
    let (session, id, replayed) = (session.clone(), id.to_string(), replayed.clone());
    tokio::spawn(async move {
        let replies = match session
            .get(format!("{key}?{AFTER_PARAMETER}={after}"))
            .consolidation(ConsolidationMode::None)
            .timeout(REPLAY_TIMEOUT)
            .await
        {
            Ok(replies) => replies,
            Err(e) => {
                tracing::warn!(
                    vehicle = id,
                    "asking for {} after {after}: {e}",
                    topic.suffix()
                );
                return;
            }
        };
        while let Ok(reply) = replies.recv_async().await {
            let Ok(sample) = reply.result() else { continue };
            if replayed
                .send(Numbered::of(&id, topic, sample))
                .await
                .is_err()
            {
                return;
            }
        }
    });
}

/// Decode and merge one message of vehicle `id` (from its key); a message naming another
/// vehicle is dropped and counted.
fn apply(fleet: &Fleet, id: &str, topic: Topic, bytes: &[u8]) -> Result<(), ApplyError> {
    let check = |inside: &str| {
        if inside == id {
            Ok(())
        } else {
            fleet.mismatched.fetch_add(1, Ordering::Relaxed);
            Err(ApplyError::WrongVehicle {
                key: id.to_string(),
                inside: inside.chars().take(64).collect(),
            })
        }
    };
    match topic {
        Topic::Telemetry => {
            let t: Telemetry = decode(bytes)?;
            check(&t.vehicle_id)?;
            fleet.apply_telemetry(id, t);
        }
        Topic::MissionStatus => {
            let status: MissionStatus = decode(bytes)?;
            check(&status.vehicle_id)?;
            fleet.apply_mission(id, status);
        }
        Topic::Map => {
            let map: FarmMap = decode(bytes)?;
            check(&map.vehicle_id)?;
            fleet.apply_map(id, map);
        }
        Topic::Events => {
            let event: VehicleEvent = decode(bytes)?;
            check(&event.vehicle_id)?;
            fleet.apply_event(event);
        }
        Topic::Profile => {
            let profile: VehicleProfile = decode(bytes)?;
            check(&profile.vehicle_id)?;
            fleet.apply_profile(id, profile);
        }
        Topic::Detections => {
            let batch: Detections = decode(bytes)?;
            check(&batch.vehicle_id)?;
            fleet.apply_detections(id, batch);
        }
        Topic::Sonar => {
            let frame: SonarFrame = decode(bytes)?;
            check(&frame.vehicle_id)?;
            fleet.apply_sonar(id, &frame);
        }
        _ => {}
    }
    Ok(())
}

/// Whether a telemetry sample's position is known well enough to be part of the track.
fn position_known(t: &Telemetry) -> bool {
    t.position_std_m.is_finite() && t.position_std_m <= TRACK_MAX_STD_M
}

/// Write what must survive a restart: downsampled tracks and the farm map of each visit.
fn record(
    fleet: &Fleet,
    store: &Store,
    id: &str,
    topic: Topic,
    bytes: &[u8],
) -> anyhow::Result<()> {
    match topic {
        Topic::Telemetry => {
            let t: Telemetry = decode(bytes)?;
            if position_known(&t) && fleet.take_track_sample(id, t.time_unix_s, [t.lat, t.lon]) {
                store.record_track_point(id, t.time_unix_s, t.lat, t.lon, t.depth_m)?;
            }
        }
        Topic::Map => {
            let map: FarmMap = decode(bytes)?;
            let (plan_id, revision) = fleet.plan_of(id);
            let json = serde_json::to_value(&map)?;
            store.record_farm_map(id, plan_id.as_deref(), revision, map.time_unix_s, &json)?;
        }
        _ => {}
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn telemetry(id: &str, lat: f64) -> Telemetry {
        Telemetry {
            vehicle_id: id.into(),
            time_unix_s: 0.0,
            lat,
            lon: 11.0,
            north_m: 0.0,
            east_m: 0.0,
            depth_m: 2.0,
            altitude_m: None,
            heading_deg: 45.0,
            pitch_deg: 0.0,
            speed_mps: 1.0,
            position_std_m: 0.1,
            mode: VehicleMode::Executing,
            battery_fraction: 0.8,
            bt_tip: None,
            depth_setpoint_m: None,
            heading_setpoint_deg: None,
        }
    }

    #[test]
    fn vehicles_are_discovered_and_go_offline() {
        let fleet = Fleet::new();
        fleet.set_online("b", true);
        fleet.set_online("a", true);
        fleet.apply_telemetry("a", telemetry("a", 58.0));
        let views = fleet.views();
        assert_eq!(
            views.iter().map(|v| v.id.as_str()).collect::<Vec<_>>(),
            ["a", "b"]
        );
        assert_eq!(views[0].lat, Some(58.0));
        assert_eq!(views[0].mode, VehicleMode::Executing);
        assert_eq!(views[1].lat, None);
        fleet.set_online("a", false);
        let a = fleet.view("a").expect("known");
        assert!(!a.online);
        assert_eq!(a.lat, Some(58.0), "last known state is kept while offline");
    }

    #[test]
    fn track_keeps_spaced_points_and_is_bounded() {
        let fleet = Fleet::new();
        for i in 0..(TRACK_POINTS * 2) {
            fleet.apply_telemetry("a", telemetry("a", 58.0 + i as f64 * 1e-4));
            fleet.apply_telemetry("a", telemetry("a", 58.0 + i as f64 * 1e-4));
        }
        assert_eq!(fleet.tracks()["a"].len(), TRACK_POINTS);
    }

    #[test]
    fn a_position_before_the_first_fix_is_shown_but_not_track() {
        let fleet = Fleet::new();
        let guess = Telemetry {
            position_std_m: 100.0,
            ..telemetry("a", 58.0)
        };
        fleet.apply_telemetry("a", guess);
        assert_eq!(fleet.view("a").and_then(|v| v.lat), Some(58.0));
        assert!(fleet.tracks()["a"].is_empty());
        fleet.apply_telemetry("a", telemetry("a", 58.001));
        assert_eq!(fleet.tracks()["a"], vec![[58.001, 11.0]]);
    }

    #[test]
    fn a_message_naming_another_vehicle_than_its_key_is_dropped_and_counted() {
        let fleet = Fleet::new();
        fleet.set_online("a", true);
        let mut updates = fleet.subscribe();
        let status = MissionStatus {
            vehicle_id: "b".into(),
            time_unix_s: 1.0,
            plan_id: Some("p".into()),
            revision: 1,
            hash: None,
            state: protocol::MissionState::Running,
            progress: 0.5,
            current: None,
            paused_at: None,
        };
        let map = FarmMap {
            vehicle_id: "b".into(),
            ..Default::default()
        };
        let event = VehicleEvent {
            vehicle_id: "b".into(),
            time_unix_s: 1.0,
            severity: protocol::Severity::Critical,
            category: "emergency".into(),
            text: "leak".into(),
        };
        let messages = [
            (Topic::Telemetry, protocol::encode(&telemetry("b", 58.0))),
            (Topic::MissionStatus, protocol::encode(&status)),
            (Topic::Map, protocol::encode(&map)),
            (Topic::Events, protocol::encode(&event)),
        ];
        for (topic, bytes) in &messages {
            let err = apply(&fleet, "a", *topic, bytes).expect_err("another vehicle's id");
            assert!(
                matches!(err, ApplyError::WrongVehicle { .. }),
                "{topic:?}: {err}"
            );
        }
        assert_eq!(fleet.mismatched_messages(), 4);
        let a = fleet.view("a").expect("a");
        assert_eq!((a.lat, a.mission), (None, None));
        assert!(fleet.map("a").is_none());
        assert!(!fleet.knows("b"));
        assert!(updates.try_recv().is_err(), "nothing was fanned out");
        let own = MissionStatus {
            vehicle_id: "a".into(),
            ..status
        };
        apply(&fleet, "a", Topic::MissionStatus, &protocol::encode(&own)).expect("its own");
        assert_eq!(fleet.view("a").and_then(|v| v.mission), Some(own));
    }

    #[test]
    fn garbage_on_a_vehicle_topic_is_an_error_not_a_change() {
        let fleet = Fleet::new();
        assert!(apply(&fleet, "a", Topic::Telemetry, b"{\"schema\":1}").is_err());
        assert!(apply(&fleet, "a", Topic::Telemetry, b"\xff\xfe").is_err());
        assert!(!fleet.knows("a"));
    }
}
