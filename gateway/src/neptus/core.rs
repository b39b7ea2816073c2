//! The Neptus bridge of one vehicle as a state machine (sans-IO, like quinn-proto): datagrams,
//! the vehicle's latest state and its answers come in with the time; datagrams to send and
//! requests for the vehicle go out. No sockets, clocks, tasks or Zenoh here.

use std::collections::{BTreeMap, VecDeque};
use std::net::SocketAddr;

use imc::{
    decode_header, split_packets, Announce, ByteOrder, CcuEvent, DecodeError, EntityList,
    EntityListOp, EstimatedState, Header, Heartbeat, Message, MessageType, OpMode, Packet,
    PlanControl, PlanControlOp, PlanControlState, PlanDB, PlanDbOp, PlanOutcome, PlanState,
    RequestType, SystemType, TextMessage, VehicleState, ADDRESS_ANNOUNCE, ADDRESS_BROADCAST,
    ADDRESS_NULL, ENTITY_UNKNOWN, HEADER_LEN,
};
use kelpie_imc::{plan_control_state, plan_point_label};
use protocol::{
    CommandAck, CommandKind, FarmMap, MissionPlan, MissionReply, MissionState, MissionStatus,
    PlanPoint, VehicleMode,
};

use super::features::map_events;
use super::plan::{convert, single_maneuver_plan, ConvertedPlan};
use super::plandb::{PlanDb, PlanDbWrite, RestoreError};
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
/// A mapped feature that moved less than this is not sent again (degrees, about 0.5 m).
const FEATURE_MOVE_DEG: f64 = 5e-6;

/// Entities of the bridge's IMC system, as listed in EntityList REPORT.
pub const ENTITY_BRIDGE: u8 = 1;
pub const ENTITY_NAVIGATION: u8 = 2;
pub const ENTITY_PLAN: u8 = 3;
pub const ENTITY_MAP: u8 = 4;
const ENTITY_LIST: &str = "Kelpie Bridge=1;Navigation=2;Plan Supervisor=3;Farm Map=4";
/// IMC version this bridge speaks (the schema imc.md was written from).
const IMC_VERSION: &str = "5.4.31";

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
}

/// Something the shell must do.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// Send this datagram from the vehicle's socket.
    Send { to: SocketAddr, bytes: Vec<u8> },
    /// Ask the vehicle; answer with [`VehicleBridge::handle_answer`] and the same ticket, always
    /// (a timeout or an unreachable vehicle is [`VehicleAnswer::Failed`]).
    Ask {
        ticket: u64,
        request: VehicleRequest,
    },
    /// Make this change of the plan database durable (the shell's store), in order.
    Persist(PlanDbWrite),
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
    /// Datagrams sent.
    pub sent: u64,
}

/// A console (or any IMC peer) that talks to this vehicle.
#[derive(Debug, Clone, PartialEq)]
struct Console {
    address: u16,
    entity: u8,
    name: String,
    last_seen_s: f64,
    /// When this console last got each periodic message; `None` = never.
    last_heartbeat_s: Option<f64>,
    last_state_s: Option<f64>,
    last_vehicle_state_s: Option<f64>,
    /// Whether this console has had a PlanControlState yet (a new console gets one at once).
    had_plan_state: bool,
    /// Features already sent to this console, by id, with their first point.
    features_sent: BTreeMap<String, (f64, f64, usize)>,
    last_map_resend_s: f64,
}

/// Where to answer a request.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Peer {
    socket: SocketAddr,
    address: u16,
    entity: u8,
}

/// How to report an operation's outcome.
#[derive(Debug, Clone, PartialEq)]
enum Reply {
    PlanControl {
        to: Peer,
        op: PlanControlOp,
        request_id: u16,
        plan_id: String,
        flags: u16,
    },
    Text {
        to: Peer,
        command: String,
    },
}

/// An operator request being carried out with the vehicle, one step at a time.
#[derive(Debug, Clone, PartialEq)]
struct Operation {
    reply: Reply,
    steps: VecDeque<VehicleRequest>,
    /// The plan to remember as running once every step succeeded (START).
    starts: Option<ConvertedPlan>,
    /// An Abort came while this was waiting for the vehicle: it ends with the current step.
    aborted: bool,
}

/// One vehicle's Neptus bridge.
#[derive(Debug)]
pub struct VehicleBridge {
    config: BridgeConfig,
    consoles: BTreeMap<SocketAddr, Console>,
    plans: PlanDb,
    view: Option<VehicleView>,
    map: Option<FarmMap>,
    /// Plans started from Neptus, by plan_id: how to name their maneuvers.
    started: BTreeMap<String, ConvertedPlan>,
    operations: VecDeque<Operation>,
    in_flight: Option<u64>,
    next_ticket: u64,
    last_announce_s: Option<f64>,
    last_plan_state: Option<(f64, PlanControlState)>,
    last_outcome: PlanOutcome,
    stats: BridgeStats,
}

fn plan_db_reply(
    request: &PlanDB,
    r#type: RequestType,
    arg: Option<Message>,
    info: &str,
) -> PlanDB {
    PlanDB {
        r#type,
        op: request.op,
        request_id: request.request_id,
        plan_id: request.plan_id.clone(),
        arg: arg.map(Box::new),
        info: info.to_string(),
    }
}

/// Reads the fields PlanDB and PlanControl both start with (type u8, op u8, request_id u16,
/// plan_id plaintext), so a request whose later fields cannot be decoded can still be refused.
fn request_prefix(payload: &[u8], order: ByteOrder) -> Option<(u8, u8, u16, String)> {
    let u16_at = |at: usize| -> Option<u16> {
        let b: [u8; 2] = payload.get(at..at + 2)?.try_into().ok()?;
        Some(match order {
            ByteOrder::Little => u16::from_le_bytes(b),
            ByteOrder::Big => u16::from_be_bytes(b),
        })
    };
    let r#type = *payload.first()?;
    let op = *payload.get(1)?;
    let request_id = u16_at(2)?;
    let len = usize::from(u16_at(4)?);
    let text = payload.get(6..6 + len)?;
    Some((
        r#type,
        op,
        request_id,
        String::from_utf8_lossy(text).into_owned(),
    ))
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
            operations: VecDeque::new(),
            in_flight: None,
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

    /// A PlanDB or PlanControl request that is well framed but carries something the codec
    /// cannot read (e.g. a maneuver Kelpie does not know) is answered FAILURE, so Neptus is told
    /// why instead of waiting.
    fn refuse_undecodable(
        &mut self,
        bytes: &[u8],
        from: SocketAddr,
        error: &DecodeError,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if !matches!(error, DecodeError::Field { .. }) {
            return;
        }
        let Ok(head) = decode_header(bytes) else {
            return;
        };
        let end = HEADER_LEN + usize::from(head.size);
        let Some(payload) = bytes.get(HEADER_LEN..end) else {
            return;
        };
        let Some((r#type, op, request_id, plan_id)) = request_prefix(payload, head.byte_order)
        else {
            return;
        };
        if RequestType(r#type) != RequestType::REQUEST || head.header.dst != self.config.address {
            return;
        }
        let to = Peer {
            socket: from,
            address: head.header.src,
            entity: head.header.src_ent,
        };
        let info = format!("cannot read the request: {error}");
        match head.mgid {
            PlanDB::ID => {
                let reply = PlanDB {
                    r#type: RequestType::FAILURE,
                    op: PlanDbOp(op),
                    request_id,
                    plan_id,
                    arg: None,
                    info,
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            PlanControl::ID => {
                let reply = PlanControl {
                    r#type: RequestType::FAILURE,
                    op: PlanControlOp(op),
                    request_id,
                    plan_id,
                    flags: 0,
                    arg: None,
                    info,
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            _ => {}
        }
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
        let console = self.consoles.entry(from).or_insert_with(|| Console {
            address: h.src,
            entity: h.src_ent,
            name: String::new(),
            last_seen_s: t_s,
            last_heartbeat_s: None,
            last_state_s: None,
            last_vehicle_state_s: None,
            had_plan_state: false,
            features_sent: BTreeMap::new(),
            last_map_resend_s: t_s,
        });
        console.address = h.src;
        console.entity = h.src_ent;
        console.last_seen_s = t_s;
        match packet.message {
            Message::Heartbeat(_) => {}
            Message::Announce(a) => console.name = a.sys_name,
            Message::EntityList(list) if list.op == EntityListOp::QUERY => {
                let report = EntityList {
                    op: EntityListOp::REPORT,
                    list: ENTITY_LIST.into(),
                };
                self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, report);
            }
            Message::PlanDB(db) if db.r#type == RequestType::REQUEST => {
                self.handle_plan_db(db, peer, t_s, out)
            }
            Message::PlanControl(pc) if pc.r#type == RequestType::REQUEST => {
                self.handle_plan_control(pc, peer, t_s, out)
            }
            Message::Abort(_) => self.abort(t_s, out),
            Message::TextMessage(text) => self.handle_text(&text.text, peer, t_s, out),
            _ => self.stats.ignored += 1,
        }
    }

    fn console_name(&self, socket: SocketAddr) -> String {
        self.consoles
            .get(&socket)
            .map(|c| c.name.clone())
            .unwrap_or_default()
    }

    fn handle_plan_db(&mut self, db: PlanDB, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let sname = self.console_name(peer.socket);
        let reply = match db.op {
            PlanDbOp::SET => match db.arg.as_deref() {
                Some(Message::PlanSpecification(spec)) => {
                    match self
                        .plans
                        .set(&db.plan_id, spec.clone(), t_s, peer.address, &sname)
                    {
                        Ok(stored) => {
                            let info = stored.info.clone();
                            plan_db_reply(&db, RequestType::SUCCESS, Some(info.into()), "")
                        }
                        Err(e) => plan_db_reply(&db, RequestType::FAILURE, None, &e.to_string()),
                    }
                }
                _ => plan_db_reply(
                    &db,
                    RequestType::FAILURE,
                    None,
                    "SET needs a PlanSpecification in arg",
                ),
            },
            PlanDbOp::GET | PlanDbOp::GET_INFO => match self.plans.get(&db.plan_id) {
                Some(stored) => {
                    let arg: Message = if db.op == PlanDbOp::GET {
                        stored.spec.clone().into()
                    } else {
                        stored.info.clone().into()
                    };
                    plan_db_reply(&db, RequestType::SUCCESS, Some(arg), "")
                }
                None => plan_db_reply(
                    &db,
                    RequestType::FAILURE,
                    None,
                    &format!("no plan {:?}", db.plan_id),
                ),
            },
            PlanDbOp::GET_STATE | PlanDbOp::GET_DSTATE => plan_db_reply(
                &db,
                RequestType::SUCCESS,
                Some(self.plans.state().into()),
                "",
            ),
            PlanDbOp::DEL => {
                if self.plans.delete(&db.plan_id, t_s, peer.address, &sname) {
                    plan_db_reply(&db, RequestType::SUCCESS, None, "")
                } else {
                    plan_db_reply(
                        &db,
                        RequestType::FAILURE,
                        None,
                        &format!("no plan {:?}", db.plan_id),
                    )
                }
            }
            PlanDbOp::CLEAR => {
                self.plans.clear(t_s, peer.address, &sname);
                plan_db_reply(&db, RequestType::SUCCESS, None, "")
            }
            other => plan_db_reply(
                &db,
                RequestType::FAILURE,
                None,
                &format!("PlanDB op {} is not supported", other.0),
            ),
        };
        out.extend(self.plans.take_writes().into_iter().map(Output::Persist));
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }

    fn plan_control_failure(
        &mut self,
        pc: &PlanControl,
        peer: Peer,
        info: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let reply = PlanControl {
            r#type: RequestType::FAILURE,
            op: pc.op,
            request_id: pc.request_id,
            plan_id: pc.plan_id.clone(),
            flags: pc.flags,
            arg: None,
            info: info.to_string(),
        };
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }

    /// The plan a START or LOAD names: an inline PlanSpecification or maneuver, else a stored plan.
    fn plan_to_run(&self, pc: &PlanControl) -> Result<ConvertedPlan, String> {
        match pc.arg.as_deref() {
            Some(Message::PlanSpecification(spec)) => {
                if !pc.plan_id.is_empty() && spec.plan_id != pc.plan_id {
                    return Err(format!(
                        "plan_id {:?} differs from the specification's {:?}",
                        pc.plan_id, spec.plan_id
                    ));
                }
                convert(spec).map_err(|e| e.to_string())
            }
            Some(other) => {
                let maneuver = imc::Maneuver::try_from(other.clone())
                    .map_err(|m| format!("arg {} is neither a plan nor a maneuver", m.name()))?;
                let id = if pc.plan_id.is_empty() {
                    "neptus-maneuver"
                } else {
                    &pc.plan_id
                };
                convert(&single_maneuver_plan(id, maneuver)).map_err(|e| e.to_string())
            }
            None => self
                .plans
                .get(&pc.plan_id)
                .map(|stored| stored.converted.clone())
                .ok_or_else(|| format!("no plan {:?} in the plan database", pc.plan_id)),
        }
    }

    fn handle_plan_control(
        &mut self,
        pc: PlanControl,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let (steps, starts) = match pc.op {
            PlanControlOp::START | PlanControlOp::LOAD => {
                let plan = match self.plan_to_run(&pc) {
                    Ok(plan) => plan,
                    Err(why) => return self.plan_control_failure(&pc, peer, &why, t_s, out),
                };
                // START while a plan runs replaces it: the vehicle swaps a running plan for an
                // accepted one and runs it from its beginning; its start then confirms.
                let mut steps = VecDeque::from([VehicleRequest::Plan(plan.plan.clone())]);
                if pc.op == PlanControlOp::START {
                    steps.push_back(VehicleRequest::Command(CommandKind::Start));
                }
                (steps, Some(plan))
            }
            PlanControlOp::STOP => (
                VecDeque::from([VehicleRequest::Command(CommandKind::Stop)]),
                None,
            ),
            other => {
                let why = format!("PlanControl op {} is not supported", other.0);
                return self.plan_control_failure(&pc, peer, &why, t_s, out);
            }
        };
        let reply = Reply::PlanControl {
            to: peer,
            op: pc.op,
            request_id: pc.request_id,
            plan_id: pc.plan_id.clone(),
            flags: pc.flags,
        };
        self.enqueue(
            Operation {
                reply,
                steps,
                starts: starts.filter(|_| pc.op == PlanControlOp::START),
                aborted: false,
            },
            out,
        );
    }

    fn handle_text(&mut self, text: &str, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let mut words = text.split_whitespace();
        let verb = words.next().unwrap_or("").to_ascii_lowercase();
        let kind = match verb.as_str() {
            "pause" => Some(CommandKind::Pause),
            // DUNE's form is "resume <plan_id> <man_id>"; the vehicle resumes where it paused.
            "resume" => Some(CommandKind::Resume),
            "clear" | "clear_emergency" => Some(CommandKind::ClearEmergency),
            _ => None,
        };
        match kind {
            Some(kind) => {
                let reply = Reply::Text {
                    to: peer,
                    command: kind.name().to_string(),
                };
                let steps = VecDeque::from([VehicleRequest::Command(kind)]);
                self.enqueue(
                    Operation {
                        reply,
                        steps,
                        starts: None,
                        aborted: false,
                    },
                    out,
                );
            }
            None if verb == "stats" || verb == "status" => {
                let s = self.stats;
                let text = format!(
                    "received={} malformed={} ignored={} misaddressed={} sent={} consoles={} plans={}",
                    s.received, s.malformed, s.ignored, s.misaddressed, s.sent,
                    self.consoles.len(), self.plans.len()
                );
                self.reply_text(peer, &text, t_s, out);
            }
            None => {
                self.stats.ignored += 1;
                let text =
                    format!("unknown command {text:?} (pause, resume, clear emergency, stats)");
                self.reply_text(peer, &text, t_s, out);
            }
        }
    }

    fn reply_text(&mut self, to: Peer, text: &str, t_s: f64, out: &mut Vec<Output>) {
        let message = TextMessage {
            origin: self.config.vehicle_id.clone(),
            text: text.to_string(),
        };
        self.send_to_peer(out, to, ENTITY_BRIDGE, t_s, message);
    }

    /// Abort stops everything at once: it does not wait behind queued requests, and those are
    /// refused.
    fn abort(&mut self, t_s: f64, out: &mut Vec<Output>) {
        let ticket = self.ticket();
        out.push(Output::Ask {
            ticket,
            request: VehicleRequest::Command(CommandKind::Abort),
        });
        // The request waiting for the vehicle keeps its place (its answer is still coming) but
        // ends there; everything queued behind it is refused.
        let current = if self.in_flight.is_some() {
            self.operations.pop_front()
        } else {
            None
        };
        let queued: Vec<Operation> = self.operations.drain(..).collect();
        if let Some(mut op) = current {
            op.aborted = true;
            self.operations.push_back(op);
        }
        for op in queued {
            self.finish(op, false, "aborted before it ran", t_s, out);
        }
    }

    fn ticket(&mut self) -> u64 {
        let t = self.next_ticket;
        self.next_ticket += 1;
        t
    }

    fn enqueue(&mut self, op: Operation, out: &mut Vec<Output>) {
        self.operations.push_back(op);
        self.pump(out);
    }

    /// Start the next step of the first operation if nothing is waiting for the vehicle.
    fn pump(&mut self, out: &mut Vec<Output>) {
        if self.in_flight.is_some() {
            return;
        }
        let Some(request) = self.operations.front().and_then(|op| op.steps.front()) else {
            return;
        };
        let request = request.clone();
        let ticket = self.ticket();
        self.in_flight = Some(ticket);
        out.push(Output::Ask { ticket, request });
    }

    /// The vehicle answered request `ticket`.
    pub fn handle_answer(&mut self, ticket: u64, answer: VehicleAnswer, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        if self.in_flight != Some(ticket) {
            // An Abort's answer: nothing waits for it.
            let (accepted, words) = answer.outcome();
            tracing::info!(vehicle = %self.config.vehicle_id, accepted, "abort: {words}");
            return out;
        }
        self.in_flight = None;
        let Some(mut op) = self.operations.pop_front() else {
            return out;
        };
        op.steps.pop_front();
        let (accepted, words) = answer.outcome();
        if op.aborted {
            self.finish(op, false, "interrupted by an Abort", t_s, &mut out);
        } else if !accepted {
            self.finish(op, false, &words, t_s, &mut out);
        } else if op.steps.is_empty() {
            self.finish(op, true, &words, t_s, &mut out);
        } else {
            self.operations.push_front(op);
        }
        self.pump(&mut out);
        out
    }

    fn finish(
        &mut self,
        op: Operation,
        success: bool,
        words: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if success {
            if let Some(plan) = op.starts {
                self.started.insert(plan.plan.plan_id.clone(), plan);
            }
        }
        match op.reply {
            Reply::PlanControl {
                to,
                op,
                request_id,
                plan_id,
                flags,
            } => {
                let reply = PlanControl {
                    r#type: if success {
                        RequestType::SUCCESS
                    } else {
                        RequestType::FAILURE
                    },
                    op,
                    request_id,
                    plan_id,
                    flags,
                    arg: None,
                    info: words.to_string(),
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            Reply::Text { to, command } => {
                let text = if success {
                    format!("{command}: done ({words})")
                } else {
                    format!("{command}: refused ({words})")
                };
                self.reply_text(to, &text, t_s, out);
            }
        }
    }

    // ---- input: time ----------------------------------------------------------------------

    /// Time passed: send what is due. Call it often (every 50-100 ms).
    pub fn tick(&mut self, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        self.consoles
            .retain(|_, c| t_s - c.last_seen_s <= CONSOLE_TIMEOUT_S);
        if !self.online() {
            // An offline vehicle falls silent, so Neptus shows it inactive after 10 s.
            return out;
        }
        if self
            .last_announce_s
            .is_none_or(|last| t_s - last >= ANNOUNCE_PERIOD_S)
        {
            self.last_announce_s = Some(t_s);
            self.announce(t_s, &mut out);
        }
        let plan_state = self.plan_control_state();
        let plan_state_due = match &self.last_plan_state {
            None => true,
            Some((last_t, last)) => {
                t_s - last_t >= PLAN_STATE_PERIOD_S
                    || (last.state, &last.plan_id, &last.man_id, last.last_outcome)
                        != (
                            plan_state.state,
                            &plan_state.plan_id,
                            &plan_state.man_id,
                            plan_state.last_outcome,
                        )
            }
        };
        if plan_state_due {
            self.last_plan_state = Some((t_s, plan_state.clone()));
        }
        let sockets: Vec<SocketAddr> = self.consoles.keys().copied().collect();
        for socket in sockets {
            self.tick_console(socket, t_s, &plan_state, plan_state_due, &mut out);
        }
        out
    }

    fn announce(&mut self, t_s: f64, out: &mut Vec<Output>) {
        let (lat, lon) = self
            .view
            .as_ref()
            .and_then(|v| Some((v.lat?, v.lon?)))
            .unwrap_or((0.0, 0.0));
        let announce = Announce {
            sys_name: self.config.vehicle_id.clone(),
            sys_type: SystemType::UUV,
            owner: ADDRESS_NULL,
            lat: lat.to_radians(),
            lon: lon.to_radians(),
            height: 0.0,
            services: format!(
                "imc+info://0.0.0.0/version/{IMC_VERSION};imc+udp://{}:{}/",
                self.config.service.ip(),
                self.config.service.port()
            ),
        };
        let header = self.header(ENTITY_BRIDGE, ADDRESS_ANNOUNCE, ENTITY_UNKNOWN, t_s);
        for to in self.config.announce_to.clone() {
            self.send(out, to, header, announce.clone());
        }
    }

    fn tick_console(
        &mut self,
        socket: SocketAddr,
        t_s: f64,
        plan_state: &PlanControlState,
        plan_state_due: bool,
        out: &mut Vec<Output>,
    ) {
        let Some(c) = self.consoles.get(&socket).cloned() else {
            return;
        };
        let peer = Peer {
            socket,
            address: c.address,
            entity: c.entity,
        };
        let due = |last: Option<f64>, period: f64| last.is_none_or(|l| t_s - l >= period);
        let mut updated = c.clone();
        if due(c.last_heartbeat_s, HEARTBEAT_PERIOD_S) {
            updated.last_heartbeat_s = Some(t_s);
            self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, Heartbeat {});
        }
        if due(c.last_state_s, ESTIMATED_STATE_PERIOD_S) {
            if let Some(state) = self.estimated_state() {
                updated.last_state_s = Some(t_s);
                self.send_to_peer(out, peer, ENTITY_NAVIGATION, t_s, state);
            }
        }
        if due(c.last_vehicle_state_s, VEHICLE_STATE_PERIOD_S) {
            updated.last_vehicle_state_s = Some(t_s);
            let state = self.vehicle_state(t_s);
            self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, state);
        }
        if plan_state_due || !c.had_plan_state {
            updated.had_plan_state = true;
            self.send_to_peer(out, peer, ENTITY_PLAN, t_s, plan_state.clone());
        }
        if t_s - c.last_map_resend_s >= MAP_RESEND_PERIOD_S {
            updated.last_map_resend_s = t_s;
            updated.features_sent.clear();
        }
        for event in self.map.as_ref().map(map_events).unwrap_or_default() {
            let Some(Message::MapFeature(feature)) = event.arg.as_deref() else {
                continue;
            };
            let key = feature
                .feature
                .first()
                .map(|p| {
                    (
                        p.lat.to_degrees(),
                        p.lon.to_degrees(),
                        feature.feature.len(),
                    )
                })
                .unwrap_or((0.0, 0.0, 0));
            let moved = updated.features_sent.get(&event.id).is_none_or(|old| {
                (old.0 - key.0).abs() > FEATURE_MOVE_DEG
                    || (old.1 - key.1).abs() > FEATURE_MOVE_DEG
                    || old.2 != key.2
            });
            if moved {
                updated.features_sent.insert(event.id.clone(), key);
                self.send_to_peer(out, peer, ENTITY_MAP, t_s, CcuEvent::clone(&event));
            }
        }
        if let Some(slot) = self.consoles.get_mut(&socket) {
            *slot = updated;
        }
    }

    fn estimated_state(&self) -> Option<EstimatedState> {
        let v = self.view.as_ref()?;
        let (lat, lon) = (v.lat?, v.lon?);
        let heading = protocol::geo::wrap_angle(v.heading_deg.unwrap_or(0.0).to_radians());
        let speed = v.speed_mps.unwrap_or(0.0);
        Some(EstimatedState {
            lat: lat.to_radians(),
            lon: lon.to_radians(),
            // Neptus adds x, y and z to lat/lon/depth: absolute position, zero offsets (imc.md).
            x: 0.0,
            y: 0.0,
            z: 0.0,
            psi: heading as f32,
            u: speed as f32,
            vx: (speed * heading.cos()) as f32,
            vy: (speed * heading.sin()) as f32,
            depth: v.depth_m.unwrap_or(0.0) as f32,
            // IMC: negative altitude is "unknown".
            alt: v.altitude_m.map_or(-1.0, |a| a as f32),
            ..EstimatedState::default()
        })
    }

    fn emergency(&self) -> bool {
        self.view
            .as_ref()
            .is_some_and(|v| v.mode == VehicleMode::Emergency)
    }

    /// PlanControlState from the vehicle's mode and mission: EXECUTING while any plan or line
    /// following runs (or is paused), BLOCKED in an emergency, READY otherwise; maneuver ids are
    /// Neptus's own when the plan came from Neptus.
    fn plan_control_state(&mut self) -> PlanControlState {
        let status = self
            .view
            .as_ref()
            .and_then(|v| v.mission.clone())
            .unwrap_or(MissionStatus {
                vehicle_id: self.config.vehicle_id.clone(),
                time_unix_s: 0.0,
                plan_id: None,
                revision: 0,
                hash: None,
                state: MissionState::None,
                progress: 0.0,
                current: None,
                paused_at: None,
            });
        let mut state = plan_control_state(&status, self.last_outcome);
        let mode = self.view.as_ref().map(|v| v.mode).unwrap_or_default();
        if matches!(mode, VehicleMode::Executing | VehicleMode::Paused) {
            state.state = PlanState::EXECUTING;
            if state.plan_progress < 0.0 {
                state.plan_progress = (status.progress * 100.0) as f32;
            }
        }
        if self.emergency() {
            state.state = PlanState::BLOCKED;
            state.last_outcome = PlanOutcome::FAILURE;
        }
        if state.state == PlanState::EXECUTING {
            let point = status.current.as_ref().or(status.paused_at.as_ref());
            // A plan started before a gateway restart is named from the stored plan it matches.
            let neptus = self.started.get(&state.plan_id).or_else(|| {
                self.plans
                    .get(&state.plan_id)
                    .map(|p| &p.converted)
                    .filter(|c| status.hash.as_deref() == Some(c.plan.content_hash().as_str()))
            });
            match (point, neptus) {
                (Some(PlanPoint::Waypoint { leg, .. }), Some(plan)) => {
                    if let Some((id, kind)) = plan.maneuver_of_leg(*leg) {
                        state.man_id = id.clone();
                        state.man_type = *kind;
                    }
                }
                (Some(point), _) => state.man_id = plan_point_label(point),
                (None, _) => {}
            }
        }
        self.last_outcome = state.last_outcome;
        state
    }

    fn vehicle_state(&mut self, t_s: f64) -> VehicleState {
        let plan = self.plan_control_state();
        let emergency = self.emergency();
        let op_mode = if emergency {
            OpMode::ERROR
        } else if plan.state == PlanState::EXECUTING {
            OpMode::MANEUVER
        } else {
            OpMode::SERVICE
        };
        VehicleState {
            op_mode,
            error_count: u8::from(emergency),
            error_ents: if emergency {
                "Kelpie Bridge".into()
            } else {
                String::new()
            },
            maneuver_type: if op_mode == OpMode::MANEUVER {
                plan.man_type
            } else {
                0xFFFF
            },
            maneuver_stime: if op_mode == OpMode::MANEUVER {
                t_s
            } else {
                -1.0
            },
            maneuver_eta: VehicleState::ETA_UNKNOWN,
            control_loops: 0,
            flags: 0,
            last_error: if emergency {
                "emergency: the vehicle surfaced and holds until cleared".into()
            } else {
                String::new()
            },
            last_error_time: if emergency { t_s } else { -1.0 },
        }
    }
}
