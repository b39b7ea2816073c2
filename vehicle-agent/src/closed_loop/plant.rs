//! A small SAM-like vehicle plant with noisy sensors, for exercising navigation and control
//! until the full simulator (`sim::SimWorld`) is available. It is a test plant, not the sea:
//! surge with quadratic drag, yaw and pitch from the thrust vector, buoyancy, a uniform current.
//! Its truth is for evaluation only; the autonomy sees it only through [`Hardware`].

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use hardware::pose::{wrap_angle, PoseEstimate};
use hardware::{
    ActuatorCommand, CompassReading, DepthReading, DvlReading, GpsFix, Hardware, ImuReading,
    SensorReading, Stamped, RPM_LIMIT, THRUST_VECTOR_LIMIT_RAD,
};
use protocol::geo::LocalFrame;

/// Integration step of the plant, s.
pub const PLANT_DT_S: f64 = 0.005;
/// Surge mass including added mass, kg (SAM 15.4 kg dry).
const MASS_SURGE_KG: f64 = 20.0;
/// Quadratic surge drag, N/(m/s)^2; with [`THRUST_PER_RPM2`] it gives 2.5 m/s at 1525 rpm.
const DRAG_UU: f64 = 10.0;
/// Thrust coefficient, N/rpm^2: thrust = k rpm|rpm|, so speed is proportional to rpm.
const THRUST_PER_RPM2: f64 = DRAG_UU * (2.5 / 1525.0) * (2.5 / 1525.0);
/// Lever arm from the thrust vector to the centre of gravity, m.
const THRUST_ARM_M: f64 = 0.6;
/// Yaw and pitch inertia including added inertia, kg m^2.
const INERTIA_KGM2: f64 = 3.0;
/// Yaw/pitch damping grows with speed: N s = DAMP_PER_MPS * u + DAMP_STILL.
const DAMP_PER_MPS: f64 = 2.4;
const DAMP_STILL: f64 = 0.5;
/// Pitch restoring moment of the centre of gravity below buoyancy, N m (W * BG, BG ~ 1 cm).
const RESTORING_NM: f64 = 1.5;
/// Sway relaxation time of the water-relative sideways velocity, s.
const SWAY_TAU_S: f64 = 0.5;
/// Heave damping, N/(m/s), and the VBS's force from empty to full, N (+-2 N about neutral).
const HEAVE_DAMP: f64 = 20.0;
const VBS_FORCE_RANGE_N: f64 = 4.0;
/// The hull floats this much when the VBS is neutral, N (the autopilot's trim must find it).
const NET_BUOYANCY_N: f64 = 0.4;
/// Depth within which the GPS antenna is out of the water, m.
const GPS_DEPTH_M: f64 = 0.2;
/// Sensor periods in plant steps, at SAM-like rates (sam-system.md).
const IMU_EVERY: u64 = 4; // 50 Hz at 5 ms
const COMPASS_EVERY: u64 = 20; // 10 Hz
const DVL_EVERY: u64 = 40; // 5 Hz
const DEPTH_EVERY: u64 = 40; // 5 Hz
const GPS_EVERY: u64 = 200; // 1 Hz

/// The plant's set-up.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    pub origin: LocalFrame,
    /// Uniform water current (north, east), m/s.
    pub current_ne_mps: (f64, f64),
    /// Start pose.
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    pub heading_rad: f64,
    /// Water depth (for the DVL's altitude), m.
    pub seafloor_m: f64,
    /// Sensor noise (one sigma).
    pub gyro_std_radps: f64,
    pub gyro_bias_std_radps: f64,
    pub attitude_std_rad: f64,
    pub compass_std_rad: f64,
    pub dvl_std_mps: f64,
    pub depth_std_m: f64,
    pub gps_std_m: f64,
    /// Whether the DVL delivers.
    pub dvl_on: bool,
}

impl Default for PlantConfig {
    fn default() -> Self {
        Self {
            origin: LocalFrame::new(58.249721, 11.44624),
            current_ne_mps: (0.0, 0.0),
            north_m: 0.0,
            east_m: 0.0,
            depth_m: 0.0,
            heading_rad: 0.0,
            seafloor_m: 15.0,
            gyro_std_radps: 0.005,
            gyro_bias_std_radps: 0.003,
            attitude_std_rad: 0.002,
            compass_std_rad: 0.02,
            dvl_std_mps: 0.01,
            depth_std_m: 0.02,
            gps_std_m: 1.0,
            dvl_on: true,
        }
    }
}

/// A SAM-like vehicle in a uniform current, with sensors at SAM's rates.
#[derive(Debug, Clone)]
pub struct TestPlant {
    pub config: PlantConfig,
    rng: ChaCha8Rng,
    tick: u64,
    north_m: f64,
    east_m: f64,
    depth_m: f64,
    heading_rad: f64,
    pitch_rad: f64,
    /// Water-relative body velocity, m/s.
    u_mps: f64,
    v_mps: f64,
    w_mps: f64,
    r_radps: f64,
    q_radps: f64,
    gyro_bias_radps: f64,
    command: ActuatorCommand,
    queue: Vec<Stamped<SensorReading>>,
}

impl TestPlant {
    /// A plant at rest at the configured pose; `seed` fixes the sensor noise and gyro bias.
    pub fn new(config: PlantConfig, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let gyro_bias_radps = gauss(&mut rng, config.gyro_bias_std_radps);
        Self {
            rng,
            tick: 0,
            north_m: config.north_m,
            east_m: config.east_m,
            depth_m: config.depth_m,
            heading_rad: config.heading_rad,
            pitch_rad: 0.0,
            u_mps: 0.0,
            v_mps: 0.0,
            w_mps: 0.0,
            r_radps: 0.0,
            q_radps: 0.0,
            gyro_bias_radps,
            command: ActuatorCommand::IDLE,
            queue: Vec::new(),
            config,
        }
    }

    /// Time of the plant, s.
    pub fn time_s(&self) -> f64 {
        self.tick as f64 * PLANT_DT_S
    }

    /// The true state, for evaluation only (velocities over ground in the body frame).
    pub fn truth(&self) -> PoseEstimate {
        let (u, v, w) = self.ground_body_velocity();
        PoseEstimate {
            t_s: self.time_s(),
            north_m: self.north_m,
            east_m: self.east_m,
            depth_m: self.depth_m,
            heading_rad: self.heading_rad,
            pitch_rad: self.pitch_rad,
            roll_rad: 0.0,
            u_mps: u,
            v_mps: v,
            w_mps: w,
            yaw_rate_radps: self.r_radps,
            altitude_m: Some(self.config.seafloor_m - self.depth_m),
            cov_ne_m2: [[0.0; 2]; 2],
            heading_var_rad2: 0.0,
        }
    }

    /// Velocity over ground in NED, m/s.
    fn ground_ned_velocity(&self) -> (f64, f64, f64) {
        let (st, ct) = self.pitch_rad.sin_cos();
        let (sp, cp) = self.heading_rad.sin_cos();
        let level_u = ct * self.u_mps + st * self.w_mps;
        let down = -st * self.u_mps + ct * self.w_mps;
        (
            cp * level_u - sp * self.v_mps + self.config.current_ne_mps.0,
            sp * level_u + cp * self.v_mps + self.config.current_ne_mps.1,
            down,
        )
    }

    fn ground_body_velocity(&self) -> (f64, f64, f64) {
        let (vn, ve, vd) = self.ground_ned_velocity();
        let (st, ct) = self.pitch_rad.sin_cos();
        let (sp, cp) = self.heading_rad.sin_cos();
        let level_u = cp * vn + sp * ve;
        let v = -sp * vn + cp * ve;
        (ct * level_u - st * vd, v, st * level_u + ct * vd)
    }

    /// Advance the plant by `dt_s` (in steps of [`PLANT_DT_S`]) and queue the sensor readings.
    pub fn step(&mut self, dt_s: f64) {
        let steps = (dt_s / PLANT_DT_S).round().max(0.0) as u64;
        for _ in 0..steps {
            self.integrate(PLANT_DT_S);
            self.tick += 1;
            self.sample();
        }
    }

    fn integrate(&mut self, dt: f64) {
        let c = self.command;
        let thrust = THRUST_PER_RPM2 * c.rpm * c.rpm.abs();
        let (dy, dp) = (c.thrust_yaw_rad, c.thrust_pitch_rad);
        let u_dot =
            (thrust * dy.cos() * dp.cos() - DRAG_UU * self.u_mps * self.u_mps.abs() - self.u_mps)
                / MASS_SURGE_KG;
        let damp = DAMP_PER_MPS * self.u_mps.abs() + DAMP_STILL;
        let r_dot = (thrust * dy.sin() * THRUST_ARM_M - damp * self.r_radps) / INERTIA_KGM2;
        let q_dot = (-thrust * dp.sin() * THRUST_ARM_M
            - damp * self.q_radps
            - RESTORING_NM * self.pitch_rad.sin())
            / INERTIA_KGM2;
        let down_force = (c.vbs_fraction - 0.5) * VBS_FORCE_RANGE_N - NET_BUOYANCY_N;
        let w_dot = (down_force - HEAVE_DAMP * self.w_mps) / MASS_SURGE_KG;
        let v_dot = -self.v_mps / SWAY_TAU_S;
        let (vn, ve, vd) = self.ground_ned_velocity();
        self.north_m += vn * dt;
        self.east_m += ve * dt;
        self.depth_m += vd * dt;
        self.heading_rad =
            wrap_angle(self.heading_rad + self.r_radps / self.pitch_rad.cos().max(0.1) * dt);
        self.pitch_rad += self.q_radps * dt;
        self.u_mps += u_dot * dt;
        self.v_mps += v_dot * dt;
        self.w_mps += w_dot * dt;
        self.r_radps += r_dot * dt;
        self.q_radps += q_dot * dt;
        if self.depth_m < 0.0 {
            self.depth_m = 0.0;
            self.w_mps = self.w_mps.max(0.0);
        }
    }

    fn sample(&mut self) {
        let t_s = self.time_s();
        let cfg = self.config.clone();
        let rng = &mut self.rng;
        let mut out = Vec::new();
        if due(self.tick, IMU_EVERY) {
            out.push(SensorReading::Imu(ImuReading {
                gyro_radps: [
                    gauss(rng, cfg.gyro_std_radps),
                    self.q_radps + gauss(rng, cfg.gyro_std_radps),
                    self.r_radps + self.gyro_bias_radps + gauss(rng, cfg.gyro_std_radps),
                ],
                accel_mps2: [0.0, 0.0, -9.81],
                roll_rad: gauss(rng, cfg.attitude_std_rad),
                pitch_rad: self.pitch_rad + gauss(rng, cfg.attitude_std_rad),
            }));
        }
        if due(self.tick, COMPASS_EVERY) {
            out.push(SensorReading::Compass(CompassReading {
                heading_rad: wrap_angle(self.heading_rad + gauss(rng, cfg.compass_std_rad)),
            }));
        }
        if due(self.tick, DVL_EVERY) && cfg.dvl_on {
            let (u, v, w) = self.ground_body_velocity();
            let rng = &mut self.rng;
            out.push(SensorReading::Dvl(DvlReading {
                velocity_mps: [
                    u + gauss(rng, cfg.dvl_std_mps),
                    v + gauss(rng, cfg.dvl_std_mps),
                    w + gauss(rng, cfg.dvl_std_mps),
                ],
                altitude_m: cfg.seafloor_m - self.depth_m,
            }));
        }
        let rng = &mut self.rng;
        if due(self.tick, DEPTH_EVERY) {
            out.push(SensorReading::Depth(DepthReading {
                depth_m: self.depth_m + gauss(rng, cfg.depth_std_m),
            }));
        }
        if due(self.tick, GPS_EVERY) && self.depth_m < GPS_DEPTH_M {
            let n = self.north_m + gauss(rng, cfg.gps_std_m);
            let e = self.east_m + gauss(rng, cfg.gps_std_m);
            let (lat, lon) = cfg.origin.to_geo(n, e);
            out.push(SensorReading::Gps(GpsFix {
                lat,
                lon,
                std_m: cfg.gps_std_m,
            }));
        }
        self.queue
            .extend(out.into_iter().map(|reading| Stamped { t_s, reading }));
    }
}

fn gauss(rng: &mut ChaCha8Rng, std: f64) -> f64 {
    match Normal::new(0.0, std.abs()) {
        Ok(d) => d.sample(rng),
        Err(_) => 0.0,
    }
}

impl Hardware for TestPlant {
    fn poll(&mut self, out: &mut Vec<Stamped<SensorReading>>) {
        out.append(&mut self.queue);
    }

    fn actuate(&mut self, command: &ActuatorCommand) {
        let finite = |v: f64, fallback: f64| if v.is_finite() { v } else { fallback };
        self.command = ActuatorCommand {
            rpm: finite(command.rpm, 0.0).clamp(-RPM_LIMIT, RPM_LIMIT),
            thrust_yaw_rad: finite(command.thrust_yaw_rad, 0.0)
                .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
            thrust_pitch_rad: finite(command.thrust_pitch_rad, 0.0)
                .clamp(-THRUST_VECTOR_LIMIT_RAD, THRUST_VECTOR_LIMIT_RAD),
            vbs_fraction: finite(command.vbs_fraction, 0.5).clamp(0.0, 1.0),
            sonar_on: command.sonar_on,
        };
    }

    fn now_s(&self) -> f64 {
        self.time_s()
    }
}

/// Whether a sensor sampling every `every` plant steps delivers at step `tick`.
fn due(tick: u64, every: u64) -> bool {
    tick.checked_rem(every) == Some(0)
}
