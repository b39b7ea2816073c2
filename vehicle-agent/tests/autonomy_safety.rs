//! The Kelpie tree's safety and data integrity against the simulator: a waypoint plan flies
//! closed loop; a leak, a DVL dropout longer than its watchdog and a depth-limit breach each
//! start emergency surfacing on the next tick and bring the vehicle up within 30 s.

use hardware::SensorKind;
use sim::{FaultKind, FaultSpec, Scenario};
use vehicle_agent::harness::{run_mission, waypoint_plan, Outcome, RunOptions};

const SEEDS: [u64; 10] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];

/// A short square south of the Kristineberg farm, at 2 m (start is at (100, 250)).
fn square(s: &Scenario, depth_m: f64) -> protocol::MissionPlan {
    waypoint_plan(
        s,
        "square",
        &[
            (90.0, 250.0, depth_m),
            (90.0, 280.0, depth_m),
            (70.0, 280.0, depth_m),
            (70.0, 250.0, depth_m),
        ],
    )
}

fn with_fault(kind: FaultKind, at_s: f64, duration_s: f64) -> Scenario {
    let mut s = Scenario::builtin("kristineberg").expect("built-in");
    s.faults.push(FaultSpec {
        at_s,
        kind,
        duration_s,
        ..FaultSpec::default()
    });
    s
}

/// Run each seed on its own thread, two at a time.
fn sweep<F: Fn(u64) + Sync>(f: F) {
    for pair in SEEDS.chunks(2) {
        std::thread::scope(|scope| {
            for &seed in pair {
                let f = &f;
                scope.spawn(move || f(seed));
            }
        });
    }
}

#[test]
fn a_waypoint_plan_flies_closed_loop_and_completes() {
    let s = Scenario::builtin("kristineberg").expect("built-in");
    for seed in [1, 2, 3] {
        let r = run_mission(
            &s,
            seed,
            RunOptions {
                plan: Some(square(&s, 2.0)),
                ..RunOptions::default()
            },
        );
        assert_eq!(r.outcome, Outcome::Completed, "seed {seed}: {r:?}");
        // Dead reckoning drifts with the simulated compass bias (sigma 1.5 deg) and the unaided
        // surface run before the DVL locks: metres, not tens (see the report).
        assert!(
            r.nav_error_max_m < 12.0,
            "seed {seed}: nav error {}",
            r.nav_error_max_m
        );
        assert!(r.emergencies.is_empty());
        assert!(r.surfaced, "seed {seed}: the plan ends at the surface");
    }
}

fn assert_emergency_surfacing(r: &vehicle_agent::harness::Report, fault_at_s: f64, reason: &str) {
    assert_eq!(r.outcome, Outcome::Emergency, "{r:?}");
    let e = &r.emergencies[0];
    assert!(
        e.reason.contains(reason),
        "reason {:?} should name {reason}",
        e.reason
    );
    let first = e.first_surface_command_t_s.expect("surface command");
    assert!(
        first - e.t_s <= 0.1 + 1e-9,
        "surfacing began {:.2} s after the emergency",
        first - e.t_s
    );
    let up = e.surfaced_t_s.expect("surfaced");
    assert!(
        up - e.t_s <= 30.0,
        "at the surface {:.1} s after the emergency",
        up - e.t_s
    );
    assert!(e.t_s >= fault_at_s);
    assert!(r.surfaced, "{r:?}");
}

#[test]
fn leak_surfaces_within_30_s_over_ten_seeds() {
    let fault_at_s = 60.0;
    let s = with_fault(FaultKind::Leak, fault_at_s, 0.0);
    sweep(|seed| {
        let r = run_mission(
            &s,
            seed,
            RunOptions {
                plan: Some(square(&s, 2.0)),
                ..RunOptions::default()
            },
        );
        assert_emergency_surfacing(&r, fault_at_s, "leak");
        // The leak reading arrives at 1 Hz: the brain acts within one reading period.
        assert!(
            r.emergencies[0].t_s - fault_at_s <= 1.1,
            "seed {seed}: {:?}",
            r.emergencies
        );
    });
}

#[test]
fn dvl_dropout_longer_than_its_watchdog_surfaces_naming_the_dvl() {
    let fault_at_s = 60.0;
    let s = with_fault(FaultKind::Dropout(SensorKind::Dvl), fault_at_s, 30.0);
    sweep(|seed| {
        let r = run_mission(
            &s,
            seed,
            RunOptions {
                plan: Some(square(&s, 2.0)),
                ..RunOptions::default()
            },
        );
        assert_emergency_surfacing(&r, fault_at_s, "dvl data lost");
    });
}

#[test]
fn depth_limit_breach_surfaces() {
    let s = Scenario::builtin("kristineberg").expect("built-in");
    sweep(|seed| {
        let mut cfg = vehicle_agent::harness::run::default_config(&s);
        cfg.safety.max_depth_m = 3.0;
        let r = run_mission(
            &s,
            seed,
            RunOptions {
                plan: Some(square(&s, 4.0)),
                config: Some(cfg),
                ..RunOptions::default()
            },
        );
        assert_emergency_surfacing(&r, 0.0, "depth");
    });
}
