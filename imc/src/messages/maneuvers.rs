//! Maneuver messages: Goto, FollowPath (+ PathPoint), StationKeeping, VehicleState.
//! Field order and types exactly as imc.md lists them; no behaviour beyond the wire layout.

imc_enum! {
    /// Units of a maneuver's `z`.
    ZUnits(u8) { NONE = 0, DEPTH = 1, ALTITUDE = 2, HEIGHT = 3 }
}

imc_enum! {
    /// Units of a maneuver's `speed`.
    SpeedUnits(u8) { METERS_PS = 0, RPM = 1, PERCENTAGE = 2 }
}

imc_message! {
    /// Go to a point.
    Goto = 450 {
        /// s
        timeout: u16,
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m, in `z_units`.
        z: f32,
        z_units: ZUnits,
        speed: f32,
        speed_units: SpeedUnits,
        /// rad (-1 unused)
        roll: f64,
        /// rad (-1 unused)
        pitch: f64,
        /// rad (-1 unused)
        yaw: f64,
        custom: String,
    }
}

imc_message! {
    /// A point of a FollowPath, offset from its start.
    PathPoint = 458 {
        /// North, m.
        x: f32,
        /// East, m.
        y: f32,
        /// Down, m.
        z: f32,
    }
}

imc_message! {
    /// Follow a path of points relative to lat/lon.
    FollowPath = 457 {
        /// s
        timeout: u16,
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m
        z: f32,
        z_units: ZUnits,
        speed: f32,
        speed_units: SpeedUnits,
        points: Vec<PathPoint>,
        custom: String,
    }
}

imc_message! {
    /// Hold position within a radius.
    StationKeeping = 461 {
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m
        z: f32,
        z_units: ZUnits,
        /// m
        radius: f32,
        /// s (0 unlimited)
        duration: u16,
        speed: f32,
        speed_units: SpeedUnits,
        custom: String,
    }
}

imc_enum! {
    /// VehicleState.op_mode.
    OpMode(u8) { SERVICE = 0, CALIBRATION = 1, ERROR = 2, MANEUVER = 3, EXTERNAL = 4, BOOT = 5 }
}

imc_message! {
    /// The vehicle's operating mode and current maneuver.
    VehicleState = 500 {
        op_mode: OpMode,
        error_count: u8,
        error_ents: String,
        maneuver_type: u16,
        /// s since 1970-01-01 UTC
        maneuver_stime: f64,
        /// s (65535 unknown)
        maneuver_eta: u16,
        /// Bitfield of active control loops.
        control_loops: u32,
        /// Bitfield: [`VehicleState::FLAG_MANEUVER_DONE`].
        flags: u8,
        last_error: String,
        /// s since 1970-01-01 UTC
        last_error_time: f64,
    }
}

impl VehicleState {
    /// `flags` bit: the current maneuver is done.
    pub const FLAG_MANEUVER_DONE: u8 = 0x01;
    /// `maneuver_eta` when unknown.
    pub const ETA_UNKNOWN: u16 = 65535;
}
