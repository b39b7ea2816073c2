//! `GET /api/ws`: a live stream of fleet changes to many browsers.
//!
//! Each client gets a snapshot, then every change. A client that falls behind skips what it
//! missed (the broadcast channel drops its oldest messages) and one that cannot take a message
//! within [`SEND_TIMEOUT`] is dropped, so a slow browser never slows the others.

use std::time::Duration;

use axum::extract::ws::{Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::response::Response;
use tokio::sync::broadcast::error::RecvError;

use super::AppState;

/// Longest a single send to one client may take before that client is dropped.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(2);

pub async fn upgrade(State(state): State<AppState>, ws: WebSocketUpgrade) -> Response {
    ws.on_upgrade(move |socket| serve(socket, state))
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
