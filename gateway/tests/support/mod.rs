//! An in-process gateway for the HTTP tests: the real axum router, store and fleet over a Zenoh
//! session with no network endpoints, and stand-in vehicles answering on that session's own
//! queryables (counting what reaches them).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use axum::body::Body;
use axum::http::{Request, StatusCode};
use axum::Router;
use gateway::fleet::Fleet;
use gateway::http::origin::AllowedOrigins;
use gateway::http::{AppState, UnauthorizedLog};
use gateway::store::Store;
use http_body_util::BodyExt;
use protocol::keys::{vehicle_key, Topic};
use protocol::{decode, encode, Command, CommandAck, MissionPut, MissionReply, VehicleMode};
use serde_json::Value;
use tower::ServiceExt;

/// The operator token of every test gateway.
pub const TOKEN: &str = "test-token";
/// The HTTP address the test gateways pretend to serve on (for their own origin).
pub const LOCAL: &str = "127.0.0.1:8080";

/// A directory under the system's temp dir, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(label: &str) -> Self {
        let path = std::env::temp_dir().join(format!(
            "kelpie-gw-{label}-{}-{:x}",
            std::process::id(),
            rand_suffix()
        ));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("temp dir");
        Self(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn rand_suffix() -> u64 {
    use std::time::{SystemTime, UNIX_EPOCH};
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// A Zenoh session that reaches only itself.
pub async fn lone_session() -> zenoh::Session {
    let mut config = zenoh::Config::default();
    for (key, value) in [
        ("mode", "\"peer\""),
        ("listen/endpoints", "[]"),
        ("connect/endpoints", "[]"),
        ("scouting/multicast/enabled", "false"),
        ("scouting/gossip/enabled", "false"),
    ] {
        config.insert_json5(key, value).expect("zenoh config");
    }
    zenoh::open(config).await.expect("zenoh session")
}

/// One gateway under test.
pub struct Gateway {
    pub state: AppState,
    pub app: Router,
}

impl Gateway {
    /// A gateway on `store`, its fleet empty.
    pub async fn on(store: Arc<Store>, session: zenoh::Session) -> Self {
        let state = AppState {
            fleet: Arc::new(Fleet::new()),
            store,
            session,
            token: Arc::new(TOKEN.to_string()),
            gateway_name: Arc::new("shore-test".to_string()),
            origins: Arc::new(AllowedOrigins::new(LOCAL.parse().expect("addr"), &[])),
            unauthorized: Arc::new(UnauthorizedLog::default()),
            tiles: None,
            fleet_inspections: Arc::new(gateway::fleet_inspection::FleetInspections::new()),
            sim_clock_rates: Arc::default(),
        };
        let app = gateway::http::router(state.clone(), Path::new("/nonexistent-web-dir"));
        Self { state, app }
    }

    /// The same gateway serving the map tiles `tiles`.
    pub fn with_tiles(mut self, tiles: gateway::tiles::Tiles) -> Self {
        self.state.tiles = Some(Arc::new(tiles));
        self.app = gateway::http::router(self.state.clone(), Path::new("/nonexistent-web-dir"));
        self
    }

    /// A gateway on a fresh in-memory store.
    pub async fn in_memory() -> Self {
        Self::on(
            Arc::new(Store::in_memory().expect("store")),
            lone_session().await,
        )
        .await
    }

    /// Send one request; the status and the body (JSON when it parses, else a string).
    pub async fn send(&self, request: Request<Body>) -> (StatusCode, Value, axum::http::HeaderMap) {
        let response = self.app.clone().oneshot(request).await.expect("infallible");
        let status = response.status();
        let headers = response.headers().clone();
        let bytes = response
            .into_body()
            .collect()
            .await
            .expect("body")
            .to_bytes();
        let body = serde_json::from_slice(&bytes)
            .unwrap_or_else(|_| Value::String(String::from_utf8_lossy(&bytes).into_owned()));
        (status, body, headers)
    }

    /// Everything the store holds that a refused request must not change: mission revisions,
    /// the vehicles it would bring back at a restart, and the fleet.
    pub fn lasting_state(&self) -> (usize, Vec<String>, Vec<String>) {
        (
            self.state.store.missions(None).expect("missions").len(),
            self.state.store.known_vehicles().expect("known"),
            self.state.fleet.views().into_iter().map(|v| v.id).collect(),
        )
    }

    /// The whole audit trail.
    pub fn trail(&self) -> Vec<gateway::store::AuditEntry> {
        self.state
            .store
            .audit_trail(None, 0, 100_000)
            .expect("trail")
    }
}

/// A request with the test token, JSON body `body`.
pub fn authed(method: &str, path: &str, body: &str) -> axum::http::request::Builder {
    Request::builder()
        .method(method)
        .uri(path)
        .header("authorization", format!("Bearer {TOKEN}"))
        .header("content-type", "application/json")
        .header("content-length", body.len())
}

/// A request built by `builder` with body `body`.
pub fn with_body(builder: axum::http::request::Builder, body: impl Into<Body>) -> Request<Body> {
    builder.body(body.into()).expect("request")
}

/// A stand-in vehicle answering commands and plans on `session`: accepts everything, plans
/// get revisions 1, 2, ... Counts the queries that reach it; `before_answer` runs before each
/// answer (a test can break the store there).
pub struct FakeVehicle {
    pub hits: Arc<AtomicUsize>,
    tasks: Vec<tokio::task::JoinHandle<()>>,
}

impl FakeVehicle {
    pub async fn start(
        session: &zenoh::Session,
        id: &str,
        before_answer: Arc<dyn Fn() + Send + Sync>,
    ) -> Self {
        let hits = Arc::new(AtomicUsize::new(0));
        let mut tasks = Vec::new();
        for topic in [Topic::Cmd, Topic::Mission] {
            let queryable = session
                .declare_queryable(vehicle_key(id, topic).expect("key"))
                .await
                .expect("queryable");
            let hits = hits.clone();
            let id = id.to_string();
            let before = before_answer.clone();
            tasks.push(tokio::spawn(async move {
                let mut revision = 0;
                while let Ok(query) = queryable.recv_async().await {
                    let n = hits.fetch_add(1, Ordering::SeqCst) + 1;
                    before();
                    let bytes = query
                        .payload()
                        .map(|p| p.to_bytes().to_vec())
                        .unwrap_or_default();
                    let reply = match topic {
                        Topic::Cmd => {
                            let Ok(command) = decode::<Command>(&bytes) else {
                                continue;
                            };
                            encode(&CommandAck {
                                vehicle_id: id.clone(),
                                request_id: command.request_id,
                                command: command.command,
                                accepted: true,
                                reason: Some(format!("done (query {n})")),
                                mode: VehicleMode::Executing,
                            })
                        }
                        _ => {
                            let Ok(put) = decode::<MissionPut>(&bytes) else {
                                continue;
                            };
                            revision += 1;
                            encode(&MissionReply {
                                vehicle_id: id.clone(),
                                request_id: put.request_id,
                                plan_id: put.plan.plan_id.clone(),
                                accepted: true,
                                revision,
                                hash: Some(put.plan.content_hash()),
                                reason: None,
                            })
                        }
                    };
                    let _ = query.reply(query.key_expr().clone(), reply).await;
                }
            }));
        }
        Self { hits, tasks }
    }

    /// Queries that reached this vehicle.
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::SeqCst)
    }
}

impl Drop for FakeVehicle {
    fn drop(&mut self) {
        for task in &self.tasks {
            task.abort();
        }
    }
}

/// A valid one-waypoint plan near the Kristineberg farm.
pub fn plan_json(plan_id: &str) -> String {
    serde_json::json!({
        "plan_id": plan_id,
        "waypoints": [{"lat": 58.2502, "lon": 11.4465, "depth_m": 2.0, "speed_mps": 1.0}],
    })
    .to_string()
}

/// Fill `store` to its page cap so that every further write fails as on a full disk.
pub fn fill_to_the_brim(store: &Store) {
    let pages = store.page_count().expect("pages");
    store.limit_pages(pages).expect("cap");
    let request = Value::Null;
    for size in [4000usize, 1000, 250, 60, 15, 1] {
        let filler = "x".repeat(size);
        for _ in 0..10_000 {
            let entry = gateway::store::NewAudit {
                time_unix_s: 0.0,
                gateway: "",
                who: "",
                vehicle_id: "",
                action: "",
                request: &request,
                outcome: "",
                answer: None,
                effect: Some(&filler),
            };
            if store.audit(&entry).is_err() {
                break;
            }
        }
    }
}
