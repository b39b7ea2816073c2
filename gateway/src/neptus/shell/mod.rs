//! The bridge's imperative shell: one UDP socket and one task per vehicle, the clock, the Zenoh
//! queries the core asks for, and the store (`records`: plan databases, audit trail, mission
//! revisions) and the Neptus directory (`vehicle_defs`) it writes to. All decisions are the
//! core's (`core::VehicleBridge`).

use std::collections::BTreeSet;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tokio::net::UdpSocket;
use tokio::sync::{mpsc, watch};
use tokio::task::JoinHandle;
use zenoh::Session;

mod records;
mod vehicle_defs;

use super::addresses::AddressBook;
use super::core::{BridgeConfig, Output, VehicleAnswer, VehicleBridge};
use super::vehicle_client::carry_out;
use super::NeptusArgs;
use crate::fleet::Fleet;
use crate::store::Store;

pub(crate) use self::records::{bridge_from_store, persist};
use self::records::{record_mission, stored_plan, write_audit};
use self::vehicle_defs::write_vehicle_def;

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
                    // Every console command in the log too (refused consoles are warned of
                    // where they are refused).
                    if record.outcome != "unauthorized" {
                        tracing::info!(
                            vehicle = %id,
                            console = %record.console.who(),
                            action = %record.action,
                            outcome = %record.outcome,
                            "{}",
                            record.effect.as_deref().unwrap_or("")
                        );
                    }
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
