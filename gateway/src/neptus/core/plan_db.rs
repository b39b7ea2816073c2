//! PlanDB requests: SET, GET, GET_INFO, GET_STATE, DEL and CLEAR on the vehicle's plan database,
//! each answered to its sender with the request's op, id and plan_id.

use imc::{Message, PlanDB, PlanDbOp, RequestType};

use super::{Output, Peer, VehicleBridge, ENTITY_PLAN};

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
                            plan_db_reply(&db, RequestType::SUCCESS, Some(info.into()), "")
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
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }
}
