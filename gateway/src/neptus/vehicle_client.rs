//! Asking a vehicle over Zenoh: a query to its `cmd` or `mission` queryable and its first reply.
//! The same exchange as the HTTP API's; this is the shell side of the bridge's vehicle requests.

use std::time::Duration;

use protocol::keys::{vehicle_key, Topic};
use protocol::{decode, encode, Command, CommandAck, MissionPut, MissionReply};
use zenoh::Session;

use super::core::{VehicleAnswer, VehicleRequest};

/// How long a vehicle has to answer: the HTTP API's 3 s, well inside the ~10 s Neptus waits for a
/// PlanControl reply.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(3);

/// Send `payload` to the vehicle's queryable `topic`; the first reply's bytes, or why none came.
/// (The same exchange as `http::api::ask_vehicle`, which is private to the HTTP module.)
pub async fn ask_vehicle(
    session: &Session,
    id: &str,
    topic: Topic,
    payload: Vec<u8>,
    timeout: Duration,
) -> Result<Vec<u8>, String> {
    let key = vehicle_key(id, topic).map_err(|e| e.to_string())?;
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(timeout)
        .await
        .map_err(|e| format!("asking the vehicle: {e}"))?;
    while let Ok(reply) = replies.recv_async().await {
        if let Ok(sample) = reply.result() {
            return Ok(sample.payload().to_bytes().to_vec());
        }
    }
    Err(format!(
        "vehicle {id:?} did not answer within {} s",
        timeout.as_secs()
    ))
}

/// Carry out one bridge request; every failure becomes [`VehicleAnswer::Failed`] with its reason.
pub async fn carry_out(
    session: &Session,
    id: &str,
    request: VehicleRequest,
    issued_by: String,
    request_id: String,
) -> VehicleAnswer {
    match request {
        VehicleRequest::Plan(plan) => {
            let put = MissionPut {
                plan,
                issued_by,
                request_id,
            };
            match ask_vehicle(session, id, Topic::Mission, encode(&put), ANSWER_TIMEOUT).await {
                Ok(bytes) => match decode::<MissionReply>(&bytes) {
                    Ok(reply) => VehicleAnswer::Plan(reply),
                    Err(e) => VehicleAnswer::Failed(format!("the vehicle's plan reply: {e}")),
                },
                Err(why) => VehicleAnswer::Failed(why),
            }
        }
        VehicleRequest::Command(command) => {
            let query = Command {
                command,
                issued_by,
                request_id,
            };
            match ask_vehicle(session, id, Topic::Cmd, encode(&query), ANSWER_TIMEOUT).await {
                Ok(bytes) => match decode::<CommandAck>(&bytes) {
                    Ok(ack) => VehicleAnswer::Command(ack),
                    Err(e) => VehicleAnswer::Failed(format!("the vehicle's ack: {e}")),
                },
                Err(why) => VehicleAnswer::Failed(why),
            }
        }
    }
}
