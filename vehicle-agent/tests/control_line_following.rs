//! Closed-loop specification on the test plant (`control::plant::TestPlant`, a SAM-like stand-in
//! for the simulator): the whole chain EKF -> LOS -> cascaded PID follows a line 3 m off a rope in
//! a 0.1 m/s cross current, holds 2 m depth, and never drives an actuator past its limits.

use autonomy::control::autopilot::AutopilotConfig;
use autonomy::control::los::LosGuidance;
use autonomy::nav::NavConfig;
use hardware::pose::PoseEstimate;
use hardware::{RPM_LIMIT, THRUST_VECTOR_LIMIT_RAD};
use vehicle_agent::closed_loop::fig14::{run_fig14, PLANT_MIN_TURN_RADIUS_M};
use vehicle_agent::closed_loop::plant::{PlantConfig, TestPlant};
use vehicle_agent::closed_loop::run::{run_plan, RunLog, RunPlan};

/// Time after which the vehicle is taken to have settled on the line and at depth, s.
const SETTLE_S: f64 = 60.0;

/// A rope along north at east = 0; the vehicle follows the line 3 m to its east, starting at
/// 2 m depth 4 m off that line (just after a GPS fix and a dive: position known to 0.3 m), in a
/// 0.1 m/s current from the east (pushing west). No GPS during the run: the true cross-track
/// error includes the dead-reckoning drift as well as the control error.
fn follow_offset_line(seed: u64, compensate_sideslip: bool) -> RunLog {
    let plant_cfg = PlantConfig {
        current_ne_mps: (0.0, -0.1),
        north_m: -10.0,
        east_m: 7.0,
        depth_m: 2.0,
        heading_rad: 0.3,
        ..PlantConfig::default()
    };
    let origin = plant_cfg.origin;
    let mut plant = TestPlant::new(plant_cfg, seed);
    let rope_offset_m = 3.0;
    let plan = RunPlan {
        waypoints: vec![(0.0, rope_offset_m), (250.0, rope_offset_m)],
        min_turn_radius_m: PLANT_MIN_TURN_RADIUS_M,
        depth_m: 2.0,
        speed_mps: 1.0,
        guidance: LosGuidance { lookahead_m: 3.0 },
        control_dt_s: 0.02,
        max_duration_s: 180.0,
        compensate_sideslip,
    };
    let initial = PoseEstimate {
        north_m: -10.0,
        east_m: 7.0,
        depth_m: 2.0,
        heading_rad: 0.3,
        cov_ne_m2: [[0.09, 0.0], [0.0, 0.09]],
        heading_var_rad2: 0.01,
        ..PoseEstimate::default()
    };
    run_plan(
        &mut plant,
        &plan,
        NavConfig::default(),
        AutopilotConfig::default(),
        origin,
        Some(initial),
    )
    .expect("valid plan")
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

#[test]
fn offset_line_in_cross_current_is_held_within_0_3_m_and_depth_within_0_1_m() {
    for seed in 1..=4 {
        let log = follow_offset_line(seed, true);
        let settled: Vec<_> = log.samples.iter().filter(|s| s.t_s >= SETTLE_S).collect();
        assert!(
            settled.len() > 5000 && log.samples.last().is_some_and(|s| s.t_s > 179.0),
            "run too short: {}",
            settled.len()
        );
        let xtrack = rms(settled.iter().map(|s| s.cross_track_true_m));
        let depth = rms(settled.iter().map(|s| s.truth.depth_m - 2.0));
        let xtrack_est = rms(settled.iter().map(|s| s.cross_track_est_m));
        println!("seed {seed}: true cross-track RMS {xtrack:.3} m (estimated {xtrack_est:.3} m), depth RMS {depth:.3} m");
        assert!(xtrack <= 0.3, "seed {seed}: cross-track RMS {xtrack:.3} m");
        assert!(depth <= 0.1, "seed {seed}: depth RMS {depth:.3} m");
    }
}

#[test]
fn plain_los_sits_downstream_of_the_line_and_crab_compensation_removes_it() {
    // Plain LOS balances the current with a standing error e = lookahead * tan(crab angle),
    // 0.3 m here; steering the course over ground (sideslip from the DVL) removes it.
    let mean_after_settling = |log: &RunLog| {
        let v: Vec<f64> = log
            .samples
            .iter()
            .filter(|s| s.t_s >= SETTLE_S)
            .map(|s| s.cross_track_est_m)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    for seed in [5, 6] {
        let plain = mean_after_settling(&follow_offset_line(seed, false));
        let crab = mean_after_settling(&follow_offset_line(seed, true));
        println!("seed {seed}: mean cross-track plain LOS {plain:.3} m, with crab compensation {crab:.3} m");
        // The current pushes west, to port of a northbound line: negative cross-track.
        assert!(plain < -0.2, "plain LOS offset {plain:.3}");
        assert!(crab.abs() < 0.05, "compensated offset {crab:.3}");
    }
}

#[test]
fn actuators_stay_within_their_limits_and_slew_rates() {
    let log = run_fig14(3).expect("valid plan");
    let cfg = AutopilotConfig::default();
    let mut prev: Option<(f64, hardware::ActuatorCommand)> = None;
    for s in &log.samples {
        let c = s.command;
        assert!(c.rpm.abs() <= RPM_LIMIT);
        assert!(c.thrust_yaw_rad.abs() <= THRUST_VECTOR_LIMIT_RAD);
        assert!(c.thrust_pitch_rad.abs() <= THRUST_VECTOR_LIMIT_RAD);
        assert!((0.0..=1.0).contains(&c.vbs_fraction));
        if let Some((t0, p)) = prev {
            let dt = s.t_s - t0;
            let tol = 1e-9;
            assert!(
                (c.thrust_yaw_rad - p.thrust_yaw_rad).abs()
                    <= cfg.thrust_vector_rate_radps * dt + tol
            );
            assert!(
                (c.thrust_pitch_rad - p.thrust_pitch_rad).abs()
                    <= cfg.thrust_vector_rate_radps * dt + tol
            );
            assert!((c.rpm - p.rpm).abs() <= cfg.rpm_rate_per_s * dt + tol);
            assert!((c.vbs_fraction - p.vbs_fraction).abs() <= cfg.vbs_rate_per_s * dt + tol);
        }
        prev = Some((s.t_s, c));
    }
}

#[test]
fn the_figure_14_pattern_is_flown_to_the_end_with_every_waypoint_change_marked() {
    for seed in [1, 2] {
        let log = run_fig14(seed).expect("valid plan");
        assert!(log.finished, "seed {seed}: pattern not finished");
        // Six waypoints: the vehicle changes target four times after the first leg.
        assert_eq!(
            log.waypoint_changes_s.len(),
            4,
            "seed {seed}: {:?}",
            log.waypoint_changes_s
        );
        let settled: Vec<_> = log.samples.iter().filter(|s| s.t_s >= 30.0).collect();
        let depth = rms(settled.iter().map(|s| s.truth.depth_m - 2.0));
        assert!(
            depth < 0.15,
            "seed {seed}: depth RMS {depth:.3} through the turns"
        );
    }
}

#[test]
fn a_seeded_run_is_bit_for_bit_repeatable() {
    let a = run_fig14(9).expect("valid");
    let b = run_fig14(9).expect("valid");
    assert_eq!(a, b);
}
