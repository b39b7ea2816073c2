//! The farm as the shore sees it across vehicles and visits: one fused map from every vehicle's
//! map of a visit, what that visit found of each buoy against the prior and the previous
//! visit and of each line side, the visit's report, and how a fleet inspection shares the
//! farm's lines among vehicles. Pure functions over
//! `protocol` messages; the store and the API call them.

pub mod allocation;
pub mod fusion;
pub mod inspection_report;
pub mod line_report;
mod plane;
pub mod report;

pub use allocation::{
    allocate, conflicts, schedule, Allocation, AllocationError, CorridorConflict, CorridorWindow,
    FleetVehicle, LineModel, VehicleShare,
};
pub use fusion::{fuse, FusedBuoy, FusedFarmMap, FusedLine, MapOffset, Source};
pub use inspection_report::{
    geojson, inspection_report, same_farm, InspectionReport, PlanRevision, VehicleVisit, VisitInput,
};
pub use line_report::{line_reports, LineReport, SideReport};
pub use report::{buoy_report, BuoyReport, PriorBuoyFinding, VisitChange};
