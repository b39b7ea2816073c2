//! PlanControl (START, LOAD, STOP, GET) and Abort: plans from the database or inline become
//! requests for the vehicle; Abort goes out at once, ahead of everything queued. Every reply
//! names its plan. In an emergency START is refused with the way out, and STOP (Neptus's "Stop
//! Plan") is that way out: it clears the emergency.

use std::collections::VecDeque;

use imc::{Message, PlanControl, PlanControlOp, RequestType};
use protocol::CommandKind;
use serde_json::{json, Value};

use super::super::export::to_spec;
use super::super::plan::{convert, single_maneuver_plan, ConvertedPlan};
use super::audit::bounded;
use super::operations::{Entry, Operation, Reply};
use super::{Output, Peer, VehicleBridge, VehicleRequest, ENTITY_PLAN};

/// A PlanControl reply's content.
struct Answer<'a> {
    success: bool,
    plan_id: &'a str,
    arg: Option<Message>,
    info: &'a str,
}

/// The PlanControl request as the audit trail records it.
fn imc_json(pc: &PlanControl) -> Value {
    json!({
        "message": "PlanControl",
        "op": pc.op.name().unwrap_or("?"),
        "request_id": pc.request_id,
        "plan_id": bounded(&pc.plan_id),
        "flags": pc.flags,
    })
}

impl VehicleBridge {
    fn plan_control_reply(
        &mut self,
        pc: &PlanControl,
        peer: Peer,
        answer: Answer<'_>,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let reply = PlanControl {
            r#type: if answer.success {
                RequestType::SUCCESS
            } else {
                RequestType::FAILURE
            },
            op: pc.op,
            request_id: pc.request_id,
            plan_id: answer.plan_id.to_string(),
            flags: pc.flags,
            arg: answer.arg.map(Box::new),
            info: answer.info.to_string(),
        };
        self.send_to_peer(out, peer, ENTITY_PLAN, t_s, reply);
    }

    /// Refuse `pc` before anything reaches the vehicle: audited, answered FAILURE naming
    /// `plan_id`.
    fn refuse_plan_control(
        &mut self,
        pc: &PlanControl,
        peer: Peer,
        plan_id: &str,
        why: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let by = self.console_ref(peer);
        let action = match pc.op {
            PlanControlOp::START | PlanControlOp::LOAD => "mission:put",
            _ => "command",
        };
        let entry = Entry {
            by: &by,
            action,
            imc: imc_json(pc),
            outcome: "rejected",
            answer: None,
            effect: why,
        };
        self.audit(t_s, entry, out);
        let answer = Answer {
            success: false,
            plan_id,
            arg: None,
            info: why,
        };
        self.plan_control_reply(pc, peer, answer, t_s, out);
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
                convert(&single_maneuver_plan(&inline_plan_id(pc), maneuver))
                    .map_err(|e| e.to_string())
            }
            None => self
                .plans
                .get(&pc.plan_id)
                .map(|stored| stored.converted.clone())
                .ok_or_else(|| format!("no plan {:?} in the plan database", pc.plan_id)),
        }
    }

    /// The plan the vehicle has now (running, paused or ended), by id; "" when none.
    fn current_plan_id(&self) -> String {
        self.view
            .as_ref()
            .and_then(|v| v.mission.as_ref())
            .and_then(|m| m.plan_id.clone())
            .unwrap_or_default()
    }

    pub(super) fn handle_plan_control(
        &mut self,
        pc: PlanControl,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let vehicle = self.config.vehicle_id.clone();
        let (steps, starts, plan_id) = match pc.op {
            PlanControlOp::START | PlanControlOp::LOAD => {
                let named = if pc.plan_id.is_empty() {
                    inline_plan_id(&pc)
                } else {
                    pc.plan_id.clone()
                };
                if pc.op == PlanControlOp::START && self.emergency() {
                    let why = format!(
                        "{vehicle} is in an emergency (BLOCKED, after an Abort or a fault) and \
                         starts nothing until it is cleared: send Stop Plan (PlanControl STOP) to \
                         clear it, then start {named} again"
                    );
                    return self.refuse_plan_control(&pc, peer, &named, &why, t_s, out);
                }
                let plan = match self.plan_to_run(&pc) {
                    Ok(plan) => plan,
                    Err(why) => return self.refuse_plan_control(&pc, peer, &named, &why, t_s, out),
                };
                // START while a plan runs replaces it: the vehicle swaps a running plan for an
                // accepted one and runs it from its beginning; its start then confirms.
                let mut steps = VecDeque::from([VehicleRequest::Plan(plan.plan.clone())]);
                if pc.op == PlanControlOp::START {
                    steps.push_back(VehicleRequest::Command(CommandKind::Start));
                }
                let plan_id = plan.plan.plan_id.clone();
                (steps, Some(plan), plan_id)
            }
            // In an emergency, Stop Plan is how a Neptus user clears it (the vehicle has
            // surfaced and holds already; clearing lets it take a plan again).
            PlanControlOp::STOP if self.emergency() => (
                VecDeque::from([VehicleRequest::Command(CommandKind::ClearEmergency)]),
                None,
                self.current_plan_id(),
            ),
            PlanControlOp::STOP => (
                VecDeque::from([VehicleRequest::Command(CommandKind::Stop)]),
                None,
                self.current_plan_id(),
            ),
            PlanControlOp::GET => return self.get_plan(&pc, peer, t_s, out),
            other => {
                let why = format!("PlanControl op {} is not supported", other.0);
                let plan_id = pc.plan_id.clone();
                return self.refuse_plan_control(&pc, peer, &plan_id, &why, t_s, out);
            }
        };
        let reply = Reply::PlanControl {
            to: peer,
            op: pc.op,
            request_id: pc.request_id,
            plan_id,
            flags: pc.flags,
        };
        let op = Operation {
            reply,
            steps,
            starts,
            aborted: false,
            by: self.console_ref(peer),
            imc: imc_json(&pc),
        };
        self.enqueue(op, t_s, out);
    }

    /// PlanControl GET ("Download Active Plan"): the plan the vehicle has, as a
    /// PlanSpecification: Neptus's own when it came from Neptus, else the Kelpie plan written as
    /// Neptus would (payloads in start actions).
    fn get_plan(&mut self, pc: &PlanControl, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let plan_id = self.current_plan_id();
        let spec = match self.running() {
            None if plan_id.is_empty() => Err(format!("{} has no plan", self.config.vehicle_id)),
            None => Err(format!(
                "the bridge does not know the content of plan {plan_id:?} (given elsewhere)"
            )),
            Some(plan) => match self.plans.get(&plan_id) {
                Some(stored) if stored.converted == *plan => Ok(stored.spec.clone()),
                _ => to_spec(&plan.plan).map_err(|e| e.to_string()),
            },
        };
        let answer = match &spec {
            Ok(spec) => Answer {
                success: true,
                plan_id: &plan_id,
                arg: Some(spec.clone().into()),
                info: "",
            },
            Err(why) => Answer {
                success: false,
                plan_id: &plan_id,
                arg: None,
                info: why,
            },
        };
        self.plan_control_reply(pc, peer, answer, t_s, out);
    }

    /// Abort stops everything at once: it does not wait behind queued requests, and those are
    /// refused.
    pub(super) fn abort(&mut self, peer: Peer, t_s: f64, out: &mut Vec<Output>) {
        let ticket = self.ticket();
        let by = self.console_ref(peer);
        self.abort_sent(ticket, by.clone());
        out.push(Output::Ask {
            ticket,
            request: VehicleRequest::Command(CommandKind::Abort),
            by,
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
            self.refuse_operation(op, "aborted before it ran", "rejected", t_s, out);
        }
    }
}

/// The plan id of a START or LOAD whose request names none: the inline plan's, else
/// `neptus-maneuver` (a single maneuver, e.g. the map's "Go here").
fn inline_plan_id(pc: &PlanControl) -> String {
    match pc.arg.as_deref() {
        Some(Message::PlanSpecification(spec)) if pc.plan_id.is_empty() => spec.plan_id.clone(),
        _ if !pc.plan_id.is_empty() => pc.plan_id.clone(),
        _ => "neptus-maneuver".into(),
    }
}
