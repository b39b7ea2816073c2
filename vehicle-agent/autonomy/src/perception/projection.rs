//! Detection to position: slant range to horizontal range from the object's and the vehicle's
//! depth and attitude, then into the local NED frame through the vehicle's pose estimate.
//!
//! Pure geometry on the navigation filter's belief; must never read the simulator's truth.

use super::detector::Detection;
use hardware::pose::PoseEstimate;
use hardware::Side;

/// Where an object seen at `detection` on `side` lies in the local frame (north_m, east_m), or
/// `None` when the geometry is impossible (slant shorter than the depth difference) or the return
/// comes from beyond the water column (object at or below the seabed, or slant range reaching the
/// seabed).
///
/// The sidescan fan is the body's y-z plane. With pitch theta, a point of that plane at depth
/// difference dz lies dz*tan(theta) ahead and sqrt(slant^2 - (dz/cos theta)^2) to the side; roll
/// only turns the point within the fan, so it does not move it once the side is known.
pub fn project(
    detection: &Detection,
    side: Side,
    pose: &PoseEstimate,
    object_depth_m: f64,
    seabed_depth_m: Option<f64>,
) -> Option<(f64, f64)> {
    let slant = detection.slant_range_m;
    if !(slant.is_finite() && object_depth_m.is_finite()) {
        return None;
    }
    if let Some(seabed) = seabed_depth_m {
        if object_depth_m >= seabed || slant >= seabed - pose.depth_m {
            return None;
        }
    }
    let dz = object_depth_m - pose.depth_m;
    let cos_p = pose.pitch_rad.cos();
    if cos_p <= 1e-6 {
        return None;
    }
    let dz_fan = dz / cos_p;
    let lateral_sq = slant * slant - dz_fan * dz_fan;
    if lateral_sq < 0.0 {
        return None;
    }
    let lateral = match side {
        Side::Starboard => lateral_sq.sqrt(),
        Side::Port => -lateral_sq.sqrt(),
    };
    let forward = dz * pose.pitch_rad.tan();
    let (sin_h, cos_h) = pose.heading_rad.sin_cos();
    Some((
        pose.north_m + forward * cos_h - lateral * sin_h,
        pose.east_m + forward * sin_h + lateral * cos_h,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::detector::DetectionKind;

    fn det(slant: f64) -> Detection {
        Detection {
            kind: DetectionKind::Rope,
            index: 0,
            slant_range_m: slant,
            ratio: 2.0,
            confidence: 0.5,
        }
    }

    #[test]
    fn level_vehicle_heading_north_puts_starboard_objects_east() {
        let pose = PoseEstimate {
            north_m: 10.0,
            east_m: 5.0,
            depth_m: 1.0,
            ..Default::default()
        };
        let (n, e) = project(&det(5.0), Side::Starboard, &pose, 4.0, Some(15.0)).unwrap();
        assert!(
            (n - 10.0).abs() < 1e-12 && (e - 9.0).abs() < 1e-12,
            "{n} {e}"
        );
        let (n, e) = project(&det(5.0), Side::Port, &pose, 4.0, Some(15.0)).unwrap();
        assert!((n - 10.0).abs() < 1e-12 && (e - 1.0).abs() < 1e-12);
    }

    #[test]
    fn heading_east_puts_starboard_objects_south() {
        let pose = PoseEstimate {
            heading_rad: std::f64::consts::FRAC_PI_2,
            ..Default::default()
        };
        let (n, e) = project(&det(3.0), Side::Starboard, &pose, 0.0, None).unwrap();
        assert!((n + 3.0).abs() < 1e-12 && e.abs() < 1e-12);
    }

    #[test]
    fn pitch_moves_the_fan_forward_for_deeper_objects() {
        let pose = PoseEstimate {
            pitch_rad: 0.1,
            ..Default::default()
        };
        // A point of the tilted fan at depth 2: check it is at slant distance and on the fan plane.
        let (n, e) = project(&det(6.0), Side::Starboard, &pose, 2.0, None).unwrap();
        assert!(((n * n + e * e + 4.0).sqrt() - 6.0).abs() < 1e-9);
        // Fan plane normal (forward axis) = (cos p, 0, -sin p) in (north, east, down).
        assert!((n * 0.1f64.cos() - 2.0 * 0.1f64.sin()).abs() < 1e-9);
    }

    #[test]
    fn impossible_or_seabed_returns_are_dropped() {
        let pose = PoseEstimate {
            depth_m: 1.0,
            ..Default::default()
        };
        assert_eq!(project(&det(0.5), Side::Port, &pose, 2.0, None), None);
        assert_eq!(
            project(&det(14.5), Side::Port, &pose, 2.0, Some(15.0)),
            None
        );
        assert_eq!(
            project(&det(3.0), Side::Port, &pose, 16.0, Some(15.0)),
            None
        );
        assert_eq!(project(&det(f64::NAN), Side::Port, &pose, 2.0, None), None);
    }
}
