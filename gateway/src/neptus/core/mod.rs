//! The Neptus bridge of one vehicle as a state machine (sans-IO, like quinn-proto): datagrams,
//! the vehicle's latest state and its answers come in with the time; datagrams to send and
//! requests for the vehicle go out. No sockets, clocks, tasks or Zenoh here.
//!
//! This module holds the bridge's state, its inputs and outputs and the dispatch of packets; each
//! message family has its own submodule: `discovery` (Announce, Heartbeat, EntityList, who the
//! consoles are), `telemetry` (EstimatedState, VehicleState, PlanControlState, the payloads'
//! states), `map` (MapFeature events), `plan_db` (PlanDB), `plan_control` (PlanControl and
//! Abort), `text` (TextMessage commands), `operations` (requests carried out with the vehicle one
//! step at a time), `known_plans` (which Kelpie plan the vehicle runs), `trust` (commands from
//! consoles off the allow-list), `audit` (what the audit trail records) and `undecodable`
//! (refusing requests the codec cannot read).

mod audit;
mod discovery;
mod known_plans;
mod map;
mod operations;
mod plan_control;
mod plan_db;
mod telemetry;
mod text;
mod trust;
mod undecodable;

use std::collections::{BTreeMap, VecDeque};
use std::net::SocketAddr;

use imc::{
    split_packets, DecodeError, Header, Message, Packet, PlanControlState, PlanOutcome,
    RequestType, ADDRESS_ANNOUNCE, ADDRESS_BROADCAST, ADDRESS_NULL,
};
use protocol::{CommandAck, CommandKind, FarmMap, MissionPlan, MissionReply};

pub use self::audit::{AuditRecord, ConsoleRef, MAX_AUDIT_TEXT};
use self::discovery::Console;
use self::known_plans::{KnownPlans, SentPlan};
use self::operations::{Operation, PendingAbort};
use self::trust::RefusalLimiter;
use super::allow::AllowList;
use super::plandb::{PlanDb, PlanDbWrite, RestoreError};
use super::progress::Tracker;
use crate::fleet::VehicleView;
use crate::store::NeptusPlanDb;

/// Announce period (imc.md: about every 10 s).
pub const ANNOUNCE_PERIOD_S: f64 = 10.0;
/// Heartbeat period (1 Hz).
pub const HEARTBEAT_PERIOD_S: f64 = 1.0;
/// EstimatedState period: 4 Hz, inside the 2-5 Hz the issue asks for.
pub const ESTIMATED_STATE_PERIOD_S: f64 = 0.25;
/// VehicleState period (1 Hz, as DUNE).
pub const VEHICLE_STATE_PERIOD_S: f64 = 1.0;
/// PlanControlState is sent on change and at least this often (imc.md: every 1-3 s).
pub const PLAN_STATE_PERIOD_S: f64 = 1.0;
/// The whole map is sent again this often, for consoles that missed or dropped it.
pub const MAP_RESEND_PERIOD_S: f64 = 30.0;
/// A console that has sent nothing for this long gets no more traffic (Neptus heartbeats at 1 Hz
/// and turns a silent vehicle inactive after 10 s).
pub const CONSOLE_TIMEOUT_S: f64 = 60.0;
/// The same for a console off the allow-list: a watcher keeps getting traffic while it
/// heartbeats, but one datagram with a forged source cannot start a minute of telemetry to
/// someone else.
pub const WATCHER_TIMEOUT_S: f64 = 5.0;

/// Most consoles one vehicle's bridge keeps (and sends telemetry to); packets from more are
/// dropped until one falls silent.
pub const MAX_CONSOLES: usize = 32;
/// Most operator requests waiting for one vehicle (the one being carried out included); more are
/// refused, naming the bound.
pub const MAX_OPERATIONS: usize = 16;

/// Entities of the bridge's IMC system, as listed in EntityList REPORT.
pub const ENTITY_BRIDGE: u8 = 1;
pub const ENTITY_NAVIGATION: u8 = 2;
pub const ENTITY_PLAN: u8 = 3;
pub const ENTITY_MAP: u8 = 4;
/// The payloads (Neptus's `Sidescan` and `Camera` entities; the waypoint sensors).
pub const ENTITY_SIDESCAN: u8 = 5;
pub const ENTITY_CAMERA: u8 = 6;

/// What one vehicle's bridge needs to know about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    pub vehicle_id: String,
    /// The vehicle's IMC system address (0x2000-0x3FFF).
    pub address: u16,
    /// Where this vehicle's UDP socket can be reached, as announced in `imc+udp://IP:PORT/`.
    pub service: SocketAddr,
    /// Where Announce goes: every announce port of 127.0.0.1, of each configured console, and of
    /// the multicast group when enabled.
    pub announce_to: Vec<SocketAddr>,
    /// Consoles allowed to command the vehicle (anyone may watch it).
    pub allow: AllowList,
}

/// Something the shell must do.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// Send this datagram from the vehicle's socket.
    Send { to: SocketAddr, bytes: Vec<u8> },
    /// Ask the vehicle on behalf of console `by`; answer with [`VehicleBridge::handle_answer`]
    /// and the same ticket, always (a timeout or an unreachable vehicle is
    /// [`VehicleAnswer::Failed`]).
    Ask {
        ticket: u64,
        request: VehicleRequest,
        by: ConsoleRef,
    },
    /// Make this change of the plan database durable (the shell's store), in order.
    Persist(PlanDbWrite),
    /// Write this to the audit trail.
    Audit(AuditRecord),
    /// The vehicle accepted `plan` from console `by`: record the mission revision, as the HTTP
    /// API does.
    RecordMission {
        plan: MissionPlan,
        reply: MissionReply,
        by: ConsoleRef,
    },
}

/// A request for the vehicle's queryables.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleRequest {
    /// Put this plan (`kelpie/v/{id}/mission`).
    Plan(MissionPlan),
    /// Send this command (`kelpie/v/{id}/cmd`).
    Command(CommandKind),
}

/// The vehicle's answer to a [`VehicleRequest`].
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleAnswer {
    Plan(MissionReply),
    Command(CommandAck),
    /// No answer: timeout, unreachable, or an undecodable reply; the text says which.
    Failed(String),
}

impl VehicleAnswer {
    /// Whether the vehicle did it, and its words.
    fn outcome(&self) -> (bool, String) {
        match self {
            VehicleAnswer::Plan(r) => (
                r.accepted,
                r.reason.clone().unwrap_or_else(|| {
                    format!("plan {} accepted as revision {}", r.plan_id, r.revision)
                }),
            ),
            VehicleAnswer::Command(a) => (
                a.accepted,
                a.reason
                    .clone()
                    .unwrap_or_else(|| format!("{} accepted", a.command.name())),
            ),
            VehicleAnswer::Failed(why) => (false, why.clone()),
        }
    }
}

/// Counters of what the bridge received, for operators and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BridgeStats {
    /// Well-formed IMC packets received.
    pub received: u64,
    /// Datagrams or packets that were not valid IMC (bad sync, CRC, truncation, bad fields).
    pub malformed: u64,
    /// Valid packets of types the bridge does not act on.
    pub ignored: u64,
    /// Valid packets addressed to another system.
    pub misaddressed: u64,
    /// Commands refused: from a console off the allow-list, or past a bound.
    pub refused: u64,
    /// Datagrams sent.
    pub sent: u64,
}

/// Where to answer a request.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Peer {
    socket: SocketAddr,
    address: u16,
    entity: u8,
}

/// One vehicle's Neptus bridge.
#[derive(Debug)]
pub struct VehicleBridge {
    config: BridgeConfig,
    consoles: BTreeMap<SocketAddr, Console>,
    plans: PlanDb,
    view: Option<VehicleView>,
    map: Option<FarmMap>,
    /// Plans the vehicle accepted from Neptus, by plan_id: how to name their maneuvers.
    started: BTreeMap<String, SentPlan>,
    /// Plans the vehicle was given elsewhere (the HTTP API), by content hash.
    known: KnownPlans,
    progress: Tracker,
    operations: VecDeque<Operation>,
    in_flight: Option<u64>,
    /// Aborts sent and not answered yet (oldest first, bounded).
    aborts: VecDeque<PendingAbort>,
    refusals: RefusalLimiter,
    next_ticket: u64,
    last_announce_s: Option<f64>,
    last_plan_state: Option<(f64, PlanControlState)>,
    last_outcome: PlanOutcome,
    stats: BridgeStats,
}

impl VehicleBridge {
    /// A bridge that has heard from no console yet.
    pub fn new(config: BridgeConfig) -> Self {
        Self {
            config,
            consoles: BTreeMap::new(),
            plans: PlanDb::default(),
            view: None,
            map: None,
            started: BTreeMap::new(),
            known: KnownPlans::default(),
            progress: Tracker::new(),
            operations: VecDeque::new(),
            in_flight: None,
            aborts: VecDeque::new(),
            refusals: RefusalLimiter::default(),
            next_ticket: 1,
            last_announce_s: None,
            last_plan_state: None,
            last_outcome: PlanOutcome::NONE,
            stats: BridgeStats::default(),
        }
    }

    /// Take the plan database as it was stored (at start, before any console is heard);
    /// the plans that could not be restored are left out and returned with the reason.
    pub fn restore_plans(&mut self, stored: &NeptusPlanDb) -> Vec<RestoreError> {
        let (plans, errors) = PlanDb::restore(stored);
        self.plans = plans;
        errors
    }

    /// The bridge's configuration.
    pub fn config(&self) -> &BridgeConfig {
        &self.config
    }

    /// What has been received so far.
    pub fn stats(&self) -> BridgeStats {
        self.stats
    }

    /// Number of consoles currently talking to this vehicle.
    pub fn console_count(&self) -> usize {
        self.consoles.len()
    }

    /// The vehicle's plan database.
    pub fn plans(&self) -> &PlanDb {
        &self.plans
    }

    /// The vehicle's latest state and map, as the fleet registry has them.
    pub fn update_vehicle(&mut self, view: Option<VehicleView>, map: Option<FarmMap>) {
        self.view = view;
        if map.is_some() {
            self.map = map;
        }
    }

    fn online(&self) -> bool {
        self.view.as_ref().is_some_and(|v| v.online)
    }

    fn header(&self, entity: u8, dst: u16, dst_ent: u8, t_s: f64) -> Header {
        Header {
            timestamp: t_s,
            src: self.config.address,
            src_ent: entity,
            dst,
            dst_ent,
        }
    }

    fn send(
        &mut self,
        out: &mut Vec<Output>,
        to: SocketAddr,
        header: Header,
        message: impl Into<Message>,
    ) {
        match imc::encode(&Packet::new(header, message)) {
            Ok(bytes) => {
                self.stats.sent += 1;
                out.push(Output::Send { to, bytes });
            }
            // Only an oversized message can fail to encode; the bridge never builds one from
            // bounded inputs, and dropping it is the only sensible thing if it did.
            Err(e) => tracing::warn!(vehicle = %self.config.vehicle_id, "not sent: {e}"),
        }
    }

    fn send_to_peer(
        &mut self,
        out: &mut Vec<Output>,
        to: Peer,
        entity: u8,
        t_s: f64,
        message: impl Into<Message>,
    ) {
        let header = self.header(entity, to.address, to.entity, t_s);
        self.send(out, to.socket, header, message);
    }

    // ---- input: datagrams ------------------------------------------------------------------

    /// A datagram arrived on the vehicle's socket from `from` at `t_s` (Unix seconds).
    pub fn handle_datagram(&mut self, bytes: &[u8], from: SocketAddr, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        if bytes.is_empty() {
            self.stats.malformed += 1;
        }
        for (at, result) in split_packets(bytes) {
            match result {
                Ok(packet) => self.handle_packet(packet, from, t_s, &mut out),
                Err(DecodeError::UnknownMessage { .. }) => {
                    self.stats.received += 1;
                    self.stats.ignored += 1;
                }
                Err(error) => {
                    self.stats.malformed += 1;
                    tracing::debug!(vehicle = %self.config.vehicle_id, %from, "malformed IMC: {error}");
                    self.refuse_undecodable(&bytes[at..], from, &error, t_s, &mut out);
                }
            }
        }
        out
    }

    fn handle_packet(&mut self, packet: Packet, from: SocketAddr, t_s: f64, out: &mut Vec<Output>) {
        self.stats.received += 1;
        let h = packet.header;
        let for_us = [
            self.config.address,
            ADDRESS_BROADCAST,
            ADDRESS_NULL,
            ADDRESS_ANNOUNCE,
        ]
        .contains(&h.dst);
        if !for_us || h.src == self.config.address {
            self.stats.misaddressed += 1;
            return;
        }
        let peer = Peer {
            socket: from,
            address: h.src,
            entity: h.src_ent,
        };
        if !self.consoles.contains_key(&from) && self.consoles.len() >= MAX_CONSOLES {
            // Bounded: telemetry goes to every console, so a flood of senders is not followed.
            self.stats.ignored += 1;
            return;
        }
        self.heard_from(peer, t_s);
        if let Some(command) = trust::command_of(&packet.message) {
            if !self.config.allow.allows(from.ip()) {
                return self.refuse_untrusted(&packet.message, &command, peer, t_s, out);
            }
        }
        match packet.message {
            Message::Heartbeat(_) => {}
            Message::Announce(a) => self.named(from, a.sys_name),
            Message::EntityList(list) => self.handle_entity_list(&list, peer, t_s, out),
            Message::RemoteActionsRequest(query) => {
                self.handle_remote_actions(&query, peer, t_s, out)
            }
            Message::PlanDB(db) if db.r#type == RequestType::REQUEST => {
                self.handle_plan_db(db, peer, t_s, out)
            }
            Message::PlanControl(pc) if pc.r#type == RequestType::REQUEST => {
                self.handle_plan_control(pc, peer, t_s, out)
            }
            Message::Abort(_) => self.abort(peer, t_s, out),
            Message::TextMessage(text) => self.handle_text(&text.text, peer, t_s, out),
            _ => self.stats.ignored += 1,
        }
    }

    // ---- input: time ----------------------------------------------------------------------

    /// Time passed: send what is due. Call it often (every 50-100 ms).
    pub fn tick(&mut self, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        self.forget_silent_consoles(t_s);
        if !self.online() {
            // An offline vehicle falls silent, so Neptus shows it inactive after 10 s.
            return out;
        }
        self.announce_if_due(t_s, &mut out);
        let (plan_state, plan_state_due) = self.plan_state_due(t_s);
        let sockets: Vec<SocketAddr> = self.consoles.keys().copied().collect();
        for socket in sockets {
            let Some(mut console) = self.consoles.get(&socket).cloned() else {
                continue;
            };
            let peer = Peer {
                socket,
                address: console.address,
                entity: console.entity,
            };
            self.heartbeat_if_due(&mut console, peer, t_s, &mut out);
            self.telemetry_if_due(
                &mut console,
                peer,
                t_s,
                &plan_state,
                plan_state_due,
                &mut out,
            );
            self.map_if_due(&mut console, peer, t_s, &mut out);
            if let Some(slot) = self.consoles.get_mut(&socket) {
                *slot = console;
            }
        }
        out
    }
}
