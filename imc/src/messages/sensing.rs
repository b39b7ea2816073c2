//! Navigation and sensing messages: EstimatedState, SonarData (+ BeamConfig), RemoteSensorInfo,
//! FuelLevel.
//! Field order and types exactly as imc.md lists them; no behaviour beyond the wire layout.

imc_message! {
    /// The navigation solution. Neptus draws the vehicle at lat/lon displaced by x, y.
    EstimatedState = 350 {
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// Height of the lat/lon reference, m.
        height: f32,
        /// North offset from lat/lon, m.
        x: f32,
        /// East offset from lat/lon, m.
        y: f32,
        /// Down offset from height, m.
        z: f32,
        /// Roll, rad.
        phi: f32,
        /// Pitch, rad.
        theta: f32,
        /// Yaw, rad.
        psi: f32,
        /// Body-frame surge, m/s.
        u: f32,
        /// Body-frame sway, m/s.
        v: f32,
        /// Body-frame heave, m/s.
        w: f32,
        /// Ground velocity north, m/s.
        vx: f32,
        /// Ground velocity east, m/s.
        vy: f32,
        /// Ground velocity down, m/s.
        vz: f32,
        /// Roll rate, rad/s.
        p: f32,
        /// Pitch rate, rad/s.
        q: f32,
        /// Yaw rate, rad/s.
        r: f32,
        /// Depth, m (< 0 invalid).
        depth: f32,
        /// Altitude above the bottom, m (< 0 invalid).
        alt: f32,
    }
}

imc_enum! {
    /// SonarData.type.
    SonarType(u8) { SIDESCAN = 0, ECHOSOUNDER = 1, MULTIBEAM = 2, PENCILBEAM = 3 }
}

imc_message! {
    /// Beam geometry of one sonar beam.
    BeamConfig = 283 {
        /// rad
        beam_width: f32,
        /// rad
        beam_height: f32,
    }
}

imc_message! {
    /// One sonar ping; Neptus MRA shows SIDESCAN pings as one array from -range to +range.
    SonarData = 276 {
        r#type: SonarType,
        /// Hz
        frequency: u32,
        /// m
        min_range: u16,
        /// m
        max_range: u16,
        bits_per_point: u8,
        scale_factor: f32,
        beam_config: Vec<BeamConfig>,
        data: Vec<u8>,
    }
}

imc_message! {
    /// A sensed object (e.g. a buoy) for the console's map.
    RemoteSensorInfo = 601 {
        id: String,
        sensor_class: String,
        /// WGS-84 latitude, rad.
        lat: f64,
        /// WGS-84 longitude, rad.
        lon: f64,
        /// m
        alt: f32,
        /// rad
        heading: f32,
        data: String,
    }
}

imc_message! {
    /// How much energy the vehicle has left; Neptus's systems list draws it as the fuel gauge.
    FuelLevel = 279 {
        /// Fuel (battery) level, percent.
        value: f32,
        /// Confidence in that estimate, percent.
        confidence: f32,
        /// Tuple list of operation modes and the hours left in each (`Motion=1.5`).
        opmodes: String,
    }
}
