//! Device messages a plan's actions may carry: PowerChannelControl (switch a power channel) and
//! LblConfig with its LblBeacons (acoustic beacons for LBL navigation).
//! Field order and types as IMC.xml (5.4.31) lists them; no behaviour beyond the wire layout.

imc_enum! {
    /// PowerChannelControl.op.
    PowerChannelOp(u8) {
        TURN_OFF = 0, TURN_ON = 1, TOGGLE = 2, SCHED_ON = 3, SCHED_OFF = 4, SCHED_RESET = 5,
        SAVE = 6, RESTART = 7,
    }
}

imc_message! {
    /// Switch the power channel `name` (now, or at `sched_time` for the SCHED ops).
    PowerChannelControl = 309 {
        name: String,
        op: PowerChannelOp,
        /// s since 1970-01-01 UTC
        sched_time: f64,
    }
}

imc_message! {
    /// One LBL beacon: where it is and how to talk to it.
    LblBeacon = 202 {
        beacon: String,
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m
        depth: f32,
        query_channel: u8,
        reply_channel: u8,
        /// ms
        transponder_delay: u8,
    }
}

imc_enum! {
    /// LblConfig.op.
    LblConfigOp(u8) { SET_CFG = 0, GET_CFG = 1, CUR_CFG = 2 }
}

imc_message! {
    /// The LBL beacons a vehicle navigates with.
    LblConfig = 203 {
        op: LblConfigOp,
        beacons: Vec<LblBeacon>,
    }
}
