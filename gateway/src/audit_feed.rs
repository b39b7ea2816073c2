//! The audit trail on the live stream: each entry written or completed in the store goes to the
//! WebSocket clients as `{"type": "audit", "entry": ...}`. Reads the store; never writes it.

use std::sync::Arc;

use tokio::sync::broadcast::error::RecvError;

use crate::fleet::{Fleet, FleetUpdate};
use crate::store::Store;

/// Forward `store`'s audit entries to `fleet`'s clients until the store goes away.
pub fn forward(store: Arc<Store>, fleet: Arc<Fleet>) -> tokio::task::JoinHandle<()> {
    let mut changes = store.subscribe_audit();
    tokio::spawn(async move {
        loop {
            match changes.recv().await {
                Ok(id) => match store.audit_entry(id) {
                    Ok(Some(entry)) => fleet.publish(&FleetUpdate::Audit { entry }),
                    Ok(None) => {}
                    Err(e) => tracing::warn!("audit entry {id} not streamed: {e}"),
                },
                // The page fetches what it missed from GET /api/events.
                Err(RecvError::Lagged(skipped)) => {
                    tracing::debug!("{skipped} audit entries not streamed");
                }
                Err(RecvError::Closed) => return,
            }
        }
    })
}
