//! `GET /api/vehicles/{id}/sonar`: the vehicle's decimated sidescan waterfall as a WebSocket,
//! one JSON row per message as the vehicle sent it. Best effort: a slow client skips rows, it
//! never holds up the others or the fleet stream. Same origin rule as `/api/ws`.

use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::HeaderMap;
use axum::response::{IntoResponse, Response};
use tokio::sync::broadcast::error::RecvError;

use super::error::ErrorBody;
use super::lookup::known;
use super::vehicle_id::VehicleId;
use super::ws::SEND_TIMEOUT;
use super::AppState;

/// Upgrade to the vehicle's waterfall stream.
#[utoipa::path(get, path = "/vehicles/{id}/sonar", tag = "fleet", operation_id = "sonar_stream",
    params(
        ("id" = String, Path, description = "Vehicle id: 1-64 of [A-Za-z0-9_-]"),
        ("Origin" = Option<String>, Header,
            description = "A browser's page origin: the gateway's own address or one given with --allow-origin"),
    ),
    responses(
        (status = 101, description = "WebSocket: rows `{vehicle_id, time_unix_s, range_m, port: [256 of 0-255, near to far], starboard, detections: [{side, range_m, kind}]}`, about 2 a second while the sidescan pings", body = protocol::SonarFrame),
        (status = 400, description = "Not a valid vehicle id, or not a WebSocket handshake", body = ErrorBody),
        (status = 403, description = "Origin not allowed", body = ErrorBody),
        (status = 404, description = "Unknown vehicle", body = ErrorBody),
    ))]
pub async fn upgrade(
    State(state): State<AppState>,
    headers: HeaderMap,
    id: VehicleId,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Response {
    if let Err(refused) = state.origins.check(&headers) {
        return refused.into_response();
    }
    if let Err(unknown) = known(&state, id.as_str()) {
        return unknown.into_response();
    }
    match ws {
        Ok(ws) => ws.on_upgrade(move |socket| serve(socket, state, id.0)),
        Err(rejection) => rejection.into_response(),
    }
}

async fn serve(mut socket: WebSocket, state: AppState, id: String) {
    let mut rows = state.fleet.subscribe_sonar();
    loop {
        tokio::select! {
            row = rows.recv() => match row {
                Ok((vehicle, text)) if *vehicle == *id => {
                    let sent = tokio::time::timeout(
                        SEND_TIMEOUT,
                        socket.send(Message::Text(Utf8Bytes::from(text.as_ref()))),
                    )
                    .await;
                    if !matches!(sent, Ok(Ok(()))) {
                        return;
                    }
                }
                Ok(_) => {}
                Err(RecvError::Lagged(skipped)) => {
                    tracing::debug!("a sonar client skipped {skipped} rows");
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
