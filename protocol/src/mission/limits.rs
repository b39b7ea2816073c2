//! What the vehicle can do and where it may go: the limits a plan is validated against.
//! Pure data and geometry in the local frame; no plan logic here.

use crate::geo::LocalFrame;
use thiserror::Error;

/// SAM's safety limit on depth (smarc_bt safety check: depth < 20 m).
pub const SAM_MAX_DEPTH_M: f64 = 20.0;
/// Kelpie's operating limit on commanded speed; SAM reaches 2.5 m/s at 1525 rpm, so 2.0 keeps margin.
pub const SAM_MAX_SPEED_MPS: f64 = 2.0;
/// Below this a torpedo hull's fins lose authority; Kelpie's choice for SAM.
pub const SAM_MIN_SPEED_MPS: f64 = 0.3;
/// Largest plan Kelpie accepts; keeps a plan well under one Zenoh message and the HTTP body limit.
pub const DEFAULT_MAX_WAYPOINTS: usize = 500;
/// Sensors SAM can switch per leg.
pub const SAM_SENSORS: [&str; 2] = ["sidescan", "camera"];
/// Smallest station-keeping radius: the widest arrival tolerance a Kelpie vehicle flies with
/// (SAM's default 5 m waypoint tolerance, also the autonomy's arrival distance). A smaller circle
/// would count the vehicle as drifted off station the moment it arrives.
pub const MIN_HOLD_RADIUS_M: f64 = 5.0;
/// Largest station-keeping radius: beyond this the vehicle is not holding station but wandering.
pub const MAX_HOLD_RADIUS_M: f64 = 1_000.0;
/// Longest timed hold: Neptus's `duration` is a u16 of seconds (IMC StationKeeping).
pub const MAX_HOLD_DURATION_S: f64 = 65_535.0;

/// The vehicle's limits a plan must respect.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct VehicleLimits {
    pub max_depth_m: f64,
    pub max_speed_mps: f64,
    pub min_speed_mps: f64,
    pub max_waypoints: usize,
    /// Sensor names a waypoint may ask for.
    pub sensors: Vec<String>,
    /// Smallest station-keeping radius; at least the arrival tolerance the vehicle flies with.
    pub min_hold_radius_m: f64,
}

impl VehicleLimits {
    /// SAM's limits.
    pub fn sam() -> Self {
        Self {
            max_depth_m: SAM_MAX_DEPTH_M,
            max_speed_mps: SAM_MAX_SPEED_MPS,
            min_speed_mps: SAM_MIN_SPEED_MPS,
            max_waypoints: DEFAULT_MAX_WAYPOINTS,
            sensors: SAM_SENSORS.iter().map(|s| s.to_string()).collect(),
            min_hold_radius_m: MIN_HOLD_RADIUS_M,
        }
    }
}

impl Default for VehicleLimits {
    fn default() -> Self {
        Self::sam()
    }
}

/// An operating area that cannot be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AreaError {
    #[error("operating area radius_m: {0:?} is not a positive finite number")]
    BadRadius(f64),
    #[error("operating area polygon: {0} vertices, at least 3 are needed")]
    TooFewVertices(usize),
    #[error("operating area polygon vertex {0}: not a finite number")]
    BadVertex(usize),
}

/// The shape of an operating area in the local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum AreaShape {
    /// Within `radius_m` of the frame's origin.
    Radius { radius_m: f64 },
    /// Inside a simple polygon of (north, east) metres.
    Polygon { vertices_ne_m: Vec<(f64, f64)> },
}

/// Where the vehicle may go: a shape in the local frame anchored at `frame`.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatingArea {
    frame: LocalFrame,
    shape: AreaShape,
}

/// Where a point lies with respect to an area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Containment {
    Inside,
    OutsideRadius { distance_m: f64, radius_m: f64 },
    OutsidePolygon,
}

impl OperatingArea {
    /// A circle of `radius_m` around the frame's origin.
    pub fn radius(frame: LocalFrame, radius_m: f64) -> Result<Self, AreaError> {
        if !(radius_m.is_finite() && radius_m > 0.0) {
            return Err(AreaError::BadRadius(radius_m));
        }
        Ok(Self {
            frame,
            shape: AreaShape::Radius { radius_m },
        })
    }

    /// A polygon of (north, east) vertices in metres, in order (either direction).
    pub fn polygon(frame: LocalFrame, vertices_ne_m: Vec<(f64, f64)>) -> Result<Self, AreaError> {
        if vertices_ne_m.len() < 3 {
            return Err(AreaError::TooFewVertices(vertices_ne_m.len()));
        }
        if let Some(i) = vertices_ne_m
            .iter()
            .position(|(n, e)| !(n.is_finite() && e.is_finite()))
        {
            return Err(AreaError::BadVertex(i));
        }
        Ok(Self {
            frame,
            shape: AreaShape::Polygon { vertices_ne_m },
        })
    }

    /// The frame the shape is expressed in.
    pub fn frame(&self) -> &LocalFrame {
        &self.frame
    }

    /// The shape.
    pub fn shape(&self) -> &AreaShape {
        &self.shape
    }

    /// Where the local point (north, east) lies.
    pub fn locate(&self, north_m: f64, east_m: f64) -> Containment {
        match &self.shape {
            AreaShape::Radius { radius_m } => {
                let distance_m = north_m.hypot(east_m);
                if distance_m <= *radius_m {
                    Containment::Inside
                } else {
                    Containment::OutsideRadius {
                        distance_m,
                        radius_m: *radius_m,
                    }
                }
            }
            AreaShape::Polygon { vertices_ne_m } => {
                if polygon_contains(vertices_ne_m, north_m, east_m) {
                    Containment::Inside
                } else {
                    Containment::OutsidePolygon
                }
            }
        }
    }

    /// Where the WGS-84 position lies.
    pub fn locate_geo(&self, lat: f64, lon: f64) -> Containment {
        let (north_m, east_m) = self.frame.to_local(lat, lon);
        self.locate(north_m, east_m)
    }
}

/// Even-odd ray casting; points on an edge may fall either way.
fn polygon_contains(vertices: &[(f64, f64)], north_m: f64, east_m: f64) -> bool {
    let mut inside = false;
    let mut j = vertices.len() - 1;
    for i in 0..vertices.len() {
        let (ni, ei) = vertices[i];
        let (nj, ej) = vertices[j];
        if (ni > north_m) != (nj > north_m) {
            let east_at_crossing = ei + (north_m - ni) / (nj - ni) * (ej - ei);
            if east_m < east_at_crossing {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> LocalFrame {
        LocalFrame::new(58.25, 11.45)
    }

    #[test]
    fn radius_area_contains_points_within_the_radius() {
        let area = OperatingArea::radius(frame(), 100.0).expect("area");
        assert_eq!(area.locate(60.0, 79.0), Containment::Inside);
        assert!(matches!(
            area.locate(80.0, 80.0),
            Containment::OutsideRadius { .. }
        ));
    }

    #[test]
    fn polygon_area_handles_a_concave_l_shape() {
        let l_shape = vec![
            (0.0, 0.0),
            (0.0, 100.0),
            (50.0, 100.0),
            (50.0, 50.0),
            (100.0, 50.0),
            (100.0, 0.0),
        ];
        let area = OperatingArea::polygon(frame(), l_shape).expect("area");
        assert_eq!(area.locate(25.0, 75.0), Containment::Inside);
        assert_eq!(area.locate(75.0, 25.0), Containment::Inside);
        assert_eq!(area.locate(75.0, 75.0), Containment::OutsidePolygon);
        assert_eq!(area.locate(-1.0, 10.0), Containment::OutsidePolygon);
    }

    #[test]
    fn bad_areas_are_refused() {
        assert_eq!(
            OperatingArea::radius(frame(), -1.0),
            Err(AreaError::BadRadius(-1.0))
        );
        assert_eq!(
            OperatingArea::polygon(frame(), vec![(0.0, 0.0), (1.0, 1.0)]),
            Err(AreaError::TooFewVertices(2))
        );
        assert_eq!(
            OperatingArea::polygon(frame(), vec![(0.0, 0.0), (1.0, f64::NAN), (2.0, 0.0)]),
            Err(AreaError::BadVertex(1))
        );
    }
}
