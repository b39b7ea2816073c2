//! The waterfall tracker on board (`AutonomyConfig::sidescan_detector = Tracker`) flying the
//! inspection against the calibrated sonar, the simulated pings made to look like SAM's real
//! ones. Not yet the default (see README "Perception on real sidescan"); this holds what it
//! does today on Kristineberg so that a change which loses it shows.

use autonomy::brain::DetectorKind;
use sim::scenario::SonarModel;
use sim::Scenario;
use vehicle_agent::harness::run::default_config;
use vehicle_agent::harness::{run_mission, Outcome, Report, RunOptions};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn run(seed: u64) -> Report {
    let mut scenario = Scenario::builtin("kristineberg").expect("built-in");
    scenario.sonar.model = SonarModel::Calibrated;
    let mut config = default_config(&scenario);
    config.sidescan_detector = DetectorKind::Tracker;
    run_mission(
        &scenario,
        seed,
        RunOptions {
            config: Some(config),
            ..RunOptions::default()
        },
    )
}

#[test]
fn the_tracker_on_the_calibrated_sonar_inspects_kristineberg_and_maps_its_buoys() {
    let reports: Vec<Report> = SEEDS.iter().map(|&s| run(s)).collect();
    let lines: usize = reports.iter().map(|r| r.lines_inspected).sum();
    let total: usize = reports.iter().map(|r| r.lines_total).sum();
    let summary: Vec<String> = reports
        .iter()
        .map(|r| {
            format!(
                "seed {}: {:?}, lines {}/{}, xtrack {:?}, buoys shape {} rmse {:?}",
                r.seed,
                r.outcome,
                r.lines_inspected,
                r.lines_total,
                r.xtrack_rms_m,
                r.buoys_mapped_aligned,
                r.buoy_rmse_aligned_m
            )
        })
        .collect();
    let summary = summary.join("\n");
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{summary}");
        // The buoy map's shape (its common offset taken off): the tracker's buoy blobs, gated by
        // contrast, find at least four of the six buoys on every seed.
        assert!(r.buoys_mapped_aligned >= 4, "{summary}");
        assert!(r.buoy_rmse_aligned_m.is_some_and(|e| e < 0.5), "{summary}");
    }
    // Measured 2026-12-18: every line on seeds 1-10, cross-track 0.30-0.37 m. With only the
    // tracker's contrast gates, seeds 1-3 inspected 2, 2 and 0 of 2 lines.
    assert_eq!(lines, total, "{summary}");
    for r in &reports {
        assert!(r.xtrack_rms_m.is_some_and(|x| x < 0.45), "{summary}");
    }
}
