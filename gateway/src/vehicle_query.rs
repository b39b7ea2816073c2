//! Asking one vehicle over Zenoh: a query to its `cmd` or `mission` queryable and its first reply.
//! Shared by the HTTP API and the Neptus bridge, so both ask the same way.

use std::time::Duration;

use protocol::keys::{vehicle_key, Topic};
use zenoh::Session;

/// Why a vehicle gave no answer.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AskError {
    #[error("{0}")]
    BadId(String),
    #[error("asking the vehicle: {0}")]
    Link(String),
    #[error("vehicle {id:?} did not answer within {secs} s")]
    Timeout { id: String, secs: u64 },
}

/// Send `payload` to the vehicle's queryable `topic`; the first reply's bytes, or why none came.
pub async fn ask_vehicle(
    session: &Session,
    id: &str,
    topic: Topic,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<Vec<u8>, AskError> {
    let key = vehicle_key(id, topic).map_err(|e| AskError::BadId(e.to_string()))?;
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(timeout)
        .await
        .map_err(|e| AskError::Link(e.to_string()))?;
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            return Ok(sample.payload().to_bytes().to_vec());
        }
    }
    Err(AskError::Timeout {
        id: id.to_string(),
        secs: timeout.as_secs(),
    })
}
