//! Plan validation: a plan is accepted whole or rejected with the field path and the reason.
//! The same function answers the gateway's 422 before sending and the vehicle's own check; it
//! never changes a plan and never panics on any input.

use crate::{FarmPrior, InspectionPlan, MissionPlan, PlanBody, StationHold, Waypoint};
use thiserror::Error;

use super::limits::{
    Containment, OperatingArea, VehicleLimits, MAX_HOLD_DURATION_S, MAX_HOLD_RADIUS_M,
};

/// Longest plan id, in characters: enough for a UUID plus a human prefix, short enough to show.
pub const MAX_PLAN_ID_CHARS: usize = 64;
/// Most lines an inspection may name; commercial farms have tens of lines.
pub const MAX_FARM_LINES: usize = 200;
/// Longest farm line; commercial lines are hundreds of metres (paper, Fig. 2).
pub const MAX_LINE_LENGTH_M: f64 = 2_000.0;
/// Widest line spacing accepted.
pub const MAX_LINE_SPACING_M: f64 = 500.0;
/// Most buoys on one line.
pub const MAX_BUOYS_PER_LINE: usize = 1_000;
/// Headings are accepted in either sense, one turn at most (-360 to 360 deg).
pub const MAX_HEADING_DEG: f64 = 360.0;
/// Shortest farm line: below a metre it is a buoy, not a line.
pub const MIN_LINE_LENGTH_M: f64 = 1.0;
/// Closest line spacing: SAM's hull (1.5 m long) could not pass between closer lines.
pub const MIN_LINE_SPACING_M: f64 = 0.5;
/// A line is held by a buoy at each end.
pub const MIN_BUOYS_PER_LINE: usize = 2;
/// Closest standoff from the rope: nearer than this the hull (0.19 m wide) risks entanglement.
pub const MIN_STANDOFF_M: f64 = 0.5;
/// Largest standoff from the rope: beyond this the sidescan no longer sees it reliably.
pub const MAX_STANDOFF_M: f64 = 30.0;

/// What is wrong with one field of a plan.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanProblem {
    #[error("not a finite number")]
    NotFinite,
    #[error("{value:?} exceeds the vehicle's {limit:?} {unit}")]
    ExceedsVehicleLimit {
        value: f64,
        limit: f64,
        unit: &'static str,
    },
    #[error("{value:?} is below the vehicle's minimum {limit:?} {unit}")]
    BelowVehicleLimit {
        value: f64,
        limit: f64,
        unit: &'static str,
    },
    #[error("{value:?} is outside the allowed {min:?} to {max:?} {unit}")]
    OutOfRange {
        value: f64,
        min: f64,
        max: f64,
        unit: &'static str,
    },
    #[error("empty")]
    Empty,
    #[error("{value:?} s is not a positive duration (omit duration_s to hold until stopped)")]
    NotPositiveDuration { value: f64 },
    #[error("{count} exceeds the limit of {limit}")]
    TooMany { count: usize, limit: usize },
    #[error("{count} is below the minimum of {min}")]
    TooFew { count: usize, min: usize },
    #[error("{chars} characters exceed the limit of {limit}")]
    TooLong { chars: usize, limit: usize },
    #[error("contains a control character")]
    ControlCharacter,
    #[error("unknown sensor {name:?} (this vehicle has: {known})")]
    UnknownSensor { name: String, known: String },
    #[error("sensor {0:?} is listed twice")]
    DuplicateSensor(String),
    #[error("line {line} is not a line of the farm (its lines are 0 to {}, {lines} in all)", lines.saturating_sub(1))]
    NoSuchLine { line: usize, lines: usize },
    #[error("line {0} is listed twice")]
    DuplicateLine(usize),
    #[error("{what} is {distance_m:.1} m from the origin, outside the operating area's {radius_m:?} m radius")]
    OutsideRadius {
        what: &'static str,
        distance_m: f64,
        radius_m: f64,
    },
    #[error("{what} at ({north_m:.1} N, {east_m:.1} E) m is outside the operating area")]
    OutsidePolygon {
        what: &'static str,
        north_m: f64,
        east_m: f64,
    },
}

/// Why a plan was rejected: the field path (`waypoints[2].depth_m`) and the problem, kept apart
/// so the gateway can answer `{"error": ..., "field": ..., "reason": ...}`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {problem}")]
pub struct PlanError {
    pub field: String,
    pub problem: PlanProblem,
}

impl PlanError {
    fn new(field: impl Into<String>, problem: PlanProblem) -> Self {
        Self {
            field: field.into(),
            problem,
        }
    }

    /// The reason in words, without the field.
    pub fn reason(&self) -> String {
        self.problem.to_string()
    }
}

/// A plan that passed [`validate`]; the only way to get one.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidPlan {
    plan: MissionPlan,
    hash: String,
}

impl ValidPlan {
    /// The plan as sent.
    pub fn plan(&self) -> &MissionPlan {
        &self.plan
    }

    /// Its id.
    pub fn plan_id(&self) -> &str {
        &self.plan.plan_id
    }

    /// [`MissionPlan::content_hash`] of the plan.
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// Give the plan back.
    pub fn into_plan(self) -> MissionPlan {
        self.plan
    }
}

/// Check a whole plan against the vehicle's limits and, when given, the operating area.
/// Reports the first problem in field order.
pub fn validate(
    plan: &MissionPlan,
    limits: &VehicleLimits,
    area: Option<&OperatingArea>,
) -> Result<ValidPlan, PlanError> {
    check_plan_id(&plan.plan_id)?;
    match &plan.body {
        PlanBody::Waypoints(waypoints) => check_waypoints(waypoints, limits, area)?,
        PlanBody::Inspection(inspection) => check_inspection(inspection, limits, area)?,
    }
    Ok(ValidPlan {
        plan: plan.clone(),
        hash: plan.content_hash(),
    })
}

fn check_plan_id(plan_id: &str) -> Result<(), PlanError> {
    let field = "plan_id";
    if plan_id.trim().is_empty() {
        return Err(PlanError::new(field, PlanProblem::Empty));
    }
    let chars = plan_id.chars().count();
    if chars > MAX_PLAN_ID_CHARS {
        return Err(PlanError::new(
            field,
            PlanProblem::TooLong {
                chars,
                limit: MAX_PLAN_ID_CHARS,
            },
        ));
    }
    if plan_id.chars().any(char::is_control) {
        return Err(PlanError::new(field, PlanProblem::ControlCharacter));
    }
    Ok(())
}

fn check_waypoints(
    waypoints: &[Waypoint],
    limits: &VehicleLimits,
    area: Option<&OperatingArea>,
) -> Result<(), PlanError> {
    if waypoints.is_empty() {
        return Err(PlanError::new("waypoints", PlanProblem::Empty));
    }
    if waypoints.len() > limits.max_waypoints {
        let problem = PlanProblem::TooMany {
            count: waypoints.len(),
            limit: limits.max_waypoints,
        };
        return Err(PlanError::new("waypoints", problem));
    }
    for (i, waypoint) in waypoints.iter().enumerate() {
        let path = format!("waypoints[{i}]");
        check_position(
            &path,
            "lat",
            "lon",
            waypoint.lat,
            waypoint.lon,
            "the waypoint",
            area,
        )?;
        check_depth(&format!("{path}.depth_m"), waypoint.depth_m, limits)?;
        check_speed(&format!("{path}.speed_mps"), waypoint.speed_mps, limits)?;
        check_sensors(&path, &waypoint.sensors, limits)?;
        if let Some(hold) = &waypoint.hold {
            check_hold(&format!("{path}.hold"), hold, limits)?;
        }
    }
    Ok(())
}

/// A hold lasts a positive, finite time (or until stopped) within a radius the vehicle can
/// tell from arriving.
fn check_hold(path: &str, hold: &StationHold, limits: &VehicleLimits) -> Result<(), PlanError> {
    if let Some(duration_s) = hold.duration_s {
        let field = format!("{path}.duration_s");
        check_finite(&field, duration_s)?;
        if duration_s <= 0.0 {
            return Err(PlanError::new(
                field,
                PlanProblem::NotPositiveDuration { value: duration_s },
            ));
        }
        if duration_s > MAX_HOLD_DURATION_S {
            return Err(PlanError::new(
                field,
                PlanProblem::OutOfRange {
                    value: duration_s,
                    min: 0.0,
                    max: MAX_HOLD_DURATION_S,
                    unit: "s",
                },
            ));
        }
    }
    let field = format!("{path}.radius_m");
    check_finite(&field, hold.radius_m)?;
    if hold.radius_m < limits.min_hold_radius_m {
        return Err(PlanError::new(
            field,
            PlanProblem::BelowVehicleLimit {
                value: hold.radius_m,
                limit: limits.min_hold_radius_m,
                unit: "m (the arrival tolerance)",
            },
        ));
    }
    if hold.radius_m > MAX_HOLD_RADIUS_M {
        return Err(PlanError::new(
            field,
            PlanProblem::ExceedsVehicleLimit {
                value: hold.radius_m,
                limit: MAX_HOLD_RADIUS_M,
                unit: "m",
            },
        ));
    }
    Ok(())
}

fn check_inspection(
    inspection: &InspectionPlan,
    limits: &VehicleLimits,
    area: Option<&OperatingArea>,
) -> Result<(), PlanError> {
    let farm = &inspection.farm;
    check_position(
        "inspection.farm",
        "center_lat",
        "center_lon",
        farm.center_lat,
        farm.center_lon,
        "the farm centre",
        None,
    )?;
    check_range(
        "inspection.farm.heading_deg",
        farm.heading_deg,
        -MAX_HEADING_DEG,
        MAX_HEADING_DEG,
        "deg",
    )?;
    check_count("inspection.farm.lines", farm.lines, 1, MAX_FARM_LINES)?;
    check_range(
        "inspection.farm.line_length_m",
        farm.line_length_m,
        MIN_LINE_LENGTH_M,
        MAX_LINE_LENGTH_M,
        "m",
    )?;
    if farm.lines > 1 {
        check_range(
            "inspection.farm.spacing_m",
            farm.spacing_m,
            MIN_LINE_SPACING_M,
            MAX_LINE_SPACING_M,
            "m",
        )?;
    } else {
        check_finite("inspection.farm.spacing_m", farm.spacing_m)?;
    }
    check_count(
        "inspection.farm.buoys_per_line",
        farm.buoys_per_line,
        MIN_BUOYS_PER_LINE,
        MAX_BUOYS_PER_LINE,
    )?;
    check_depth("inspection.farm.rope_depth_m", farm.rope_depth_m, limits)?;
    check_depth("inspection.depth_m", inspection.depth_m, limits)?;
    if let Some(transit_depth_m) = inspection.transit_depth_m {
        check_depth("inspection.transit_depth_m", transit_depth_m, limits)?;
    }
    check_speed("inspection.speed_mps", inspection.speed_mps, limits)?;
    check_range(
        "inspection.standoff_m",
        inspection.standoff_m,
        MIN_STANDOFF_M,
        MAX_STANDOFF_M,
        "m",
    )?;
    if let Some(lines) = &inspection.lines {
        check_line_share(lines, farm.lines)?;
    }
    if let Some(area) = area {
        check_farm_in_area(farm, inspection.standoff_m, area)?;
    }
    Ok(())
}

/// A vehicle's share of a fleet inspection names at least one line, each a line of the prior,
/// none twice (a repeat would fly a line twice and count it once).
fn check_line_share(lines: &[usize], farm_lines: usize) -> Result<(), PlanError> {
    if lines.is_empty() {
        return Err(PlanError::new("inspection.lines", PlanProblem::Empty));
    }
    for (i, &line) in lines.iter().enumerate() {
        let field = format!("inspection.lines[{i}]");
        if line >= farm_lines {
            return Err(PlanError::new(
                field,
                PlanProblem::NoSuchLine {
                    line,
                    lines: farm_lines,
                },
            ));
        }
        if lines[..i].contains(&line) {
            return Err(PlanError::new(field, PlanProblem::DuplicateLine(line)));
        }
    }
    Ok(())
}

/// Every corner of the farm's footprint, widened by the standoff, must be inside the area.
fn check_farm_in_area(
    farm: &FarmPrior,
    standoff_m: f64,
    area: &OperatingArea,
) -> Result<(), PlanError> {
    let (centre_n, centre_e) = area.frame().to_local(farm.center_lat, farm.center_lon);
    let heading = farm.heading_deg.to_radians();
    let (along_n, along_e) = (heading.cos(), heading.sin());
    let (across_n, across_e) = (-heading.sin(), heading.cos());
    let half_length_m = farm.line_length_m / 2.0 + standoff_m;
    let half_width_m =
        farm.spacing_m.max(0.0) * (farm.lines.saturating_sub(1)) as f64 / 2.0 + standoff_m;
    for (sa, sc) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)] {
        let north_m = centre_n + sa * half_length_m * along_n + sc * half_width_m * across_n;
        let east_m = centre_e + sa * half_length_m * along_e + sc * half_width_m * across_e;
        check_inside(
            "inspection.farm",
            "a corner of the farm (with standoff)",
            north_m,
            east_m,
            area,
        )?;
    }
    Ok(())
}

fn check_position(
    path: &str,
    lat_name: &str,
    lon_name: &str,
    lat: f64,
    lon: f64,
    what: &'static str,
    area: Option<&OperatingArea>,
) -> Result<(), PlanError> {
    check_range(&format!("{path}.{lat_name}"), lat, -90.0, 90.0, "deg")?;
    check_range(&format!("{path}.{lon_name}"), lon, -180.0, 180.0, "deg")?;
    if let Some(area) = area {
        let (north_m, east_m) = area.frame().to_local(lat, lon);
        check_inside(path, what, north_m, east_m, area)?;
    }
    Ok(())
}

fn check_inside(
    path: &str,
    what: &'static str,
    north_m: f64,
    east_m: f64,
    area: &OperatingArea,
) -> Result<(), PlanError> {
    match area.locate(north_m, east_m) {
        Containment::Inside => Ok(()),
        Containment::OutsideRadius {
            distance_m,
            radius_m,
        } => Err(PlanError::new(
            path,
            PlanProblem::OutsideRadius {
                what,
                distance_m,
                radius_m,
            },
        )),
        Containment::OutsidePolygon => Err(PlanError::new(
            path,
            PlanProblem::OutsidePolygon {
                what,
                north_m,
                east_m,
            },
        )),
    }
}

fn check_finite(field: &str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(PlanError::new(field, PlanProblem::NotFinite))
    }
}

fn check_range(
    field: &str,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), PlanError> {
    check_finite(field, value)?;
    if value < min || value > max {
        return Err(PlanError::new(
            field,
            PlanProblem::OutOfRange {
                value,
                min,
                max,
                unit,
            },
        ));
    }
    Ok(())
}

fn check_count(field: &str, count: usize, min: usize, max: usize) -> Result<(), PlanError> {
    if count < min {
        return Err(PlanError::new(field, PlanProblem::TooFew { count, min }));
    }
    if count > max {
        return Err(PlanError::new(
            field,
            PlanProblem::TooMany { count, limit: max },
        ));
    }
    Ok(())
}

fn check_depth(field: &str, depth_m: f64, limits: &VehicleLimits) -> Result<(), PlanError> {
    check_finite(field, depth_m)?;
    if depth_m < 0.0 {
        return Err(PlanError::new(
            field,
            PlanProblem::OutOfRange {
                value: depth_m,
                min: 0.0,
                max: limits.max_depth_m,
                unit: "m",
            },
        ));
    }
    if depth_m > limits.max_depth_m {
        return Err(PlanError::new(
            field,
            PlanProblem::ExceedsVehicleLimit {
                value: depth_m,
                limit: limits.max_depth_m,
                unit: "m",
            },
        ));
    }
    Ok(())
}

fn check_speed(field: &str, speed_mps: f64, limits: &VehicleLimits) -> Result<(), PlanError> {
    check_finite(field, speed_mps)?;
    if speed_mps > limits.max_speed_mps {
        return Err(PlanError::new(
            field,
            PlanProblem::ExceedsVehicleLimit {
                value: speed_mps,
                limit: limits.max_speed_mps,
                unit: "m/s",
            },
        ));
    }
    if speed_mps < limits.min_speed_mps {
        return Err(PlanError::new(
            field,
            PlanProblem::BelowVehicleLimit {
                value: speed_mps,
                limit: limits.min_speed_mps,
                unit: "m/s",
            },
        ));
    }
    Ok(())
}

fn check_sensors(path: &str, sensors: &[String], limits: &VehicleLimits) -> Result<(), PlanError> {
    for (j, name) in sensors.iter().enumerate() {
        let field = format!("{path}.sensors[{j}]");
        if !limits.sensors.iter().any(|known| known == name) {
            let known = limits.sensors.join(", ");
            return Err(PlanError::new(
                field,
                PlanProblem::UnknownSensor {
                    name: name.clone(),
                    known,
                },
            ));
        }
        if sensors[..j].contains(name) {
            return Err(PlanError::new(
                field,
                PlanProblem::DuplicateSensor(name.clone()),
            ));
        }
    }
    Ok(())
}
