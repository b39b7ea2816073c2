//! Discovery and presence: the Announce that lets Neptus find the vehicle, the consoles that talk
//! to it (and when they fall silent), the 1 Hz Heartbeat to each, EntityList, and the answer to
//! a console's question for remote-control actions.

use std::collections::BTreeMap;
use std::net::SocketAddr;

use imc::{
    Announce, EntityList, EntityListOp, Heartbeat, RemoteActionsOp, RemoteActionsRequest,
    SystemType, ADDRESS_ANNOUNCE, ADDRESS_NULL, ENTITY_UNKNOWN,
};

use super::{
    Output, Peer, VehicleBridge, ANNOUNCE_PERIOD_S, CONSOLE_TIMEOUT_S, ENTITY_BRIDGE,
    HEARTBEAT_PERIOD_S, WATCHER_TIMEOUT_S,
};

const ENTITY_LIST: &str =
    "Kelpie Bridge=1;Navigation=2;Plan Supervisor=3;Farm Map=4;Sidescan=5;Camera=6";
/// IMC version this bridge speaks (the schema imc.md was written from).
const IMC_VERSION: &str = "5.4.31";

/// A console (or any IMC peer) that talks to this vehicle.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Console {
    pub(super) address: u16,
    pub(super) entity: u8,
    pub(super) name: String,
    pub(super) last_seen_s: f64,
    /// When this console last got each periodic message; `None` = never.
    pub(super) last_heartbeat_s: Option<f64>,
    pub(super) last_state_s: Option<f64>,
    pub(super) last_vehicle_state_s: Option<f64>,
    /// Whether this console has had a PlanControlState yet (a new console gets one at once).
    pub(super) had_plan_state: bool,
    /// Features already sent to this console, by id, with their first point.
    pub(super) features_sent: BTreeMap<String, (f64, f64, usize)>,
    pub(super) last_map_resend_s: f64,
}

/// Whether a periodic message last sent at `last` is due again at `t_s`.
pub(super) fn due(last: Option<f64>, period_s: f64, t_s: f64) -> bool {
    last.is_none_or(|l| t_s - l >= period_s)
}

impl VehicleBridge {
    /// A packet from `peer` arrived: remember the console (or refresh it).
    pub(super) fn heard_from(&mut self, peer: Peer, t_s: f64) {
        let console = self.consoles.entry(peer.socket).or_insert_with(|| Console {
            address: peer.address,
            entity: peer.entity,
            name: String::new(),
            last_seen_s: t_s,
            last_heartbeat_s: None,
            last_state_s: None,
            last_vehicle_state_s: None,
            had_plan_state: false,
            features_sent: BTreeMap::new(),
            last_map_resend_s: t_s,
        });
        console.address = peer.address;
        console.entity = peer.entity;
        console.last_seen_s = t_s;
    }

    /// The console at `socket` announced itself as `name`.
    pub(super) fn named(&mut self, socket: SocketAddr, name: String) {
        if let Some(console) = self.consoles.get_mut(&socket) {
            console.name = name;
        }
    }

    /// The name the console at `socket` announced, or "".
    pub(super) fn console_name(&self, socket: SocketAddr) -> String {
        self.consoles
            .get(&socket)
            .map(|c| c.name.clone())
            .unwrap_or_default()
    }

    pub(super) fn forget_silent_consoles(&mut self, t_s: f64) {
        let allow = &self.config.allow;
        self.consoles.retain(|socket, c| {
            let timeout = if allow.allows(socket.ip()) {
                CONSOLE_TIMEOUT_S
            } else {
                WATCHER_TIMEOUT_S
            };
            t_s - c.last_seen_s <= timeout
        });
    }

    pub(super) fn announce_if_due(&mut self, t_s: f64, out: &mut Vec<Output>) {
        if due(self.last_announce_s, ANNOUNCE_PERIOD_S, t_s) {
            self.last_announce_s = Some(t_s);
            self.announce(t_s, out);
        }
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

    pub(super) fn heartbeat_if_due(
        &mut self,
        console: &mut Console,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if due(console.last_heartbeat_s, HEARTBEAT_PERIOD_S, t_s) {
            console.last_heartbeat_s = Some(t_s);
            self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, Heartbeat {});
        }
    }

    /// EntityList QUERY is answered with the bridge's entities; other ops are not for us.
    pub(super) fn handle_entity_list(
        &mut self,
        list: &EntityList,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if list.op != EntityListOp::QUERY {
            self.stats.ignored += 1;
            return;
        }
        let report = EntityList {
            op: EntityListOp::REPORT,
            list: ENTITY_LIST.into(),
        };
        self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, report);
    }

    /// RemoteActionsRequest QUERY is answered with no actions: a Kelpie vehicle offers no
    /// remote-control (joystick) actions. Neptus asks every system every 30 s.
    pub(super) fn handle_remote_actions(
        &mut self,
        query: &RemoteActionsRequest,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if query.op != RemoteActionsOp::QUERY {
            self.stats.ignored += 1;
            return;
        }
        let report = RemoteActionsRequest {
            op: RemoteActionsOp::REPORT,
            actions: String::new(),
        };
        self.send_to_peer(out, peer, ENTITY_BRIDGE, t_s, report);
    }
}
