//! Operator requests carried out with the vehicle one step at a time (a START is "put the plan,
//! then start it"), one request waiting for the vehicle at a time, at most [`MAX_OPERATIONS`]
//! queued, each answered to the console that asked in its own terms (PlanControl or text) and
//! each step written to the audit trail with the console's addresses.

use std::collections::VecDeque;

use imc::{PlanControl, PlanControlOp, RequestType};
use serde_json::{json, Value};

use super::super::plan::ConvertedPlan;
use super::audit::{request_json, AuditRecord, ConsoleRef};
use super::{
    Output, Peer, VehicleAnswer, VehicleBridge, VehicleRequest, ENTITY_PLAN, MAX_OPERATIONS,
};

/// Most Aborts remembered while their answers are awaited (for the audit trail).
const MAX_PENDING_ABORTS: usize = 16;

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
    /// The plan sent (START, LOAD): how to name its maneuvers once the vehicle accepts it.
    pub(super) starts: Option<ConvertedPlan>,
    /// An Abort came while this was waiting for the vehicle: it ends with the current step.
    pub(super) aborted: bool,
    /// Who asked, and what they sent (the IMC request, summed up), for the audit trail.
    pub(super) by: ConsoleRef,
    pub(super) imc: Value,
}

/// An Abort sent to the vehicle, awaiting its answer.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PendingAbort {
    pub(super) ticket: u64,
    pub(super) by: ConsoleRef,
}

/// One audit entry before it is written: who, what, how it went.
pub(super) struct Entry<'a> {
    pub(super) by: &'a ConsoleRef,
    pub(super) action: &'a str,
    pub(super) imc: Value,
    pub(super) outcome: &'a str,
    pub(super) answer: Option<Value>,
    pub(super) effect: &'a str,
}

/// The audit trail's name of a vehicle request, as the HTTP API names the same request.
pub(super) fn action_of(request: &VehicleRequest) -> String {
    match request {
        VehicleRequest::Plan(_) => "mission:put".into(),
        VehicleRequest::Command(kind) => format!("command:{}", kind.name()),
    }
}

fn answer_json(answer: &VehicleAnswer) -> Option<Value> {
    match answer {
        VehicleAnswer::Plan(r) => serde_json::to_value(r).ok(),
        VehicleAnswer::Command(a) => serde_json::to_value(a).ok(),
        VehicleAnswer::Failed(_) => None,
    }
}

fn outcome_of(answer: &VehicleAnswer) -> &'static str {
    match answer {
        VehicleAnswer::Plan(r) if r.accepted => "accepted",
        VehicleAnswer::Command(a) if a.accepted => "accepted",
        VehicleAnswer::Failed(_) => "no_answer",
        _ => "rejected",
    }
}

impl VehicleBridge {
    pub(super) fn ticket(&mut self) -> u64 {
        let t = self.next_ticket;
        self.next_ticket += 1;
        t
    }

    /// Queue `op`, or refuse it when [`MAX_OPERATIONS`] are waiting already.
    pub(super) fn enqueue(&mut self, op: Operation, t_s: f64, out: &mut Vec<Output>) {
        if self.operations.len() >= MAX_OPERATIONS {
            self.stats.refused += 1;
            let why = format!(
                "{MAX_OPERATIONS} requests are already waiting for {} (the bridge's bound); send \
                 it again once they are answered",
                self.config.vehicle_id
            );
            self.refuse_operation(op, &why, "rejected", t_s, out);
            return;
        }
        self.operations.push_back(op);
        self.pump(out);
    }

    /// End `op` unsent: audited under its first step's name, answered to the console.
    pub(super) fn refuse_operation(
        &mut self,
        op: Operation,
        why: &str,
        outcome: &str,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        let action = op
            .steps
            .front()
            .map(action_of)
            .unwrap_or_else(|| "command".into());
        let entry = Entry {
            by: &op.by,
            action: &action,
            imc: op.imc.clone(),
            outcome,
            answer: None,
            effect: why,
        };
        self.audit(t_s, entry, out);
        self.finish(op, false, why, t_s, out);
    }

    /// Write one entry to the audit trail.
    pub(super) fn audit(&self, t_s: f64, entry: Entry<'_>, out: &mut Vec<Output>) {
        out.push(Output::Audit(AuditRecord {
            time_unix_s: t_s,
            console: entry.by.clone(),
            action: entry.action.to_string(),
            request: request_json(entry.by, entry.imc),
            outcome: entry.outcome.to_string(),
            answer: entry.answer,
            effect: Some(entry.effect.to_string()),
        }));
    }

    /// Start the next step of the first operation if nothing is waiting for the vehicle.
    fn pump(&mut self, out: &mut Vec<Output>) {
        if self.in_flight.is_some() {
            return;
        }
        let Some(op) = self.operations.front() else {
            return;
        };
        let Some(request) = op.steps.front() else {
            return;
        };
        let (request, by) = (request.clone(), op.by.clone());
        let ticket = self.ticket();
        self.in_flight = Some(ticket);
        out.push(Output::Ask {
            ticket,
            request,
            by,
        });
    }

    /// Remember an Abort sent as `ticket`, to audit its answer.
    pub(super) fn abort_sent(&mut self, ticket: u64, by: ConsoleRef) {
        if self.aborts.len() >= MAX_PENDING_ABORTS {
            self.aborts.pop_front();
        }
        self.aborts.push_back(PendingAbort { ticket, by });
    }

    /// The vehicle answered request `ticket`.
    pub fn handle_answer(&mut self, ticket: u64, answer: VehicleAnswer, t_s: f64) -> Vec<Output> {
        let mut out = Vec::new();
        if self.in_flight != Some(ticket) {
            // An Abort's answer: nothing waits for it but the audit trail.
            let (accepted, words) = answer.outcome();
            tracing::info!(vehicle = %self.config.vehicle_id, accepted, "abort: {words}");
            if let Some(at) = self.aborts.iter().position(|a| a.ticket == ticket) {
                if let Some(abort) = self.aborts.remove(at) {
                    let entry = Entry {
                        by: &abort.by,
                        action: "command:abort",
                        imc: json!({"message": "Abort"}),
                        outcome: outcome_of(&answer),
                        answer: answer_json(&answer),
                        effect: &words,
                    };
                    self.audit(t_s, entry, &mut out);
                }
            }
            return out;
        }
        self.in_flight = None;
        let Some(mut op) = self.operations.pop_front() else {
            return out;
        };
        let step = op.steps.pop_front();
        let (accepted, words) = answer.outcome();
        if let Some(step) = &step {
            let mut imc = op.imc.clone();
            if let (VehicleRequest::Plan(plan), Some(map)) = (step, imc.as_object_mut()) {
                map.insert(
                    "plan".into(),
                    serde_json::to_value(plan).unwrap_or(Value::Null),
                );
            }
            let entry = Entry {
                by: &op.by,
                action: &action_of(step),
                imc,
                outcome: outcome_of(&answer),
                answer: answer_json(&answer),
                effect: &words,
            };
            self.audit(t_s, entry, &mut out);
            if let (VehicleRequest::Plan(plan), VehicleAnswer::Plan(reply)) = (step, &answer) {
                if reply.accepted {
                    if let Some(converted) = op.starts.take() {
                        self.remember_sent(converted, reply.hash.clone());
                    }
                    out.push(Output::RecordMission {
                        plan: plan.clone(),
                        reply: reply.clone(),
                        by: op.by.clone(),
                    });
                }
            }
        }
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
