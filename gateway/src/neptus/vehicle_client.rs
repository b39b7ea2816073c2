//! Asking a vehicle over Zenoh: a query to its `cmd` or `mission` queryable and its first reply.
//! The shell side of the bridge's vehicle requests, through the shared `vehicle_query`.

use std::time::Duration;

use protocol::keys::Topic;
use protocol::{decode, encode, Command, CommandAck, MissionPut, MissionReply};
use zenoh::Session;

use super::core::{VehicleAnswer, VehicleRequest};
use crate::vehicle_query::ask_vehicle;

/// How long a vehicle has to answer: the HTTP API's 3 s, well inside the ~10 s Neptus waits for a
/// PlanControl reply.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(3);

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
                Err(why) => VehicleAnswer::Failed(why.to_string()),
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
                Err(why) => VehicleAnswer::Failed(why.to_string()),
            }
        }
    }
}
