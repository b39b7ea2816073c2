//! `SimWorld`: the whole simulated world behind the `Hardware` trait. A fixed 10 ms physics step
//! advances the vehicle, the battery, the faults and every sensor (each at its own rate) into a
//! buffer that `poll` drains.
//!
//! Time is simulated only (no clock, no thread); the same scenario and seed give a bit-identical
//! run. Ground truth leaves only through `truth()`, for the evaluation harness.

use super::dynamics::{clamp_command, Surroundings, VehicleParams, VehicleState};
use super::environment::Environment;
use super::farm::Farm;
use super::faults::{apply_farm_faults, FaultState};
use super::scenario::Scenario;
use super::sensors::{Schedule, SensorInputs, SensorParams, SensorSuite};
use super::sonar::calibrated::CalibratedParams;
use super::sonar::{PingGeometry, Sidescan, SonarParams};
use super::truth::Truth;
use hardware::pose::PoseEstimate;
use hardware::{ActuatorCommand, Hardware, SensorKind, SensorReading, Side, SonarPing, Stamped};
use protocol::geo::LocalFrame;

/// The fixed physics step, s. Results do not depend on the caller's `dt`.
pub const PHYSICS_STEP_S: f64 = 0.01;
/// Usable battery energy, Wh (assumed: a small AUV's Li-ion pack, several hours at cruise).
pub const BATTERY_CAPACITY_WH: f64 = 500.0;
/// Electronics, computers and sensors, W (assumed).
pub const HOTEL_POWER_W: f64 = 15.0;
/// The sidescan while pinging, W (assumed).
pub const SONAR_POWER_W: f64 = 8.0;
/// Propeller and motor efficiency, shaft-to-water (assumed).
pub const PROPULSION_EFFICIENCY: f64 = 0.35;
/// Pack voltage when empty and full (4-cell Li-ion, 13.0-16.8 V).
pub const BATTERY_EMPTY_V: f64 = 13.0;
pub const BATTERY_FULL_V: f64 = 16.8;

/// The simulated sea, farm and vehicle.
#[derive(Debug, Clone)]
pub struct SimWorld {
    scenario: Scenario,
    params: VehicleParams,
    env: Environment,
    frame: LocalFrame,
    base_farm: Farm,
    state: VehicleState,
    command: ActuatorCommand,
    sensors: SensorSuite,
    sonar: Sidescan,
    sonar_params: SonarParams,
    seed: u64,
    sonar_schedule: Schedule,
    faults: FaultState,
    /// Fault start and end times still ahead, ascending.
    fault_changes_s: Vec<f64>,
    buffer: Vec<Stamped<SensorReading>>,
    /// The last port and starboard pings, which a stuck sonar repeats.
    last_pings: Vec<SonarPing>,
    tick: u64,
    pending_s: f64,
    battery_wh: f64,
    truth: Truth,
}

impl SimWorld {
    /// A world for a (validated) scenario; `seed` drives the farm's shape and every noise.
    pub fn new(scenario: &Scenario, seed: u64) -> SimWorld {
        SimWorld::with_params(
            scenario,
            seed,
            VehicleParams::default(),
            SensorParams::default().with_gnss(scenario.vehicle.gnss),
            SonarParams::default(),
        )
    }

    /// As [`SimWorld::new`] with non-default vehicle, sensor or sonar parameters.
    pub fn with_params(
        scenario: &Scenario,
        seed: u64,
        params: VehicleParams,
        sensor_params: SensorParams,
        sonar_params: SonarParams,
    ) -> SimWorld {
        let env = Environment::new(
            &scenario.environment,
            scenario.farm.center_n_m,
            scenario.farm.center_e_m,
        );
        let base_farm = Farm::new(&scenario.farm, &env, &scenario.prior.missing_buoys, seed);
        let v = &scenario.vehicle;
        let state = VehicleState::at_rest(
            v.start_n_m,
            v.start_e_m,
            v.start_depth_m,
            v.start_heading_deg.to_radians(),
            params.hull_radius_m,
        );
        let faults = FaultState::at(&scenario.faults, 0.0);
        let farm = apply_farm_faults(&base_farm, &scenario.faults, &faults.farm_faults, &env);
        let mut fault_changes_s: Vec<f64> = scenario
            .faults
            .iter()
            .flat_map(|f| {
                [
                    f.at_s,
                    if f.duration_s > 0.0 {
                        f.at_s + f.duration_s
                    } else {
                        f64::INFINITY
                    },
                ]
            })
            .filter(|t| t.is_finite() && *t > 0.0)
            .collect();
        fault_changes_s.sort_by(|a, b| b.total_cmp(a));
        let battery_wh = BATTERY_CAPACITY_WH * v.battery_fraction;
        let sensors = SensorSuite::new(sensor_params, seed);
        let truth = Truth {
            t_s: 0.0,
            pose: PoseEstimate::default(),
            vehicle: state,
            farm,
            at_surface: false,
            on_bottom: false,
            current_n_mps: 0.0,
            current_e_mps: 0.0,
            seabed_depth_m: 0.0,
            leak: false,
            link_up: true,
            battery_fraction: 0.0,
            gyro_bias_radps: [0.0; 3],
        };
        let mut world = SimWorld {
            sonar: Sidescan::new(&scenario.sonar, sonar_params.clone(), seed),
            sonar_params,
            seed,
            sonar_schedule: Schedule::new(scenario.sonar.rate_hz, 0.0),
            scenario: scenario.clone(),
            params,
            env,
            frame: scenario.frame(),
            base_farm,
            state,
            command: ActuatorCommand::IDLE,
            sensors,
            faults,
            fault_changes_s,
            buffer: Vec::new(),
            last_pings: Vec::new(),
            tick: 0,
            pending_s: 0.0,
            battery_wh,
            truth,
        };
        world.refresh_truth();
        world
    }

    /// Advance the world by `dt_s` in whole physics steps (a remainder carries to the next call).
    pub fn step(&mut self, dt_s: f64) {
        if !dt_s.is_finite() || dt_s <= 0.0 {
            return;
        }
        self.pending_s += dt_s;
        let n = (self.pending_s / PHYSICS_STEP_S + 1e-9).floor();
        self.pending_s = (self.pending_s - n * PHYSICS_STEP_S).max(0.0);
        for _ in 0..n as u64 {
            self.tick();
        }
    }

    /// Ground truth, for the evaluation harness ONLY (never for the autonomy).
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// Whether the link to the shore is up (down during a comms_loss fault).
    pub fn link_up(&self) -> bool {
        !self.faults.comms_loss
    }

    /// The scenario this world runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The local frame (origin of N/E).
    pub fn frame(&self) -> LocalFrame {
        self.frame
    }

    /// The sidescan; its last echoes are ground truth (for calibration and pictures only).
    pub fn sonar(&self) -> &Sidescan {
        &self.sonar
    }

    /// Give the calibrated sonar model other constants (a fresh sonar with the world's seed;
    /// call before the first ping).
    pub fn set_sonar_calibration(&mut self, calibration: CalibratedParams) {
        self.sonar = Sidescan::with_calibration(
            &self.scenario.sonar,
            self.sonar_params.clone(),
            calibration,
            self.seed,
        );
    }

    /// The vehicle's physical parameters.
    pub fn vehicle_params(&self) -> &VehicleParams {
        &self.params
    }

    /// The actuator command in force, as clamped by the hardware.
    pub fn command(&self) -> ActuatorCommand {
        self.command
    }

    fn tick(&mut self) {
        let t_before = self.tick as f64 * PHYSICS_STEP_S;
        let (cn, ce) = self.env.current_mps(t_before);
        let sea = Surroundings {
            current_n_mps: cn,
            current_e_mps: ce,
            seabed_depth_m: self
                .env
                .seabed_depth_m(self.state.north_m, self.state.east_m),
            thrust_factor: self.faults.thrust_factor,
        };
        self.state
            .step(&self.command, &self.params, &sea, PHYSICS_STEP_S);
        self.tick += 1;
        let t = self.tick as f64 * PHYSICS_STEP_S;
        self.update_faults(t);

        let thrust = self.params.thrust_n(self.state.rpm) * self.faults.thrust_factor;
        let power_w = HOTEL_POWER_W
            + if self.command.sonar_on {
                SONAR_POWER_W
            } else {
                0.0
            }
            + (thrust * self.state.u_mps).abs() / PROPULSION_EFFICIENCY;
        self.battery_wh = (self.battery_wh - power_w * PHYSICS_STEP_S / 3600.0).max(0.0);
        self.refresh_truth();

        let fraction = self.battery_fraction();
        let inputs = SensorInputs {
            t_s: t,
            state: &self.state,
            current_n_mps: self.truth.current_n_mps,
            current_e_mps: self.truth.current_e_mps,
            altitude_m: self.truth.altitude_m(),
            battery_fraction: fraction,
            battery_voltage_v: BATTERY_EMPTY_V + (BATTERY_FULL_V - BATTERY_EMPTY_V) * fraction,
            frame: &self.frame,
        };
        self.sensors.sample(&inputs, &self.faults, &mut self.buffer);
        if self.sonar_schedule.due(t) && self.command.sonar_on {
            self.ping(t);
        }
    }

    fn ping(&mut self, t: f64) {
        if self.faults.is_dropped(SensorKind::Sonar) {
            return;
        }
        if self.faults.is_stuck(SensorKind::Sonar) {
            for ping in &self.last_pings {
                self.buffer.push(Stamped {
                    t_s: t,
                    reading: SensorReading::Sonar(ping.clone()),
                });
            }
            return;
        }
        let geometry = PingGeometry {
            north_m: self.state.north_m,
            east_m: self.state.east_m,
            depth_m: self.state.depth_m,
            heading_rad: self.state.heading_rad,
            seabed_depth_m: self.truth.seabed_depth_m,
            seabed_gradient: self.env.seabed_gradient(),
            rpm: self.state.rpm,
            farm: &self.truth.farm,
        };
        let port = self.sonar.ping(&geometry, Side::Port);
        let starboard = self.sonar.ping(&geometry, Side::Starboard);
        // Keep a copy for a stuck sonar to repeat (reusing the buffers: pings are large).
        self.last_pings.resize_with(2, || SonarPing {
            side: Side::Port,
            range_m: 0.0,
            samples: Vec::new(),
        });
        for (last, ping) in self.last_pings.iter_mut().zip([&port, &starboard]) {
            last.side = ping.side;
            last.range_m = ping.range_m;
            last.samples.clone_from(&ping.samples);
        }
        self.buffer.push(Stamped {
            t_s: t,
            reading: SensorReading::Sonar(port),
        });
        self.buffer.push(Stamped {
            t_s: t,
            reading: SensorReading::Sonar(starboard),
        });
    }

    fn battery_fraction(&self) -> f64 {
        self.battery_wh / BATTERY_CAPACITY_WH
    }

    fn update_faults(&mut self, t: f64) {
        let mut changed = false;
        while self.fault_changes_s.last().is_some_and(|&c| c <= t + 1e-9) {
            self.fault_changes_s.pop();
            changed = true;
        }
        if !changed {
            return;
        }
        let next = FaultState::at(&self.scenario.faults, t + 1e-9);
        if next.farm_faults != self.faults.farm_faults {
            self.truth.farm = apply_farm_faults(
                &self.base_farm,
                &self.scenario.faults,
                &next.farm_faults,
                &self.env,
            );
        }
        self.faults = next;
    }

    fn refresh_truth(&mut self) {
        let s = &self.state;
        let t = self.tick as f64 * PHYSICS_STEP_S;
        let (cn, ce) = self.env.current_mps(t);
        let ground = s.ground_velocity_body(cn, ce);
        let tr = &mut self.truth;
        tr.t_s = t;
        tr.vehicle = *s;
        tr.pose = PoseEstimate {
            t_s: t,
            north_m: s.north_m,
            east_m: s.east_m,
            depth_m: s.depth_m,
            heading_rad: s.heading_rad,
            pitch_rad: s.pitch_rad,
            roll_rad: 0.0,
            u_mps: ground[0],
            v_mps: ground[1],
            w_mps: ground[2],
            yaw_rate_radps: s.r_radps,
            altitude_m: None,
            cov_ne_m2: [[0.0; 2]; 2],
            heading_var_rad2: 0.0,
        };
        tr.seabed_depth_m = self.env.seabed_depth_m(s.north_m, s.east_m);
        tr.pose.altitude_m = Some(tr.seabed_depth_m - s.depth_m);
        tr.at_surface = self.sensors.antenna_dry(s.depth_m);
        tr.on_bottom = s.on_bottom;
        tr.current_n_mps = cn;
        tr.current_e_mps = ce;
        tr.leak = self.faults.leak;
        tr.link_up = !self.faults.comms_loss;
        tr.battery_fraction = self.battery_wh / BATTERY_CAPACITY_WH;
        tr.gyro_bias_radps = self.sensors.gyro_bias_radps();
    }
}

impl Hardware for SimWorld {
    fn poll(&mut self, out: &mut Vec<Stamped<SensorReading>>) {
        out.append(&mut self.buffer);
    }

    /// The command is clamped to the vehicle's limits; it holds until the next call.
    fn actuate(&mut self, command: &ActuatorCommand) {
        self.command = clamp_command(command);
    }

    fn now_s(&self) -> f64 {
        self.tick as f64 * PHYSICS_STEP_S
    }
}
