//! Fault injection: which of a scenario's faults are in force at a time, and what that means for
//! the sensors, the thruster, the link, the vehicle's freedom to move and the farm.
//!
//! Pure functions of the fault list and the time; it never changes anything itself.

use super::environment::Environment;
use super::farm::Farm;
use super::scenario::{FaultKind, FaultSpec};
use hardware::SensorKind;

/// Number of sensor kinds (`SensorKind` variants).
pub const SENSOR_COUNT: usize = 9;

/// Dense index of a sensor kind, for per-sensor tables.
pub fn sensor_index(kind: SensorKind) -> usize {
    match kind {
        SensorKind::Imu => 0,
        SensorKind::Compass => 1,
        SensorKind::Dvl => 2,
        SensorKind::Depth => 3,
        SensorKind::Altimeter => 4,
        SensorKind::Gps => 5,
        SensorKind::Leak => 6,
        SensorKind::Battery => 7,
        SensorKind::Sonar => 8,
    }
}

/// The effect of all faults in force at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultState {
    /// Per sensor (see [`sensor_index`]): delivers nothing.
    pub dropout: [bool; SENSOR_COUNT],
    /// Per sensor: repeats its last reading.
    pub stuck: [bool; SENSOR_COUNT],
    pub leak: bool,
    /// Fraction of the thrust the propellers still deliver.
    pub thrust_factor: f64,
    pub comms_loss: bool,
    /// The vehicle is held in place horizontally.
    pub entangled: bool,
    /// For each fault of the scenario: whether it changes the farm and is in force now.
    pub farm_faults: Vec<bool>,
}

impl FaultState {
    /// The faults of `faults` in force at `t_s`.
    pub fn at(faults: &[FaultSpec], t_s: f64) -> FaultState {
        let mut s = FaultState {
            dropout: [false; SENSOR_COUNT],
            stuck: [false; SENSOR_COUNT],
            leak: false,
            thrust_factor: 1.0,
            comms_loss: false,
            entangled: false,
            farm_faults: vec![false; faults.len()],
        };
        for (i, f) in faults.iter().enumerate() {
            if !f.active_at(t_s) {
                continue;
            }
            match f.kind {
                FaultKind::Leak => s.leak = true,
                FaultKind::Dropout(k) => s.dropout[sensor_index(k)] = true,
                FaultKind::Stuck(k) => s.stuck[sensor_index(k)] = true,
                FaultKind::ThrusterDegraded => s.thrust_factor *= 1.0 - f.severity.clamp(0.0, 1.0),
                FaultKind::CommsLoss => s.comms_loss = true,
                FaultKind::Entangled => s.entangled = true,
                FaultKind::BuoyMissing | FaultKind::BuoyDrifted | FaultKind::RopeBroken => {
                    s.farm_faults[i] = true
                }
            }
        }
        s
    }

    /// Whether a sensor is silenced.
    pub fn is_dropped(&self, kind: SensorKind) -> bool {
        self.dropout[sensor_index(kind)]
    }

    /// Whether a sensor repeats itself.
    pub fn is_stuck(&self, kind: SensorKind) -> bool {
        self.stuck[sensor_index(kind)]
    }
}

/// The farm as the faults in force have changed it (missing or drifted buoys, broken ropes).
pub fn apply_farm_faults(
    base: &Farm,
    faults: &[FaultSpec],
    active: &[bool],
    env: &Environment,
) -> Farm {
    let mut farm = base.clone();
    for (f, _) in faults.iter().zip(active).filter(|(_, on)| **on) {
        match f.kind {
            FaultKind::BuoyMissing => farm.remove_buoy(f.buoy),
            FaultKind::BuoyDrifted => farm.drift_buoy(f.buoy, f.drift_n_m, f.drift_e_m),
            FaultKind::RopeBroken => farm.break_rope(f.line, f.at_fraction, env),
            _ => {}
        }
    }
    farm
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: FaultKind, at_s: f64, duration_s: f64) -> FaultSpec {
        FaultSpec {
            kind,
            at_s,
            duration_s,
            ..FaultSpec::default()
        }
    }

    #[test]
    fn faults_start_on_time_and_end_after_their_duration() {
        let faults = [
            fault(FaultKind::Dropout(SensorKind::Dvl), 10.0, 5.0),
            fault(FaultKind::Leak, 20.0, 0.0),
        ];
        assert!(!FaultState::at(&faults, 9.99).is_dropped(SensorKind::Dvl));
        assert!(FaultState::at(&faults, 10.0).is_dropped(SensorKind::Dvl));
        assert!(!FaultState::at(&faults, 15.0).is_dropped(SensorKind::Dvl));
        assert!(!FaultState::at(&faults, 19.0).leak);
        assert!(
            FaultState::at(&faults, 1e6).leak,
            "duration 0 lasts for good"
        );
    }

    #[test]
    fn degraded_thruster_loses_its_severity() {
        let faults = [FaultSpec {
            severity: 0.3,
            ..fault(FaultKind::ThrusterDegraded, 0.0, 0.0)
        }];
        assert!((FaultState::at(&faults, 1.0).thrust_factor - 0.7).abs() < 1e-12);
    }
}
