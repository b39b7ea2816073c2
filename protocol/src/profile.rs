//! `kelpie/v/{id}/profile`: what a vehicle is, from its own configuration: its local frame's
//! origin, the limits it validates plans against and the figures an energy estimate needs.
//! Published at start and now and then, so a shore that comes later learns it. Data only.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::codec::Message;
use crate::geo::LocalFrame;
use crate::mission::VehicleLimits;

/// The vehicle's energy budget as its configuration describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct EnergyFigures {
    /// Usable battery energy, Wh.
    pub battery_capacity_wh: f64,
    /// Electronics and computers, always on, W.
    pub hotel_power_w: f64,
    /// Each switchable sensor while on, W.
    pub sensor_power_w: BTreeMap<String, f64>,
    /// Surge drag: quadratic, N/(m/s)^2, and linear, N/(m/s).
    pub drag_quadratic_n_per_mps2: f64,
    pub drag_linear_n_per_mps: f64,
    /// Shaft to water, 0-1.
    pub propulsion_efficiency: f64,
}

impl EnergyFigures {
    /// Power drawn moving at `speed_mps` with `sensors` on: electronics, sensors, and the
    /// thrust that balances drag through the propulsion's efficiency, W.
    pub fn power_at_w(&self, speed_mps: f64, sensors: &[&str]) -> f64 {
        let sensors_w: f64 = sensors
            .iter()
            .filter_map(|name| self.sensor_power_w.get(*name))
            .sum();
        let drag_n = self.drag_quadratic_n_per_mps2 * speed_mps * speed_mps
            + self.drag_linear_n_per_mps * speed_mps;
        let thrust_w = if self.propulsion_efficiency > 0.0 {
            drag_n * speed_mps / self.propulsion_efficiency
        } else {
            0.0
        };
        self.hotel_power_w + sensors_w + thrust_w
    }
}

/// How a vehicle's inspection reaches and rounds the farm, from its own tuning. A shore that
/// plans a fleet's ways in and out (where each vehicle fixes by the farm, dives and circles it)
/// reads it here instead of restating the vehicle's tuning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct InspectionGeometry {
    /// The circuit's distance outside the farm's outer lines and ends, m.
    pub survey_margin_m: f64,
    /// The fix by the farm is at least this far from where the vehicle set off, m.
    pub calibration_leg_m: f64,
    /// The fix by the farm is this far before the circuit's first corner, m.
    pub farm_fix_run_m: f64,
}

impl InspectionGeometry {
    /// SAM's on-board inspection as tuned by default (`autonomy`'s `InspectionTuning` takes
    /// its figures from here); what a shore assumes of a vehicle whose profile does not say.
    pub const SAM: Self = Self {
        survey_margin_m: 12.0,
        calibration_leg_m: 40.0,
        farm_fix_run_m: 30.0,
    };
}

/// A vehicle's description of itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct VehicleProfile {
    pub vehicle_id: String,
    /// The origin of the local frame its `north_m`/`east_m` are measured from.
    pub origin: LocalFrame,
    pub limits: VehicleLimits,
    /// `None` for a vehicle that models no energy.
    pub energy: Option<EnergyFigures>,
    /// `None` for a vehicle that flies no inspection (or an agent from before this field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inspection: Option<InspectionGeometry>,
}

impl Message for VehicleProfile {
    const KIND: &'static str = "profile";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};

    #[test]
    fn power_at_speed_is_electronics_sensors_and_drag_through_the_propulsion() {
        let energy = EnergyFigures {
            battery_capacity_wh: 500.0,
            hotel_power_w: 15.0,
            sensor_power_w: BTreeMap::from([("sidescan".to_string(), 8.0)]),
            drag_quadratic_n_per_mps2: 3.0,
            drag_linear_n_per_mps: 0.3,
            propulsion_efficiency: 0.5,
        };
        // At 2 m/s: drag 3 * 4 + 0.3 * 2 = 12.6 N, 25.2 W at the shaft, 50.4 W drawn.
        let watts = energy.power_at_w(2.0, &["sidescan", "no such sensor"]);
        assert!((watts - (15.0 + 8.0 + 50.4)).abs() < 1e-9, "{watts}");
        assert_eq!(energy.power_at_w(0.0, &[]), 15.0);
    }

    #[test]
    fn a_profile_round_trips_with_the_limits_flat() {
        let profile = VehicleProfile {
            vehicle_id: "v".into(),
            origin: LocalFrame::new(58.2, 11.4),
            limits: VehicleLimits::sam(),
            energy: Some(EnergyFigures {
                battery_capacity_wh: 500.0,
                hotel_power_w: 15.0,
                sensor_power_w: BTreeMap::from([("sidescan".to_string(), 8.0)]),
                drag_quadratic_n_per_mps2: 3.0,
                drag_linear_n_per_mps: 0.3,
                propulsion_efficiency: 0.35,
            }),
            inspection: Some(InspectionGeometry::SAM),
        };
        let json = serde_json::to_value(&profile).expect("json");
        assert_eq!(json["origin"]["lat"], 58.2);
        assert_eq!(json["limits"]["max_depth_m"], 20.0);
        assert_eq!(json["inspection"]["survey_margin_m"], 12.0);
        assert_eq!(decode::<VehicleProfile>(&encode(&profile)), Ok(profile));
    }

    #[test]
    fn a_profile_without_the_inspection_geometry_still_decodes() {
        // An agent from before the field: its profile has no `inspection` at all.
        let profile = VehicleProfile {
            vehicle_id: "v".into(),
            origin: LocalFrame::new(58.2, 11.4),
            limits: VehicleLimits::sam(),
            energy: None,
            inspection: Some(InspectionGeometry::SAM),
        };
        let mut wire: serde_json::Value =
            serde_json::from_slice(&encode(&profile)).expect("json on the wire");
        wire.as_object_mut()
            .expect("an object")
            .remove("inspection")
            .expect("the field was sent");
        let older = serde_json::to_vec(&wire).expect("json");
        let decoded = decode::<VehicleProfile>(&older).expect("an older profile decodes");
        assert_eq!(decoded.inspection, None);
        assert_eq!(decoded.vehicle_id, "v");
    }
}
