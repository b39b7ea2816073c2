//! The inspection mission of the full stack against the simulator: Kristineberg with a wrong
//! prior (10 m off, 10 degrees turned) and the commercial farm over ten seeds each, pause and resume in
//! the middle of a line, and a replacement plan with a NaN depth that must be rejected.

use hardware::GnssReceiver;
use protocol::PlanBody;
use sim::Scenario;
use vehicle_agent::harness::{
    inspection_plan, run_mission, Outcome, PauseOnLine, Report, RunOptions, ScriptAction,
    ScriptItem,
};

const SEEDS: [u64; 10] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10];

fn kristineberg_wrong_prior() -> Scenario {
    let mut s = Scenario::builtin("kristineberg").expect("built-in");
    // 10 m off (6 north, 8 east) and turned by 10 degrees.
    s.prior.offset_n_m = 6.0;
    s.prior.offset_e_m = 8.0;
    s.prior.heading_error_deg = 10.0;
    s
}

fn sweep<F: Fn(u64) -> Report + Sync>(seeds: &[u64], f: F) -> Vec<Report> {
    let mut out = Vec::new();
    for pair in seeds.chunks(2) {
        std::thread::scope(|scope| {
            let handles: Vec<_> = pair
                .iter()
                .map(|&seed| {
                    let f = &f;
                    scope.spawn(move || f(seed))
                })
                .collect();
            for h in handles {
                out.push(h.join().expect("run"));
            }
        });
    }
    out
}

fn summary(r: &Report) -> String {
    format!(
        "seed {} {:?} t {:.0} s lines {}/{} port/starboard % {:?} xtrack {:?} buoys {}/{} rmse {:?} shape {} rmse {:?} offset {:?} nav max {:.2} rope {:.0} s",
        r.seed,
        r.outcome,
        r.sim_time_s,
        r.lines_inspected,
        r.lines_total,
        r.lines
            .iter()
            .map(|l| ((l.port_fraction * 100.0).round(), (l.starboard_fraction * 100.0).round()))
            .collect::<Vec<_>>(),
        r.xtrack_rms_m,
        r.buoys_mapped,
        r.buoys_total,
        r.buoy_rmse_m,
        r.buoys_mapped_aligned,
        r.buoy_rmse_aligned_m,
        r.map_offset_m,
        r.nav_error_max_m,
        r.rope_following_s
    )
}

#[test]
fn kristineberg_with_a_wrong_prior_is_inspected_on_both_sides_on_every_seed() {
    let s = kristineberg_wrong_prior();
    let reports = sweep(&SEEDS, |seed| run_mission(&s, seed, RunOptions::default()));
    for r in &reports {
        eprintln!("{}", summary(r));
    }
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
        assert!(r.surfaced, "{}", summary(r));
        // Every line, on both of its sides, at least 90 % within the standoff band.
        assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
        assert!(r.xtrack_rms_m.is_some_and(|x| x <= 0.5), "{}", summary(r));
        // The map's shape: every buoy found, and within 0.6 m (0.05-0.37 m measured) once the
        // offset the whole map shares (the navigation error) is removed.
        assert_eq!(r.buoys_mapped_aligned, r.buoys_total, "{}", summary(r));
        assert!(
            r.buoy_rmse_aligned_m.is_some_and(|x| x <= 0.6),
            "{}",
            summary(r)
        );
    }
}

#[test]
fn kristineberg_is_inspected_whichever_way_the_prior_is_off() {
    // 10 m off in each quadrant and turned either way: the circuit ends in a different place
    // relative to line 0 each time, and the run-in must still line up before the rope begins.
    for (n, e, turn) in [(-6.0, -8.0, -10.0), (8.0, -6.0, -10.0), (-8.0, 6.0, 10.0)] {
        let mut s = Scenario::builtin("kristineberg").expect("built-in");
        s.prior.offset_n_m = n;
        s.prior.offset_e_m = e;
        s.prior.heading_error_deg = turn;
        let reports = sweep(&SEEDS[..5], |seed| {
            run_mission(&s, seed, RunOptions::default())
        });
        for r in &reports {
            eprintln!("prior ({n}, {e}) m {turn} deg: {}", summary(r));
            assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
            assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
            assert!(r.xtrack_rms_m.is_some_and(|x| x <= 0.5), "{}", summary(r));
        }
    }
}

/// The same with an RTK receiver on the vehicle (corrections from a base on shore).
fn kristineberg_wrong_prior_rtk() -> Scenario {
    let mut s = kristineberg_wrong_prior();
    s.vehicle.gnss = GnssReceiver::Rtk;
    s
}

#[test]
fn with_rtk_gnss_the_kristineberg_buoy_map_is_within_half_a_metre_of_the_true_buoys() {
    // The fix after a 40 m leg teaches the filter the compass's bias and the DVL's scale, so
    // the map is where the buoys are, not only their shape: 0.11-0.39 m measured on seeds 1-20.
    // With the standalone receiver the map sits metres off, the GPS error at the fixes, though
    // its shape is right (the test above).
    let s = kristineberg_wrong_prior_rtk();
    let reports = sweep(&SEEDS, |seed| run_mission(&s, seed, RunOptions::default()));
    for r in &reports {
        eprintln!("{}", summary(r));
    }
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
        assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
        assert!(r.xtrack_rms_m.is_some_and(|x| x <= 0.5), "{}", summary(r));
        assert_eq!(r.buoys_mapped, r.buoys_total, "{}", summary(r));
        assert!(r.buoy_rmse_m.is_some_and(|x| x <= 0.5), "{}", summary(r));
    }
}

#[test]
fn commercial_farm_is_inspected_on_both_sides_on_every_seed() {
    // Speed (at least 500x real time) is a figure for the bench command in the README, not
    // an assertion here: this machine may be loaded.
    let s = Scenario::builtin("commercial").expect("built-in");
    let reports = sweep(&SEEDS, |seed| run_mission(&s, seed, RunOptions::default()));
    for r in &reports {
        eprintln!("{} speedup {:.0}x", summary(r), r.speedup);
    }
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
        assert!(r.surfaced, "{}", summary(r));
        assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
        assert!(r.xtrack_rms_m.is_some_and(|x| x <= 0.5), "{}", summary(r));
    }
}

#[test]
fn with_rtk_gnss_the_commercial_buoy_map_stays_on_its_buoys() {
    // An RTK vehicle fixes beyond a line's end every ten minutes, so the 1.5-hour mission's
    // dead reckoning never drifts far: 84-86 of 87 buoys mapped, 0.13-0.66 m off, shape
    // 0.11-0.29 m over seeds 1-10 (without the fixes the shape was 0.3-1.7 m).
    let mut s = Scenario::builtin("commercial").expect("built-in");
    s.vehicle.gnss = GnssReceiver::Rtk;
    let reports = sweep(&SEEDS[..4], |seed| {
        run_mission(&s, seed, RunOptions::default())
    });
    for r in &reports {
        eprintln!("{}", summary(r));
    }
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
        assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
        assert!(r.buoys_mapped + 4 >= r.buoys_total, "{}", summary(r));
        assert!(r.buoy_rmse_m.is_some_and(|x| x <= 0.75), "{}", summary(r));
        assert!(
            r.buoy_rmse_aligned_m.is_some_and(|x| x <= 0.4),
            "{}",
            summary(r)
        );
    }
}

#[test]
fn pause_mid_line_and_resume_continues_from_the_paused_point_and_completes() {
    let s = kristineberg_wrong_prior();
    let reports = sweep(&SEEDS, |seed| {
        let pause = PauseOnLine {
            line: 0,
            along_m: 12.0,
            hold_s: 30.0,
        };
        run_mission(
            &s,
            seed,
            RunOptions {
                pause_on_line: Some(pause),
                ..RunOptions::default()
            },
        )
    });
    for r in &reports {
        eprintln!("{}", summary(r));
        let pause = r
            .operator
            .iter()
            .find(|o| o.what == "pause")
            .expect("pause sent");
        assert!(pause.accepted, "{pause:?}");
        let why = pause.reason.as_deref().unwrap_or_default();
        assert!(why.contains("line 0"), "paused on line 0: {pause:?}");
        let resume = r
            .operator
            .iter()
            .find(|o| o.what == "resume")
            .expect("resume sent");
        let again = resume.reason.as_deref().unwrap_or_default();
        assert!(resume.accepted && again.contains("line 0"), "{resume:?}");
        // Resumed where it paused (at least 12 m along), not from the first item.
        let along: f64 = again
            .split_whitespace()
            .find_map(|w| w.parse::<f64>().ok().filter(|v| *v >= 1.0))
            .unwrap_or(0.0);
        assert!(along >= 12.0, "resumed at {along} m: {again}");
        assert!(resume.t_s - pause.t_s >= 29.9);
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
        assert_eq!(r.lines_inspected, r.lines_total, "{}", summary(r));
    }
}

#[test]
fn replace_with_a_nan_depth_is_rejected_and_the_old_plan_continues() {
    let s = kristineberg_wrong_prior();
    let mut bad = inspection_plan(&s);
    bad.plan_id = "bad".to_string();
    if let PlanBody::Inspection(i) = &mut bad.body {
        i.depth_m = f64::NAN;
    }
    let reports = sweep(&SEEDS, |seed| {
        let script = vec![ScriptItem {
            at_s: 150.0,
            action: ScriptAction::Put(bad.clone()),
        }];
        run_mission(
            &s,
            seed,
            RunOptions {
                script,
                ..RunOptions::default()
            },
        )
    });
    for r in &reports {
        let put = r
            .operator
            .iter()
            .find(|o| o.what == "put bad")
            .expect("put sent");
        assert!(!put.accepted, "{put:?}");
        assert!(
            put.reason
                .as_deref()
                .is_some_and(|why| why.to_lowercase().contains("depth")),
            "{put:?}"
        );
        assert_eq!(put.revision, Some(1), "the old revision stays");
        // The old plan ran on to its end.
        assert_eq!(r.outcome, Outcome::Completed, "{}", summary(r));
    }
}
