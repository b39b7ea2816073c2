//! Specification of path smoothing and LOS guidance: flyable paths (no arc tighter than the
//! turn radius, no gaps or kinks), the end-of-line turn and its bulb form for close lines.

use std::f64::consts::PI;

use autonomy::control::los::{LosGuidance, PathFollower};
use autonomy::control::path::{line_turn, smooth_path, Path, PathError};
use hardware::pose::wrap_angle;

/// Walk the path in small steps: positions must be continuous and headings must change no
/// faster than 1/r per metre.
fn assert_flyable(path: &Path, r: f64) {
    let ds = 0.05;
    let steps = (path.length_m() / ds) as usize;
    let mut prev = path.point_at(0.0);
    for k in 1..=steps {
        let p = path.point_at(k as f64 * ds);
        let jump = (p.0 - prev.0).hypot(p.1 - prev.1);
        assert!(
            jump <= ds * 1.001 + 1e-9,
            "gap of {jump} m at s={}",
            k as f64 * ds
        );
        let turn = wrap_angle(p.2 - prev.2).abs();
        assert!(
            turn <= ds / r * 1.01 + 1e-9,
            "kink of {turn} rad at s={}",
            k as f64 * ds
        );
        prev = p;
    }
    assert!(path.min_radius_m() >= r - 1e-9);
}

#[test]
fn wide_line_turn_is_quarter_straight_quarter_and_lands_on_the_next_line() {
    let r = 5.0;
    let turn = line_turn(30.0, 0.0, 0.0, 14.0, true, r).expect("valid");
    assert_flyable(&turn, r);
    let (n, e, h) = turn.point_at(turn.length_m());
    assert!(
        (n - 30.0).abs() < 1e-9 && (e - 14.0).abs() < 1e-9,
        "ends at ({n}, {e})"
    );
    assert!((wrap_angle(h - PI)).abs() < 1e-9);
    assert!((turn.length_m() - (PI * r + 4.0)).abs() < 1e-9);
    // Never past the end of the line further than the radius.
    assert!(
        (0..=100).all(|k| turn.point_at(turn.length_m() * k as f64 / 100.0).0 <= 30.0 + r + 1e-9)
    );
}

#[test]
fn close_lines_get_a_wider_bulb_turn_not_a_tighter_one() {
    let r = 5.0;
    for spacing in [0.0, 2.0, 6.0, 9.99] {
        for right in [true, false] {
            let turn = line_turn(0.0, 0.0, 0.5, spacing, right, r).expect("valid");
            assert_flyable(&turn, r);
            let (n, e, h) = turn.point_at(turn.length_m());
            let side = if right { 1.0 } else { -1.0 };
            // The next line is `spacing` to the chosen side of the start, heading back.
            let (s, c) = 0.5f64.sin_cos();
            let (en, ee) = (-s * spacing * side, c * spacing * side);
            assert!(
                (n - en).abs() < 1e-6 && (e - ee).abs() < 1e-6,
                "spacing {spacing}: ends at ({n}, {e})"
            );
            assert!(wrap_angle(h - 0.5 - PI).abs() < 1e-6);
            // A bulb turn is longer than a semicircle of the turn radius.
            assert!(turn.length_m() > PI * r);
        }
    }
}

#[test]
fn lawnmower_waypoints_become_a_flyable_path_near_every_line() {
    let r = 5.0;
    let wps = [
        (0.0, 0.0),
        (40.0, 0.0),
        (40.0, 6.0),
        (0.0, 6.0),
        (0.0, 18.0),
        (40.0, 18.0),
    ];
    let path = smooth_path(&wps, r).expect("valid");
    assert_flyable(&path, r);
    // Mid-points of each survey line lie on the path.
    for (n, e) in [(20.0, 0.0), (20.0, 6.0), (20.0, 18.0)] {
        let (_, xt, _) = path.closest(n, e);
        assert!(xt.abs() < 1e-6, "line through ({n}, {e}) missed by {xt}");
    }
    let (n, e, _) = path.point_at(path.length_m());
    assert!((n - 40.0).abs() < 1e-9 && (e - 18.0).abs() < 1e-9);
}

#[test]
fn gentle_corners_are_rounded_and_sharp_ones_flown_past_the_waypoint() {
    let r = 4.0;
    let gentle = smooth_path(&[(0.0, 0.0), (20.0, 0.0), (40.0, 20.0)], r).expect("valid");
    assert_flyable(&gentle, r);
    assert!(gentle.length_m() < 20.0 + 20.0 * 2f64.sqrt());
    let sharp = smooth_path(&[(0.0, 0.0), (20.0, 0.0), (18.0, 3.0), (0.0, 3.5)], r).expect("valid");
    assert_flyable(&sharp, r);
    let (n, e, _) = sharp.point_at(sharp.length_m());
    assert!((n - 0.0).abs() < 1e-9 && (e - 3.5).abs() < 1e-9);
}

#[test]
fn bad_inputs_are_named_errors() {
    assert_eq!(
        smooth_path(&[(1.0, 1.0)], 3.0),
        Err(PathError::TooFewWaypoints(1))
    );
    assert_eq!(
        smooth_path(&[(1.0, 1.0), (1.0, 1.0)], 3.0),
        Err(PathError::TooFewWaypoints(1))
    );
    assert!(matches!(
        smooth_path(&[(0.0, 0.0), (f64::NAN, 1.0)], 3.0),
        Err(PathError::NonFiniteWaypoint { index: 1, .. })
    ));
    assert_eq!(
        smooth_path(&[(0.0, 0.0), (1.0, 1.0)], 0.0),
        Err(PathError::BadTurnRadius(0.0))
    );
    assert_eq!(
        line_turn(0.0, 0.0, 0.0, -1.0, true, 3.0),
        Err(PathError::BadSpacing(-1.0))
    );
}

#[test]
fn closest_reports_progress_cross_track_and_heading() {
    let path = smooth_path(&[(0.0, 0.0), (100.0, 0.0)], 3.0).expect("valid");
    let (s, xt, h) = path.closest(30.0, -2.0);
    assert!((s - 30.0).abs() < 1e-9 && (xt + 2.0).abs() < 1e-9 && h.abs() < 1e-12);
}

#[test]
fn path_follower_flies_a_bulb_turn_in_order() {
    let r = 5.0;
    let path = smooth_path(&[(0.0, 0.0), (30.0, 0.0), (30.0, 2.0), (0.0, 2.0)], r).expect("valid");
    let mut follower = PathFollower::new(path.clone(), LosGuidance { lookahead_m: 3.0 });
    // A kinematic vehicle flying the LOS heading at 1 m/s.
    let (mut n, mut e, mut psi) = (0.0, 0.0, 0.0f64);
    let mut last_s = 0.0;
    for _ in 0..20_000 {
        let out = follower.update(n, e);
        assert!(follower.s_m >= last_s);
        last_s = follower.s_m;
        let dpsi = wrap_angle(out.heading_setpoint_rad - psi).clamp(-0.02, 0.02);
        psi += dpsi;
        n += 0.1 * psi.cos();
        e += 0.1 * psi.sin();
        if follower.finished(1.0) {
            break;
        }
    }
    assert!(
        follower.finished(1.0),
        "stopped at s={} of {}",
        follower.s_m,
        path.length_m()
    );
}

#[test]
fn curvature_is_plus_one_over_r_on_starboard_arcs_minus_on_port_and_zero_on_lines() {
    let r = 5.0;
    // A wide turn to starboard: quarter arc, straight, quarter arc.
    let turn = line_turn(30.0, 0.0, 0.0, 14.0, true, r).expect("valid");
    let quarter = PI / 2.0 * r;
    assert!((turn.curvature_at(0.5 * quarter) - 1.0 / r).abs() < 1e-12);
    assert!(turn.curvature_at(quarter + 2.0).abs() < 1e-12);
    assert!((turn.curvature_at(turn.length_m() - 0.5 * quarter) - 1.0 / r).abs() < 1e-12);
    let port = line_turn(30.0, 0.0, 0.0, 14.0, false, r).expect("valid");
    assert!((port.curvature_at(0.5 * quarter) + 1.0 / r).abs() < 1e-12);
    // Outside the path: clamped to its ends; nonsense in, nothing turned.
    assert!((turn.curvature_at(-10.0) - 1.0 / r).abs() < 1e-12);
    assert_eq!(turn.curvature_at(f64::NAN), 0.0);
}

#[test]
fn the_turn_rate_feed_forward_reads_the_arc_ahead_and_scales_with_speed() {
    use autonomy::control::los::{path_turn_rate_radps, TURN_RATE_PREVIEW_S};
    let r = 10.0;
    let path = smooth_path(&[(0.0, 0.0), (50.0, 0.0), (50.0, 50.0)], r).expect("valid");
    // The corner's arc starts r before the corner at 50 m: 40 m along.
    let arc_start_m = 50.0 - r;
    let speed = 1.0;
    let lead_m = speed * TURN_RATE_PREVIEW_S;
    assert_eq!(
        path_turn_rate_radps(&path, arc_start_m - lead_m - 1.0, speed),
        0.0
    );
    let rate = path_turn_rate_radps(&path, arc_start_m - lead_m + 0.5, speed);
    assert!((rate - speed / r).abs() < 1e-9, "rate {rate}");
    assert!((path_turn_rate_radps(&path, arc_start_m + 1.0, 2.0) - 2.0 / r).abs() < 1e-9);
    assert_eq!(path_turn_rate_radps(&path, arc_start_m, -1.0), 0.0);
}

#[test]
fn on_heading_the_autopilot_asks_for_exactly_the_fed_forward_turn_rate() {
    use autonomy::control::autopilot::{Autopilot, AutopilotConfig, Setpoints};
    use hardware::pose::PoseEstimate;
    let mut ap = Autopilot::new(AutopilotConfig::default());
    let pose = PoseEstimate {
        heading_rad: 0.4,
        depth_m: 2.0,
        u_mps: 1.0,
        yaw_rate_radps: 0.1,
        ..PoseEstimate::default()
    };
    let sp = Setpoints {
        heading_rad: 0.4,
        depth_m: 2.0,
        speed_mps: 1.0,
    };
    ap.update_with_turn_rate(0.0, &pose, sp, 0.1);
    ap.update_with_turn_rate(0.02, &pose, sp, 0.1);
    assert!((ap.cascade().yaw_rate_setpoint_radps - 0.1).abs() < 1e-12);
    // Without it the heading loop asks for no turn at all (and lags the path).
    let mut plain = Autopilot::new(AutopilotConfig::default());
    plain.update(0.0, &pose, sp);
    assert!(plain.cascade().yaw_rate_setpoint_radps.abs() < 0.05);
}
