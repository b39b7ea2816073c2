//! A simulated vehicle: the simulator's world as hardware with the brain driving it, stepped at
//! a fixed control period. Behind `onboard::Onboard` it replaces the kinematic stand-in for
//! `vehicle-agent run` and `gateway --sim`. Time is the caller's `t_s`; no clock of its own.

use std::collections::BTreeMap;

use protocol::geo::LocalFrame;
use protocol::{
    Command, CommandAck, Detections, EnergyFigures, FarmMap, MissionPut, MissionReply,
    MissionStatus, SonarFrame, Telemetry, VehicleEvent, VehicleProfile,
};

use crate::onboard::Onboard;
use hardware::{ActuatorCommand, Hardware, SensorReading, Stamped};
use sim::SimWorld;

/// The simulated world a vehicle is composed with (re-exported for the shore's `--sim` vehicles).
pub use sim::Scenario;

use autonomy::brain::preview::Planner;
use autonomy::brain::Autonomy;
use autonomy::brain::AutonomyConfig;
use sim::world::{BATTERY_CAPACITY_WH, HOTEL_POWER_W, PROPULSION_EFFICIENCY, SONAR_POWER_W};

/// The brain's control period, s (20 Hz; the physics runs at 100 Hz underneath).
pub const CONTROL_STEP_S: f64 = 0.05;

/// The simulated world and the brain flying it.
pub struct SimulatedVehicle {
    pub world: SimWorld,
    pub autonomy: Autonomy,
    readings: Vec<Stamped<SensorReading>>,
    last_command: ActuatorCommand,
}

impl SimulatedVehicle {
    /// The built-in or file scenario's world with seed `seed` and a SAM-like brain in its frame.
    /// The vehicle carries the scenario's GNSS receiver, so its filter and its fixes are tuned
    /// to that receiver.
    pub fn new(scenario: &Scenario, seed: u64, mut cfg: AutonomyConfig) -> Self {
        cfg = cfg.for_gnss(scenario.vehicle.gnss);
        let world = SimWorld::new(scenario, seed);
        let frame: LocalFrame = world.frame();
        Self::from_parts(world, Autonomy::new(cfg, frame))
    }

    /// From an existing world and brain.
    pub fn from_parts(world: SimWorld, autonomy: Autonomy) -> Self {
        Self {
            world,
            autonomy,
            readings: Vec::new(),
            last_command: ActuatorCommand::SURFACE,
        }
    }

    /// One control step: physics for `CONTROL_STEP_S`, readings to the brain, its command back.
    pub fn step(&mut self) -> ActuatorCommand {
        self.world.step(CONTROL_STEP_S);
        self.readings.clear();
        self.world.poll(&mut self.readings);
        let t_s = self.world.now_s();
        let cmd = self.autonomy.step(t_s, &self.readings);
        self.world.actuate(&cmd);
        self.last_command = cmd;
        cmd
    }

    /// The readings the brain got in the last step (for the mission log).
    pub fn last_readings(&self) -> &[Stamped<SensorReading>] {
        &self.readings
    }

    /// The command in force.
    pub fn last_command(&self) -> ActuatorCommand {
        self.last_command
    }

    /// The simulated hardware's energy budget: its battery, hotel and sonar load, and drag.
    pub fn energy(&self) -> EnergyFigures {
        let params = self.world.vehicle_params();
        EnergyFigures {
            battery_capacity_wh: BATTERY_CAPACITY_WH,
            hotel_power_w: HOTEL_POWER_W,
            // The simulated camera draws nothing of its own.
            sensor_power_w: BTreeMap::from([
                ("sidescan".to_string(), SONAR_POWER_W),
                ("camera".to_string(), 0.0),
            ]),
            drag_quadratic_n_per_mps2: params.drag_surge_quadratic,
            drag_linear_n_per_mps: params.drag_surge_linear,
            propulsion_efficiency: PROPULSION_EFFICIENCY,
        }
    }
}

impl Onboard for SimulatedVehicle {
    fn advance_to(&mut self, t_s: f64) {
        while self.world.now_s() + CONTROL_STEP_S <= t_s + 1e-9 {
            self.step();
        }
    }
    fn telemetry(&self) -> Telemetry {
        self.autonomy.telemetry()
    }
    fn mission_status(&self) -> MissionStatus {
        self.autonomy.mission_status()
    }
    fn farm_map(&self) -> Option<FarmMap> {
        self.autonomy.farm_map()
    }
    fn drain_events(&mut self) -> Vec<VehicleEvent> {
        self.autonomy.drain_events()
    }
    fn command(&mut self, command: &Command) -> CommandAck {
        self.autonomy.command(command)
    }
    fn put_plan(&mut self, put: &MissionPut) -> MissionReply {
        self.autonomy.put_plan(put)
    }
    fn profile(&self) -> VehicleProfile {
        let cfg = self.autonomy.config();
        VehicleProfile {
            vehicle_id: cfg.vehicle_id.clone(),
            origin: self.autonomy.frame(),
            limits: cfg.limits.clone(),
            energy: Some(self.energy()),
            inspection: Some(cfg.inspection.geometry()),
        }
    }
    fn sonar_frame(&mut self) -> Option<SonarFrame> {
        self.autonomy.sonar_frame()
    }
    fn drain_detections(&mut self, max: usize) -> Option<Detections> {
        self.autonomy.drain_detections(max)
    }
    fn planner(&self) -> Option<Planner> {
        Some(self.autonomy.planner())
    }
}
