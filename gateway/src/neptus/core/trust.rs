//! Commands from consoles off the allow-list. Anyone may watch a vehicle (Announce, telemetry,
//! reading the plan database); commanding it (changing the plan database, PlanControl START /
//! STOP / LOAD, Abort, text commands) needs a console on the allow-list. A refused command is
//! answered in IMC terms where IMC has a way (PlanDB or PlanControl FAILURE, else a text
//! message), counted, logged and audited, and in bounded form: per sending address at most one
//! audit entry and log line and [`MAX_REPLIES_PER_WINDOW`] replies per [`REFUSAL_WINDOW_S`], later
//! ones counted and reported with the next entry; at most [`MAX_REFUSAL_SOURCES`] addresses are
//! tracked.

use std::collections::BTreeMap;
use std::net::IpAddr;

use imc::{Message, PlanControl, PlanControlOp, PlanDbOp, RequestType, TextMessage};
use serde_json::json;

use super::audit::bounded;
use super::operations::Entry;
use super::plan_db::plan_db_reply;
use super::text::text_command;
use super::{Output, Peer, VehicleBridge, ENTITY_PLAN};

/// The window refusals from one address are summed up over, s.
pub const REFUSAL_WINDOW_S: f64 = 10.0;
/// Replies to one refused address per window.
pub const MAX_REPLIES_PER_WINDOW: u32 = 5;
/// Addresses whose refusals are tracked at once; the oldest is forgotten first.
pub const MAX_REFUSAL_SOURCES: usize = 64;

/// What a message asks of the vehicle, when it is a command (None: it only watches or reads).
pub(super) fn command_of(message: &Message) -> Option<String> {
    match message {
        Message::PlanDB(db) if db.r#type == RequestType::REQUEST => match db.op {
            PlanDbOp::SET | PlanDbOp::DEL | PlanDbOp::CLEAR | PlanDbOp::BOOT => {
                Some(format!("PlanDB {}", db.op.name().unwrap_or("?")))
            }
            _ => None,
        },
        Message::PlanControl(pc) if pc.r#type == RequestType::REQUEST => match pc.op {
            PlanControlOp::GET => None,
            op => Some(format!(
                "PlanControl {}",
                op.name().map_or_else(|| op.0.to_string(), str::to_string)
            )),
        },
        Message::Abort(_) => Some("Abort".into()),
        Message::TextMessage(TextMessage { text, .. }) => {
            text_command(text).map(|k| format!("text command {}", k.name()))
        }
        _ => None,
    }
}

/// Refusals from one address in the current window.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    start_s: f64,
    /// Refusals in this window (the first one is audited).
    count: u32,
    /// Refusals not audited, to report with the next entry.
    unreported: u64,
}

/// Refusals by sending address, bounded.
#[derive(Debug, Clone, Default)]
pub(super) struct RefusalLimiter {
    windows: BTreeMap<IpAddr, Window>,
}

/// What to do about one refusal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Verdict {
    /// Write an audit entry and a log line, mentioning `unreported` earlier refusals.
    audit: Option<u64>,
    reply: bool,
}

impl RefusalLimiter {
    fn note(&mut self, ip: IpAddr, t_s: f64) -> Verdict {
        if !self.windows.contains_key(&ip) && self.windows.len() >= MAX_REFUSAL_SOURCES {
            let oldest = self
                .windows
                .iter()
                .min_by(|a, b| a.1.start_s.total_cmp(&b.1.start_s))
                .map(|(ip, _)| *ip);
            if let Some(oldest) = oldest {
                self.windows.remove(&oldest);
            }
        }
        let w = self.windows.entry(ip).or_insert(Window {
            start_s: t_s,
            count: 0,
            unreported: 0,
        });
        if t_s - w.start_s >= REFUSAL_WINDOW_S || t_s < w.start_s {
            w.start_s = t_s;
            w.count = 0;
        }
        w.count = w.count.saturating_add(1);
        let verdict = Verdict {
            audit: (w.count == 1).then_some(w.unreported),
            reply: w.count <= MAX_REPLIES_PER_WINDOW,
        };
        if verdict.audit.is_some() {
            w.unreported = 0;
        } else {
            w.unreported += 1;
        }
        verdict
    }
}

impl VehicleBridge {
    /// `message` (a command, `what`) came from a console off the allow-list.
    pub(super) fn refuse_untrusted(
        &mut self,
        message: &Message,
        what: &str,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        self.stats.refused += 1;
        let verdict = self.refusals.note(peer.socket.ip(), t_s);
        let why = format!(
            "{what} refused: {} may not command {} (consoles allowed: {}; the gateway's \
             --neptus-allow)",
            peer.socket.ip(),
            self.config.vehicle_id,
            self.config.allow
        );
        if let Some(unreported) = verdict.audit {
            tracing::warn!(vehicle = %self.config.vehicle_id, from = %peer.socket, unreported, "{why}");
            let by = self.console_ref(peer);
            let effect = if unreported > 0 {
                format!("{why}; {unreported} more refused from this address before")
            } else {
                why.clone()
            };
            let entry = Entry {
                by: &by,
                action: &format!("neptus:{}", what.replace(' ', "_")),
                imc: json!({"message": message.name(), "command": bounded(what)}),
                outcome: "unauthorized",
                answer: None,
                effect: &effect,
            };
            self.audit(t_s, entry, out);
        }
        if !verdict.reply {
            return;
        }
        match message {
            Message::PlanDB(db) => {
                let reply = plan_db_reply(db, RequestType::FAILURE, None, &why);
                self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
            }
            Message::PlanControl(pc) => {
                let reply = PlanControl {
                    r#type: RequestType::FAILURE,
                    arg: None,
                    info: why,
                    ..pc.clone()
                };
                self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
            }
            _ => self.reply_text(peer, &why, t_s, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imc::PlanDB;

    #[test]
    fn one_entry_per_address_and_window_the_rest_counted_and_replies_bounded() {
        let mut l = RefusalLimiter::default();
        let a: IpAddr = "127.0.0.2".parse().unwrap();
        let first = l.note(a, 0.0);
        assert_eq!(first.audit, Some(0));
        let mut replies = 1;
        for i in 1..20 {
            let v = l.note(a, f64::from(i) * 0.1);
            assert_eq!(v.audit, None);
            replies += u32::from(v.reply);
        }
        assert_eq!(replies, MAX_REPLIES_PER_WINDOW);
        assert_eq!(
            l.note(a, 10.5).audit,
            Some(19),
            "the next window reports the rest"
        );
        for i in 0..200u8 {
            l.note(IpAddr::from([10, 0, 0, i]), 11.0 + f64::from(i));
        }
        assert!(l.windows.len() <= MAX_REFUSAL_SOURCES);
    }

    #[test]
    fn reading_and_watching_are_not_commands() {
        let db = |op| {
            Message::PlanDB(PlanDB {
                r#type: RequestType::REQUEST,
                op,
                ..Default::default()
            })
        };
        assert!(command_of(&db(PlanDbOp::GET_STATE)).is_none());
        assert!(command_of(&db(PlanDbOp::GET)).is_none());
        assert_eq!(
            command_of(&db(PlanDbOp::SET)).as_deref(),
            Some("PlanDB SET")
        );
        assert!(command_of(&Message::Heartbeat(imc::Heartbeat {})).is_none());
        let text = |t: &str| {
            Message::TextMessage(TextMessage {
                origin: String::new(),
                text: t.into(),
            })
        };
        assert!(command_of(&text("stats")).is_none());
        assert!(command_of(&text("clear emergency")).is_some());
        let pc = |op| {
            Message::PlanControl(PlanControl {
                r#type: RequestType::REQUEST,
                op,
                ..Default::default()
            })
        };
        assert!(command_of(&pc(PlanControlOp::GET)).is_none());
        assert_eq!(
            command_of(&pc(PlanControlOp::START)).as_deref(),
            Some("PlanControl START")
        );
        assert_eq!(
            command_of(&Message::Abort(imc::Abort {})).as_deref(),
            Some("Abort")
        );
    }
}
