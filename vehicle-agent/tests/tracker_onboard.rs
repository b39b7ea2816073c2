//! The waterfall tracker on board (`AutonomyConfig::sidescan_detector = Tracker`) flying the
//! inspection against the calibrated sonar, the simulated pings made to look like SAM's real
//! ones. Not yet the default (see README "Perception on real sidescan"); this holds what it
//! does today on Kristineberg and the commercial farm so that a change which loses it shows.

use autonomy::brain::DetectorKind;
use sim::scenario::SonarModel;
use sim::Scenario;
use vehicle_agent::harness::run::default_config;
use vehicle_agent::harness::{run_mission, Outcome, Report, RunOptions};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// One whole inspection of `farm` with the tracker on the calibrated sonar.
fn run_on(farm: &str, seed: u64) -> Report {
    let mut scenario = Scenario::builtin(farm).expect("built-in");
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

/// The runs of `farm` on `seeds`, side by side (each is a whole inspection), in seed order.
fn runs(farm: &str, seeds: &[u64]) -> Vec<Report> {
    std::thread::scope(|scope| {
        let runs: Vec<_> = seeds
            .iter()
            .map(|&s| scope.spawn(move || run_on(farm, s)))
            .collect();
        runs.into_iter()
            .map(|r| r.join().expect("a run panicked"))
            .collect()
    })
}

/// Each run in a line: outcome, lines, the sides of the lines left short, cross-track and the
/// buoy map's shape, for the assertions' messages.
fn summary(reports: &[Report]) -> String {
    reports
        .iter()
        .map(|r| {
            let short: Vec<String> = r
                .lines
                .iter()
                .filter(|l| l.inspected_fraction < vehicle_agent::harness::INSPECTED_FRACTION)
                .map(|l| {
                    format!(
                        "line {} port {:.2} starboard {:.2}",
                        l.id, l.port_fraction, l.starboard_fraction
                    )
                })
                .collect();
            format!(
                "seed {}: {:?}, lines {}/{} ({}), xtrack {:?}, buoys shape {} rmse {:?}",
                r.seed,
                r.outcome,
                r.lines_inspected,
                r.lines_total,
                short.join(", "),
                r.xtrack_rms_m,
                r.buoys_mapped_aligned,
                r.buoy_rmse_aligned_m
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_tracker_on_the_calibrated_sonar_inspects_kristineberg_and_maps_its_buoys() {
    let reports = runs("kristineberg", &SEEDS);
    let lines: usize = reports.iter().map(|r| r.lines_inspected).sum();
    let total: usize = reports.iter().map(|r| r.lines_total).sum();
    let summary = summary(&reports);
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

#[test]
fn the_tracker_on_the_calibrated_sonar_inspects_most_of_the_commercial_farm() {
    let reports = runs("commercial", &[1, 2, 3]);
    let summary = summary(&reports);
    for r in &reports {
        assert_eq!(r.outcome, Outcome::Completed, "{summary}");
    }
    // Measured 2026-12-18 (seeds 1-10: 76 of 80 lines): seeds 1-3 inspect 8, 8 and 7 of 8.
    // Before the survey map took a rope seen in stretches for a whole one, and before a pass
    // took its rope from either side until it held a fit, they inspected 5, 4 and 3.
    let lines: usize = reports.iter().map(|r| r.lines_inspected).sum();
    assert!(lines >= 22, "{lines} of 24 lines\n{summary}");
}
