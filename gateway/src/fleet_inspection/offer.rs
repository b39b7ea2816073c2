//! A vehicle as the allocator sees it: where it is in the farm's frame, how fast it flies the
//! plan, what power that draws and how much energy it may spend, and how long before it can
//! leave for its first line. Pure: built from what the vehicle last said.

use protocol::farm_layout::PriorLine;
use protocol::geo::LocalFrame;
use protocol::{InspectionGeometry, InspectionPlan, VehicleProfile};
use thiserror::Error;

use crate::farm::FleetVehicle;
use crate::fleet::VehicleView;

/// Share of its battery a vehicle keeps in reserve, never given to lines.
pub const RESERVE_FRACTION: f64 = 0.2;
/// A first GPS fix at the surface before the vehicle dives, s (the inspection waits 20 s for a
/// good one; a margin for the receiver).
pub const FIX_S: f64 = 30.0;

/// Why a vehicle cannot be offered; each names the vehicle.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OfferError {
    #[error("vehicle {0:?} is not known to the gateway")]
    Unknown(String),
    #[error("vehicle {0:?} is offline")]
    Offline(String),
    #[error("vehicle {0:?} has not reported a position yet")]
    NoPosition(String),
    #[error("vehicle {0:?} is offered twice")]
    Repeated(String),
}

/// The frame the fleet inspection's geometry is worked in: centred on the prior farm.
pub fn farm_frame(plan: &InspectionPlan) -> LocalFrame {
    LocalFrame::new(plan.farm.center_lat, plan.farm.center_lon)
}

/// The prior's lines in [`farm_frame`].
pub fn farm_lines(plan: &InspectionPlan) -> Vec<PriorLine> {
    plan.farm.layout(&farm_frame(plan))
}

/// Time a vehicle at `(north_m, east_m)` needs before its first line when its plan starts:
/// its fix, the transit to the farm and one circuit around it, `inspection`'s margin outside
/// the farm (the on-board inspection finds and maps the whole farm before its lines), at
/// `speed_mps`.
pub fn ready_s(
    lines: &[PriorLine],
    north_m: f64,
    east_m: f64,
    speed_mps: f64,
    inspection: &InspectionGeometry,
) -> f64 {
    let Some(first) = lines.first() else {
        return FIX_S;
    };
    let last = lines.last().unwrap_or(first);
    let length_m =
        (first.end_ne_m.0 - first.start_ne_m.0).hypot(first.end_ne_m.1 - first.start_ne_m.1);
    let width_m =
        (last.start_ne_m.0 - first.start_ne_m.0).hypot(last.start_ne_m.1 - first.start_ne_m.1);
    let circuit_m = 2.0 * (length_m + width_m) + 8.0 * inspection.survey_margin_m;
    let transit_m = (first.start_ne_m.0 - north_m).hypot(first.start_ne_m.1 - east_m);
    FIX_S + (transit_m + circuit_m) / speed_mps.max(0.1)
}

/// The allocator's view of `view` for `plan`: `profile` gives its energy figures (none, and
/// energy is not counted).
pub fn offer(
    view: &VehicleView,
    profile: Option<&VehicleProfile>,
    plan: &InspectionPlan,
    lines: &[PriorLine],
) -> Result<FleetVehicle, OfferError> {
    if !view.online {
        return Err(OfferError::Offline(view.id.clone()));
    }
    let (Some(lat), Some(lon)) = (view.lat, view.lon) else {
        return Err(OfferError::NoPosition(view.id.clone()));
    };
    let (north_m, east_m) = farm_frame(plan).to_local(lat, lon);
    let speed_mps = plan.speed_mps;
    let inspection = profile
        .and_then(|p| p.inspection)
        .unwrap_or(InspectionGeometry::SAM);
    let (usable_energy_wh, power_w) = match profile.and_then(|p| p.energy.as_ref()) {
        Some(energy) => {
            let charge = view.battery_fraction.unwrap_or(1.0).clamp(0.0, 1.0);
            let usable = energy.battery_capacity_wh * (charge - RESERVE_FRACTION).max(0.0);
            (usable, energy.power_at_w(speed_mps, &["sidescan"]))
        }
        None => (0.0, 0.0),
    };
    Ok(FleetVehicle {
        vehicle_id: view.id.clone(),
        north_m,
        east_m,
        speed_mps,
        usable_energy_wh,
        power_w,
        ready_s: ready_s(lines, north_m, east_m, speed_mps, &inspection),
        inspection,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::FarmPrior;

    fn plan() -> InspectionPlan {
        InspectionPlan {
            farm: FarmPrior {
                center_lat: 58.25,
                center_lon: 11.45,
                heading_deg: 0.0,
                lines: 3,
                line_length_m: 100.0,
                spacing_m: 10.0,
                buoys_per_line: 2,
                rope_depth_m: 2.0,
            },
            depth_m: 1.5,
            speed_mps: 1.0,
            standoff_m: 3.0,
            lines: None,
            transit_depth_m: None,
        }
    }

    #[test]
    fn the_time_before_the_first_line_covers_the_fix_the_transit_and_one_circuit() {
        let plan = plan();
        let lines = farm_lines(&plan);
        let start = lines[0].start_ne_m;
        // At line 0's start: the fix and a circuit of 2 (100 + 20) m + 8 margins.
        let sam = InspectionGeometry::SAM;
        let at_start = ready_s(&lines, start.0, start.1, 1.0, &sam);
        assert!(
            (at_start - (FIX_S + 240.0 + 96.0)).abs() < 1e-6,
            "{at_start}"
        );
        // 50 m away at half the speed: twice the moving time, the fix as before.
        let away = ready_s(&lines, start.0 - 50.0, start.1, 0.5, &sam);
        assert!(
            (away - (FIX_S + 2.0 * (50.0 + 336.0))).abs() < 1e-6,
            "{away}"
        );
    }
}
