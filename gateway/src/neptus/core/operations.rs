//! Operator requests carried out with the vehicle one step at a time (a START is "put the plan,
//! then start it"), one request waiting for the vehicle at a time, each answered to the console
//! that asked in its own terms (PlanControl or text).

use std::collections::VecDeque;

use imc::{PlanControl, PlanControlOp, RequestType};

use super::super::plan::ConvertedPlan;
use super::{Output, Peer, VehicleAnswer, VehicleBridge, VehicleRequest, ENTITY_PLAN};

/// How to report an operation's outcome.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Reply {
    PlanControl {
        to: Peer,
        op: PlanControlOp,
        request_id: u16,
        plan_id: String,
        flags: u16,
    },
    Text {
        to: Peer,
        command: String,
    },
}

/// An operator request being carried out with the vehicle, one step at a time.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Operation {
    pub(super) reply: Reply,
    pub(super) steps: VecDeque<VehicleRequest>,
    /// The plan to remember as running once every step succeeded (START).
    pub(super) starts: Option<ConvertedPlan>,
    /// An Abort came while this was waiting for the vehicle: it ends with the current step.
    pub(super) aborted: bool,
}

impl VehicleBridge {
    pub(super) fn ticket(&mut self) -> u64 {
        let t = self.next_ticket;
        self.next_ticket += 1;
        t
    }

    pub(super) fn enqueue(&mut self, op: Operation, out: &mut Vec<Output>) {
        self.operations.push_back(op);
        self.pump(out);
    }

    /// Start the next step of the first operation if nothing is waiting for the vehicle.
    fn pump(&mut self, out: &mut Vec<Output>) {
        if self.in_flight.is_some() {
            return;
        }
        let Some(request) = self.operations.front().and_then(|op| op.steps.front()) else {
            return;
        };
        let request = request.clone();
        let ticket = self.ticket();
        self.in_flight = Some(ticket);
        out.push(Output::Ask { ticket, request });
    }

    /// The vehicle answered request `ticket`.
    pub fn handle_answer(&mut self, ticket: u64, answer: VehicleAnswer, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        if self.in_flight != Some(ticket) {
            // An Abort's answer: nothing waits for it.
            let (accepted, words) = answer.outcome();
            tracing::info!(vehicle = %self.config.vehicle_id, accepted, "abort: {words}");
            return out;
        }
        self.in_flight = None;
        let Some(mut op) = self.operations.pop_front() else {
            return out;
        };
        op.steps.pop_front();
        let (accepted, words) = answer.outcome();
        if op.aborted {
            self.finish(op, false, "interrupted by an Abort", t_s, &mut out);
        } else if !accepted {
            self.finish(op, false, &words, t_s, &mut out);
        } else if op.steps.is_empty() {
            self.finish(op, true, &words, t_s, &mut out);
        } else {
            self.operations.push_front(op);
        }
        self.pump(&mut out);
        out
    }

    pub(super) fn finish(
        &mut self,
        op: Operation,
        success: bool,
        words: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if success {
            if let Some(plan) = op.starts {
                self.started.insert(plan.plan.plan_id.clone(), plan);
            }
        }
        match op.reply {
            Reply::PlanControl {
                to,
                op,
                request_id,
                plan_id,
                flags,
            } => {
                let reply = PlanControl {
                    r#type: if success {
                        RequestType::SUCCESS
                    } else {
                        RequestType::FAILURE
                    },
                    op,
                    request_id,
                    plan_id,
                    flags,
                    arg: None,
                    info: words.to_string(),
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            Reply::Text { to, command } => {
                let text = if success {
                    format!("{command}: done ({words})")
                } else {
                    format!("{command}: refused ({words})")
                };
                self.reply_text(to, &text, t_s, out);
            }
        }
    }
}
