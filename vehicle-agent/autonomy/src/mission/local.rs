//! A validated plan in the local frame: waypoint legs in metres, or the farm prior's lines.
//! Pure geometry from `protocol::geo::LocalFrame`; it decides nothing about execution.

use protocol::geo::LocalFrame;
use protocol::{PlanBody, Side};

use protocol::mission::ValidPlan;

/// A point in the local frame, metres north and east of the origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LocalPoint {
    pub north_m: f64,
    pub east_m: f64,
}

impl LocalPoint {
    /// The point at (north, east) metres.
    pub fn new(north_m: f64, east_m: f64) -> Self {
        Self { north_m, east_m }
    }

    /// Horizontal distance to `other`.
    pub fn distance_m(&self, other: &LocalPoint) -> f64 {
        (other.north_m - self.north_m).hypot(other.east_m - self.east_m)
    }

    /// The point `t` of the way from `self` to `other` (0 here, 1 there).
    pub fn lerp(&self, other: &LocalPoint, t: f64) -> LocalPoint {
        LocalPoint::new(
            self.north_m + t * (other.north_m - self.north_m),
            self.east_m + t * (other.east_m - self.east_m),
        )
    }
}

/// One leg of a waypoint plan: from the previous waypoint (none for leg 0, the transit from
/// wherever the vehicle is) to waypoint `index`, at that waypoint's depth, speed and sensors.
#[derive(Debug, Clone, PartialEq)]
pub struct Leg {
    pub index: usize,
    pub from: Option<LocalPoint>,
    pub to: LocalPoint,
    pub depth_m: f64,
    pub speed_mps: f64,
    pub sensors: Vec<String>,
}

impl Leg {
    /// Length of the leg; 0 for the transit leg, whose start is not part of the plan.
    pub fn length_m(&self) -> f64 {
        self.from.map_or(0.0, |from| from.distance_m(&self.to))
    }

    /// The point `along_m` metres along the leg (clamped to the leg); the waypoint itself for
    /// the transit leg. Where a resumed plan rejoins its leg.
    pub fn point_at(&self, along_m: f64) -> LocalPoint {
        match self.from {
            Some(from) if self.length_m() > 0.0 => {
                let t = (along_m / self.length_m()).clamp(0.0, 1.0);
                from.lerp(&self.to, if t.is_nan() { 0.0 } else { t })
            }
            _ => self.to,
        }
    }
}

/// A farm line from the operator's prior, in the local frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FarmLine {
    pub index: usize,
    pub start: LocalPoint,
    pub end: LocalPoint,
    /// Buoys evenly spaced from start to end, both ends included.
    pub buoys: Vec<LocalPoint>,
}

impl FarmLine {
    /// Direction from start to end, clockwise from north, rad.
    pub fn heading_rad(&self) -> f64 {
        (self.end.east_m - self.start.east_m).atan2(self.end.north_m - self.start.north_m)
    }

    /// Length of the line.
    pub fn length_m(&self) -> f64 {
        self.start.distance_m(&self.end)
    }

    /// The track parallel to the line at `standoff_m` on `side` of it, as seen looking from
    /// start to end (port = left), returned as (start, end).
    pub fn track(&self, side: Side, standoff_m: f64) -> (LocalPoint, LocalPoint) {
        let heading = self.heading_rad();
        let sign = match side {
            Side::Starboard => 1.0,
            Side::Port => -1.0,
        };
        let (dn, de) = (
            -heading.sin() * sign * standoff_m,
            heading.cos() * sign * standoff_m,
        );
        let shift = |p: &LocalPoint| LocalPoint::new(p.north_m + dn, p.east_m + de);
        (shift(&self.start), shift(&self.end))
    }
}

/// An inspection plan in the local frame: the farm prior's lines plus how to run them.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalInspection {
    pub center: LocalPoint,
    /// Direction of the lines, clockwise from north, rad.
    pub heading_rad: f64,
    /// Lines ordered from port to starboard as seen looking along `heading_rad`.
    pub lines: Vec<FarmLine>,
    pub spacing_m: f64,
    pub line_length_m: f64,
    pub rope_depth_m: f64,
    pub depth_m: f64,
    pub speed_mps: f64,
    pub standoff_m: f64,
    /// The lines this vehicle follows (indices into `lines`, ascending, each once): every line,
    /// or its share of a fleet inspection. The circuit still maps the whole farm.
    pub assigned: Vec<usize>,
    /// Depth of the way to the farm and the way home (the plan's `transit_depth_m`); `None`,
    /// the inspection's own transit depth.
    pub transit_depth_m: Option<f64>,
}

/// A validated plan converted into the local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum LocalPlan {
    Waypoints(Vec<Leg>),
    Inspection(LocalInspection),
}

impl LocalPlan {
    /// Convert `plan` into `frame`.
    pub fn new(plan: &ValidPlan, frame: &LocalFrame) -> Self {
        match &plan.plan().body {
            PlanBody::Waypoints(waypoints) => {
                let mut legs = Vec::with_capacity(waypoints.len());
                let mut previous: Option<LocalPoint> = None;
                for (index, waypoint) in waypoints.iter().enumerate() {
                    let (north_m, east_m) = frame.to_local(waypoint.lat, waypoint.lon);
                    let to = LocalPoint::new(north_m, east_m);
                    legs.push(Leg {
                        index,
                        from: previous,
                        to,
                        depth_m: waypoint.depth_m,
                        speed_mps: waypoint.speed_mps,
                        sensors: waypoint.sensors.clone(),
                    });
                    previous = Some(to);
                }
                LocalPlan::Waypoints(legs)
            }
            PlanBody::Inspection(inspection) => {
                let farm = &inspection.farm;
                let (north_m, east_m) = frame.to_local(farm.center_lat, farm.center_lon);
                let center = LocalPoint::new(north_m, east_m);
                let heading_rad = farm.heading_deg.to_radians();
                let point = |(north_m, east_m): (f64, f64)| LocalPoint::new(north_m, east_m);
                let lines: Vec<FarmLine> = farm
                    .layout(frame)
                    .into_iter()
                    .map(|line| FarmLine {
                        index: line.index,
                        start: point(line.start_ne_m),
                        end: point(line.end_ne_m),
                        buoys: line.buoys_ne_m.into_iter().map(point).collect(),
                    })
                    .collect();
                // Validation refused shares naming a line the farm lacks or one twice; the
                // filter and dedup keep a plan that skipped it from indexing out of the farm.
                let mut assigned: Vec<usize> = match &inspection.lines {
                    Some(share) => share.iter().copied().filter(|&i| i < lines.len()).collect(),
                    None => (0..lines.len()).collect(),
                };
                assigned.sort_unstable();
                assigned.dedup();
                LocalPlan::Inspection(LocalInspection {
                    center,
                    heading_rad,
                    lines,
                    spacing_m: farm.spacing_m,
                    line_length_m: farm.line_length_m,
                    rope_depth_m: farm.rope_depth_m,
                    depth_m: inspection.depth_m,
                    speed_mps: inspection.speed_mps,
                    standoff_m: inspection.standoff_m,
                    assigned,
                    transit_depth_m: inspection.transit_depth_m,
                })
            }
        }
    }

    /// The legs of a waypoint plan; `None` for an inspection.
    pub fn legs(&self) -> Option<&[Leg]> {
        match self {
            LocalPlan::Waypoints(legs) => Some(legs),
            LocalPlan::Inspection(_) => None,
        }
    }

    /// The inspection; `None` for a waypoint plan.
    pub fn inspection(&self) -> Option<&LocalInspection> {
        match self {
            LocalPlan::Waypoints(_) => None,
            LocalPlan::Inspection(inspection) => Some(inspection),
        }
    }
}
