//! The WebSocket over a real socket: pages of the gateway's own origin or a listed one get the
//! stream, clients without `Origin` too, and a page of any other origin gets 403.

mod support;

use std::path::Path;
use std::sync::Arc;

use futures::StreamExt;
use gateway::http::origin::AllowedOrigins;
use support::Gateway;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Error as WsError;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_allowed_origins_and_non_browsers_get_the_stream() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let local = listener.local_addr().expect("addr");
    let mut gw = Gateway::in_memory().await;
    gw.state.origins = Arc::new(AllowedOrigins::new(local, &["https://ops.example".into()]));
    gw.state.fleet.set_online("v1", true);
    let app = gateway::http::router(gw.state.clone(), Path::new("/nonexistent-web-dir"));
    let server = tokio::spawn(async move { axum::serve(listener, app).await });
    let url = format!("ws://{local}/api/ws");

    let port = local.port();
    for origin in [
        Some(format!("http://{local}")),
        Some(format!("http://localhost:{port}")),
        Some("https://ops.example".to_string()),
        None,
    ] {
        let mut request = url.as_str().into_client_request().expect("request");
        if let Some(origin) = &origin {
            request
                .headers_mut()
                .insert("origin", origin.parse().expect("header"));
        }
        let (mut socket, _) = tokio_tungstenite::connect_async(request)
            .await
            .unwrap_or_else(|e| panic!("{origin:?} refused: {e}"));
        let first = socket.next().await.expect("a message").expect("ok");
        let text = first.into_text().expect("text");
        assert!(
            text.contains("\"snapshot\"") && text.contains("v1"),
            "{origin:?}: {text}"
        );
    }
    for origin in [
        "http://evil.example",
        &format!("http://127.0.0.1:{}", port + 1),
        "null",
    ] {
        let mut request = url.as_str().into_client_request().expect("request");
        request
            .headers_mut()
            .insert("origin", origin.parse().expect("header"));
        match tokio_tungstenite::connect_async(request).await {
            Err(WsError::Http(response)) => {
                assert_eq!(response.status(), 403, "{origin}");
                let body = String::from_utf8_lossy(response.body().as_deref().unwrap_or_default())
                    .to_string();
                assert!(
                    body.contains("not allowed") && body.contains("--allow-origin"),
                    "{body}"
                );
            }
            other => panic!("{origin}: expected 403, got {other:?}"),
        }
    }
    server.abort();
}
