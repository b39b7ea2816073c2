//! PlanControl (START, LOAD, STOP) and Abort: plans from the database or inline become requests
//! for the vehicle; Abort goes out at once, ahead of everything queued.

use std::collections::VecDeque;

use imc::{Message, PlanControl, PlanControlOp, RequestType};
use protocol::CommandKind;

use super::super::plan::{convert, single_maneuver_plan, ConvertedPlan};
use super::operations::{Operation, Reply};
use super::{Output, Peer, VehicleBridge, VehicleRequest, ENTITY_PLAN};

impl VehicleBridge {
    fn plan_control_failure(
        &mut self,
        pc: &PlanControl,
        peer: Peer,
        info: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let reply = PlanControl {
            r#type: RequestType::FAILURE,
            op: pc.op,
            request_id: pc.request_id,
            plan_id: pc.plan_id.clone(),
            flags: pc.flags,
            arg: None,
            info: info.to_string(),
        };
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }

    /// The plan a START or LOAD names: an inline PlanSpecification or maneuver, else a stored plan.
    fn plan_to_run(&self, pc: &PlanControl) -> Result<ConvertedPlan, String> {
        match pc.arg.as_deref() {
            Some(Message::PlanSpecification(spec)) => {
                if !pc.plan_id.is_empty() && spec.plan_id != pc.plan_id {
                    return Err(format!(
                        "plan_id {:?} differs from the specification's {:?}",
                        pc.plan_id, spec.plan_id
                    ));
                }
                convert(spec).map_err(|e| e.to_string())
            }
            Some(other) => {
                let maneuver = imc::Maneuver::try_from(other.clone())
                    .map_err(|m| format!("arg {} is neither a plan nor a maneuver", m.name()))?;
                let id = if pc.plan_id.is_empty() {
                    "neptus-maneuver"
                } else {
                    &pc.plan_id
                };
                convert(&single_maneuver_plan(id, maneuver)).map_err(|e| e.to_string())
            }
            None => self
                .plans
                .get(&pc.plan_id)
                .map(|stored| stored.converted.clone())
                .ok_or_else(|| format!("no plan {:?} in the plan database", pc.plan_id)),
        }
    }

    pub(super) fn handle_plan_control(
        &mut self,
        pc: PlanControl,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let (steps, starts) = match pc.op {
            PlanControlOp::START | PlanControlOp::LOAD => {
                let plan = match self.plan_to_run(&pc) {
                    Ok(plan) => plan,
                    Err(why) => return self.plan_control_failure(&pc, peer, &why, t_s, out),
                };
                // START while a plan runs replaces it: the vehicle swaps a running plan for an
                // accepted one and runs it from its beginning; its start then confirms.
                let mut steps = VecDeque::from([VehicleRequest::Plan(plan.plan.clone())]);
                if pc.op == PlanControlOp::START {
                    steps.push_back(VehicleRequest::Command(CommandKind::Start));
                }
                (steps, Some(plan))
            }
            PlanControlOp::STOP => (
                VecDeque::from([VehicleRequest::Command(CommandKind::Stop)]),
                None,
            ),
            other => {
                let why = format!("PlanControl op {} is not supported", other.0);
                return self.plan_control_failure(&pc, peer, &why, t_s, out);
            }
        };
        let reply = Reply::PlanControl {
            to: peer,
            op: pc.op,
            request_id: pc.request_id,
            plan_id: pc.plan_id.clone(),
            flags: pc.flags,
        };
        self.enqueue(
            Operation {
                reply,
                steps,
                starts: starts.filter(|_| pc.op == PlanControlOp::START),
                aborted: false,
            },
            out,
        );
    }

    /// Abort stops everything at once: it does not wait behind queued requests, and those are
    /// refused.
    pub(super) fn abort(&mut self, t_s: f64, out: &mut Vec<Output>) {
        let ticket = self.ticket();
        out.push(Output::Ask {
            ticket,
            request: VehicleRequest::Command(CommandKind::Abort),
        });
        // The request waiting for the vehicle keeps its place (its answer is still coming) but
        // ends there; everything queued behind it is refused.
        let current = if self.in_flight.is_some() {
            self.operations.pop_front()
        } else {
            None
        };
        let queued: Vec<Operation> = self.operations.drain(..).collect();
        if let Some(mut op) = current {
            op.aborted = true;
            self.operations.push_back(op);
        }
        for op in queued {
            self.finish(op, false, "aborted before it ran", t_s, out);
        }
    }
}
