//! `GET /api/ws`: a live stream of fleet changes to many browsers.
//!
//! Each client gets a snapshot, then every change. A client that falls behind skips what it
//! missed (the broadcast channel drops its oldest messages) and one that cannot take a message
//! within [`SEND_TIMEOUT`] is dropped, so a slow browser never slows the others. A handshake
//! from a web page of another origin is refused with 403 (see `origin`).

use std::time::Duration;

use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use tokio::sync::broadcast::error::RecvError;

use super::error::ErrorBody;
use super::AppState;

/// Longest a single send to one client may take before that client is dropped.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(2);

/// Upgrade to the WebSocket stream of fleet changes.
#[utoipa::path(get, path = "/ws", tag = "fleet",
    params(("Origin" = Option<String>, Header,
        description = "A browser's page origin: the gateway's own address or one given with --allow-origin")),
    responses(
        (status = 101, description = "WebSocket: a `snapshot` (vehicles, tracks), then `vehicle`, `map`, `event`, `detections` and `audit` messages"),
        (status = 400, description = "Not a WebSocket handshake"),
        (status = 403, description = "Origin not allowed", body = ErrorBody),
    ))]
pub async fn upgrade(
    State(state): State<AppState>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Response {
    // The origin first: a refused page learns nothing else about the endpoint.
    if let Err(refused) = state.origins.check(&headers) {
        return refused.into_response();
    }
    match ws {
        Ok(ws) => ws.on_upgrade(move |socket| serve(socket, state)),
        Err(rejection) => rejection.into_response(),
    }
}

async fn send(socket: &mut WebSocket, text: Utf8Bytes) -> bool {
    matches!(
        tokio::time::timeout(SEND_TIMEOUT, socket.send(Message::Text(text))).await,
        Ok(Ok(()))
    )
}

async fn serve(mut socket: WebSocket, state: AppState) {
    let mut updates = state.fleet.subscribe();
    let snapshot = serde_json::json!({
        "type": "snapshot",
        "vehicles": state.fleet.views(),
        "tracks": state.fleet.tracks(),
    });
    if !send(&mut socket, snapshot.to_string().into()).await {
        return;
    }
    loop {
        tokio::select! {
            update = updates.recv() => match update {
                Ok(text) => {
                    if !send(&mut socket, Utf8Bytes::from(text.as_ref())).await {
                        return;
                    }
                }
                Err(RecvError::Lagged(skipped)) => {
                    tracing::debug!("a WebSocket client skipped {skipped} updates");
                }
                Err(RecvError::Closed) => return,
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => return,
                Some(Ok(_)) => {}
            },
        }
    }
}
