//! The bridge's imperative shell: one UDP socket and one task per vehicle, the clock, the Zenoh
//! queries the core asks for, and the store its plan database is kept in. All decisions are the
//! core's (`core::VehicleBridge`).

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tokio::net::UdpSocket;
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use zenoh::Session;

use super::addresses::AddressBook;
use super::core::{AuditRecord, BridgeConfig, ConsoleRef, Output, VehicleAnswer, VehicleBridge};
use super::plandb::PlanDbWrite;
use super::vehicle_client::carry_out;
use super::vehicle_def::{self, MARKER};
use super::NeptusArgs;
use crate::fleet::Fleet;
use crate::store::{MissionRecord, NewAudit, Store, StoreError};

/// How often the core is ticked (its periods are 0.25 s and longer).
const TICK_PERIOD: Duration = Duration::from_millis(50);
/// How often the fleet is checked for new vehicles.
const DISCOVERY_PERIOD: Duration = Duration::from_millis(250);
/// Ports tried after the base before falling back to an ephemeral one.
const PORT_TRIES: u16 = 64;
/// Largest IMC packet (65535 bytes).
const DATAGRAM_BUF: usize = 65_536;
/// TTL of multicast Announces: the local network only.
const MULTICAST_TTL: u32 = 1;

fn now_unix_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Start the bridge with its plan databases in memory only (lost when the gateway stops); the
/// gateway keeps them in its store through [`start_with_store`].
pub async fn start(
    args: NeptusArgs,
    fleet: Arc<Fleet>,
    session: Session,
    gateway_name: String,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<JoinHandle<()>> {
    start_with_store(args, fleet, session, gateway_name, None, stop).await
}

/// Start the bridge: every vehicle the fleet registry knows (now or later) gets its own IMC
/// system, its plan database loaded from `store` and every change written back to it. Runs
/// until `stop` turns true.
pub async fn start_with_store(
    args: NeptusArgs,
    fleet: Arc<Fleet>,
    session: Session,
    gateway_name: String,
    store: Option<Arc<Store>>,
    stop: watch::Receiver<bool>,
) -> anyhow::Result<JoinHandle<()>> {
    let targets = args.announce_targets();
    tracing::info!(
        "Neptus bridge: announcing to {} address(es), ports {}-{}; commands from {}",
        targets.len(),
        args.neptus_announce_ports.first,
        args.neptus_announce_ports.last,
        args.allow_list()
    );
    if !args.neptus_bind.is_loopback() {
        tracing::warn!(
            "Neptus bridge bound to {}: anyone who can reach it sees the fleet; only {} may command it",
            args.neptus_bind,
            args.allow_list()
        );
    }
    Ok(tokio::spawn(supervise(
        args,
        targets,
        fleet,
        session,
        gateway_name,
        store,
        stop,
    )))
}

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
fn record_mission(
    store: &Store,
    gateway: &str,
    vehicle: &str,
    plan: &protocol::MissionPlan,
    reply: &protocol::MissionReply,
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
fn stored_plan(store: &Store, vehicle: &str, hash: &str) -> Option<protocol::MissionPlan> {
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

/// Write `vehicle`'s Neptus definition into `neptus_dir`, replacing only files Kelpie wrote.
fn write_vehicle_def(neptus_dir: &Path, config: &BridgeConfig) -> Result<Vec<PathBuf>, String> {
    let id = &config.vehicle_id;
    let def = vehicle_def::render(id, config.address, config.service).map_err(|e| e.to_string())?;
    let (nvcl, params) = vehicle_def::paths(neptus_dir, id).map_err(|e| e.to_string())?;
    let mut written = Vec::new();
    for (path, text) in [(nvcl, def.nvcl), (params, def.params)] {
        if let Ok(existing) = std::fs::read_to_string(&path) {
            if !existing.contains(MARKER) {
                return Err(format!(
                    "{} exists and is not Kelpie's; left as it is",
                    path.display()
                ));
            }
        }
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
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

async fn bind(args: &NeptusArgs, taken: &BTreeSet<u16>) -> std::io::Result<UdpSocket> {
    if args.neptus_port_base != 0 {
        for offset in 0..PORT_TRIES {
            let Some(port) = args.neptus_port_base.checked_add(offset) else {
                break;
            };
            if taken.contains(&port) {
                continue;
            }
            if let Ok(socket) = UdpSocket::bind(SocketAddr::new(args.neptus_bind, port)).await {
                return Ok(socket);
            }
        }
    }
    UdpSocket::bind(SocketAddr::new(args.neptus_bind, 0)).await
}

async fn supervise(
    args: NeptusArgs,
    targets: Vec<SocketAddr>,
    fleet: Arc<Fleet>,
    session: Session,
    gateway_name: String,
    store: Option<Arc<Store>>,
    mut stop: watch::Receiver<bool>,
) {
    let mut book = AddressBook::default();
    let mut bridged = BTreeSet::new();
    let mut ports = BTreeSet::new();
    let mut tasks = Vec::new();
    let mut discovery = tokio::time::interval(DISCOVERY_PERIOD);
    loop {
        tokio::select! {
            _ = stop.wait_for(|s| *s) => break,
            _ = discovery.tick() => {}
        }
        for view in fleet.views() {
            if bridged.contains(&view.id) {
                continue;
            }
            let address = match book.assign(&view.id) {
                Ok(a) => a,
                Err(e) => {
                    tracing::error!(vehicle = %view.id, "no IMC address: {e}");
                    continue;
                }
            };
            if book.collided(&view.id) {
                tracing::warn!(vehicle = %view.id, "IMC address collision resolved: 0x{address:04X}");
            }
            let socket = match bind(&args, &ports).await {
                Ok(s) => s,
                Err(e) => {
                    tracing::error!(vehicle = %view.id, "binding its IMC socket: {e}");
                    continue;
                }
            };
            let Ok(local) = socket.local_addr() else {
                continue;
            };
            if args.neptus_multicast {
                let _ = socket.set_multicast_ttl_v4(MULTICAST_TTL);
            }
            ports.insert(local.port());
            bridged.insert(view.id.clone());
            let config = BridgeConfig {
                vehicle_id: view.id.clone(),
                address,
                service: args.advertised(local),
                announce_to: targets.clone(),
                allow: args.allow_list(),
            };
            println!(
                "Neptus: {} is IMC system 0x{address:04X} on udp {}",
                view.id, config.service
            );
            if let Some(dir) = &args.neptus_vehicle_defs {
                match write_vehicle_def(dir, &config) {
                    Ok(paths) => {
                        tracing::info!(vehicle = %view.id, ?paths, "Neptus vehicle definition written")
                    }
                    Err(e) => {
                        tracing::warn!(vehicle = %view.id, "Neptus vehicle definition not written: {e}")
                    }
                }
            }
            tasks.push(tokio::spawn(serve_vehicle(
                socket,
                bridge_from_store(config, store.as_deref()),
                fleet.clone(),
                session.clone(),
                gateway_name.clone(),
                store.clone(),
                stop.clone(),
            )));
        }
    }
    for task in tasks {
        let _ = task.await;
    }
}

async fn serve_vehicle(
    socket: UdpSocket,
    mut bridge: VehicleBridge,
    fleet: Arc<Fleet>,
    session: Session,
    gateway_name: String,
    store: Option<Arc<Store>>,
    mut stop: watch::Receiver<bool>,
) {
    let id = bridge.config().vehicle_id.clone();
    let (answers_tx, mut answers_rx) = mpsc::unbounded_channel::<(u64, VehicleAnswer)>();
    let mut tick = tokio::time::interval(TICK_PERIOD);
    let mut buf = vec![0u8; DATAGRAM_BUF];
    loop {
        let outputs = tokio::select! {
            _ = stop.wait_for(|s| *s) => break,
            received = socket.recv_from(&mut buf) => match received {
                Ok((n, from)) => bridge.handle_datagram(&buf[..n], from, now_unix_s()),
                Err(e) => {
                    tracing::debug!(vehicle = %id, "IMC socket: {e}");
                    continue;
                }
            },
            Some((ticket, answer)) = answers_rx.recv() => {
                bridge.handle_answer(ticket, answer, now_unix_s())
            }
            _ = tick.tick() => {
                bridge.update_vehicle(fleet.view(&id), fleet.map(&id));
                if let Some(hash) = bridge.plan_wanted() {
                    let plan = store.as_deref().and_then(|s| stored_plan(s, &id, &hash));
                    bridge.learn_plan(&hash, plan);
                }
                bridge.tick(now_unix_s())
            }
        };
        for output in outputs {
            match output {
                Output::Send { to, bytes } => {
                    if let Err(e) = socket.send_to(&bytes, to).await {
                        tracing::debug!(vehicle = %id, %to, "IMC send: {e}");
                    }
                }
                Output::Persist(write) => {
                    if let Some(store) = &store {
                        if let Err(e) = persist(store, &id, &write) {
                            tracing::error!(vehicle = %id, "storing the Neptus plan database: {e}");
                        }
                    }
                }
                Output::Audit(record) => {
                    if let Some(store) = &store {
                        if let Err(e) = write_audit(store, &gateway_name, &id, &record) {
                            tracing::error!(vehicle = %id, "could not write the audit trail: {e}");
                        }
                    }
                }
                Output::RecordMission { plan, reply, by } => {
                    if let Some(store) = &store {
                        if let Err(e) =
                            record_mission(store, &gateway_name, &id, &plan, &reply, &by)
                        {
                            tracing::error!(vehicle = %id, "could not store the mission revision: {e}");
                        }
                    }
                }
                Output::Ask {
                    ticket,
                    request,
                    by,
                } => {
                    let session = session.clone();
                    let id = id.clone();
                    let issued_by = format!("{}@{gateway_name}", by.who());
                    let answers = answers_tx.clone();
                    let request_id = format!("neptus-{ticket}-{:08x}", rand::random::<u32>());
                    tokio::spawn(async move {
                        let answer = carry_out(&session, &id, request, issued_by, request_id).await;
                        let _ = answers.send((ticket, answer));
                    });
                }
            }
        }
    }
    let stats = bridge.stats();
    tracing::info!(vehicle = %id, ?stats, "Neptus bridge stopped");
}
