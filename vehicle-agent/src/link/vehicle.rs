//! What the real-time shell flies: the full stack (`SimulatedVehicle`: simulator, EKF, behaviour
//! tree, control, sidescan perception) by default, or the kinematic point vehicle on request.
//! Builds the vehicle only; it must never step it, publish, or read a clock.

use crate::harness::run::AREA_RADIUS_M;
use crate::kinematic::KinematicVehicle;
use crate::onboard::Onboard;
use crate::simulated::SimulatedVehicle;
use autonomy::brain::AutonomyConfig;
use protocol::mission::OperatingArea;
use sim::Scenario;

/// Which vehicle stands behind the link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleKind {
    /// The full stack on the simulated world of the scenario; waits at the surface for a plan.
    Simulated,
    /// The kinematic point vehicle (no sensors, instant start, loops a demonstration square).
    Kinematic,
}

/// The full stack for vehicle `id` in `scenario`'s world with hardware seed `seed`: SAM's
/// configuration with the operating area `vehicle-agent simulate` gives (2 km round the origin).
pub fn simulated_vehicle(id: &str, scenario: &Scenario, seed: u64) -> SimulatedVehicle {
    let mut cfg = AutonomyConfig::sam(id);
    cfg.safety.area = OperatingArea::radius(scenario.frame(), AREA_RADIUS_M).ok();
    SimulatedVehicle::new(scenario, seed, cfg)
}

/// The vehicle of `kind` for `id`, boxed for [`super::serve`].
pub fn onboard(kind: VehicleKind, id: &str, scenario: &Scenario, seed: u64) -> Box<dyn Onboard> {
    match kind {
        VehicleKind::Simulated => Box::new(simulated_vehicle(id, scenario, seed)),
        VehicleKind::Kinematic => Box::new(KinematicVehicle::new(id, scenario.frame(), seed)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::run::inspection_plan;
    use protocol::{MissionPut, MissionState, VehicleMode};

    fn put(scenario: &Scenario) -> MissionPut {
        MissionPut {
            plan: inspection_plan(scenario),
            issued_by: "test".into(),
            request_id: "1".into(),
        }
    }

    #[test]
    fn the_simulated_vehicle_waits_idle_at_the_surface_for_a_plan_under_its_own_id() {
        let scenario = Scenario::builtin("kristineberg").expect("built-in");
        for seed in 1..=3 {
            let mut v = onboard(VehicleKind::Simulated, "sam-7", &scenario, seed);
            v.advance_to(30.0);
            let t = v.telemetry();
            assert_eq!(t.vehicle_id, "sam-7");
            assert_eq!(t.mode, VehicleMode::Idle);
            assert!(t.depth_m < 0.5, "seed {seed}: depth {}", t.depth_m);
            let status = v.mission_status();
            assert_eq!(status.state, MissionState::None);
            assert_eq!(status.plan_id, None);
            assert!(v.farm_map().is_none());
        }
    }

    #[test]
    fn the_simulated_vehicle_takes_an_inspection_plan_the_kinematic_one_refuses() {
        let scenario = Scenario::builtin("kristineberg").expect("built-in");
        let mut full = onboard(VehicleKind::Simulated, "a", &scenario, 1);
        let reply = full.put_plan(&put(&scenario));
        assert!(reply.accepted, "{reply:?}");
        let mut point = onboard(VehicleKind::Kinematic, "b", &scenario, 1);
        assert!(!point.put_plan(&put(&scenario)).accepted);
    }
}
