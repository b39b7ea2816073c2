//! Text commands (TextMessage): what IMC has no message for (pause, resume, clearing an
//! emergency) and the bridge's counters, each answered by a text message from the vehicle.

use std::collections::VecDeque;

use imc::TextMessage;
use protocol::CommandKind;
use serde_json::json;

use super::audit::bounded;
use super::operations::{Operation, Reply};
use super::{Output, Peer, VehicleBridge, VehicleRequest, ENTITY_BRIDGE};

/// The command a text message asks for, if it is one (`stats` only reads).
pub(super) fn text_command(text: &str) -> Option<CommandKind> {
    let verb = text
        .split_whitespace()
        .next()
        .unwrap_or("")
        .to_ascii_lowercase();
    match verb.as_str() {
        "pause" => Some(CommandKind::Pause),
        // DUNE's form is "resume <plan_id> <man_id>"; the vehicle resumes where it paused.
        "resume" => Some(CommandKind::Resume),
        "clear" | "clear_emergency" => Some(CommandKind::ClearEmergency),
        _ => None,
    }
}

impl VehicleBridge {
    pub(super) fn handle_text(&mut self, text: &str, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let verb = text
            .split_whitespace()
            .next()
            .unwrap_or("")
            .to_ascii_lowercase();
        match text_command(text) {
            Some(kind) => {
                let reply = Reply::Text {
                    to: peer,
                    command: kind.name().to_string(),
                };
                let steps = VecDeque::from([VehicleRequest::Command(kind)]);
                let op = Operation {
                    reply,
                    steps,
                    starts: None,
                    aborted: false,
                    by: self.console_ref(peer),
                    imc: json!({"message": "TextMessage", "text": bounded(text)}),
                };
                self.enqueue(op, t_s, out);
            }
            None if verb == "stats" || verb == "status" => {
                let s = self.stats;
                let text = format!(
                    "received={} malformed={} ignored={} misaddressed={} refused={} sent={} consoles={} plans={}",
                    s.received, s.malformed, s.ignored, s.misaddressed, s.refused, s.sent,
                    self.consoles.len(), self.plans.len()
                );
                self.reply_text(peer, &text, t_s, out);
            }
            None => {
                self.stats.ignored += 1;
                let text = format!(
                    "unknown command {:?} (pause, resume, clear emergency, stats)",
                    bounded(text)
                );
                self.reply_text(peer, &text, t_s, out);
            }
        }
    }

    pub(super) fn reply_text(&mut self, to: Peer, text: &str, t_s: f64, out: &mut Vec<Output>) {
        let message = TextMessage {
            origin: self.config.vehicle_id.clone(),
            text: text.to_string(),
        };
        self.send_to_peer(out, to, ENTITY_BRIDGE, t_s, message);
    }
}
