//! The calibrated sidescan against SAM's real recording over the algae farm: the same Rust code
//! measures both (checked first against the Python peer's figures on the recording), and every
//! figure of the simulation must lie within its stated tolerance of the recording's, on several
//! seeds. The ideal model must fail, so the comparison can tell the two apart.

use std::sync::OnceLock;

use sim::calibration::{compare, simulated, table};
use sim::scenario::SonarModel;
use sim::sidescan_stats::{measure, Statistics};
use sim::sonar::calibrated::CalibratedParams;

/// The recording's figures, measured once for all tests.
fn real() -> &'static Statistics {
    static REAL: OnceLock<Statistics> = OnceLock::new();
    REAL.get_or_init(|| {
        let (w, notes) =
            sim::recording::load(&sim::recording::default_dir()).expect("the vendored recording");
        measure(&w, &notes)
    })
}

fn peer_json() -> serde_json::Value {
    let path = sim::recording::default_dir().join("measured-statistics.json");
    let text = std::fs::read_to_string(&path).expect("measured-statistics.json");
    serde_json::from_str(&text).expect("valid JSON")
}

/// `value` within `tol` (absolute) of the peer's figure at `path` (slash-separated keys).
fn agrees(json: &serde_json::Value, path: &str, value: f64, tol: f64) {
    let peer = path
        .split('/')
        .fold(json, |v, k| match k.parse::<usize>() {
            Ok(i) => &v[i],
            Err(_) => &v[k],
        })
        .as_f64()
        .unwrap_or_else(|| panic!("{path} missing from the peer's figures"));
    assert!(
        (value - peer).abs() <= tol,
        "{path}: Rust {value}, Python peer {peer}"
    );
}

#[test]
fn the_rust_statistics_of_the_recording_agree_with_the_python_peer() {
    let (r, j) = (real(), peer_json());
    for (side, key) in [(&r.port, "port"), (&r.starboard, "stbd")] {
        let p = |k: &str| format!("sides/{key}/{k}");
        agrees(&j, &p("water_column/mean"), side.water_column.mean, 0.02);
        agrees(
            &j,
            &p("water_column/std_over_mean"),
            side.water_column.std_over_mean,
            0.002,
        );
        agrees(
            &j,
            &p("water_column/gamma_shape"),
            side.water_column.gamma_shape.unwrap_or(0.0),
            0.05,
        );
        agrees(
            &j,
            &p("water_column_block_normalised/std_over_mean"),
            side.water_column_block_normalised.std_over_mean,
            0.002,
        );
        agrees(&j, &p("seabed/mean"), side.seabed.mean, 0.02);
        agrees(
            &j,
            &p("seabed/std_over_mean"),
            side.seabed.std_over_mean,
            0.002,
        );
        agrees(
            &j,
            &p("seabed_block_normalised/std_over_mean"),
            side.seabed_block_normalised.std_over_mean,
            0.002,
        );
        for lag in ["range_lag_1", "range_lag_2", "range_lag_5", "track_lag_1"] {
            let (w, b) = (&side.water_column_correlation, &side.seabed_correlation);
            let pick = |c: &sim::sidescan_stats::speckle::Correlation| match lag {
                "range_lag_1" => c.range_lag_1,
                "range_lag_2" => c.range_lag_2,
                "range_lag_5" => c.range_lag_5,
                _ => c.track_lag_1,
            };
            agrees(
                &j,
                &p(&format!("water_column_correlation/{lag}")),
                pick(w),
                0.002,
            );
            agrees(&j, &p(&format!("seabed_correlation/{lag}")), pick(b), 0.002);
        }
        let f = &side.first_return;
        agrees(&j, &p("first_return/pings"), f.pings as f64, 0.0);
        agrees(
            &j,
            &p("first_return/per_ping_seabed_over_water/median"),
            f.per_ping_seabed_over_water.median,
            0.002,
        );
        agrees(
            &j,
            &p("first_return/rise_10_90_samples_9_ping_groups/median"),
            f.rise_10_90_samples_9_ping_groups.median,
            0.05,
        );
        agrees(
            &j,
            &p("first_return/mean_profile_every_5_samples_from_minus_30/7"),
            f.mean_profile_every_5_samples_from_minus_30[7],
            0.06,
        );
        agrees(
            &j,
            &p("ring_down/sample_0_over_water"),
            side.ring_down.sample_0_over_water,
            0.006,
        );
        agrees(
            &j,
            &p("ring_down/sample_40_over_water"),
            side.ring_down.sample_40_over_water,
            0.006,
        );
    }
    agrees(
        &j,
        "rope/port/peak_over_local_median/median",
        r.port.rope.peak_over_local_median.median,
        0.002,
    );
    agrees(
        &j,
        "rope/stbd/peak_over_local_median/median",
        r.starboard.rope.peak_over_local_median.median,
        0.002,
    );
    agrees(
        &j,
        "rope/port/sam_region_ratio_at_rope/share_at_least_1_55",
        r.port.rope.share_at_least_1_55,
        0.002,
    );
    agrees(
        &j,
        "rope/width_at_half_height_samples/median",
        r.rope_width_at_half_height_samples.median,
        0.0,
    );
    agrees(
        &j,
        "buoys/peak_over_background_median",
        r.buoy_peak_over_background.median,
        0.002,
    );
    agrees(
        &j,
        "gain/ping_to_ping_step_abs_median_pct",
        r.gain.ping_to_ping_step_abs_median_pct,
        0.01,
    );
    agrees(
        &j,
        "gain/ping_to_ping_log_step_std",
        r.gain.ping_to_ping_log_step_std,
        0.0002,
    );
    agrees(
        &j,
        "gain/ratio_to_running_median_101/p99",
        r.gain.ratio_to_running_median_p99,
        0.002,
    );
    agrees(
        &j,
        "rope_range/1/waviness_std_about_moving_mean",
        r.rope_range[1].range.waviness_std_about_moving_mean,
        0.01,
    );
}

#[test]
fn the_calibrated_sonar_matches_the_recording_on_every_figure() {
    for seed in [1, 2, 3] {
        let (w, notes) =
            simulated(seed, SonarModel::Calibrated, &CalibratedParams::default()).unwrap();
        let sim = measure(&w, &notes);
        let checks = compare(real(), &sim);
        let failed: Vec<_> = checks
            .iter()
            .filter(|c| !c.passes())
            .map(|c| c.name)
            .collect();
        assert!(
            failed.is_empty(),
            "seed {seed}: {failed:?}\n{}",
            table(&checks)
        );
    }
}

#[test]
fn the_ideal_sonar_is_told_apart() {
    let (w, notes) = simulated(1, SonarModel::Ideal, &CalibratedParams::default()).unwrap();
    let checks = compare(real(), &measure(&w, &notes));
    let failed = checks.iter().filter(|c| !c.passes()).count();
    assert!(
        failed >= checks.len() / 2,
        "only {failed} of {} checks fail on the ideal sonar\n{}",
        checks.len(),
        table(&checks)
    );
}
