//! The plan preview queryable `kelpie/v/{id}/mission/preview`: the vehicle's planning code works
//! out the path of the asked plan from where the vehicle is. The control loop hands over a copy
//! of what the planner needs; the path is worked out on a blocking thread, off that loop.

use protocol::{decode, encode, PreviewRefusal, PreviewReply, PreviewRequest, RefusalKind};
use tokio::sync::{mpsc, oneshot};
use zenoh::query::Queryable;

use super::Request;

/// Answer preview queries until the loop goes away.
pub(super) async fn serve(
    queryable: Queryable<zenoh::handlers::FifoChannelHandler<zenoh::query::Query>>,
    vehicle_id: String,
    requests: mpsc::Sender<Request>,
) {
    while let Ok(query) = queryable.recv_async().await {
        let bytes = query
            .payload()
            .map(|p| p.to_bytes().to_vec())
            .unwrap_or_default();
        let reply = match decode::<PreviewRequest>(&bytes) {
            Ok(request) => {
                let (tx, rx) = oneshot::channel();
                if requests.send(Request::Planner(tx)).await.is_err() {
                    break;
                }
                let Ok(planner) = rx.await else { break };
                let request_id = request.request_id.clone();
                let outcome = match planner {
                    Some(planner) => {
                        tokio::task::spawn_blocking(move || planner.preview(&request.plan))
                            .await
                            .unwrap_or_else(|e| {
                                Err(refusal(RefusalKind::Unsupported, e.to_string()))
                            })
                    }
                    None => Err(refusal(
                        RefusalKind::Unsupported,
                        "this vehicle cannot preview plans".into(),
                    )),
                };
                reply_of(&vehicle_id, request_id, outcome)
            }
            Err(e) => reply_of(
                &vehicle_id,
                String::new(),
                Err(refusal(
                    RefusalKind::Invalid,
                    format!("bad preview request: {e}"),
                )),
            ),
        };
        if let Err(e) = query.reply(query.key_expr().clone(), encode(&reply)).await {
            tracing::warn!("preview reply failed: {e}");
        }
    }
}

fn refusal(kind: RefusalKind, reason: String) -> PreviewRefusal {
    PreviewRefusal {
        kind,
        field: None,
        reason,
    }
}

fn reply_of(
    vehicle_id: &str,
    request_id: String,
    outcome: Result<protocol::PlanPreview, PreviewRefusal>,
) -> PreviewReply {
    let (preview, refusal) = match outcome {
        Ok(p) => (Some(p), None),
        Err(r) => (None, Some(r)),
    };
    PreviewReply {
        vehicle_id: vehicle_id.to_string(),
        request_id,
        preview,
        refusal,
    }
}
