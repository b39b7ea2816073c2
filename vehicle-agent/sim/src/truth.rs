//! Ground truth of a simulation: the true pose, the true farm and the state of the sea and link.
//!
//! For the evaluation harness and tests ONLY. The autonomy stack must never read it: it sees the
//! world only through `Hardware`.

use super::dynamics::VehicleState;
use super::farm::{Anchor, Farm, TrueBuoy, TrueRope};
use hardware::pose::PoseEstimate;

/// Everything true about the world at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub t_s: f64,
    /// The true pose, in the navigation filter's own type (covariances zero; velocities over the
    /// ground in the body frame) so a harness can compare them directly.
    pub pose: PoseEstimate,
    /// The full dynamic state (velocities relative to the water, actuator positions).
    pub vehicle: VehicleState,
    /// The farm as it is now (after missing or drifted buoys and broken ropes).
    pub farm: Farm,
    /// The GPS antenna is out of the water.
    pub at_surface: bool,
    pub on_bottom: bool,
    pub current_n_mps: f64,
    pub current_e_mps: f64,
    /// Water depth below the vehicle.
    pub seabed_depth_m: f64,
    pub leak: bool,
    pub link_up: bool,
    pub battery_fraction: f64,
    /// The gyro's true bias (p, q, r), rad/s.
    pub gyro_bias_radps: [f64; 3],
}

impl Truth {
    /// The true ropes, as polylines with their line index.
    pub fn ropes(&self) -> &[TrueRope] {
        &self.farm.ropes
    }

    /// The true buoys (check `present`).
    pub fn buoys(&self) -> &[TrueBuoy] {
        &self.farm.buoys
    }

    pub fn anchors(&self) -> &[Anchor] {
        &self.farm.anchors
    }

    /// (metres along the line's true rope from its first buoy, signed horizontal offset from the
    /// rope, positive to the right looking along the line), or `None` if there is no such line.
    pub fn rope_offset(&self, line: usize, north_m: f64, east_m: f64) -> Option<(f64, f64)> {
        self.farm.rope_offset(line, north_m, east_m)
    }

    /// Horizontal distance from a point to a line's true rope.
    pub fn distance_to_rope_m(&self, line: usize, north_m: f64, east_m: f64) -> Option<f64> {
        let rope = self.farm.rope(line)?;
        let (along, lateral) = rope.offset(north_m, east_m);
        let beyond = if along < 0.0 {
            -along
        } else if along > rope.length_m() {
            along - rope.length_m()
        } else {
            0.0
        };
        Some(lateral.hypot(beyond))
    }

    /// The vehicle's altitude above the seabed.
    pub fn altitude_m(&self) -> f64 {
        self.seabed_depth_m - self.vehicle.depth_m
    }
}
