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
}

impl Message for VehicleProfile {
    const KIND: &'static str = "profile";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode, encode};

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
        };
        let json = serde_json::to_value(&profile).expect("json");
        assert_eq!(json["origin"]["lat"], 58.2);
        assert_eq!(json["limits"]["max_depth_m"], 20.0);
        assert_eq!(decode::<VehicleProfile>(&encode(&profile)), Ok(profile));
    }
}
