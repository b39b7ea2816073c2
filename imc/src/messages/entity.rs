//! Entity and logging messages: EntityState, EntityInfo, EntityList, LoggingControl, LogBookEntry.
//! Field order and types exactly as imc.md lists them; no behaviour beyond the wire layout.

imc_enum! {
    /// EntityState.state: the health of one entity.
    HealthState(u8) { BOOT = 0, NORMAL = 1, FAULT = 2, ERROR = 3, FAILURE = 4 }
}

imc_message! {
    /// Health of one entity (a task or device) of a system.
    EntityState = 1 {
        state: HealthState,
        /// Bitfield: [`EntityState::FLAG_HUMAN_INTERVENTION`].
        flags: u8,
        description: String,
    }
}

impl EntityState {
    /// `flags` bit: a human must intervene.
    pub const FLAG_HUMAN_INTERVENTION: u8 = 0x01;
}

imc_message! {
    /// Describes one entity (id, label, component and activation times).
    EntityInfo = 3 {
        id: u8,
        label: String,
        component: String,
        /// Activation time, s.
        act_time: u16,
        /// Deactivation time, s.
        deact_time: u16,
    }
}

imc_enum! {
    /// EntityList.op.
    EntityListOp(u8) { REPORT = 0, QUERY = 1, RELOAD = 2 }
}

imc_message! {
    /// The list of a system's entities, "Label=id;Label=id".
    EntityList = 5 {
        op: EntityListOp,
        list: String,
    }
}

imc_enum! {
    /// LoggingControl.op.
    LoggingOp(u8) {
        REQUEST_START = 0, STARTED = 1, REQUEST_STOP = 2, STOPPED = 3,
        REQUEST_CURRENT_NAME = 4, CURRENT_NAME = 5,
    }
}

imc_message! {
    /// Starts, stops and names logs; an LSF log begins with op STARTED.
    LoggingControl = 102 {
        op: LoggingOp,
        name: String,
    }
}

imc_enum! {
    /// LogBookEntry.type.
    LogBookType(u8) { INFO = 0, WARNING = 1, ERROR = 2, CRITICAL = 3, DEBUG = 4 }
}

imc_message! {
    /// A human-readable log book line.
    LogBookEntry = 103 {
        r#type: LogBookType,
        /// Time of the entry, s since 1970-01-01 UTC.
        htime: f64,
        context: String,
        text: String,
    }
}
