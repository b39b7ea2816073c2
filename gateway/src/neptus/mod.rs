//! The Neptus bridge: each vehicle of the fleet appears to Neptus as its own IMC system over UDP.
//!
//! `core` is the sans-IO state machine of one vehicle's bridge (with `plan`, `export`, `actions`,
//! `plandb`, `progress`, `features`, `addresses`, `allow` and `vehicle_def` as its plain-data
//! parts); `shell` owns the UDP sockets, the clock, the store, the Neptus directory and the Zenoh
//! queries. Nothing outside `shell` and `vehicle_client` does IO.

pub mod actions;
pub mod addresses;
pub mod allow;
pub mod core;
pub mod export;
pub mod features;
pub mod plan;
pub mod plandb;
pub mod progress;
pub mod shell;
pub mod vehicle_client;
pub mod vehicle_def;

#[cfg(test)]
mod core_plan_tests;
#[cfg(test)]
mod core_tests;
#[cfg(test)]
mod core_trust_tests;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

pub use self::allow::{AllowList, AllowedNet};
pub use self::core::{
    AuditRecord, BridgeConfig, BridgeStats, ConsoleRef, Output, VehicleAnswer, VehicleBridge,
    VehicleRequest,
};
pub use self::shell::{start, start_with_store};

/// Neptus's multicast discovery group (imc.md).
pub const MULTICAST_GROUP: Ipv4Addr = Ipv4Addr::new(224, 0, 75, 69);

/// An inclusive range of UDP ports, written `FIRST-LAST` or `PORT`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PortRange {
    pub first: u16,
    pub last: u16,
}

impl PortRange {
    /// Every port of the range.
    pub fn ports(self) -> impl Iterator<Item = u16> {
        self.first..=self.last
    }
}

/// Parse `--neptus-announce-ports`.
pub fn parse_port_range(text: &str) -> Result<PortRange, String> {
    let parse = |s: &str| {
        s.trim()
            .parse::<u16>()
            .map_err(|e| format!("{s:?} is not a port: {e}"))
    };
    let (first, last) = match text.split_once('-') {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let p = parse(text)?;
            (p, p)
        }
    };
    if first == 0 || last < first || last - first > 64 {
        return Err(format!(
            "{text:?}: expected FIRST-LAST with 0 < FIRST <= LAST and at most 65 ports"
        ));
    }
    Ok(PortRange { first, last })
}

/// Command-line options of the Neptus bridge (flattened into the gateway's).
#[derive(Debug, Clone, clap::Args)]
pub struct NeptusArgs {
    /// Do not start the Neptus (IMC over UDP) bridge.
    #[arg(long)]
    pub no_neptus: bool,
    /// Address the vehicles' IMC sockets bind to (loopback: consoles on this machine only).
    #[arg(long, default_value = "127.0.0.1")]
    pub neptus_bind: IpAddr,
    /// A console address (IP or IP/PREFIX) allowed to command the vehicles: plans, start, stop,
    /// abort, text commands (repeat for several; default: this machine only). Anyone who can
    /// reach the sockets may watch.
    #[arg(long = "neptus-allow", value_name = "IP[/PREFIX]")]
    pub neptus_allow: Vec<AllowedNet>,
    /// Write a Neptus vehicle definition of every bridged vehicle into this Neptus directory
    /// (`vehicles-defs/<id>.nvcl`, `conf/params/<id>.en_US.xml`); restart Neptus to load them.
    #[arg(long, value_name = "NEPTUS_DIR")]
    pub neptus_vehicle_defs: Option<PathBuf>,
    /// UDP port of the first vehicle's IMC socket; the next vehicles take the next free ports.
    /// 0 gives every vehicle an ephemeral port.
    #[arg(long, default_value_t = 6002)]
    pub neptus_port_base: u16,
    /// Address put in the Announce's `imc+udp://` service (default: the bind address, or
    /// 127.0.0.1 when binding to all interfaces).
    #[arg(long)]
    pub neptus_advertise: Option<IpAddr>,
    /// A Neptus console's address to announce to, besides 127.0.0.1 (repeat for several).
    #[arg(long = "neptus-console")]
    pub neptus_consoles: Vec<IpAddr>,
    /// UDP ports Announce goes to on each console address.
    #[arg(long, default_value = "30100-30104", value_parser = parse_port_range)]
    pub neptus_announce_ports: PortRange,
    /// Also announce on Neptus's multicast group 224.0.75.69 (off unless asked for).
    #[arg(long)]
    pub neptus_multicast: bool,
}

impl NeptusArgs {
    /// The consoles allowed to command.
    pub fn allow_list(&self) -> AllowList {
        AllowList::new(self.neptus_allow.clone())
    }

    /// Where Announce goes: every announce port of 127.0.0.1 and of each console (and of the
    /// multicast group when enabled), without duplicates.
    pub fn announce_targets(&self) -> Vec<SocketAddr> {
        let mut hosts: Vec<IpAddr> = vec![IpAddr::V4(Ipv4Addr::LOCALHOST)];
        hosts.extend(self.neptus_consoles.iter().copied());
        if self.neptus_multicast {
            hosts.push(IpAddr::V4(MULTICAST_GROUP));
        }
        let mut targets = Vec::new();
        for host in hosts {
            for port in self.neptus_announce_ports.ports() {
                let target = SocketAddr::new(host, port);
                if !targets.contains(&target) {
                    targets.push(target);
                }
            }
        }
        targets
    }

    /// The address announced for a socket bound to `bound`.
    pub fn advertised(&self, bound: SocketAddr) -> SocketAddr {
        let ip = self
            .neptus_advertise
            .unwrap_or(if bound.ip().is_unspecified() {
                IpAddr::V4(Ipv4Addr::LOCALHOST)
            } else {
                bound.ip()
            });
        SocketAddr::new(ip, bound.port())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, clap::Parser)]
    struct Cli {
        #[command(flatten)]
        neptus: NeptusArgs,
    }

    #[test]
    fn defaults_announce_to_loopback_only_and_ranges_parse() {
        let cli = Cli::parse_from(["x"]);
        let targets = cli.neptus.announce_targets();
        assert_eq!(targets.len(), 5);
        assert!(targets.iter().all(|t| t.ip().is_loopback()));
        assert_eq!(targets[0].port(), 30100);
        let cli = Cli::parse_from([
            "x",
            "--neptus-announce-ports",
            "40000-40001",
            "--neptus-console",
            "10.0.0.5",
            "--neptus-multicast",
        ]);
        let targets = cli.neptus.announce_targets();
        assert_eq!(targets.len(), 6);
        assert!(targets.contains(&"224.0.75.69:40001".parse().unwrap()));
        assert!(parse_port_range("30104-30100").is_err());
        assert!(parse_port_range("0").is_err());
        assert_eq!(
            parse_port_range("7").unwrap(),
            PortRange { first: 7, last: 7 }
        );
        assert_eq!(
            cli.neptus.advertised("0.0.0.0:6002".parse().unwrap()),
            "127.0.0.1:6002".parse().unwrap()
        );
    }

    #[test]
    fn only_loopback_consoles_command_unless_others_are_allowed() {
        let cli = Cli::parse_from(["x"]);
        assert!(cli.neptus.neptus_bind.is_loopback());
        let allow = cli.neptus.allow_list();
        assert!(allow.allows("127.0.0.1".parse().unwrap()));
        assert!(!allow.allows("192.168.1.20".parse().unwrap()));
        let cli = Cli::parse_from([
            "x",
            "--neptus-allow",
            "192.168.1.20",
            "--neptus-allow",
            "10.1.0.0/16",
        ]);
        let allow = cli.neptus.allow_list();
        assert!(allow.allows("192.168.1.20".parse().unwrap()));
        assert!(allow.allows("10.1.2.3".parse().unwrap()));
        assert!(!allow.allows("127.0.0.1".parse().unwrap()));
        let err = Cli::try_parse_from(["x", "--neptus-allow", "10.0.0.0/40"]).unwrap_err();
        assert!(err.to_string().contains("--neptus-allow"), "{err}");
    }
}
