//! Safety checks on what the brain believes: depth, altitude, leak, battery reserve, operating
//! area and entanglement (thrust commanded, no progress). Each check gives the breach in words.
//! It reads only estimates and readings passed in, never the simulator's truth, and never acts.

use std::collections::VecDeque;

use hardware::pose::PoseEstimate;
use protocol::mission::Containment;

use super::config::SafetyLimits;

/// Sensor facts the checks need besides the pose.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SafetyInputs {
    pub depth_m: Option<f64>,
    pub altitude_m: Option<f64>,
    pub leak: bool,
    pub battery_fraction: Option<f64>,
    /// The rpm the brain commanded last.
    pub commanded_rpm: f64,
}

/// The outcome of every check at one instant; `None` means fine.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SafetyStatus {
    pub data: Option<String>,
    pub depth: Option<String>,
    pub altitude: Option<String>,
    pub leak: Option<String>,
    pub battery: Option<String>,
    pub area: Option<String>,
    pub entangled: Option<String>,
}

impl SafetyStatus {
    /// The first breach, in the order the tree checks them.
    pub fn first_breach(&self) -> Option<&str> {
        [
            &self.data,
            &self.leak,
            &self.depth,
            &self.altitude,
            &self.battery,
            &self.area,
            &self.entangled,
        ]
        .into_iter()
        .find_map(|b| b.as_deref())
    }
}

/// The checks, with the short history entanglement needs.
#[derive(Debug, Clone)]
pub struct SafetyMonitor {
    limits: SafetyLimits,
    /// (t_s, north_m, east_m) while thrust has been commanded without a break.
    thrusting: VecDeque<(f64, f64, f64)>,
}

impl SafetyMonitor {
    pub fn new(limits: SafetyLimits) -> Self {
        Self {
            limits,
            thrusting: VecDeque::new(),
        }
    }

    pub fn limits(&self) -> &SafetyLimits {
        &self.limits
    }

    /// Run every check except data integrity (the watchdogs fill that in).
    pub fn check(&mut self, t_s: f64, pose: &PoseEstimate, inputs: &SafetyInputs) -> SafetyStatus {
        let l = &self.limits;
        let depth_m = inputs.depth_m.unwrap_or(pose.depth_m);
        let depth = (depth_m > l.max_depth_m).then(|| {
            format!(
                "depth {depth_m:.1} m beyond the {:.1} m limit",
                l.max_depth_m
            )
        });
        let altitude = inputs.altitude_m.and_then(|a| {
            (a < l.min_altitude_m).then(|| {
                format!(
                    "altitude {a:.1} m below the {:.1} m minimum",
                    l.min_altitude_m
                )
            })
        });
        let leak = inputs.leak.then(|| "leak detected".to_string());
        let battery = inputs.battery_fraction.and_then(|b| {
            (b < l.battery_reserve).then(|| {
                format!(
                    "battery {:.0} % below the {:.0} % reserve",
                    100.0 * b,
                    100.0 * l.battery_reserve
                )
            })
        });
        let area = l
            .area
            .as_ref()
            .and_then(|a| match a.locate(pose.north_m, pose.east_m) {
                Containment::Inside => None,
                Containment::OutsideRadius {
                    distance_m,
                    radius_m,
                } => Some(format!(
                    "outside the operating area ({distance_m:.0} m from its centre, radius {radius_m:.0} m)"
                )),
                Containment::OutsidePolygon => Some("outside the operating area".to_string()),
            });
        let entangled = self.entanglement(t_s, pose, inputs.commanded_rpm);
        SafetyStatus {
            data: None,
            depth,
            altitude,
            leak,
            battery,
            area,
            entangled,
        }
    }

    fn entanglement(&mut self, t_s: f64, pose: &PoseEstimate, rpm: f64) -> Option<String> {
        let l = &self.limits;
        if rpm.abs() < l.entangled_min_rpm {
            self.thrusting.clear();
            return None;
        }
        self.thrusting.push_back((t_s, pose.north_m, pose.east_m));
        while self
            .thrusting
            .front()
            .is_some_and(|(t0, _, _)| t_s - t0 > l.entangled_window_s)
        {
            self.thrusting.pop_front();
        }
        let (t0, n0, e0) = *self.thrusting.front()?;
        if t_s - t0 < l.entangled_window_s * 0.99 {
            return None;
        }
        let moved = self
            .thrusting
            .iter()
            .map(|(_, n, e)| (n - n0).hypot(e - e0))
            .fold(0.0, f64::max);
        (moved < l.entangled_min_progress_m).then(|| {
            format!(
                "entangled: {:.0} rpm for {:.0} s moved only {moved:.1} m",
                rpm,
                t_s - t0
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose_at(n: f64, e: f64, depth: f64) -> PoseEstimate {
        PoseEstimate {
            north_m: n,
            east_m: e,
            depth_m: depth,
            ..PoseEstimate::default()
        }
    }

    #[test]
    fn depth_beyond_the_limit_is_a_breach() {
        let mut m = SafetyMonitor::new(SafetyLimits {
            max_depth_m: 5.0,
            ..SafetyLimits::default()
        });
        let s = m.check(0.0, &pose_at(0.0, 0.0, 5.5), &SafetyInputs::default());
        assert!(s.first_breach().is_some_and(|b| b.starts_with("depth 5.5")));
    }

    #[test]
    fn thrust_without_progress_is_entanglement_and_progress_is_not() {
        let mut m = SafetyMonitor::new(SafetyLimits::default());
        let inputs = SafetyInputs {
            commanded_rpm: 600.0,
            ..SafetyInputs::default()
        };
        let mut breach = None;
        for i in 0..400 {
            let s = m.check(i as f64 * 0.1, &pose_at(0.0, 0.0, 1.0), &inputs);
            breach = breach.or(s.entangled);
        }
        assert!(breach.is_some());
        let mut m = SafetyMonitor::new(SafetyLimits::default());
        for i in 0..400 {
            let t = i as f64 * 0.1;
            let s = m.check(t, &pose_at(t, 0.0, 1.0), &inputs);
            assert_eq!(s.entangled, None);
        }
    }
}
