//! PlanDB requests: SET, GET, GET_INFO, GET_STATE, DEL and CLEAR on the vehicle's plan database,
//! each answered to its sender with the request's op, id and plan_id.

use imc::{Message, PlanDB, PlanDbOp, RequestType};
use serde_json::json;

use super::audit::bounded;
use super::operations::Entry;
use super::{Output, Peer, VehicleBridge, ENTITY_PLAN};

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

pub(super) fn plan_db_reply(
    request: &PlanDB,
    r#type: RequestType,
    arg: Option<Message>,
    info: &str,
) -> PlanDB {
    PlanDB {
        r#type,
        op: request.op,
        request_id: request.request_id,
        plan_id: request.plan_id.clone(),
        arg: arg.map(Box::new),
        info: info.to_string(),
    }
}

/// What a SET's reply says besides success: what the plan asked that a Kelpie vehicle does not
/// do (accepted, not carried out).
fn notes_text(notes: &[String]) -> String {
    if notes.is_empty() {
        String::new()
    } else {
        format!("accepted; not applied: {}", notes.join("; "))
    }
}

impl VehicleBridge {
    pub(super) fn handle_plan_db(
        &mut self,
        db: PlanDB,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let sname = self.console_name(peer.socket);
        let reply = match db.op {
            PlanDbOp::SET => match db.arg.as_deref() {
                Some(Message::PlanSpecification(spec)) => {
                    match self
                        .plans
                        .set(&db.plan_id, spec.clone(), t_s, peer.address, &sname)
                    {
                        Ok(stored) => {
                            let info = stored.info.clone();
                            let notes = notes_text(&stored.converted.notes);
                            if !notes.is_empty() {
                                tracing::info!(vehicle = %self.config.vehicle_id, plan = %db.plan_id, "{notes}");
                            }
                            plan_db_reply(&db, RequestType::SUCCESS, Some(info.into()), &notes)
                        }
                        Err(e) => plan_db_reply(&db, RequestType::FAILURE, None, &e.to_string()),
                    }
                }
                _ => plan_db_reply(
                    &db,
                    RequestType::FAILURE,
                    None,
                    "SET needs a PlanSpecification in arg",
                ),
            },
            PlanDbOp::GET | PlanDbOp::GET_INFO => match self.plans.get(&db.plan_id) {
                Some(stored) => {
                    let arg: Message = if db.op == PlanDbOp::GET {
                        stored.spec.clone().into()
                    } else {
                        stored.info.clone().into()
                    };
                    plan_db_reply(&db, RequestType::SUCCESS, Some(arg), "")
                }
                None => plan_db_reply(
                    &db,
                    RequestType::FAILURE,
                    None,
                    &format!("no plan {:?}", db.plan_id),
                ),
            },
            PlanDbOp::GET_STATE | PlanDbOp::GET_DSTATE => plan_db_reply(
                &db,
                RequestType::SUCCESS,
                Some(self.plans.state().into()),
                "",
            ),
            PlanDbOp::DEL => {
                if self.plans.delete(&db.plan_id, t_s, peer.address, &sname) {
                    plan_db_reply(&db, RequestType::SUCCESS, None, "")
                } else {
                    plan_db_reply(
                        &db,
                        RequestType::FAILURE,
                        None,
                        &format!("no plan {:?}", db.plan_id),
                    )
                }
            }
            PlanDbOp::CLEAR => {
                self.plans.clear(t_s, peer.address, &sname);
                plan_db_reply(&db, RequestType::SUCCESS, None, "")
            }
            other => plan_db_reply(
                &db,
                RequestType::FAILURE,
                None,
                &format!("PlanDB op {} is not supported", other.0),
            ),
        };
        out.extend(self.plans.take_writes().into_iter().map(Output::Persist));
        if let Some(action) = match db.op {
            PlanDbOp::SET => Some("neptus_plan:set"),
            PlanDbOp::DEL => Some("neptus_plan:delete"),
            PlanDbOp::CLEAR => Some("neptus_plan:clear"),
            _ => None,
        } {
            let by = self.console_ref(peer);
            let success = reply.r#type == RequestType::SUCCESS;
            let md5 = match reply.arg.as_deref() {
                Some(Message::PlanDBInformation(i)) => hex(&i.md5),
                _ => String::new(),
            };
            let effect = match (db.op, success) {
                (PlanDbOp::SET, true) => format!(
                    "plan {} stored (md5 {md5}){}",
                    bounded(&db.plan_id),
                    if reply.info.is_empty() {
                        String::new()
                    } else {
                        format!("; {}", reply.info)
                    }
                ),
                (PlanDbOp::DEL, true) => format!("plan {} deleted", bounded(&db.plan_id)),
                (PlanDbOp::CLEAR, true) => "plan database cleared".to_string(),
                _ => reply.info.clone(),
            };
            let entry = Entry {
                by: &by,
                action,
                imc: json!({
                    "message": "PlanDB",
                    "op": db.op.name().unwrap_or("?"),
                    "request_id": db.request_id,
                    "plan_id": bounded(&db.plan_id),
                }),
                outcome: if success { "accepted" } else { "rejected" },
                answer: None,
                effect: &effect,
            };
            self.audit(t_s, entry, out);
        }
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }
}
