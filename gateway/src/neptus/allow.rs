//! Which consoles may command the vehicles: an allow-list of network addresses (`IP` or
//! `IP/PREFIX`), loopback only unless the operator names others. Watching (Announce, telemetry,
//! reading the plan database) needs no allow-list; commanding does. Pure data.

use std::fmt;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr};
use std::str::FromStr;

/// One allowed network: an address and how many leading bits must match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllowedNet {
    pub addr: IpAddr,
    pub prefix: u8,
}

impl AllowedNet {
    fn max_prefix(addr: IpAddr) -> u8 {
        match addr {
            IpAddr::V4(_) => 32,
            IpAddr::V6(_) => 128,
        }
    }

    /// Whether `ip` is in this network (an IPv4-mapped IPv6 address counts as its IPv4 one).
    pub fn contains(&self, ip: IpAddr) -> bool {
        let ip = match ip {
            IpAddr::V6(v6) => v6.to_ipv4_mapped().map_or(ip, IpAddr::V4),
            v4 => v4,
        };
        match (self.addr, ip) {
            (IpAddr::V4(net), IpAddr::V4(ip)) => {
                let mask = u32::MAX
                    .checked_shl(32 - u32::from(self.prefix))
                    .unwrap_or(0);
                u32::from(net) & mask == u32::from(ip) & mask
            }
            (IpAddr::V6(net), IpAddr::V6(ip)) => {
                let mask = u128::MAX
                    .checked_shl(128 - u32::from(self.prefix))
                    .unwrap_or(0);
                u128::from(net) & mask == u128::from(ip) & mask
            }
            _ => false,
        }
    }
}

impl fmt::Display for AllowedNet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.prefix == Self::max_prefix(self.addr) {
            write!(f, "{}", self.addr)
        } else {
            write!(f, "{}/{}", self.addr, self.prefix)
        }
    }
}

impl FromStr for AllowedNet {
    type Err = String;

    /// `IP` (that address only) or `IP/PREFIX`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (addr, prefix) = match text.trim().split_once('/') {
            Some((a, p)) => (a, Some(p)),
            None => (text.trim(), None),
        };
        let addr: IpAddr = addr
            .parse()
            .map_err(|e| format!("{text:?}: not an IP address ({e})"))?;
        let max = Self::max_prefix(addr);
        let prefix = match prefix {
            None => max,
            Some(p) => match p.parse::<u8>() {
                Ok(p) if p <= max => p,
                _ => return Err(format!("{text:?}: the prefix must be 0-{max}")),
            },
        };
        Ok(AllowedNet { addr, prefix })
    }
}

/// The consoles allowed to command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AllowList {
    nets: Vec<AllowedNet>,
}

impl AllowList {
    /// This machine only: 127.0.0.0/8 and ::1.
    pub fn loopback() -> Self {
        Self {
            nets: vec![
                AllowedNet {
                    addr: IpAddr::V4(Ipv4Addr::new(127, 0, 0, 0)),
                    prefix: 8,
                },
                AllowedNet {
                    addr: IpAddr::V6(Ipv6Addr::LOCALHOST),
                    prefix: 128,
                },
            ],
        }
    }

    /// Exactly these networks (loopback when `nets` is empty).
    pub fn new(nets: Vec<AllowedNet>) -> Self {
        if nets.is_empty() {
            Self::loopback()
        } else {
            Self { nets }
        }
    }

    /// Whether a console at `ip` may command.
    pub fn allows(&self, ip: IpAddr) -> bool {
        self.nets.iter().any(|n| n.contains(ip))
    }
}

impl Default for AllowList {
    fn default() -> Self {
        Self::loopback()
    }
}

impl fmt::Display for AllowList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let nets: Vec<String> = self.nets.iter().map(ToString::to_string).collect();
        write!(f, "{}", nets.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ip(s: &str) -> IpAddr {
        s.parse().unwrap()
    }

    #[test]
    fn loopback_by_default_and_listed_addresses_or_networks_otherwise() {
        let default = AllowList::new(vec![]);
        assert!(default.allows(ip("127.0.0.1")) && default.allows(ip("127.3.4.5")));
        assert!(default.allows(ip("::1")) && default.allows(ip("::ffff:127.0.0.1")));
        assert!(!default.allows(ip("192.168.1.20")));
        let one = AllowList::new(vec!["127.0.0.1".parse().unwrap()]);
        assert!(one.allows(ip("127.0.0.1")) && !one.allows(ip("127.0.0.2")));
        let lan = AllowList::new(vec!["192.168.1.0/24".parse().unwrap()]);
        assert!(lan.allows(ip("192.168.1.20")) && !lan.allows(ip("192.168.2.20")));
        assert!(
            !lan.allows(ip("127.0.0.1")),
            "naming networks replaces loopback"
        );
        let any: AllowedNet = "0.0.0.0/0".parse().unwrap();
        assert!(any.contains(ip("8.8.8.8")) && !any.contains(ip("2001:db8::1")));
        assert_eq!(lan.to_string(), "192.168.1.0/24");
        assert_eq!(one.to_string(), "127.0.0.1");
        for bad in ["", "x", "10.0.0.0/33", "::1/129", "10.0.0.1/-1"] {
            assert!(bad.parse::<AllowedNet>().is_err(), "{bad}");
        }
    }
}
