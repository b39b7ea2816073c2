//! The navigation filter against the real simulator (`sim::SimWorld`: its dynamics, current,
//! sensor noise, biases and dropouts), flown by the on-board chain, perception not involved.
//! Specifies: compass calibration on a straight dive between surface fixes, dead-reckoning drift
//! under 1 % of distance, graceful DVL dropout, GPS pull-back and filter consistency (NEES).

use autonomy::control::autopilot::AutopilotConfig;
use autonomy::control::los::LosGuidance;
use autonomy::nav::NavConfig;
use hardware::pose::wrap_angle;
use hardware::SensorKind;
use sim::{FaultKind, FaultSpec, Scenario, SimWorld};
use vehicle_agent::closed_loop::fig14::{SIM_LOOKAHEAD_M, SIM_MIN_TURN_RADIUS_M};
use vehicle_agent::closed_loop::run::{ClosedLoop, RunPlan, RunSample, SteppedVehicle};

const SEEDS: [u64; 4] = [1, 2, 3, 4];
/// Control period, s.
const DT_S: f64 = 0.02;
/// Depth of the dived legs, m.
const DIVE_DEPTH_M: f64 = 2.0;
/// Time at rest on the surface before moving (GPS fixes converge), s.
const REST_S: f64 = 30.0;
/// The straight calibration leg under water, m.
const CALIBRATION_LEG_M: f64 = 500.0;

/// Open water 15 m deep with a 0.1 m/s current from the west, the vehicle at rest on the
/// surface at the origin.
fn scenario(faults: Vec<FaultSpec>) -> Scenario {
    let mut s = Scenario::default();
    s.environment.current_e_mps = 0.1;
    s.vehicle.start_n_m = 0.0;
    s.vehicle.start_e_m = 0.0;
    s.vehicle.start_depth_m = 0.0;
    s.faults = faults;
    s
}

/// One phase of a trial: fly to `until_m` along the path at `depth_m` (0 = on the surface).
#[derive(Clone, Copy)]
struct Phase {
    until_m: f64,
    depth_m: f64,
}

/// What a trial logs every control step, with the filter's view.
struct Step {
    sample: RunSample,
    progress_m: f64,
    compass_bias_std_rad: f64,
    cov_ne: [[f64; 2]; 2],
}

impl Step {
    fn error_ne(&self) -> (f64, f64) {
        (
            self.sample.estimate.north_m - self.sample.truth.north_m,
            self.sample.estimate.east_m - self.sample.truth.east_m,
        )
    }
    fn error_m(&self) -> f64 {
        let (n, e) = self.error_ne();
        n.hypot(e)
    }
    fn heading_error_rad(&self) -> f64 {
        wrap_angle(self.sample.estimate.heading_rad - self.sample.truth.heading_rad)
    }
    fn position_std_m(&self) -> f64 {
        self.sample.estimate.position_std_m()
    }
    fn underwater(&self) -> bool {
        self.sample.truth.depth_m > 1.0
    }
}

/// Fly north along `waypoints` through `phases` (rest first), ending with `final_surface_s` on
/// the surface. The filter starts knowing nothing (as the autonomy starts it).
fn trial(
    seed: u64,
    faults: Vec<FaultSpec>,
    waypoints: Vec<(f64, f64)>,
    phases: &[Phase],
    final_surface_s: f64,
) -> Vec<Step> {
    trial_with(
        NavConfig::default(),
        seed,
        faults,
        waypoints,
        phases,
        final_surface_s,
    )
}

/// [`trial`] with a given filter configuration.
fn trial_with(
    nav: NavConfig,
    seed: u64,
    faults: Vec<FaultSpec>,
    waypoints: Vec<(f64, f64)>,
    phases: &[Phase],
    final_surface_s: f64,
) -> Vec<Step> {
    let sc = scenario(faults);
    let mut world = SimWorld::new(&sc, seed);
    let plan = RunPlan {
        waypoints,
        min_turn_radius_m: SIM_MIN_TURN_RADIUS_M,
        depth_m: 0.0,
        speed_mps: 1.0,
        guidance: LosGuidance {
            lookahead_m: SIM_LOOKAHEAD_M,
        },
        control_dt_s: DT_S,
        max_duration_s: 0.0,
        compensate_sideslip: true,
    };
    let autopilot = AutopilotConfig {
        sonar_on: false,
        ..AutopilotConfig::default()
    };
    let mut chain =
        ClosedLoop::new(&plan, nav, autopilot, world.frame(), None).expect("valid path");
    let mut log = Vec::new();
    let mut surfaced_at: Option<f64> = None;
    loop {
        let t = world.truth().t_s;
        let p = chain.progress_m();
        chain.speed_mps = if t < REST_S { 0.0 } else { 1.0 };
        let phase = phases.iter().find(|ph| p < ph.until_m);
        chain.depth_m = phase.map_or(0.0, |ph| ph.depth_m);
        if phase.is_none() {
            let since = *surfaced_at.get_or_insert(t);
            if t - since >= final_surface_s {
                break;
            }
        }
        let sample = chain.step(&mut world);
        let est = sample.estimate;
        log.push(Step {
            sample,
            progress_m: p,
            compass_bias_std_rad: chain.ekf().compass_bias_std_rad(),
            cov_ne: est.cov_ne_m2,
        });
        assert!(t < 5000.0, "trial did not end");
        world.step_world(DT_S);
    }
    log
}

/// Rest, a straight calibration dive, surface fixes: the start of every mission.
fn calibration_phases() -> Vec<Phase> {
    calibration_phases_of(CALIBRATION_LEG_M)
}

/// Rest, 30 m on the surface, a straight dive of `leg_m`.
fn calibration_phases_of(leg_m: f64) -> Vec<Phase> {
    vec![
        Phase {
            until_m: 30.0,
            depth_m: 0.0,
        },
        Phase {
            until_m: 30.0 + leg_m,
            depth_m: DIVE_DEPTH_M,
        },
    ]
}

fn straight_north(length_m: f64) -> Vec<(f64, f64)> {
    vec![(0.0, 0.0), (length_m, 0.0)]
}

fn at(log: &[Step], t_s: f64) -> &Step {
    let i = log
        .partition_point(|s| s.sample.t_s < t_s)
        .min(log.len() - 1);
    &log[i]
}

/// The calibration dive: north from a surface fix, a straight leg at depth, then 40 s of fixes.
fn calibration_dive(seed: u64) -> Vec<Step> {
    trial(
        seed,
        vec![],
        straight_north(1000.0),
        &calibration_phases(),
        40.0,
    )
}

#[test]
fn a_straight_dive_between_surface_fixes_calibrates_the_compass() {
    for seed in SEEDS {
        let log = calibration_dive(seed);
        let end = log.last().expect("steps");
        let dived = log.iter().find(|s| s.underwater()).expect("dived");
        let before = dived.heading_error_rad().to_degrees();
        let after = end.heading_error_rad().to_degrees();
        println!(
            "seed {seed}: heading error {before:.2} deg before, {after:.2} deg after; compass bias sigma {:.2} -> {:.2} deg",
            dived.compass_bias_std_rad.to_degrees(),
            end.compass_bias_std_rad.to_degrees()
        );
        assert!(end.compass_bias_std_rad.to_degrees() < 0.35);
        assert!(
            after.abs() < 0.7,
            "seed {seed}: heading error {after:.2} deg"
        );
    }
}

#[test]
fn the_compass_bias_sigma_falls_with_the_length_of_the_calibration_dive() {
    // How long a calibration leg the mission start needs: sigma and heading error after 40 s
    // of fixes at the end of straight dives of several lengths (1 m/s, 2 m depth).
    let mut sigma_by_leg = Vec::new();
    for leg_m in [100.0, 200.0, 300.0, 400.0, 500.0, 700.0] {
        let (mut sigma_deg, mut rms_deg) = (0.0, 0.0);
        for seed in SEEDS {
            let log = trial(
                seed,
                vec![],
                straight_north(leg_m + 200.0),
                &calibration_phases_of(leg_m),
                40.0,
            );
            let end = log.last().expect("steps");
            sigma_deg += end.compass_bias_std_rad.to_degrees() / SEEDS.len() as f64;
            rms_deg += end.heading_error_rad().to_degrees().powi(2) / SEEDS.len() as f64;
        }
        println!(
            "calibration dive {leg_m:.0} m: compass bias sigma {sigma_deg:.2} deg, heading error RMS {:.2} deg over {} seeds",
            rms_deg.sqrt(),
            SEEDS.len()
        );
        sigma_by_leg.push((leg_m, sigma_deg));
    }
    assert!(sigma_by_leg.windows(2).all(|w| w[1].1 < w[0].1));
    assert!(sigma_by_leg[0].1 > 0.6);
    assert!(sigma_by_leg[4].1 < 0.3, "{sigma_by_leg:?}");
}

/// Surface run between the calibration and the dead-reckoning leg, m.
const SURFACE_RUN_M: f64 = 40.0;
/// Where the dead-reckoning leg starts along the path, m.
const DR_START_M: f64 = 30.0 + CALIBRATION_LEG_M + SURFACE_RUN_M;
/// Length of the dead-reckoning leg, m.
const DR_LEG_M: f64 = 600.0;

/// The shape of the dead-reckoning leg.
#[derive(Clone, Copy, PartialEq)]
enum Pattern {
    /// Straight on north: the worst case for a heading error.
    Straight,
    /// 200 m legs 30 m apart: turns, with the current now ahead, now astern.
    LawnMower,
}

/// Calibration, then `DR_LEG_M` of dead reckoning under water from `DR_START_M`, then the
/// surface.
fn mission(seed: u64, faults: Vec<FaultSpec>, pattern: Pattern) -> Vec<Step> {
    let north = DR_START_M - 30.0;
    let waypoints = match pattern {
        Pattern::Straight => straight_north(DR_START_M + DR_LEG_M + 100.0),
        Pattern::LawnMower => vec![
            (0.0, 0.0),
            (north, 0.0),
            (north + 200.0, 0.0),
            (north + 200.0, 30.0),
            (north, 30.0),
            (north, 60.0),
            (north + 200.0, 60.0),
            (north + 200.0, 90.0),
            (north, 90.0),
        ],
    };
    let mut phases = calibration_phases();
    phases.push(Phase {
        until_m: DR_START_M,
        depth_m: 0.0,
    });
    phases.push(Phase {
        until_m: DR_START_M + DR_LEG_M,
        depth_m: DIVE_DEPTH_M,
    });
    trial(seed, faults, waypoints, &phases, 40.0)
}

/// The steps of the dead-reckoning leg while under water.
fn dr_leg(log: &[Step]) -> &[Step] {
    let first = log
        .iter()
        .position(|s| s.progress_m > DR_START_M && s.underwater())
        .expect("dived for the DR leg");
    let len = log[first..]
        .iter()
        .position(|s| !s.underwater())
        .expect("surfaced after the DR leg");
    &log[first..first + len]
}

fn distance_m(steps: &[Step]) -> f64 {
    steps
        .windows(2)
        .map(|w| {
            (w[1].sample.truth.north_m - w[0].sample.truth.north_m)
                .hypot(w[1].sample.truth.east_m - w[0].sample.truth.east_m)
        })
        .sum()
}

#[test]
fn dead_reckoning_with_the_dvl_drifts_under_one_percent_of_distance() {
    for pattern in [Pattern::Straight, Pattern::LawnMower] {
        for seed in SEEDS {
            let log = mission(seed, vec![], pattern);
            let leg = dr_leg(&log);
            let (first, last) = (&leg[0], &leg[leg.len() - 1]);
            let (e0, e1) = (first.error_ne(), last.error_ne());
            let drift_m = (e1.0 - e0.0).hypot(e1.1 - e0.1);
            let dist = distance_m(leg);
            println!(
                "{}, seed {seed}: drift {drift_m:.2} m over {dist:.0} m = {:.2} % (error {:.2} -> {:.2} m, std {:.2} -> {:.2} m)",
                if pattern == Pattern::Straight { "straight" } else { "lawn-mower" },
                100.0 * drift_m / dist,
                first.error_m(),
                last.error_m(),
                first.position_std_m(),
                last.position_std_m()
            );
            assert!(dist > 550.0, "seed {seed}: only {dist:.0} m under water");
            assert!(drift_m <= 0.01 * dist, "seed {seed}: drift {drift_m:.2} m");
        }
    }
}

/// The time the fault-free lawn-mower reaches its first turn under water (20 m before it), s:
/// a dropout there spans the turn, where the velocity over ground in body axes changes.
fn first_turn_s(seed: u64) -> f64 {
    let clean = mission(seed, vec![], Pattern::LawnMower);
    let turn_m = DR_START_M - 30.0 + 200.0 - 20.0;
    clean
        .iter()
        .find(|s| s.progress_m > turn_m)
        .expect("reached the turn")
        .sample
        .t_s
        .round()
}

fn velocity_error_mps(s: &Step) -> f64 {
    let (e, t) = (&s.sample.estimate, &s.sample.truth);
    (e.u_mps - t.u_mps).hypot(e.v_mps - t.v_mps)
}

#[test]
fn a_60_s_dvl_dropout_grows_error_and_covariance_then_the_dvl_and_gps_bring_them_back() {
    for seed in SEEDS {
        let gap_s = first_turn_s(seed);
        let end_s = gap_s + 60.0;
        let log = mission(
            seed,
            vec![FaultSpec {
                at_s: gap_s,
                kind: FaultKind::Dropout(SensorKind::Dvl),
                duration_s: 60.0,
                ..FaultSpec::default()
            }],
            Pattern::LawnMower,
        );
        let before = at(&log, gap_s - 0.5);
        let during = at(&log, end_s - 0.5);
        let after = at(&log, end_s + 30.0);
        let later = at(&log, end_s + 150.0);
        let grown_m = {
            let (a, b) = (before.error_ne(), during.error_ne());
            (b.0 - a.0).hypot(b.1 - a.1)
        };
        let leg = dr_leg(&log);
        let surfacing = &leg[leg.len() - 1];
        let end = log.last().expect("steps");
        println!(
            "seed {seed}: gap {gap_s:.0}-{end_s:.0} s: error {:.2} -> {:.2} m (moved {grown_m:.2} m), std {:.2} -> {:.2} m, velocity error {:.3} m/s at the end of the gap, {:.3} 30 s after; std 150 s after {:.2} m; surfacing: error {:.2} m std {:.2} m -> after 40 s of GPS error {:.2} m std {:.2} m",
            before.error_m(),
            during.error_m(),
            before.position_std_m(),
            during.position_std_m(),
            velocity_error_mps(during),
            velocity_error_mps(after),
            later.position_std_m(),
            surfacing.error_m(),
            surfacing.position_std_m(),
            end.error_m(),
            end.position_std_m(),
        );
        // Degrades: the error moves and the covariance says so, the error within 3 sigma.
        assert!(
            grown_m > 0.3,
            "seed {seed}: error moved only {grown_m:.2} m"
        );
        assert!(during.position_std_m() > before.position_std_m() + 1.5);
        assert!(during.error_m() < 3.0 * std::f64::consts::SQRT_2 * during.position_std_m());
        // Recovers: the velocity is re-acquired and the covariance stops growing.
        assert!(velocity_error_mps(during) > 0.05);
        assert!(velocity_error_mps(after) < 0.03, "seed {seed}");
        assert!(after.position_std_m() < during.position_std_m());
        assert!(later.position_std_m() < during.position_std_m());
        // GPS at the surface: the covariance falls to what the receiver allows, the error with it.
        assert!(end.position_std_m() < 0.7 * surfacing.position_std_m());
        assert!(end.error_m() < 3.0 * std::f64::consts::SQRT_2 * end.position_std_m());
    }
}

#[test]
fn gps_fixes_at_the_surface_pull_back_a_drifted_estimate() {
    // The calibration dive is flown with the compass bias unknown (1.5 deg sigma): the estimate
    // drifts by up to ~3 % of 500 m before it surfaces.
    for seed in SEEDS {
        let log = calibration_dive(seed);
        let dived = log.iter().rposition(|s| s.underwater()).expect("dived");
        let (before, end) = (&log[dived], log.last().expect("steps"));
        println!(
            "seed {seed}: before surfacing error {:.2} m (std {:.2}), after 40 s of fixes {:.2} m (std {:.2})",
            before.error_m(),
            before.position_std_m(),
            end.error_m(),
            end.position_std_m()
        );
        assert!(end.position_std_m() < 0.5 * before.position_std_m());
        assert!(
            end.error_m() < (0.5 * before.error_m()).max(GPS_LEVEL_ERROR_M),
            "seed {seed}: error {:.2} m",
            end.error_m()
        );
    }
}

/// Horizontal error the simulated receiver alone leaves (1.5 m white and 1.5 m wandering per
/// axis: about 3 m RMS horizontally), m.
const GPS_LEVEL_ERROR_M: f64 = 4.0;

/// Error the filter adds between the last GPS fix and DVL lock when it dives, m.
fn lost_diving_m(nav: NavConfig, seed: u64) -> f64 {
    let phases = [
        calibration_phases()[0],
        Phase {
            until_m: 150.0,
            depth_m: DIVE_DEPTH_M,
        },
    ];
    let log = trial_with(nav, seed, vec![], straight_north(300.0), &phases, 0.0);
    let last_fix = log
        .iter()
        .position(|s| s.sample.t_s > REST_S + 5.0 && s.sample.truth.depth_m > 0.15)
        .expect("left the surface");
    let locked = at(&log, log[last_fix].sample.t_s + 20.0);
    let (a, b) = (log[last_fix].error_ne(), locked.error_ne());
    let lost_m = (b.0 - a.0).hypot(b.1 - a.1);
    println!(
        "seed {seed}: error {:.2} m at the last fix, {:.2} m 20 s later at {:.1} m depth: {lost_m:.2} m lost",
        log[last_fix].error_m(),
        locked.error_m(),
        locked.sample.truth.depth_m
    );
    lost_m
}

#[test]
fn leaving_the_surface_loses_no_position_before_the_dvl_locks() {
    // Between the last GPS fix (antenna under at 0.15 m) and DVL lock (0.2 m) the filter runs
    // on the velocity it learnt from GPS alone: at the surface it must let that velocity change
    // as fast as the vehicle does (it starts from rest there).
    for seed in SEEDS {
        let lost_m = lost_diving_m(NavConfig::default(), seed);
        assert!(lost_m < 0.75, "seed {seed}: lost {lost_m:.2} m diving");
    }
    // With the under-water velocity walk at the surface too, metres were lost.
    let stiff = NavConfig {
        horizontal_velocity_walk_at_surface_density: NavConfig::default()
            .horizontal_velocity_walk_density,
        ..NavConfig::default()
    };
    let worst = SEEDS
        .iter()
        .map(|&seed| lost_diving_m(stiff.clone(), seed))
        .fold(0.0, f64::max);
    assert!(
        worst > 1.5,
        "the stiff surface model lost only {worst:.2} m"
    );
}

#[test]
fn nees_of_position_and_heading_stays_within_its_95_percent_bounds_over_seeded_runs() {
    // One NEES value per 5 s per run over a whole mission (surface, calibration, lawn-mower,
    // surface), averaged over the runs and compared with the chi-square 95 % interval.
    const EPOCH_S: f64 = 5.0;
    let runs: Vec<Vec<Step>> = SEEDS
        .iter()
        .map(|&seed| mission(seed, vec![], Pattern::LawnMower))
        .collect();
    let end_s = runs
        .iter()
        .map(|log| log.last().expect("steps").sample.t_s)
        .fold(f64::INFINITY, f64::min);
    let m = runs.len() as f64;
    let (mut pos_in, mut head_in, mut epochs) = (0usize, 0usize, 0usize);
    let (mut pos_mean, mut head_mean) = (0.0, 0.0);
    let mut t = 2.0 * EPOCH_S;
    while t < end_s {
        let (mut pos, mut head) = (0.0, 0.0);
        for log in &runs {
            let s = at(log, t);
            let (en, ee) = s.error_ne();
            let c = s.cov_ne;
            let det = c[0][0] * c[1][1] - c[0][1] * c[1][0];
            pos += (en * en * c[1][1] - 2.0 * en * ee * c[0][1] + ee * ee * c[0][0]) / det / m;
            head += s.heading_error_rad().powi(2) / s.sample.estimate.heading_var_rad2 / m;
        }
        pos_in += usize::from((POS_NEES_95.0..=POS_NEES_95.1).contains(&pos));
        head_in += usize::from((HEADING_NEES_95.0..=HEADING_NEES_95.1).contains(&head));
        pos_mean += pos;
        head_mean += head;
        epochs += 1;
        t += EPOCH_S;
    }
    let n = epochs as f64;
    println!(
        "{epochs} epochs over {} runs: mean position NEES {:.2} (dim 2), {:.1} % inside [{:.3}, {:.3}]; mean heading NEES {:.2} (dim 1), {:.1} % inside [{:.3}, {:.3}]",
        runs.len(),
        pos_mean / n,
        100.0 * pos_in as f64 / n,
        POS_NEES_95.0,
        POS_NEES_95.1,
        head_mean / n,
        100.0 * head_in as f64 / n,
        HEADING_NEES_95.0,
        HEADING_NEES_95.1,
    );
    assert!(epochs > 200);
    assert!(pos_in as f64 >= 0.9 * n, "position NEES outside too often");
    assert!(head_in as f64 >= 0.9 * n, "heading NEES outside too often");
}

/// 95 % interval of the mean of 4 chi-square(2) values: chi2(8) 2.5 % and 97.5 % quantiles
/// (2.180, 17.535) over 4.
const POS_NEES_95: (f64, f64) = (2.180 / 4.0, 17.535 / 4.0);
/// The same for 4 chi-square(1) values: chi2(4) quantiles (0.484, 11.143) over 4.
const HEADING_NEES_95: (f64, f64) = (0.484 / 4.0, 11.143 / 4.0);
