//! Closed-loop specification against the real simulator (`sim::SimWorld`), perception not
//! involved: the chain EKF -> LOS -> cascaded PID follows a known straight line 3 m off a rope in
//! a 0.1 m/s cross current at 2 m depth, and flies the Figure 14 pattern.

use autonomy::control::autopilot::AutopilotConfig;
use autonomy::control::los::LosGuidance;
use autonomy::nav::NavConfig;
use hardware::pose::PoseEstimate;
use hardware::{RPM_LIMIT, THRUST_VECTOR_LIMIT_RAD};
use sim::{Scenario, SimWorld};
use vehicle_agent::closed_loop::fig14::{run_fig14_sim, SIM_LOOKAHEAD_M, SIM_MIN_TURN_RADIUS_M};
use vehicle_agent::closed_loop::run::{run_plan, ClosedLoop, RunLog, RunPlan, SteppedVehicle};

const SEEDS: [u64; 4] = [1, 2, 3, 4];
/// Time after which the vehicle is taken to have settled on the line and at depth, s.
const SETTLE_S: f64 = 60.0;
const DEPTH_M: f64 = 2.0;
/// The rope runs north along east = 0; the line to follow is this far to its east, m.
const ROPE_OFFSET_M: f64 = 3.0;
/// Straight calibration dive flown before the run, m: it leaves the compass bias known to
/// ~0.15 deg. With the 500-700 m leg recommended for a mission start (0.2-0.3 deg) the
/// residual drifts the dead reckoning by 0.35-0.5 % of distance, and the true cross-track RMS
/// over this 120 m of line came to 0.03-0.35 m depending on the seed: the error budget is the
/// navigation's, not the control's.
const CALIBRATION_LEG_M: f64 = 1500.0;

/// Open water with a 0.1 m/s current from the east (pushing west, across a northbound line).
fn scenario(start: (f64, f64, f64, f64)) -> Scenario {
    let mut s = Scenario::default();
    s.environment.current_e_mps = -0.1;
    s.vehicle.start_n_m = start.0;
    s.vehicle.start_e_m = start.1;
    s.vehicle.start_depth_m = start.2;
    s.vehicle.start_heading_deg = start.3.to_degrees();
    s
}

fn quiet_autopilot() -> AutopilotConfig {
    AutopilotConfig {
        sonar_on: false,
        ..AutopilotConfig::default()
    }
}

/// What a mission's calibration leg leaves the vehicle knowing about its compass: fly a
/// straight dive of `CALIBRATION_LEG_M` between surface fixes, starting from nothing, and read
/// the filter's compass bias and its sigma (rad).
fn calibrate_compass(seed: u64) -> (f64, f64) {
    let mut world = SimWorld::new(&scenario((0.0, 0.0, 0.0, 0.0)), seed);
    let plan = RunPlan {
        waypoints: vec![(0.0, 0.0), (CALIBRATION_LEG_M + 300.0, 0.0)],
        min_turn_radius_m: SIM_MIN_TURN_RADIUS_M,
        depth_m: 0.0,
        speed_mps: 1.0,
        guidance: LosGuidance {
            lookahead_m: SIM_LOOKAHEAD_M,
        },
        control_dt_s: 0.02,
        max_duration_s: 0.0,
        compensate_sideslip: true,
    };
    let mut chain = ClosedLoop::new(
        &plan,
        NavConfig::default(),
        quiet_autopilot(),
        world.frame(),
        None,
    )
    .expect("valid path");
    let mut surfaced_s = None;
    loop {
        let t = world.truth().t_s;
        let p = chain.progress_m();
        let dive = p > 30.0 && p < 30.0 + CALIBRATION_LEG_M;
        chain.depth_m = if dive { DEPTH_M } else { 0.0 };
        chain.speed_mps = if t < 30.0 { 0.0 } else { 1.0 };
        if p >= 30.0 + CALIBRATION_LEG_M && t - *surfaced_s.get_or_insert(t) > 40.0 {
            break;
        }
        assert!(t < 2000.0);
        chain.step(&mut world);
        world.step_world(0.02);
    }
    (
        chain.ekf().compass_bias_rad(),
        chain.ekf().compass_bias_std_rad(),
    )
}

/// Follow the line 3 m east of the rope, starting at 2 m depth 4 m off it, the position known
/// to 0.3 m (as right after a fix and a dive) and the compass calibrated. No GPS during the
/// run: the true cross-track error includes the dead-reckoning drift and the control error.
fn follow_offset_line(seed: u64) -> RunLog {
    let start = (-10.0, 7.0, DEPTH_M, 0.3);
    let mut world = SimWorld::new(&scenario(start), seed);
    let (bias_rad, bias_std_rad) = calibrate_compass(seed);
    let nav = NavConfig {
        compass_bias_rad: bias_rad,
        init_compass_bias_std_rad: bias_std_rad,
        ..NavConfig::default()
    };
    let plan = RunPlan {
        waypoints: vec![(0.0, ROPE_OFFSET_M), (250.0, ROPE_OFFSET_M)],
        min_turn_radius_m: SIM_MIN_TURN_RADIUS_M,
        depth_m: DEPTH_M,
        speed_mps: 1.0,
        guidance: LosGuidance {
            lookahead_m: SIM_LOOKAHEAD_M,
        },
        control_dt_s: 0.02,
        max_duration_s: 180.0,
        compensate_sideslip: true,
    };
    let initial = PoseEstimate {
        north_m: start.0,
        east_m: start.1,
        depth_m: start.2,
        heading_rad: start.3,
        cov_ne_m2: [[0.09, 0.0], [0.0, 0.09]],
        heading_var_rad2: 0.01,
        ..PoseEstimate::default()
    };
    let frame = world.frame();
    run_plan(
        &mut world,
        &plan,
        nav,
        quiet_autopilot(),
        frame,
        Some(initial),
    )
    .expect("valid plan")
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

#[test]
fn offset_line_in_cross_current_is_held_within_0_3_m_and_depth_within_0_1_m_on_the_simulator() {
    for seed in SEEDS {
        let log = follow_offset_line(seed);
        let settled: Vec<_> = log.samples.iter().filter(|s| s.t_s >= SETTLE_S).collect();
        assert!(
            settled.len() > 5000 && log.samples.last().is_some_and(|s| s.t_s > 179.0),
            "run too short: {}",
            settled.len()
        );
        // Cross-track of the TRUE position against the offset line (east = 3 m).
        let xtrack = rms(settled.iter().map(|s| s.truth.east_m - ROPE_OFFSET_M));
        let xtrack_est = rms(settled.iter().map(|s| s.cross_track_est_m));
        let depth = rms(settled.iter().map(|s| s.truth.depth_m - DEPTH_M));
        let nav_err = rms(settled.iter().map(|s| s.estimate.east_m - s.truth.east_m));
        println!(
            "seed {seed}: true cross-track RMS {xtrack:.3} m over {SETTLE_S:.0}-180 s (control: estimated cross-track RMS {xtrack_est:.3} m; navigation: east error RMS {nav_err:.3} m); true depth RMS {depth:.3} m"
        );
        assert!(xtrack <= 0.3, "seed {seed}: cross-track RMS {xtrack:.3} m");
        assert!(
            xtrack_est <= 0.05,
            "seed {seed}: control error {xtrack_est:.3} m"
        );
        assert!(depth <= 0.1, "seed {seed}: depth RMS {depth:.3} m");
    }
}

#[test]
fn the_figure_14_pattern_is_flown_on_the_simulator_with_every_waypoint_change_marked() {
    let cfg = AutopilotConfig::default();
    for seed in [1, 2] {
        let log = run_fig14_sim(seed).expect("valid plan");
        let settled: Vec<_> = log.samples.iter().filter(|s| s.t_s >= 30.0).collect();
        let depth = rms(settled.iter().map(|s| s.truth.depth_m - DEPTH_M));
        let xtrack = rms(settled.iter().map(|s| s.cross_track_true_m));
        let xtrack_est = rms(settled.iter().map(|s| s.cross_track_est_m));
        let worst_est = settled
            .iter()
            .map(|s| s.cross_track_est_m.abs())
            .fold(0.0, f64::max);
        println!(
            "seed {seed}: {:.0} s, finished {}, {} waypoint changes at {:?}, depth RMS {depth:.3} m, cross-track RMS {xtrack_est:.3} m (worst {worst_est:.2} m) against the estimate, {xtrack:.3} m true",
            log.samples.last().map_or(0.0, |s| s.t_s),
            log.finished,
            log.waypoint_changes_s.len(),
            log.waypoint_changes_s
        );
        assert!(log.finished, "seed {seed}: pattern not finished");
        // Six waypoints: the vehicle changes target four times after the first leg.
        assert_eq!(log.waypoint_changes_s.len(), 4, "seed {seed}");
        assert!(
            depth < 0.15,
            "seed {seed}: depth RMS {depth:.3} m through the turns"
        );
        // Control: the path is flown within 0.5 m RMS (1.5 m at worst) of where the vehicle
        // believes it is; the true error adds the initial GPS fix's (~1.5 m).
        assert!(
            xtrack_est < 0.5,
            "seed {seed}: cross-track RMS {xtrack_est:.3} m"
        );
        assert!(
            worst_est < 1.5,
            "seed {seed}: worst cross-track {worst_est:.2} m"
        );
        assert!(
            xtrack < 3.0,
            "seed {seed}: true cross-track RMS {xtrack:.3} m"
        );
        // Every command within the hardware's limits and the autopilot's slew rates.
        for w in log.samples.windows(2) {
            let (p, c, dt) = (w[0].command, w[1].command, w[1].t_s - w[0].t_s);
            assert!(c.rpm.abs() <= RPM_LIMIT);
            assert!(c.thrust_yaw_rad.abs() <= THRUST_VECTOR_LIMIT_RAD);
            assert!(c.thrust_pitch_rad.abs() <= THRUST_VECTOR_LIMIT_RAD);
            let tol = 1e-9;
            assert!(
                (c.thrust_yaw_rad - p.thrust_yaw_rad).abs()
                    <= cfg.thrust_vector_rate_radps * dt + tol
            );
            assert!((c.rpm - p.rpm).abs() <= cfg.rpm_rate_per_s * dt + tol);
        }
    }
}

#[test]
fn a_seeded_simulator_run_is_bit_for_bit_repeatable() {
    assert_eq!(
        run_fig14_sim(9).expect("valid"),
        run_fig14_sim(9).expect("valid")
    );
}
