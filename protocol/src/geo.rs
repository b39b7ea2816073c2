//! The local frame: metres north and east of a farm origin, and its conversion to WGS-84.
//!
//! Farms span at most a few kilometres, so a tangent-plane approximation with the WGS-84 radii of
//! curvature at the origin is accurate to millimetres over a farm.

use serde::{Deserialize, Serialize};

/// WGS-84 semi-major axis.
const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 first eccentricity squared.
const WGS84_E2: f64 = 6.694_379_990_14e-3;

/// A local NED tangent plane anchored at `lat`, `lon` (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct LocalFrame {
    pub lat: f64,
    pub lon: f64,
}

impl LocalFrame {
    /// The frame anchored at an origin in degrees.
    pub fn new(lat: f64, lon: f64) -> Self {
        Self { lat, lon }
    }

    /// Metres per radian of latitude (meridional radius) and of longitude (parallel radius).
    fn radii_m(&self) -> (f64, f64) {
        let phi = self.lat.to_radians();
        let s = phi.sin();
        let w = (1.0 - WGS84_E2 * s * s).sqrt();
        let meridional = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w);
        let normal = WGS84_A_M / w;
        (meridional, normal * phi.cos())
    }

    /// Local (north, east) metres of a WGS-84 position in degrees.
    pub fn to_local(&self, lat: f64, lon: f64) -> (f64, f64) {
        let (rn, re) = self.radii_m();
        (
            (lat - self.lat).to_radians() * rn,
            (lon - self.lon).to_radians() * re,
        )
    }

    /// WGS-84 (lat, lon) degrees of a local (north, east) position in metres.
    pub fn to_geo(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let (rn, re) = self.radii_m();
        (
            self.lat + (north_m / rn).to_degrees(),
            self.lon + (east_m / re).to_degrees(),
        )
    }
}

/// Wrap an angle to [-pi, pi): headings in the local frame, on the vehicle and on the shore.
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let a = (angle_rad + std::f64::consts::PI).rem_euclid(two_pi);
    a - std::f64::consts::PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn local_and_geo_are_inverse() {
        let frame = LocalFrame::new(58.249721, 11.44624);
        let (lat, lon) = frame.to_geo(120.0, 253.0);
        let (n, e) = frame.to_local(lat, lon);
        assert!((n - 120.0).abs() < 1e-9 && (e - 253.0).abs() < 1e-9);
    }

    #[test]
    fn one_degree_of_latitude_is_about_111_km() {
        let frame = LocalFrame::new(58.0, 11.0);
        let (n, e) = frame.to_local(59.0, 11.0);
        assert!((n - 111_400.0).abs() < 500.0, "{n}");
        assert_eq!(e, 0.0);
    }
}
