//! Link-level messages: Heartbeat, Announce, TextMessage, Abort.
//! Field order and types exactly as imc.md lists them; no behaviour beyond the wire layout.

imc_message! {
    /// Keep-alive; Neptus sends one a second to each vehicle.
    Heartbeat = 150 {}
}

imc_enum! {
    /// Announce.sys_type.
    SystemType(u8) {
        CCU = 0, HUMANSENSOR = 1, UUV = 2, USV = 3, UAV = 4, UGV = 5,
        STATICSENSOR = 6, MOBILESENSOR = 7, WSN = 8,
    }
}

imc_message! {
    /// Discovery: who a system is, where, and the `services` URIs it listens on.
    Announce = 151 {
        sys_name: String,
        sys_type: SystemType,
        /// Owner system address (0xFFFF none).
        owner: u16,
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// Height above the WGS-84 ellipsoid, m.
        height: f32,
        /// ';'-separated URIs, e.g. `imc+udp://127.0.0.1:6002/`.
        services: String,
    }
}

imc_message! {
    /// Free text between systems (DUNE resumes plans through `resume <plan_id> <man_id>`).
    TextMessage = 160 {
        origin: String,
        text: String,
    }
}

imc_message! {
    /// Stop everything now.
    Abort = 550 {}
}

imc_enum! {
    /// RemoteActionsRequest.op.
    RemoteActionsOp(u8) { REPORT = 0, QUERY = 1, REGISTER = 2 }
}

imc_message! {
    /// A console's question for the remote-control actions a vehicle offers (op QUERY, no
    /// actions) and the vehicle's answer (op REPORT, `actions` a tuple list `Name=Type;...`).
    /// Neptus asks every system every 30 s.
    RemoteActionsRequest = 304 {
        op: RemoteActionsOp,
        actions: String,
    }
}
