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

/// A vehicle's map of a commercial-size farm (8 lines of 200 m, 8 m apart, a buoy every 20 m,
/// running north about the origin) turned by `turn_deg` about where it dived, the farm's south-west
/// corner, as a compass bias turns it, then shifted by `shift`.
fn turned_map(vehicle: &str, turn_deg: f64, shift: (f64, f64)) -> FarmMap {
    let (s, c) = turn_deg.to_radians().sin_cos();
    let dive = (-100.0, -28.0);
    let buoys = (0..8)
        .flat_map(|line| {
            (0..11).map(move |k| (-100.0 + 20.0 * k as f64, -28.0 + 8.0 * line as f64))
        })
        .enumerate()
        .map(|(id, (n, e))| {
            let (dn, de) = (n - dive.0, e - dive.1);
            buoy(
                id,
                dive.0 + c * dn - s * de + shift.0,
                dive.1 + s * dn + c * de + shift.1,
                0.04,
                6,
            )
        })
        .collect();
    FarmMap {
        vehicle_id: vehicle.into(),
        time_unix_s: 100.0,
        buoys,
        lines: Vec::new(),
        rope_fit: None,
        coverage: Vec::new(),
    }
}

#[test]
fn maps_turned_by_each_vehicles_compass_are_turned_back_and_each_buoy_is_one() {
    // Compass biases of 1.5, -1.2 and 0.5 degrees put the far buoys of one map 2-5 m from the
    // others': with shifts alone, those would be two or three buoys each.
    let maps = [
        turned_map("sim-1", 1.5, (1.0, -0.5)),
        turned_map("sim-2", -1.2, (-0.8, 0.6)),
        turned_map("sim-3", 0.5, (0.3, 1.2)),
    ];
    let fused = fuse(&maps, &frame());
    assert_eq!(fused.buoys.len(), 88, "{:?}", fused.offsets);
    assert!(fused.buoys.iter().all(|b| b.sources.len() == 3));
    // The turns average to zero: the fused map lies turned by the mean of the three (0.27 deg).
    let turns: Vec<f64> = fused.offsets.iter().map(|o| o.rotation_deg).collect();
    let expected = [-1.5 + 0.2667, 1.2 + 0.2667, -0.5 + 0.2667];
    for (t, e) in turns.iter().zip(expected) {
        assert!((t - e).abs() < 0.05, "{turns:?}");
    }
}

/// A visit kept from a three-vehicle run on the commercial farm (`testdata/fleet-maps/`): the
/// prior the gateway was given, the fused map or the vehicles' own maps, and the simulator's
/// buoys.
pub(crate) struct KeptRun {
    pub prior: protocol::FarmPrior,
    pub fused: Option<FusedFarmMap>,
    pub maps: Vec<FarmMap>,
    /// North, east in the prior's frame, and whether the buoy is in the water.
    pub truth: Vec<(Vector2<f64>, bool)>,
}

pub(crate) fn kept_run(json: &str) -> KeptRun {
    #[derive(Deserialize)]
    struct TrueBuoy {
        lat: f64,
        lon: f64,
        present: bool,
    }
    #[derive(Deserialize)]
    struct Kept {
        prior: protocol::FarmPrior,
        #[serde(default)]
        fused: Option<FusedFarmMap>,
        #[serde(default)]
        maps: Vec<FarmMap>,
        truth: Vec<TrueBuoy>,
    }
    let kept: Kept = serde_json::from_str(json).expect("a kept run");
    let frame = LocalFrame::new(kept.prior.center_lat, kept.prior.center_lon);
    let truth = kept
        .truth
        .iter()
        .map(|t| {
            let (n, e) = frame.to_local(t.lat, t.lon);
            (Vector2::new(n, e), t.present)
        })
        .collect();
    KeptRun {
        prior: kept.prior,
        fused: kept.fused,
        maps: kept.maps,
        truth,
    }
}

/// The three vehicles' own maps of run c.
pub(crate) fn kept_vehicle_maps() -> KeptRun {
    kept_run(include_str!(
        "../../../../testdata/fleet-maps/three-vehicles-c-maps.json"
    ))
}

#[test]
fn a_fleet_runs_maps_turned_by_their_compasses_fuse_into_one_buoy_each() {
    // On this run the vehicles' maps lay turned 1.4, -2.4 and -0.9 degrees from the truth (38,
    // 78 and 59 buoys). Moved by shifts alone they fused into 116 buoys for 87, 85 of them
    // within 3 m of a true one, and the shape (turn and offset from the truth taken off) held
    // 71 within 1 m. Each turned onto the reference alone: 92 buoys, 69 and 84, the fused map
    // turned 1.4 degrees (sim-1 overlaps the reference on one side). Each turned onto all the
    // others as well: 87 buoys, 87 and 87, turned 0.6 degrees (the compasses' mean).
    let KeptRun {
        prior, maps, truth, ..
    } = kept_vehicle_maps();
    let frame = LocalFrame::new(prior.center_lat, prior.center_lon);
    let fused = fuse(&maps, &frame);
    assert!(fused.buoys.len() <= 90, "{} buoys", fused.buoys.len());
    let mapped = fused.buoy_positions(&frame);
    let present: Vec<Vector2<f64>> = truth.iter().filter(|t| t.1).map(|t| t.0).collect();
    let nearest = |q: &Vector2<f64>, laid: &dyn Fn(Vector2<f64>) -> Vector2<f64>| {
        mapped
            .iter()
            .map(|p| (laid(*p) - q).norm())
            .fold(f64::INFINITY, f64::min)
    };
    let within_3_m = present.iter().filter(|q| nearest(q, &|p| p) <= 3.0).count();
    assert!(within_3_m >= 84, "{within_3_m} of 87 within 3 m");
    let shape = place_onto(&mapped, &present);
    let within_1_m = present
        .iter()
        .filter(|q| nearest(q, &|p| shape.apply(p)) <= 1.0)
        .count();
    assert!(
        within_1_m >= 84,
        "{within_1_m} of 87 within 1 m of the shape"
    );
    assert!(shape.angle_rad.to_degrees().abs() < 1.0, "{shape:?}");
}
