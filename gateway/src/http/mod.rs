//! The HTTP and WebSocket API for operators, and the browser map's static files (`web/`, its npm
//! packages under `/vendor/npm/`, Leaflet also under `/vendor/leaflet/`).
//!
//! Every request that changes anything needs `Authorization: Bearer <token>`; errors are JSON
//! objects `{"error": "..."}` with a 4xx/5xx status.

mod api;
mod ws;

use std::path::Path;
use std::sync::Arc;

use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{header, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post, put};
use axum::{Json, Router};
use tower_http::services::ServeDir;

use crate::fleet::Fleet;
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
}

/// A JSON error response.
pub struct ApiError {
    pub status: StatusCode,
    pub message: String,
    pub field: Option<String>,
}

impl ApiError {
    pub fn new(status: StatusCode, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
            field: None,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut body = serde_json::json!({ "error": self.message });
        if let Some(field) = self.field {
            body["field"] = field.into();
        }
        (self.status, Json(body)).into_response()
    }
}

/// The whole HTTP application.
pub fn router(state: AppState, web_dir: &Path) -> Router {
    let api = Router::new()
        .route("/vehicles", get(api::list_vehicles))
        .route("/vehicles/{id}", get(api::get_vehicle))
        .route("/vehicles/{id}/farm", get(api::get_farm))
        .route("/vehicles/{id}/commands", post(api::post_command))
        .route("/vehicles/{id}/mission", put(api::put_mission))
        .route("/vehicles/{id}/missions", get(api::get_missions))
        .route("/vehicles/{id}/track", get(api::get_stored_track))
        .route("/tracks", get(api::get_tracks))
        .route("/events", get(api::get_events))
        .route("/openapi.json", get(openapi))
        .route("/ws", get(ws::upgrade))
        .fallback(|| async { ApiError::new(StatusCode::NOT_FOUND, "no such API endpoint") })
        .layer(middleware::from_fn_with_state(state.clone(), require_token))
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

async fn openapi() -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        include_str!("openapi.json"),
    )
        .into_response()
}

async fn require_token(State(state): State<AppState>, request: Request, next: Next) -> Response {
    let changes_something = !matches!(
        *request.method(),
        Method::GET | Method::HEAD | Method::OPTIONS
    );
    if changes_something {
        let header = request
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok());
        if !crate::auth::bearer_matches(header, &state.token) {
            let path = request.uri().path().to_string();
            let vehicle = path
                .strip_prefix("/vehicles/")
                .and_then(|rest| rest.split('/').next());
            let request_json =
                serde_json::json!({"method": request.method().as_str(), "path": path});
            let who = api::operator_of(request.headers());
            let audit = api::Audit {
                state: &state,
                who: &who,
                vehicle_id: vehicle.unwrap_or(""),
                action: "unauthorized",
                request: &request_json,
            };
            audit.write(
                "unauthorized",
                None,
                Some("refused: missing or wrong bearer token"),
            );
            return ApiError::new(StatusCode::UNAUTHORIZED, "missing or wrong bearer token")
                .into_response();
        }
    }
    next.run(request).await
}
