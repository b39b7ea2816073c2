//! The one boundary between Kelpie's autonomy and a vehicle's hardware: sensor readings out,
//! actuator commands in, and the pose type both sides of it speak ([`pose`]).
//!
//! The simulator (the `sim` crate) implements [`Hardware`]; a driver for a real vehicle would
//! implement the same trait. The autonomy (the `autonomy` crate) depends on this crate and never on
//! the simulator: no ground truth crosses this trait. This crate knows nothing of either side:
//! plain types, no IO, no clock.

pub mod pose;

/// SAM's thrust-vector limit, +-7 deg (sam-system.md).
pub const THRUST_VECTOR_LIMIT_RAD: f64 = 0.12;
/// SAM's propeller speed limit (about 1500-2000 rpm; 2.5 m/s at 1525 rpm).
pub const RPM_LIMIT: f64 = 2000.0;

/// Which side of the vehicle a sidescan channel looks to.
pub use protocol::Side;

/// Body angular rates and attitude from the IMU/AHRS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// Body rates p, q, r (roll, pitch, yaw rate) in rad/s, including the gyro's bias.
    pub gyro_radps: [f64; 3],
    /// Specific force in the body frame, m/s^2.
    pub accel_mps2: [f64; 3],
    /// Roll and pitch from the AHRS's gravity reference, rad.
    pub roll_rad: f64,
    pub pitch_rad: f64,
}

/// Magnetic compass, corrected to true north.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompassReading {
    /// Heading clockwise from north, rad, in [-pi, pi).
    pub heading_rad: f64,
}

/// Doppler velocity log: velocity over the ground in the body frame while bottom-locked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DvlReading {
    /// Body-frame velocity u (forward), v (starboard), w (down), m/s.
    pub velocity_mps: [f64; 3],
    /// Range to the bottom along the vertical, m.
    pub altitude_m: f64,
}

/// Pressure sensor converted to depth below the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthReading {
    pub depth_m: f64,
}

/// Echo-sounder altitude above the seabed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AltimeterReading {
    pub altitude_m: f64,
}

/// A GPS fix; only available with the antenna at the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    pub lat: f64,
    pub lon: f64,
    /// One-sigma horizontal accuracy the receiver reports, m.
    pub std_m: f64,
}

/// The class of GNSS receiver a vehicle carries, which sets how good its surface fixes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GnssReceiver {
    /// A single-frequency receiver on its own (SAM's class): white noise and a slow wander of
    /// about 1.5 m per axis each.
    #[default]
    Standalone,
    /// A receiver with RTK corrections from a base on shore, relayed over the radio link while
    /// the vehicle is at the surface: centimetres (a fixed solution).
    Rtk,
}

impl GnssReceiver {
    /// White noise of each horizontal axis, m.
    pub const fn white_noise_m(self) -> f64 {
        match self {
            GnssReceiver::Standalone => 1.5,
            GnssReceiver::Rtk => 0.02,
        }
    }

    /// Sigma of the slowly wandering error of each axis (multipath, atmosphere), m.
    pub const fn wander_m(self) -> f64 {
        match self {
            GnssReceiver::Standalone => 1.5,
            GnssReceiver::Rtk => 0.02,
        }
    }

    /// Correlation time of that wander, s (about a minute, assumed typical).
    pub const fn wander_time_s(self) -> f64 {
        60.0
    }
}

/// Water-ingress sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeakReading {
    pub leak: bool,
}

/// Battery state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryReading {
    /// Remaining charge, 0-1.
    pub fraction: f64,
    pub voltage_v: f64,
}

/// One sidescan ping of one side: intensity per sample, index 0 nearest the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct SonarPing {
    pub side: Side,
    /// Slant range covered by the samples, m.
    pub range_m: f64,
    pub samples: Vec<f32>,
}

impl SonarPing {
    /// Slant range per sample, m (taken from the sonar's own range and sample count).
    pub fn resolution_m(&self) -> f64 {
        if self.samples.is_empty() {
            0.0
        } else {
            self.range_m / self.samples.len() as f64
        }
    }
}

/// Any sensor's output.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorReading {
    Imu(ImuReading),
    Compass(CompassReading),
    Dvl(DvlReading),
    Depth(DepthReading),
    Altimeter(AltimeterReading),
    Gps(GpsFix),
    Leak(LeakReading),
    Battery(BatteryReading),
    Sonar(SonarPing),
}

impl SensorReading {
    /// The sensor this reading came from.
    pub fn sensor(&self) -> SensorKind {
        match self {
            SensorReading::Imu(_) => SensorKind::Imu,
            SensorReading::Compass(_) => SensorKind::Compass,
            SensorReading::Dvl(_) => SensorKind::Dvl,
            SensorReading::Depth(_) => SensorKind::Depth,
            SensorReading::Altimeter(_) => SensorKind::Altimeter,
            SensorReading::Gps(_) => SensorKind::Gps,
            SensorReading::Leak(_) => SensorKind::Leak,
            SensorReading::Battery(_) => SensorKind::Battery,
            SensorReading::Sonar(_) => SensorKind::Sonar,
        }
    }
}

/// The vehicle's sensors, for watchdogs and fault injection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SensorKind {
    Imu,
    Compass,
    Dvl,
    Depth,
    Altimeter,
    Gps,
    Leak,
    Battery,
    Sonar,
}

/// A reading stamped with the vehicle-clock time it was taken, seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<T> {
    pub t_s: f64,
    pub reading: T,
}

/// Actuator set-points, all within the vehicle's limits (the controllers saturate them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorCommand {
    /// Propeller speed, both counter-rotating propellers, rpm (negative = astern).
    pub rpm: f64,
    /// Thrust-vector angle about the vertical axis (positive turns to starboard), rad.
    pub thrust_yaw_rad: f64,
    /// Thrust-vector angle about the lateral axis (positive pitches the nose down), rad.
    pub thrust_pitch_rad: f64,
    /// Variable buoyancy system fill: 0 = most buoyant, 1 = heaviest, 0.5 = neutral.
    pub vbs_fraction: f64,
    /// Whether the sidescan sonar should ping.
    pub sonar_on: bool,
}

impl ActuatorCommand {
    /// Everything off and buoyant: what emergency surfacing commands.
    pub const SURFACE: ActuatorCommand = ActuatorCommand {
        rpm: 0.0,
        thrust_yaw_rad: 0.0,
        thrust_pitch_rad: 0.0,
        vbs_fraction: 0.0,
        sonar_on: false,
    };
    /// Propeller off, neutral buoyancy.
    pub const IDLE: ActuatorCommand = ActuatorCommand {
        rpm: 0.0,
        thrust_yaw_rad: 0.0,
        thrust_pitch_rad: 0.0,
        vbs_fraction: 0.5,
        sonar_on: false,
    };
}

/// A vehicle's hardware as the autonomy sees it.
pub trait Hardware {
    /// Move every reading produced since the last call into `out`, oldest first.
    fn poll(&mut self, out: &mut Vec<Stamped<SensorReading>>);
    /// Apply actuator set-points; they hold until the next call.
    fn actuate(&mut self, command: &ActuatorCommand);
    /// The vehicle clock, seconds.
    fn now_s(&self) -> f64;
}
