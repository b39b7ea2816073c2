use super::*;
use crate::farm::fusion::tests::{kept_run, kept_vehicle_maps, KeptRun};
use crate::farm::fusion::{fuse, RELATIVE_NAV_STD_M};
use protocol::{BuoyEstimate, FarmMap};

/// Small algae farm origin (sam-system.md).
fn frame() -> LocalFrame {
    LocalFrame::new(58.250833, 11.450283)
}

/// Two north-running lines 10 m apart, 40 m long, five buoys each, centred on the origin.
fn prior() -> FarmPrior {
    FarmPrior {
        center_lat: 58.250833,
        center_lon: 11.450283,
        heading_deg: 0.0,
        lines: 2,
        line_length_m: 40.0,
        spacing_m: 10.0,
        buoys_per_line: 5,
        rope_depth_m: 2.0,
    }
}

/// A one-vehicle fused map with buoys at `positions` (north, east), 0.2 m standard deviation.
fn visit(positions: &[(f64, f64)]) -> FusedFarmMap {
    let buoys = positions
        .iter()
        .enumerate()
        .map(|(id, &(north_m, east_m))| {
            let (lat, lon) = frame().to_geo(north_m, east_m);
            BuoyEstimate {
                id,
                lat,
                lon,
                north_m,
                east_m,
                cov_ne_m2: [[0.04, 0.0], [0.0, 0.04]],
                count: 5,
                last_seen_unix_s: None,
            }
        })
        .collect();
    let map = FarmMap {
        vehicle_id: "sam-1".into(),
        time_unix_s: 1.0,
        buoys,
        lines: vec![],
        rope_fit: None,
        coverage: Vec::new(),
    };
    fuse(&[map], &frame())
}

/// The commercial farm's shape about the same centre: 8 lines of 200 m, 8 m apart, 11 buoys
/// each, heading 35 degrees.
fn commercial_prior() -> FarmPrior {
    FarmPrior {
        lines: 8,
        line_length_m: 200.0,
        spacing_m: 8.0,
        buoys_per_line: 11,
        heading_deg: 35.0,
        ..prior()
    }
}

fn prior_positions() -> Vec<(f64, f64)> {
    prior()
        .layout(&frame())
        .into_iter()
        .flat_map(|l| l.buoys_ne_m)
        .collect()
}

#[test]
fn every_prior_buoy_found_where_the_farm_is_as_laid() {
    let shifted: Vec<(f64, f64)> = prior_positions()
        .iter()
        .map(|(n, e)| (n + 0.5, e - 0.3))
        .collect();
    let report = buoy_report(&visit(&shifted), &prior(), None, &frame());
    assert_eq!((report.found, report.missing), (10, 0));
    for finding in &report.prior {
        let offset = finding.offset_m.expect("found");
        assert!((offset - 0.5f64.hypot(0.3)).abs() < 1e-6, "{finding:?}");
    }
    assert!(report.since_previous.is_empty());
}

#[test]
fn a_buoy_the_fleet_did_not_map_is_missing_against_the_prior() {
    let mut positions = prior_positions();
    let gone = positions.remove(3);
    let report = buoy_report(&visit(&positions), &prior(), None, &frame());
    assert_eq!((report.found, report.missing), (9, 1));
    let missing: Vec<&PriorBuoyFinding> =
        report.prior.iter().filter(|f| f.found.is_none()).collect();
    assert_eq!((missing[0].prior_north_m, missing[0].prior_east_m), gone);
    assert_eq!((missing[0].line, missing[0].index), (0, 3));
}

#[test]
fn a_second_visit_names_the_buoy_moved_3_m_and_the_one_removed() {
    let first = visit(&prior_positions());
    let mut positions = prior_positions();
    positions[2].1 += 3.0; // moved 3 m east
    let removed = positions.remove(7);
    let second = visit(&positions);
    let report = buoy_report(&second, &prior(), Some(&first), &frame());

    let moved: Vec<(f64, f64)> = report
        .since_previous
        .iter()
        .filter_map(|c| match c {
            VisitChange::Seen {
                moved: true,
                moved_m,
                moved_std_m,
                ..
            } => Some((*moved_m, *moved_std_m)),
            _ => None,
        })
        .collect();
    assert_eq!(moved.len(), 1, "{:?}", report.since_previous);
    assert!((moved[0].0 - 3.0).abs() < 1e-6);
    assert!(
        (moved[0].1 - (0.08f64 + 2.0 * RELATIVE_NAV_STD_M.powi(2)).sqrt()).abs() < 1e-6,
        "both visits' 0.2 m and their navigation"
    );

    let gone: Vec<(f64, f64)> = report
        .since_previous
        .iter()
        .filter_map(|c| match c {
            VisitChange::Removed {
                north_m, east_m, ..
            } => Some((*north_m, *east_m)),
            _ => None,
        })
        .collect();
    assert_eq!(gone.len(), 1);
    assert!((gone[0].0 - removed.0).abs() < 1e-6 && (gone[0].1 - removed.1).abs() < 1e-6);
    assert!(!report
        .since_previous
        .iter()
        .any(|c| matches!(c, VisitChange::New { .. })));
    // Against the prior the moved buoy (3 m, inside half the 10 m spacing) is still found.
    assert_eq!((report.found, report.missing), (9, 1));
}

#[test]
fn buoys_that_stayed_within_their_uncertainty_are_not_reported_moved() {
    let first = visit(&prior_positions());
    let jittered: Vec<(f64, f64)> = prior_positions()
        .iter()
        .map(|(n, e)| (n + 0.1, e - 0.1))
        .collect();
    let report = buoy_report(&visit(&jittered), &prior(), Some(&first), &frame());
    assert_eq!(report.since_previous.len(), 10);
    assert!(report
        .since_previous
        .iter()
        .all(|c| matches!(c, VisitChange::Seen { moved: false, .. })));
}

#[test]
fn a_map_shifted_whole_by_navigation_reports_the_shift_and_only_the_buoy_that_moved() {
    let first = visit(&prior_positions());
    let mut positions: Vec<(f64, f64)> = prior_positions()
        .iter()
        .map(|(n, e)| (n + 1.5, e - 1.0))
        .collect();
    positions[4].0 += 3.0;
    let report = buoy_report(&visit(&positions), &prior(), Some(&first), &frame());
    let [dn, de] = report.shift_since_previous_m;
    assert!(
        (dn - 1.5).abs() < 1e-6 && (de + 1.0).abs() < 1e-6,
        "{dn} {de}"
    );
    let moved: Vec<f64> = report
        .since_previous
        .iter()
        .filter_map(|c| match c {
            VisitChange::Seen {
                moved: true,
                moved_m,
                ..
            } => Some(*moved_m),
            _ => None,
        })
        .collect();
    assert_eq!(moved.len(), 1, "{:?}", report.since_previous);
    assert!((moved[0] - 3.0).abs() < 1e-6);
}

#[test]
fn a_prior_metres_and_degrees_off_is_laid_on_the_map_before_its_buoys_are_judged() {
    let prior = commercial_prior();
    let (turn, shift) = (2.5f64.to_radians(), (-3.0, 2.0));
    let (s, c) = turn.sin_cos();
    let mut truth: Vec<(f64, f64)> = prior
        .layout(&frame())
        .into_iter()
        .flat_map(|l| l.buoys_ne_m)
        .map(|(n, e)| (c * n - s * e + shift.0, s * n + c * e + shift.1))
        .collect();
    // The far end's buoys lie more than the 4 m gate from where the prior puts them.
    let far = truth[10];
    let laid = prior.layout(&frame())[0].buoys_ne_m[10];
    assert!((far.0 - laid.0).hypot(far.1 - laid.1) > 5.0);
    truth.remove(17);
    let report = buoy_report(&visit(&truth), &prior, None, &frame());
    assert_eq!(
        (report.found, report.missing),
        (87, 1),
        "{:?}",
        report.prior_alignment
    );
    let missing = report.prior.iter().find(|f| f.found.is_none()).unwrap();
    assert_eq!((missing.line, missing.index), (1, 6));
    let a = report.prior_alignment;
    assert!((a.rotation_deg - 2.5).abs() < 1e-6, "{a:?}");
    assert!(
        (a.shift_m[0] + 3.0).abs() < 1e-6 && (a.shift_m[1] - 2.0).abs() < 1e-6,
        "{a:?}"
    );
}

#[test]
fn bowed_lines_mapped_by_vehicles_with_their_own_errors_are_found_buoy_by_buoy() {
    // The commercial farm's shape, as the sea and a fleet leave it: every line bowed 2.5 m by
    // the current; lines 0-1, 2-4 and 5-7 mapped by three vehicles, each map turned and shifted
    // by its own navigation error; the whole turned 2 degrees from the prior; some buoys twice
    // in the map (a fused map's duplicates); one buoy gone.
    let prior = commercial_prior();
    let heading = prior.heading_deg.to_radians();
    let across = (-heading.sin(), heading.cos());
    // Each vehicle's (turn in degrees, north and east shift in m).
    let vehicle_errors = [(0.5, (0.6, 0.4)), (-0.4, (-0.5, 0.3)), (0.4, (0.3, -0.6))];
    let vehicle_of = |line: usize| match line {
        0..=1 => 0,
        2..=4 => 1,
        _ => 2,
    };
    let turned = |(n, e): (f64, f64), deg: f64, about: (f64, f64)| {
        let (s, c) = deg.to_radians().sin_cos();
        let (dn, de) = (n - about.0, e - about.1);
        (about.0 + c * dn - s * de, about.1 + s * dn + c * de)
    };
    let layout = prior.layout(&frame());
    let mut truth: Vec<(f64, f64)> = Vec::new();
    for line in &layout {
        let (turn, (sn, se)) = vehicle_errors[vehicle_of(line.index)];
        let about = line.buoys_ne_m[5];
        for (b, (n, e)) in line.buoys_ne_m.iter().enumerate() {
            let t = b as f64 / 5.0 - 1.0;
            let bow = 2.5 * (1.0 - t * t);
            let bowed = (n + bow * across.0, e + bow * across.1);
            let (n, e) = turned(bowed, turn, about);
            truth.push(turned((n + sn, e + se), 2.0, (0.0, 0.0)));
        }
    }
    truth.remove(17);
    let duplicates: Vec<(f64, f64)> = truth
        .iter()
        .step_by(4)
        .map(|(n, e)| (n + 1.2, e - 0.9))
        .collect();
    truth.extend(duplicates);
    let report = buoy_report(&visit(&truth), &prior, None, &frame());
    let missing: Vec<(usize, usize)> = report
        .prior
        .iter()
        .filter(|f| f.found.is_none())
        .map(|f| (f.line, f.index))
        .collect();
    assert_eq!(missing, vec![(1, 6)], "{:?}", report.prior_alignment);
}

#[test]
fn fleet_maps_with_a_vehicles_drifted_copies_have_every_buoy_they_hold_found() {
    // Each vehicle's map is turned by its compass's bias, and fused by shifts alone these maps
    // hold two or three buoys of many (110-120 buoys for 87). On map a the report once laid the
    // prior a whole buoy gap along the lines (77 found); on map b, 84 of the prior's buoys with
    // several real ones missing.
    for (name, json) in [
        (
            "a",
            include_str!("../../../../testdata/fleet-maps/three-vehicles-a.json"),
        ),
        (
            "b",
            include_str!("../../../../testdata/fleet-maps/three-vehicles-b.json"),
        ),
    ] {
        let run = kept_run(json);
        let fused = run.fused.expect("a fused map");
        let frame = LocalFrame::new(run.prior.center_lat, run.prior.center_lon);
        let mapped = fused.buoy_positions(&frame);
        let present: Vec<Vector2<f64>> = run.truth.iter().filter(|t| t.1).map(|t| t.0).collect();
        // As the end-to-end test scores a map: true buoys with a mapped one within 3 m.
        let held = nearest_pairs(&present, &mapped, 3.0).len();
        let report = buoy_report(&fused, &run.prior, None, &frame);
        assert!(
            report.found >= held,
            "map {name}: {} found, the map holds {held}: {:?}",
            report.found,
            report.prior_alignment
        );
    }
}

#[test]
fn the_prior_is_laid_on_a_fleet_map_fused_from_turned_vehicle_maps() {
    // The fused map of `a_fleet_runs_maps_turned_by_their_compasses_fuse_into_one_buoy_each`:
    // with each anchor buoy's own shift judged unrefined, the search laid the prior a whole buoy
    // gap along the lines (78 found) on one such run and turned it 6 degrees on another.
    let KeptRun { prior, maps, .. } = kept_vehicle_maps();
    let frame = LocalFrame::new(prior.center_lat, prior.center_lon);
    let report = buoy_report(&fuse(&maps, &frame), &prior, None, &frame);
    assert!(
        report.found >= 85,
        "{} found: {:?}",
        report.found,
        report.prior_alignment
    );
    let a = report.prior_alignment;
    assert!(a.shift_m[0].hypot(a.shift_m[1]) < 5.0, "{a:?}");
}
