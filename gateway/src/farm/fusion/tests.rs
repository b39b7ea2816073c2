use super::*;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Small algae farm origin (sam-system.md).
fn frame() -> LocalFrame {
    LocalFrame::new(58.250833, 11.450283)
}

/// Three lines running north, 10 m apart, five buoys each 10 m apart: (line, north, east).
fn truth() -> Vec<(usize, f64, f64)> {
    (0..3)
        .flat_map(|line| (0..5).map(move |k| (line, 10.0 * k as f64, 10.0 * line as f64)))
        .collect()
}

fn buoy(id: usize, north_m: f64, east_m: f64, variance_m2: f64, count: usize) -> BuoyEstimate {
    let (lat, lon) = frame().to_geo(north_m, east_m);
    BuoyEstimate {
        id,
        lat,
        lon,
        north_m,
        east_m,
        cov_ne_m2: [[variance_m2, 0.0], [0.0, variance_m2]],
        count,
        last_seen_unix_s: None,
    }
}

fn point(north_m: f64, east_m: f64) -> MapPoint {
    let (lat, lon) = frame().to_geo(north_m, east_m);
    MapPoint {
        lat,
        lon,
        north_m,
        east_m,
    }
}

fn line(id: usize, from: (f64, f64), to: (f64, f64), buoy_ids: Vec<usize>) -> LineEstimate {
    LineEstimate {
        id,
        start: point(from.0, from.1),
        end: point(to.0, to.1),
        heading_deg: 0.0,
        lateral_std_m: 0.3,
        buoy_ids,
    }
}

/// A vehicle's map of the truth farm: each buoy displaced by the vehicle's navigation bias and
/// its own noise (standard deviation `noise_m`), each line through its buoys.
fn vehicle_map(vehicle: &str, bias: (f64, f64), noise_m: f64, rng: &mut ChaCha8Rng) -> FarmMap {
    let normal = Normal::new(0.0, noise_m).expect("normal");
    let buoys: Vec<BuoyEstimate> = truth()
        .iter()
        .enumerate()
        .map(|(id, (_, n, e))| {
            buoy(
                id,
                n + bias.0 + normal.sample(rng),
                e + bias.1 + normal.sample(rng),
                noise_m * noise_m,
                4,
            )
        })
        .collect();
    let lines = (0..3)
        .map(|l| {
            let ids: Vec<usize> = (0..5).map(|k| l * 5 + k).collect();
            let first = &buoys[ids[0]];
            let last = &buoys[ids[4]];
            line(
                l,
                (first.north_m, first.east_m),
                (last.north_m, last.east_m),
                ids,
            )
        })
        .collect();
    FarmMap {
        vehicle_id: vehicle.into(),
        time_unix_s: 100.0,
        buoys,
        lines,
        rope_fit: None,
        coverage: Vec::new(),
    }
}

/// RMS distance of each true buoy to the nearest mapped buoy.
fn rms_error_m(buoys: &[BuoyEstimate]) -> f64 {
    let truth = truth();
    let sum: f64 = truth
        .iter()
        .map(|(_, n, e)| {
            buoys
                .iter()
                .map(|b| (b.north_m - n).hypot(b.east_m - e))
                .fold(f64::INFINITY, f64::min)
                .powi(2)
        })
        .sum();
    (sum / truth.len() as f64).sqrt()
}

#[test]
fn a_buoy_seen_by_two_vehicles_is_one_buoy_with_both_sources_and_a_smaller_covariance() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let a = vehicle_map("sam-1", (0.0, 0.0), 0.5, &mut rng);
    let b = vehicle_map("sam-2", (0.0, 0.0), 0.5, &mut rng);
    let fused = fuse(&[a, b], &frame());
    assert_eq!(fused.vehicles, vec!["sam-1", "sam-2"]);
    assert_eq!(fused.buoys.len(), 15);
    for buoy in &fused.buoys {
        let vehicles: Vec<&str> = buoy.sources.iter().map(|s| s.vehicle_id.as_str()).collect();
        assert_eq!(vehicles, vec!["sam-1", "sam-2"]);
        assert_eq!(buoy.estimate.count, 8, "both vehicles' detections");
        let variance = buoy.estimate.cov_ne_m2[0][0];
        assert!((variance - 0.125).abs() < 1e-9, "half of each: {variance}");
    }
    assert_eq!(fused.lines.len(), 3);
    for line in &fused.lines {
        assert_eq!(line.sources.len(), 2);
        assert_eq!(line.estimate.buoy_ids.len(), 5);
        assert!((line.estimate.lateral_std_m - 0.3 / 2f64.sqrt()).abs() < 1e-9);
        assert!(line.estimate.heading_deg < 5.0 || line.estimate.heading_deg > 355.0);
    }
}

#[test]
fn a_fused_buoy_was_last_seen_when_its_latest_source_saw_it() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut a = vehicle_map("sam-1", (0.0, 0.0), 0.5, &mut rng);
    let mut b = vehicle_map("sam-2", (0.0, 0.0), 0.5, &mut rng);
    a.buoys[0].last_seen_unix_s = Some(100.0);
    b.buoys[0].last_seen_unix_s = Some(250.0);
    b.buoys[1].last_seen_unix_s = Some(f64::NAN);
    let fused = fuse(&[a, b], &frame());
    let seen: Vec<Option<f64>> = fused
        .buoys
        .iter()
        .map(|b| b.estimate.last_seen_unix_s)
        .collect();
    assert!(seen.contains(&Some(250.0)), "{seen:?}");
    assert_eq!(seen.iter().filter(|s| s.is_some()).count(), 1, "{seen:?}");
}

#[test]
fn a_buoy_only_one_vehicle_saw_is_kept_with_that_one_source() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let a = vehicle_map("sam-1", (0.0, 0.0), 0.3, &mut rng);
    let mut b = vehicle_map("sam-2", (0.0, 0.0), 0.3, &mut rng);
    b.buoys.retain(|buoy| buoy.id != 7);
    let fused = fuse(&[a, b], &frame());
    assert_eq!(fused.buoys.len(), 15);
    let single: Vec<&FusedBuoy> = fused
        .buoys
        .iter()
        .filter(|b| b.sources.len() == 1)
        .collect();
    assert_eq!(single.len(), 1);
    assert_eq!(single[0].sources[0].vehicle_id, "sam-1");
    assert_eq!(single[0].sources[0].id, 7);
}

#[test]
fn two_buoys_of_one_vehicle_are_never_merged_however_close() {
    let map = FarmMap {
        vehicle_id: "sam-1".into(),
        time_unix_s: 1.0,
        buoys: vec![buoy(0, 0.0, 0.0, 1.0, 3), buoy(1, 0.2, 0.0, 1.0, 3)],
        lines: vec![],
        rope_fit: None,
        coverage: Vec::new(),
    };
    let fused = fuse(&[map], &frame());
    assert_eq!(fused.buoys.len(), 2);
}

#[test]
fn a_line_mapped_in_the_opposite_direction_is_the_same_line() {
    let map = |vehicle: &str, from, to| FarmMap {
        vehicle_id: vehicle.into(),
        time_unix_s: 1.0,
        buoys: vec![],
        lines: vec![line(0, from, to, vec![])],
        rope_fit: None,
        coverage: Vec::new(),
    };
    let fused = fuse(
        &[
            map("sam-1", (0.0, 0.0), (40.0, 0.4)),
            map("sam-2", (40.0, -0.4), (0.0, 0.0)),
        ],
        &frame(),
    );
    assert_eq!(fused.lines.len(), 1);
    let fused_line = &fused.lines[0].estimate;
    assert!(fused_line.start.north_m.abs() < 1e-6);
    assert!((fused_line.end.north_m - 40.0).abs() < 1e-6);
    assert!(fused_line.end.east_m.abs() < 1e-6);
}

#[test]
fn only_each_vehicles_newest_map_counts() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let old = FarmMap {
        time_unix_s: 50.0,
        ..vehicle_map("sam-1", (5.0, 0.0), 0.3, &mut rng)
    };
    let new = vehicle_map("sam-1", (0.0, 0.0), 0.3, &mut rng);
    let fused = fuse(&[new.clone(), old], &frame());
    assert_eq!(fused.vehicles, vec!["sam-1"]);
    assert!(fused.buoys.iter().all(|b| b.sources.len() == 1));
    assert_eq!(fused, fuse(&[new], &frame()));
}

#[test]
fn a_buoy_with_a_broken_covariance_is_left_out_and_the_rest_is_fused() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let a = vehicle_map("sam-1", (0.0, 0.0), 0.3, &mut rng);
    let mut b = vehicle_map("sam-2", (0.0, 0.0), 0.3, &mut rng);
    b.buoys[0].cov_ne_m2 = [[f64::NAN, 0.0], [0.0, 1.0]];
    b.buoys[1].cov_ne_m2 = [[-1.0, 0.0], [0.0, 1.0]];
    let fused = fuse(&[a, b], &frame());
    assert_eq!(fused.buoys.len(), 15);
    assert_eq!(
        fused.buoys.iter().filter(|b| b.sources.len() == 1).count(),
        2
    );
    assert!(fused
        .buoys
        .iter()
        .all(|b| b.estimate.north_m.is_finite() && b.estimate.cov_ne_m2[0][0] > 0.0));
}

#[test]
fn the_fused_map_is_at_least_as_good_as_the_best_single_vehicles_over_seeds() {
    let (mut fused_sum, mut best_sum) = (0.0, 0.0);
    for seed in 1..=10 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let maps: Vec<FarmMap> = (1..=3)
            .map(|v| {
                let bias = (rng.random_range(-0.4..0.4), rng.random_range(-0.4..0.4));
                vehicle_map(&format!("sam-{v}"), bias, 0.4, &mut rng)
            })
            .collect();
        let best = maps
            .iter()
            .map(|m| rms_error_m(&m.buoys))
            .fold(f64::INFINITY, f64::min);
        let fused = fuse(&maps, &frame());
        assert_eq!(fused.buoys.len(), 15, "seed {seed}: one buoy per true buoy");
        let estimates: Vec<BuoyEstimate> = fused.buoys.iter().map(|b| b.estimate.clone()).collect();
        fused_sum += rms_error_m(&estimates);
        best_sum += best;
    }
    assert!(
        fused_sum <= best_sum,
        "fused RMS {:.3} m against the best vehicle's {:.3} m (mean of 10 seeds)",
        fused_sum / 10.0,
        best_sum / 10.0
    );
}

#[test]
fn nothing_in_nothing_out() {
    let fused = fuse(&[], &frame());
    assert!(fused.buoys.is_empty() && fused.lines.is_empty() && fused.vehicles.is_empty());
}

proptest! {
    /// Whatever the vehicles report, fusion neither panics nor invents or loses buoys, and the
    /// order the maps come in does not matter.
    #[test]
    fn any_maps_fuse_in_any_order(
        maps in proptest::collection::vec(
            proptest::collection::vec((-50.0f64..50.0, -50.0f64..50.0, 0.0f64..4.0, 0usize..9), 0..8),
            0..4,
        )
    ) {
        let maps: Vec<FarmMap> = maps
            .into_iter()
            .enumerate()
            .map(|(v, buoys)| FarmMap {
                vehicle_id: format!("v{v}"),
                time_unix_s: 1.0,
                buoys: buoys
                    .into_iter()
                    .enumerate()
                    .map(|(id, (n, e, var, count))| buoy(id, n, e, var, count))
                    .collect(),
                lines: vec![],
                rope_fit: None,
                coverage: Vec::new(),
            })
            .collect();
        let fused = fuse(&maps, &frame());
        let most = maps.iter().map(|m| m.buoys.len()).max().unwrap_or(0);
        let total: usize = maps.iter().map(|m| m.buoys.len()).sum();
        prop_assert!(fused.buoys.len() >= most && fused.buoys.len() <= total);
        let sources: usize = fused.buoys.iter().map(|b| b.sources.len()).sum();
        prop_assert_eq!(sources, total);
        let mut reversed = maps.clone();
        reversed.reverse();
        prop_assert_eq!(fuse(&reversed, &frame()), fused);
    }
}

#[test]
fn two_vehicles_metres_apart_by_navigation_map_one_buoy_each_between_them() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let maps = [
        vehicle_map("sam-1", (2.0, 0.5), 0.1, &mut rng),
        vehicle_map("sam-2", (-1.8, -0.5), 0.1, &mut rng),
    ];
    let fused = fuse(&maps, &frame());
    assert_eq!(fused.buoys.len(), truth().len(), "{:#?}", fused.buoys);
    assert!(fused.buoys.iter().all(|b| b.sources.len() == 2));
    // Each map moved half-way: the fused buoys lie where the two vehicles' mean puts them.
    let shifts: Vec<[f64; 2]> = fused.offsets.iter().map(|o| o.shift_m).collect();
    assert!(
        (shifts[0][0] + 1.9).abs() < 0.2 && (shifts[1][0] - 1.9).abs() < 0.2,
        "{shifts:?}"
    );
    let estimates: Vec<BuoyEstimate> = fused.buoys.iter().map(|b| b.estimate.clone()).collect();
    let rms = rms_error_m(&estimates);
    assert!(rms < 0.3, "{rms}");
}
