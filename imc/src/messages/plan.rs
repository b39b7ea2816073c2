//! Plan messages: PlanSpecification and its parts, PlanDB and its state, PlanControl(+State).
//! Field order and types exactly as imc.md lists them; plan storage and execution live elsewhere.

use super::{Maneuver, Message};

imc_enum! {
    /// PlanVariable.type.
    PlanVariableType(u8) { BOOLEAN = 0, NUMBER = 1, TEXT = 2, MESSAGE = 3 }
}

imc_enum! {
    /// PlanVariable.access.
    PlanVariableAccess(u8) { INPUT = 0, OUTPUT = 1, LOCAL = 2 }
}

imc_message! {
    /// A plan variable. Fields from IMC.xml (5.4.31, id 561): name plaintext, value plaintext,
    /// type u8 (0 BOOLEAN, 1 NUMBER, 2 TEXT, 3 MESSAGE), access u8 (0 INPUT, 1 OUTPUT, 2 LOCAL).
    PlanVariable = 561 {
        name: String,
        value: String,
        r#type: PlanVariableType,
        access: PlanVariableAccess,
    }
}

imc_message! {
    /// One maneuver of a plan and the actions around it.
    PlanManeuver = 552 {
        maneuver_id: String,
        /// The maneuver (IMC's abstract `Maneuver`; this codec knows Goto, FollowPath, StationKeeping).
        data: Option<Maneuver>,
        start_actions: Vec<Message>,
        end_actions: Vec<Message>,
    }
}

imc_message! {
    /// A transition between two maneuvers of a plan.
    PlanTransition = 553 {
        source_man: String,
        dest_man: String,
        /// Neptus's default is "ManeuverIsDone".
        conditions: String,
        actions: Vec<Message>,
    }
}

imc_message! {
    /// A whole plan; its payload's MD5 is how Neptus checks a vehicle holds the same plan.
    PlanSpecification = 551 {
        plan_id: String,
        description: String,
        vnamespace: String,
        variables: Vec<PlanVariable>,
        start_man_id: String,
        maneuvers: Vec<PlanManeuver>,
        transitions: Vec<PlanTransition>,
        start_actions: Vec<Message>,
        end_actions: Vec<Message>,
    }
}

imc_enum! {
    /// PlanDB.type and PlanControl.type: request or reply.
    RequestType(u8) { REQUEST = 0, SUCCESS = 1, FAILURE = 2, IN_PROGRESS = 3 }
}

imc_enum! {
    /// PlanDB.op.
    PlanDbOp(u8) {
        SET = 0, DEL = 1, GET = 2, GET_INFO = 3, CLEAR = 4, GET_STATE = 5, GET_DSTATE = 6, BOOT = 7,
    }
}

imc_message! {
    /// Plan database request or reply (upload, delete, get, state).
    PlanDB = 556 {
        r#type: RequestType,
        op: PlanDbOp,
        request_id: u16,
        plan_id: String,
        /// PlanSpecification on SET, PlanDBInformation / PlanDBState on replies.
        arg: Option<Box<Message>>,
        info: String,
    }
}

imc_message! {
    /// Summary of one stored plan.
    PlanDBInformation = 558 {
        plan_id: String,
        /// Payload size of the PlanSpecification, bytes.
        plan_size: u16,
        /// s since 1970-01-01 UTC
        change_time: f64,
        change_sid: u16,
        change_sname: String,
        /// MD5 of the PlanSpecification payload.
        md5: Vec<u8>,
    }
}

imc_message! {
    /// Summary of the whole plan database.
    PlanDBState = 557 {
        plan_count: u16,
        /// Total of the plans' payload sizes, bytes.
        plan_size: u32,
        /// s since 1970-01-01 UTC
        change_time: f64,
        change_sid: u16,
        change_sname: String,
        /// MD5 of the per-plan MD5s concatenated in plan_id order.
        md5: Vec<u8>,
        plans_info: Vec<PlanDBInformation>,
    }
}

imc_enum! {
    /// PlanControl.op (IMC has no pause or resume).
    PlanControlOp(u8) { START = 0, STOP = 1, LOAD = 2, GET = 3 }
}

imc_message! {
    /// Start, stop, load or get a plan.
    PlanControl = 559 {
        r#type: RequestType,
        op: PlanControlOp,
        request_id: u16,
        plan_id: String,
        /// Bitfield: [`PlanControl::FLAG_CALIBRATE`], [`PlanControl::FLAG_IGNORE_ERRORS`].
        flags: u16,
        arg: Option<Box<Message>>,
        info: String,
    }
}

impl PlanControl {
    /// `flags` bit: calibrate before starting.
    pub const FLAG_CALIBRATE: u16 = 0x0001;
    /// `flags` bit: ignore errors while starting.
    pub const FLAG_IGNORE_ERRORS: u16 = 0x0002;
}

imc_enum! {
    /// PlanControlState.state.
    PlanState(u8) { BLOCKED = 0, READY = 1, INITIALIZING = 2, EXECUTING = 3 }
}

imc_enum! {
    /// PlanControlState.last_outcome.
    PlanOutcome(u8) { NONE = 0, SUCCESS = 1, FAILURE = 2 }
}

imc_message! {
    /// State of plan execution, sent on change and every 1-3 s.
    PlanControlState = 560 {
        state: PlanState,
        plan_id: String,
        /// s (-1 unknown)
        plan_eta: i32,
        /// % (< 0 unknown)
        plan_progress: f32,
        man_id: String,
        man_type: u16,
        /// s (-1 unknown)
        man_eta: i32,
        last_outcome: PlanOutcome,
    }
}
