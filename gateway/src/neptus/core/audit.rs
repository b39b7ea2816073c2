//! The audit trail's view of what consoles do: who (the console's IMC address, name and network
//! address) asked what (the IMC request, summed up) with what outcome. The shell writes each
//! [`AuditRecord`] to the store beside the HTTP API's, so `/api/events` lists both.

use std::net::SocketAddr;

use serde_json::{json, Value};

use super::Peer;

/// Longest console name or plan id kept in an audit entry; longer ones are cut (with `...`).
pub const MAX_AUDIT_TEXT: usize = 64;

/// A console as the audit trail names it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConsoleRef {
    /// Its IMC system address (the packets' `src`).
    pub imc_address: u16,
    /// The name it announced itself with ("" until it announces).
    pub name: String,
    /// Where its datagrams come from.
    pub socket: SocketAddr,
}

impl ConsoleRef {
    /// `neptus:NAME(0x4001)@127.0.0.1:6001`, the `who` of its audit entries.
    pub fn who(&self) -> String {
        let name = bounded(&self.name);
        if name.is_empty() {
            format!("neptus:0x{:04X}@{}", self.imc_address, self.socket)
        } else {
            format!("neptus:{name}(0x{:04X})@{}", self.imc_address, self.socket)
        }
    }

    /// The console as JSON, for an entry's request.
    pub fn to_json(&self) -> Value {
        json!({
            "imc_address": format!("0x{:04X}", self.imc_address),
            "name": bounded(&self.name),
            "address": self.socket.to_string(),
        })
    }
}

/// One entry for the audit trail.
#[derive(Debug, Clone, PartialEq)]
pub struct AuditRecord {
    pub time_unix_s: f64,
    pub console: ConsoleRef,
    /// `mission:put`, `command:start`, `neptus_plan:set`, ... (as the HTTP API names them).
    pub action: String,
    /// The IMC request and the console.
    pub request: Value,
    /// `accepted`, `rejected`, `unauthorized`, `no_answer`.
    pub outcome: String,
    /// The vehicle's answer, when it answered.
    pub answer: Option<Value>,
    /// What happened, in words.
    pub effect: Option<String>,
}

/// Printable ASCII of `text`, at most [`MAX_AUDIT_TEXT`] characters.
pub fn bounded(text: &str) -> String {
    let clean: String = text
        .chars()
        .map(|c| {
            if c.is_ascii_graphic() || c == ' ' {
                c
            } else {
                '?'
            }
        })
        .collect();
    if clean.chars().count() > MAX_AUDIT_TEXT {
        let cut: String = clean.chars().take(MAX_AUDIT_TEXT - 3).collect();
        format!("{cut}...")
    } else {
        clean
    }
}

/// The request part of an entry: the console and what it sent.
pub fn request_json(console: &ConsoleRef, imc: Value) -> Value {
    json!({ "console": console.to_json(), "imc": imc })
}

impl super::VehicleBridge {
    /// The console behind `peer`, as the audit trail names it.
    pub(super) fn console_ref(&self, peer: Peer) -> ConsoleRef {
        ConsoleRef {
            imc_address: peer.address,
            name: self.console_name(peer.socket),
            socket: peer.socket,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn who_names_the_console_by_name_imc_address_and_socket_and_text_is_bounded() {
        let mut c = ConsoleRef {
            imc_address: 0x4001,
            name: String::new(),
            socket: "127.0.0.1:6001".parse().unwrap(),
        };
        assert_eq!(c.who(), "neptus:0x4001@127.0.0.1:6001");
        c.name = "ccu-lab".into();
        assert_eq!(c.who(), "neptus:ccu-lab(0x4001)@127.0.0.1:6001");
        let long = "x".repeat(500) + "\u{7}";
        assert_eq!(bounded(&long).len(), MAX_AUDIT_TEXT);
        assert_eq!(bounded("a\nb"), "a?b");
    }
}
