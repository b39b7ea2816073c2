//! The vehicle's navigation sensors, each with its own rate, noise, bias and seeded random stream:
//! IMU/AHRS, compass, DVL, pressure depth, altimeter, GPS (surface only), leak and battery.
//! Faults silence a sensor or freeze its last reading.
//!
//! Sensors see the true state and turn it into readings; nothing here reaches the autonomy except
//! through `Hardware::poll`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::dynamics::VehicleState;
use super::faults::{sensor_index, FaultState, SENSOR_COUNT};
use hardware::pose::wrap_angle;
use hardware::{
    AltimeterReading, BatteryReading, CompassReading, DepthReading, DvlReading, GnssReceiver,
    GpsFix, ImuReading, LeakReading, SensorKind, SensorReading, Stamped,
};
use protocol::geo::LocalFrame;

/// Rates, noises and biases of the sensor suite. Rates from sam-system.md where given.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorParams {
    /// SAM's IMU: 20-50 Hz.
    pub imu_rate_hz: f64,
    /// Gyro white noise, rad/s.
    pub gyro_noise_radps: f64,
    /// Standard deviation of each gyro axis's constant bias, drawn once per run, rad/s.
    pub gyro_bias_std_radps: f64,
    /// Gyro bias random walk, rad/s per sqrt(s).
    pub gyro_bias_walk_radps: f64,
    pub accel_noise_mps2: f64,
    /// AHRS roll/pitch noise, rad.
    pub attitude_noise_rad: f64,
    pub compass_rate_hz: f64,
    pub compass_noise_rad: f64,
    /// Standard deviation of the compass's residual deviation (a constant bias), rad.
    pub compass_bias_std_rad: f64,
    /// SAM's DVL: 5 Hz.
    pub dvl_rate_hz: f64,
    pub dvl_noise_mps: f64,
    /// Standard deviation of the DVL's scale-factor error.
    pub dvl_scale_std: f64,
    /// Bottom lock only within this altitude range (SAM's DVL: 0.5-81 m).
    pub dvl_min_altitude_m: f64,
    pub dvl_max_altitude_m: f64,
    /// Chance that a DVL ping loses bottom lock even within range.
    pub dvl_dropout_probability: f64,
    /// The DVL's beams need water above them: a surfaced hull (centre about 0.08 m deep, in
    /// aerated water) has no bottom lock, so GPS and DVL never overlap (the harder case for
    /// the filter, which must carry the surface fix through the dive on its own).
    pub dvl_min_depth_m: f64,
    /// Beams lose the bottom beyond this pitch, rad.
    pub dvl_max_pitch_rad: f64,
    /// SAM's pressure sensor: 5 Hz.
    pub depth_rate_hz: f64,
    pub depth_noise_m: f64,
    /// Standard deviation of the pressure sensor's offset, m.
    pub depth_bias_std_m: f64,
    pub altimeter_rate_hz: f64,
    pub altimeter_noise_m: f64,
    pub altimeter_min_m: f64,
    pub altimeter_max_m: f64,
    /// SAM's GPS: 1 Hz, at the surface only.
    pub gps_rate_hz: f64,
    /// White noise of each horizontal axis, m.
    pub gps_noise_m: f64,
    /// Slowly wandering error (Gauss-Markov) of each axis, m, and its time constant.
    pub gps_wander_m: f64,
    pub gps_wander_time_s: f64,
    /// The antenna sits this far above the hull's centre; under water there is no fix.
    pub gps_antenna_height_m: f64,
    /// Time after the antenna clears the water before the first fix.
    pub gps_reacquire_s: f64,
    pub leak_rate_hz: f64,
    pub battery_rate_hz: f64,
    pub battery_voltage_noise_v: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            imu_rate_hz: 50.0,
            gyro_noise_radps: 0.002,
            gyro_bias_std_radps: 0.003,
            gyro_bias_walk_radps: 1e-5,
            accel_noise_mps2: 0.02,
            attitude_noise_rad: 0.003,
            compass_rate_hz: 10.0,
            compass_noise_rad: 1f64.to_radians(),
            compass_bias_std_rad: 1.5f64.to_radians(),
            dvl_rate_hz: 5.0,
            dvl_noise_mps: 0.01,
            dvl_scale_std: 0.003,
            dvl_min_altitude_m: 0.5,
            dvl_max_altitude_m: 81.0,
            dvl_dropout_probability: 0.02,
            dvl_min_depth_m: 0.2,
            dvl_max_pitch_rad: 0.5,
            depth_rate_hz: 5.0,
            depth_noise_m: 0.02,
            depth_bias_std_m: 0.03,
            altimeter_rate_hz: 5.0,
            altimeter_noise_m: 0.05,
            altimeter_min_m: 0.3,
            altimeter_max_m: 50.0,
            gps_rate_hz: 1.0,
            gps_noise_m: GnssReceiver::Standalone.white_noise_m(),
            gps_wander_m: GnssReceiver::Standalone.wander_m(),
            gps_wander_time_s: GnssReceiver::Standalone.wander_time_s(),
            gps_antenna_height_m: 0.15,
            gps_reacquire_s: 2.0,
            leak_rate_hz: 1.0,
            battery_rate_hz: 1.0,
            battery_voltage_noise_v: 0.02,
        }
    }
}

impl SensorParams {
    /// These parameters with the GPS of `receiver`.
    pub fn with_gnss(self, receiver: GnssReceiver) -> Self {
        SensorParams {
            gps_noise_m: receiver.white_noise_m(),
            gps_wander_m: receiver.wander_m(),
            gps_wander_time_s: receiver.wander_time_s(),
            ..self
        }
    }
}

/// Emits at a fixed rate: at phase, phase + period, ...
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    period_s: f64,
    phase_s: f64,
    next: u64,
}

impl Schedule {
    /// A schedule at `rate_hz` starting at `phase_s`.
    pub fn new(rate_hz: f64, phase_s: f64) -> Self {
        Schedule {
            period_s: 1.0 / rate_hz.max(1e-6),
            phase_s,
            next: 0,
        }
    }

    /// Whether a sample is due at `t_s`; if so the schedule moves past it.
    pub fn due(&mut self, t_s: f64) -> bool {
        let at = self.phase_s + self.next as f64 * self.period_s;
        if t_s + 1e-9 < at {
            return false;
        }
        self.next = ((t_s + 1e-9 - self.phase_s) / self.period_s)
            .floor()
            .max(0.0) as u64
            + 1;
        true
    }
}

/// The true quantities the sensors measure at one instant.
#[derive(Debug, Clone, Copy)]
pub struct SensorInputs<'a> {
    pub t_s: f64,
    pub state: &'a VehicleState,
    pub current_n_mps: f64,
    pub current_e_mps: f64,
    /// Vertical distance from the vehicle to the seabed.
    pub altitude_m: f64,
    pub battery_fraction: f64,
    pub battery_voltage_v: f64,
    pub frame: &'a LocalFrame,
}

/// All navigation sensors of one vehicle.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    params: SensorParams,
    rngs: Vec<ChaCha8Rng>,
    schedules: [Schedule; 8],
    gyro_bias_radps: [f64; 3],
    compass_bias_rad: f64,
    depth_bias_m: f64,
    dvl_scale: f64,
    gps_error_m: (f64, f64),
    antenna_dry_since_s: Option<f64>,
    last: Vec<Option<SensorReading>>,
}

/// The sensor kinds in schedule order (the sonar is scheduled by the world).
const SCHEDULED: [SensorKind; 8] = [
    SensorKind::Imu,
    SensorKind::Compass,
    SensorKind::Dvl,
    SensorKind::Depth,
    SensorKind::Altimeter,
    SensorKind::Gps,
    SensorKind::Leak,
    SensorKind::Battery,
];

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

impl SensorSuite {
    /// A suite whose biases and noise come from `seed` (one random stream per sensor).
    pub fn new(params: SensorParams, seed: u64) -> Self {
        let mut rngs: Vec<ChaCha8Rng> = (0..SENSOR_COUNT)
            .map(|k| {
                let mut r = ChaCha8Rng::seed_from_u64(seed);
                r.set_stream(k as u64 + 1);
                r
            })
            .collect();
        let imu = sensor_index(SensorKind::Imu);
        let gyro_bias_radps = [
            params.gyro_bias_std_radps * normal(&mut rngs[imu]),
            params.gyro_bias_std_radps * normal(&mut rngs[imu]),
            params.gyro_bias_std_radps * normal(&mut rngs[imu]),
        ];
        let compass_bias_rad =
            params.compass_bias_std_rad * normal(&mut rngs[sensor_index(SensorKind::Compass)]);
        let depth_bias_m =
            params.depth_bias_std_m * normal(&mut rngs[sensor_index(SensorKind::Depth)]);
        let dvl_scale =
            1.0 + params.dvl_scale_std * normal(&mut rngs[sensor_index(SensorKind::Dvl)]);
        let gps = sensor_index(SensorKind::Gps);
        let gps_error_m = (
            params.gps_wander_m * normal(&mut rngs[gps]),
            params.gps_wander_m * normal(&mut rngs[gps]),
        );
        // Sensors are staggered by whole 10 ms ticks so they do not all fire at once.
        let rates = [
            params.imu_rate_hz,
            params.compass_rate_hz,
            params.dvl_rate_hz,
            params.depth_rate_hz,
            params.altimeter_rate_hz,
            params.gps_rate_hz,
            params.leak_rate_hz,
            params.battery_rate_hz,
        ];
        let schedules = std::array::from_fn(|i| Schedule::new(rates[i], 0.01 * i as f64));
        SensorSuite {
            params,
            rngs,
            schedules,
            gyro_bias_radps,
            compass_bias_rad,
            depth_bias_m,
            dvl_scale,
            gps_error_m,
            antenna_dry_since_s: None,
            last: vec![None; SENSOR_COUNT],
        }
    }

    /// The gyro's current bias, rad/s (truth for tests and the harness).
    pub fn gyro_bias_radps(&self) -> [f64; 3] {
        self.gyro_bias_radps
    }

    /// Whether the GPS antenna is out of the water (GPS possible).
    pub fn antenna_dry(&self, depth_m: f64) -> bool {
        depth_m < self.params.gps_antenna_height_m
    }

    /// Produce every reading due at `inp.t_s` into `out`, after the faults in force.
    pub fn sample(
        &mut self,
        inp: &SensorInputs<'_>,
        faults: &FaultState,
        out: &mut Vec<Stamped<SensorReading>>,
    ) {
        let t = inp.t_s;
        if self.antenna_dry(inp.state.depth_m) {
            self.antenna_dry_since_s.get_or_insert(t);
        } else {
            self.antenna_dry_since_s = None;
        }
        for (i, kind) in SCHEDULED.iter().enumerate() {
            if self.schedules[i].due(t) {
                let reading = self.measure(*kind, inp, faults);
                self.emit(t, *kind, reading, faults, out);
            }
        }
    }

    /// Pass a reading (or its absence) through the faults: a dropped sensor says nothing; a stuck
    /// one repeats what it last said.
    pub fn emit(
        &mut self,
        t_s: f64,
        kind: SensorKind,
        reading: Option<SensorReading>,
        faults: &FaultState,
        out: &mut Vec<Stamped<SensorReading>>,
    ) {
        let idx = sensor_index(kind);
        if faults.is_dropped(kind) {
            return;
        }
        if faults.is_stuck(kind) {
            if let Some(last) = &self.last[idx] {
                out.push(Stamped {
                    t_s,
                    reading: last.clone(),
                });
            }
            return;
        }
        if let Some(r) = reading {
            self.last[idx] = Some(r.clone());
            out.push(Stamped { t_s, reading: r });
        }
    }

    fn measure(
        &mut self,
        kind: SensorKind,
        inp: &SensorInputs<'_>,
        faults: &FaultState,
    ) -> Option<SensorReading> {
        let p = &self.params;
        let s = inp.state;
        let rng = &mut self.rngs[sensor_index(kind)];
        match kind {
            SensorKind::Imu => {
                let dt = 1.0 / p.imu_rate_hz;
                for b in &mut self.gyro_bias_radps {
                    *b += p.gyro_bias_walk_radps * dt.sqrt() * normal(rng);
                }
                let rates = [0.0, s.q_radps, s.r_radps];
                let gyro = std::array::from_fn(|i| {
                    rates[i] + self.gyro_bias_radps[i] + p.gyro_noise_radps * normal(rng)
                });
                let accel = std::array::from_fn(|i| {
                    s.specific_force_mps2[i] + p.accel_noise_mps2 * normal(rng)
                });
                Some(SensorReading::Imu(ImuReading {
                    gyro_radps: gyro,
                    accel_mps2: accel,
                    roll_rad: p.attitude_noise_rad * normal(rng),
                    pitch_rad: s.pitch_rad + p.attitude_noise_rad * normal(rng),
                }))
            }
            SensorKind::Compass => {
                let h = s.heading_rad + self.compass_bias_rad + p.compass_noise_rad * normal(rng);
                Some(SensorReading::Compass(CompassReading {
                    heading_rad: wrap_angle(h),
                }))
            }
            SensorKind::Dvl => {
                let lost = rng.random::<f64>() < p.dvl_dropout_probability;
                let noise: [f64; 3] = std::array::from_fn(|_| p.dvl_noise_mps * normal(rng));
                let alt_noise = 0.02 * normal(rng);
                let locked = !lost
                    && inp.altitude_m >= p.dvl_min_altitude_m
                    && inp.altitude_m <= p.dvl_max_altitude_m
                    && s.depth_m >= p.dvl_min_depth_m
                    && s.pitch_rad.abs() <= p.dvl_max_pitch_rad;
                if !locked {
                    return None;
                }
                let v = s.ground_velocity_body(inp.current_n_mps, inp.current_e_mps);
                Some(SensorReading::Dvl(DvlReading {
                    velocity_mps: std::array::from_fn(|i| v[i] * self.dvl_scale + noise[i]),
                    altitude_m: inp.altitude_m + alt_noise,
                }))
            }
            SensorKind::Depth => {
                let d = s.depth_m + self.depth_bias_m + p.depth_noise_m * normal(rng);
                Some(SensorReading::Depth(DepthReading { depth_m: d }))
            }
            SensorKind::Altimeter => {
                let a = inp.altitude_m + p.altimeter_noise_m * normal(rng);
                let valid =
                    inp.altitude_m >= p.altimeter_min_m && inp.altitude_m <= p.altimeter_max_m;
                valid.then_some(SensorReading::Altimeter(AltimeterReading { altitude_m: a }))
            }
            SensorKind::Gps => {
                let decay = (-1.0 / (p.gps_rate_hz * p.gps_wander_time_s)).exp();
                let kick = p.gps_wander_m * (1.0 - decay * decay).sqrt();
                self.gps_error_m.0 = self.gps_error_m.0 * decay + kick * normal(rng);
                self.gps_error_m.1 = self.gps_error_m.1 * decay + kick * normal(rng);
                let (wn, we) = (p.gps_noise_m * normal(rng), p.gps_noise_m * normal(rng));
                let fixed = self
                    .antenna_dry_since_s
                    .is_some_and(|since| inp.t_s - since >= p.gps_reacquire_s);
                if !fixed {
                    return None;
                }
                let (lat, lon) = inp.frame.to_geo(
                    s.north_m + self.gps_error_m.0 + wn,
                    s.east_m + self.gps_error_m.1 + we,
                );
                let std_m = p.gps_noise_m.hypot(p.gps_wander_m);
                Some(SensorReading::Gps(GpsFix { lat, lon, std_m }))
            }
            SensorKind::Leak => Some(SensorReading::Leak(LeakReading { leak: faults.leak })),
            SensorKind::Battery => Some(SensorReading::Battery(BatteryReading {
                fraction: inp.battery_fraction.clamp(0.0, 1.0),
                voltage_v: inp.battery_voltage_v + p.battery_voltage_noise_v * normal(rng),
            })),
            SensorKind::Sonar => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_fire_at_their_rate_on_a_10_ms_clock() {
        let mut s = Schedule::new(5.0, 0.02);
        let fired: Vec<u64> = (0..1000u64).filter(|&k| s.due(k as f64 * 0.01)).collect();
        assert_eq!(fired.len(), 50);
        assert_eq!(fired[0], 2);
        assert!(fired.windows(2).all(|w| w[1] - w[0] == 20));
        let mut fifteen = Schedule::new(15.0, 0.0);
        assert_eq!(
            (0..1000u64)
                .filter(|&k| fifteen.due(k as f64 * 0.01))
                .count(),
            150
        );
    }
}
