//! The HTTP and WebSocket API for operators, and the browser map's static files (`web/`, its npm
//! packages under `/vendor/npm/`, Leaflet also under `/vendor/leaflet/`).
//!
//! Every request that changes anything needs `Authorization: Bearer <token>`; errors are JSON
//! objects `{"error": "..."}` with a 4xx/5xx status.

mod api;
mod audit;
mod commands;
mod dispatch;
mod error;
mod fleet_inspections;
mod fleet_runner;
mod guard;
mod idempotency;
mod lookup;
pub mod openapi;
pub mod origin;
mod preview;
mod routes;
mod solo_visits;
mod sonar;
mod tiles;
mod vehicle_feeds;
mod vehicle_id;
mod visit_reports;
mod ws;

use std::path::Path;
use std::sync::Arc;

use axum::extract::DefaultBodyLimit;
use axum::http::StatusCode;
use axum::middleware;
use axum::Router;
use tower_http::services::ServeDir;

pub use error::ApiError;
pub use guard::UnauthorizedLog;
pub use tiles::TILE_URL;

use crate::fleet::Fleet;
use crate::fleet_inspection::FleetInspections;
use crate::store::Store;

/// Largest request body accepted (a plan of a few thousand waypoints fits).
pub const BODY_LIMIT_BYTES: usize = 256 * 1024;

/// What every handler can reach.
#[derive(Clone)]
pub struct AppState {
    pub fleet: Arc<Fleet>,
    pub store: Arc<Store>,
    pub session: zenoh::Session,
    pub token: Arc<String>,
    pub gateway_name: Arc<String>,
    /// Who may open the WebSocket from a browser.
    pub origins: Arc<origin::AllowedOrigins>,
    /// Counts unauthenticated requests and bounds their audit rows.
    pub unauthorized: Arc<UnauthorizedLog>,
    /// The map tiles of `--tiles`, if given.
    pub tiles: Option<Arc<crate::tiles::Tiles>>,
    /// The fleet inspections created on this gateway.
    pub fleet_inspections: Arc<FleetInspections>,
    /// Vehicle seconds per wall second of the gateway's own `--sim` vehicles, by id: their
    /// stamps follow the wall clock while their clocks run faster (none for vehicles at sea).
    pub sim_clock_rates: Arc<std::collections::BTreeMap<String, f64>>,
}

/// What the station does on its own beside answering requests: keeping the report of each
/// inspection a vehicle flew alone once it ends ([`solo_visits`]). Runs until aborted.
pub fn background(state: AppState) -> tokio::task::JoinHandle<()> {
    tokio::spawn(solo_visits::watch(state))
}

/// The whole HTTP application.
pub fn router(state: AppState, web_dir: &Path) -> Router {
    let (api, _) = routes::api();
    let api = api
        .fallback(|| async { ApiError::new(StatusCode::NOT_FOUND, "no such API endpoint") })
        .method_not_allowed_fallback(|| async {
            ApiError::new(
                StatusCode::METHOD_NOT_ALLOWED,
                "this API endpoint does not take that method",
            )
        })
        .layer(middleware::from_fn_with_state(
            state.clone(),
            guard::require_token,
        ))
        .layer(DefaultBodyLimit::max(BODY_LIMIT_BYTES))
        .with_state(state);
    let leaflet = ServeDir::new(web_dir.join("node_modules/leaflet/dist"));
    // The page's npm packages (Leaflet-Geoman, uPlot, Turf), loaded as plain files: no build step.
    let packages = ServeDir::new(web_dir.join("node_modules"));
    Router::new()
        .nest("/api", api)
        .nest_service("/vendor/leaflet", leaflet)
        .nest_service("/vendor/npm", packages)
        .fallback_service(ServeDir::new(web_dir))
}
