//! Which web pages may open the WebSocket. A browser sends `Origin` with every WebSocket
//! handshake; a page from another site must not read the fleet through an operator's browser, so
//! only the gateway's own address and the origins the operator lists (`--allow-origin`) pass.
//! Clients that send no `Origin` (not browsers: tools, benchmarks) are let through.

use std::net::SocketAddr;

use axum::http::{header, HeaderMap, StatusCode};

use super::ApiError;

/// The origins allowed to open the WebSocket, normalised (lower case, no trailing `/`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AllowedOrigins(Vec<String>);

impl AllowedOrigins {
    /// The gateway's own origins for the HTTP address `local` (on a loopback or unspecified
    /// address also `localhost` and `127.0.0.1` at its port), plus `extra`.
    pub fn new(local: SocketAddr, extra: &[String]) -> Self {
        let ip = local.ip();
        let host = match ip {
            std::net::IpAddr::V4(v4) => v4.to_string(),
            std::net::IpAddr::V6(v6) => format!("[{v6}]"),
        };
        let mut hosts = vec![host];
        if ip.is_loopback() || ip.is_unspecified() {
            hosts.extend(["localhost", "127.0.0.1", "[::1]"].map(String::from));
        }
        // Browsers leave the default port out of an origin.
        let port = match local.port() {
            80 => String::new(),
            p => format!(":{p}"),
        };
        let mut list: Vec<String> = hosts.iter().map(|h| format!("http://{h}{port}")).collect();
        list.extend(extra.iter().map(|o| normalise(o)));
        list.sort();
        list.dedup();
        Self(list)
    }

    /// The allowed origins.
    pub fn list(&self) -> &[String] {
        &self.0
    }

    /// Let a request through when it has no `Origin` or an allowed one; 403 naming the origin
    /// otherwise.
    pub fn check(&self, headers: &HeaderMap) -> Result<(), ApiError> {
        let Some(origin) = headers.get(header::ORIGIN) else {
            return Ok(());
        };
        let text = origin.to_str().unwrap_or("");
        if self.0.iter().any(|allowed| *allowed == normalise(text)) {
            return Ok(());
        }
        Err(ApiError::new(
            StatusCode::FORBIDDEN,
            format!(
                "WebSocket from origin {} is not allowed (allowed: {}; add one with --allow-origin)",
                super::vehicle_id::shown(text),
                self.0.join(", ")
            ),
        ))
    }
}

fn normalise(origin: &str) -> String {
    origin.trim().trim_end_matches('/').to_ascii_lowercase()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_origin(origin: &str) -> HeaderMap {
        let mut h = HeaderMap::new();
        h.insert(header::ORIGIN, origin.parse().expect("header"));
        h
    }

    #[test]
    fn own_and_listed_origins_pass_others_are_refused() {
        let local: SocketAddr = "127.0.0.1:8080".parse().expect("addr");
        let allowed = AllowedOrigins::new(local, &["https://Ops.Example/".into()]);
        assert!(
            allowed.check(&HeaderMap::new()).is_ok(),
            "no Origin: not a browser"
        );
        for ok in [
            "http://127.0.0.1:8080",
            "http://localhost:8080",
            "https://ops.example",
        ] {
            assert!(allowed.check(&with_origin(ok)).is_ok(), "{ok}");
        }
        for bad in ["http://evil.example", "http://127.0.0.1:8081", "null", ""] {
            let err = allowed.check(&with_origin(bad)).expect_err(bad);
            assert_eq!(err.status, StatusCode::FORBIDDEN);
            assert!(err.message.contains("--allow-origin"), "{}", err.message);
        }
    }

    #[test]
    fn a_specific_address_does_not_allow_localhost() {
        let local: SocketAddr = "192.0.2.7:80".parse().expect("addr");
        let allowed = AllowedOrigins::new(local, &[]);
        assert_eq!(allowed.list(), ["http://192.0.2.7"]);
    }
}
