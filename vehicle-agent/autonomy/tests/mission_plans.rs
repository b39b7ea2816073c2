//! Specification of plan validation (field paths and reasons), conversion into the local frame
//! (waypoint legs, farm prior lines) and the pure waypoint executor.

use autonomy::mission::{
    ArrivalTolerance, ExecutorError, LocalPlan, LocalPoint, NedPosition, WaypointExecutor,
};
use proptest::prelude::*;
use protocol::mission::{validate, OperatingArea, PlanError, PlanProblem, VehicleLimits};
use protocol::{InspectionPlan, MissionPlan, PlanBody, PlanPoint, Side, Waypoint};

mod support;

use support::{algae_farm as frame, FarmLayout};

fn waypoint(north_m: f64, east_m: f64) -> Waypoint {
    Waypoint {
        sensors: vec!["sidescan".into()],
        ..support::waypoint(&frame(), north_m, east_m)
    }
}

fn waypoints(points: &[(f64, f64)]) -> MissionPlan {
    MissionPlan {
        plan_id: "survey".into(),
        body: PlanBody::Waypoints(points.iter().map(|(n, e)| waypoint(*n, *e)).collect()),
    }
}

fn square() -> MissionPlan {
    waypoints(&[(0.0, 0.0), (40.0, 0.0), (40.0, 30.0), (0.0, 30.0)])
}

fn edit(mut plan: MissionPlan, f: impl FnOnce(&mut Vec<Waypoint>)) -> MissionPlan {
    if let PlanBody::Waypoints(w) = &mut plan.body {
        f(w);
    }
    plan
}

/// The small algae farm: two 10 m lines 10 m apart running north, centred at (9, 0).
fn farm_inspection() -> MissionPlan {
    support::inspection_plan(
        &frame(),
        "algae-farm",
        FarmLayout {
            center_north_m: 9.0,
            center_east_m: 0.0,
            lines: 2,
            line_length_m: 10.0,
            spacing_m: 10.0,
        },
    )
}

fn edit_inspection(mut plan: MissionPlan, f: impl FnOnce(&mut InspectionPlan)) -> MissionPlan {
    if let PlanBody::Inspection(i) = &mut plan.body {
        f(i);
    }
    plan
}

fn error(plan: &MissionPlan) -> PlanError {
    validate(plan, &VehicleLimits::sam(), None).expect_err("plan should be rejected")
}

#[test]
fn a_good_plan_is_accepted_with_its_content_hash() {
    let plan = square();
    let valid = validate(&plan, &VehicleLimits::sam(), None).expect("valid");
    assert_eq!(valid.hash(), plan.content_hash());
    assert_eq!(valid.plan_id(), "survey");
    assert_eq!(valid.plan(), &plan);
    assert!(validate(&farm_inspection(), &VehicleLimits::sam(), None).is_ok());
}

#[test]
fn a_nan_depth_names_the_waypoint_and_field() {
    let e = error(&edit(square(), |w| w[2].depth_m = f64::NAN));
    assert_eq!(e.field, "waypoints[2].depth_m");
    assert_eq!(e.reason(), "not a finite number");
    assert_eq!(e.to_string(), "waypoints[2].depth_m: not a finite number");
}

#[test]
fn a_speed_above_the_vehicle_limit_is_rejected_with_the_limit() {
    let e = error(&edit(square(), |w| w[0].speed_mps = 3.5));
    assert_eq!(
        e.to_string(),
        "waypoints[0].speed_mps: 3.5 exceeds the vehicle's 2.0 m/s"
    );
    let e = error(&edit(square(), |w| w[1].speed_mps = 0.1));
    assert_eq!(e.field, "waypoints[1].speed_mps");
    assert!(
        matches!(e.problem, PlanProblem::BelowVehicleLimit { .. }),
        "{e}"
    );
}

#[test]
fn depths_beyond_sams_20_m_or_above_the_surface_are_rejected() {
    let e = error(&edit(square(), |w| w[3].depth_m = 25.0));
    assert_eq!(
        e.to_string(),
        "waypoints[3].depth_m: 25.0 exceeds the vehicle's 20.0 m"
    );
    let e = error(&edit(square(), |w| w[3].depth_m = -1.0));
    assert_eq!(e.field, "waypoints[3].depth_m");
    assert!(matches!(e.problem, PlanProblem::OutOfRange { .. }));
    assert!(validate(
        &edit(square(), |w| w[3].depth_m = 20.0),
        &VehicleLimits::sam(),
        None
    )
    .is_ok());
}

#[test]
fn empty_and_oversized_plans_are_rejected() {
    let e = error(&edit(square(), |w| w.clear()));
    assert_eq!(e.to_string(), "waypoints: empty");
    let limits = VehicleLimits {
        max_waypoints: 3,
        ..VehicleLimits::sam()
    };
    let e = validate(&square(), &limits, None).expect_err("too many");
    assert_eq!(e.to_string(), "waypoints: 4 exceeds the limit of 3");
}

#[test]
fn plan_ids_must_be_present_short_and_printable() {
    let mut plan = square();
    plan.plan_id = "  ".into();
    assert_eq!(error(&plan).to_string(), "plan_id: empty");
    plan.plan_id = "x".repeat(65);
    assert_eq!(
        error(&plan).to_string(),
        "plan_id: 65 characters exceed the limit of 64"
    );
    plan.plan_id = "bad\nid".into();
    assert_eq!(error(&plan).problem, PlanProblem::ControlCharacter);
    plan.plan_id = "ø".repeat(64);
    assert!(
        validate(&plan, &VehicleLimits::sam(), None).is_ok(),
        "64 characters, more bytes, is fine"
    );
}

#[test]
fn positions_must_be_real_coordinates() {
    let e = error(&edit(square(), |w| w[1].lat = 91.0));
    assert_eq!(e.field, "waypoints[1].lat");
    let e = error(&edit(square(), |w| w[0].lon = f64::INFINITY));
    assert_eq!(e.to_string(), "waypoints[0].lon: not a finite number");
}

#[test]
fn sensors_must_be_ones_the_vehicle_has_and_listed_once() {
    let e = error(&edit(square(), |w| w[1].sensors = vec!["sidescna".into()]));
    assert_eq!(e.field, "waypoints[1].sensors[0]");
    assert!(
        e.reason().contains("sidescan"),
        "lists the known sensors: {e}"
    );
    let e = error(&edit(square(), |w| {
        w[0].sensors = vec!["sidescan".into(), "sidescan".into()]
    }));
    assert_eq!(e.field, "waypoints[0].sensors[1]");
}

#[test]
fn waypoints_outside_a_radius_area_are_rejected_with_the_distance() {
    let area = OperatingArea::radius(frame(), 55.0).expect("area");
    assert!(validate(&square(), &VehicleLimits::sam(), Some(&area)).is_ok());
    let far = edit(square(), |w| w[2] = waypoint(40.0, 60.0));
    let e = validate(&far, &VehicleLimits::sam(), Some(&area)).expect_err("outside");
    assert_eq!(e.field, "waypoints[2]");
    assert!(e.reason().contains("72.1 m from the origin"), "{e}");
}

#[test]
fn waypoints_outside_a_polygon_area_are_rejected() {
    let area = OperatingArea::polygon(
        frame(),
        vec![(-5.0, -5.0), (50.0, -5.0), (50.0, 35.0), (-5.0, 35.0)],
    )
    .expect("area");
    assert!(validate(&square(), &VehicleLimits::sam(), Some(&area)).is_ok());
    let e = validate(
        &edit(square(), |w| w[1] = waypoint(60.0, 0.0)),
        &VehicleLimits::sam(),
        Some(&area),
    )
    .expect_err("outside");
    assert_eq!(e.field, "waypoints[1]");
    assert!(matches!(e.problem, PlanProblem::OutsidePolygon { .. }));
}

#[test]
fn every_inspection_field_is_checked_by_name() {
    type Edit = fn(&mut InspectionPlan);
    let cases: [(Edit, &str); 15] = [
        (
            |i| i.farm.center_lat = f64::NAN,
            "inspection.farm.center_lat",
        ),
        (|i| i.farm.center_lon = 200.0, "inspection.farm.center_lon"),
        (
            |i| i.farm.heading_deg = f64::INFINITY,
            "inspection.farm.heading_deg",
        ),
        (|i| i.farm.lines = 0, "inspection.farm.lines"),
        (
            |i| i.farm.line_length_m = f64::NAN,
            "inspection.farm.line_length_m",
        ),
        (|i| i.farm.spacing_m = 0.0, "inspection.farm.spacing_m"),
        (
            |i| i.farm.buoys_per_line = 1,
            "inspection.farm.buoys_per_line",
        ),
        (
            |i| i.farm.rope_depth_m = 30.0,
            "inspection.farm.rope_depth_m",
        ),
        (|i| i.depth_m = f64::NAN, "inspection.depth_m"),
        (|i| i.speed_mps = 5.0, "inspection.speed_mps"),
        (|i| i.standoff_m = 0.0, "inspection.standoff_m"),
        (
            |i| i.standoff_m = f64::NEG_INFINITY,
            "inspection.standoff_m",
        ),
        (
            |i| i.transit_depth_m = Some(f64::NAN),
            "inspection.transit_depth_m",
        ),
        (
            |i| i.transit_depth_m = Some(-1.0),
            "inspection.transit_depth_m",
        ),
        (
            |i| i.transit_depth_m = Some(25.0),
            "inspection.transit_depth_m",
        ),
    ];
    for (change, field) in cases {
        let e = error(&edit_inspection(farm_inspection(), change));
        assert_eq!(e.field, field, "{e}");
    }
}

/// A fleet inspection's transit depth is a depth like any other: within the vehicle's limits,
/// and carried into the local plan.
#[test]
fn a_transit_depth_within_the_limits_is_accepted_and_carried_into_the_local_plan() {
    let plan = edit_inspection(farm_inspection(), |i| i.transit_depth_m = Some(3.0));
    let valid = validate(&plan, &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    assert_eq!(
        local.inspection().expect("inspection").transit_depth_m,
        Some(3.0)
    );
    let e = error(&edit_inspection(farm_inspection(), |i| {
        i.transit_depth_m = Some(20.5)
    }));
    assert_eq!(e.field, "inspection.transit_depth_m");
    assert!(
        matches!(e.problem, PlanProblem::ExceedsVehicleLimit { limit, .. } if limit == 20.0),
        "{e}"
    );
    let valid = validate(&farm_inspection(), &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    assert_eq!(
        local.inspection().expect("inspection").transit_depth_m,
        None
    );
}

#[test]
fn a_share_of_the_lines_is_accepted_and_a_bad_one_is_refused_naming_the_entry() {
    let share = |lines: Vec<usize>| edit_inspection(farm_inspection(), |i| i.lines = Some(lines));
    for ok in [vec![0], vec![1], vec![1, 0]] {
        assert!(
            validate(&share(ok.clone()), &VehicleLimits::sam(), None).is_ok(),
            "{ok:?}"
        );
    }
    let e = error(&share(vec![]));
    assert_eq!(e.field, "inspection.lines");
    assert_eq!(e.problem, PlanProblem::Empty);
    let e = error(&share(vec![0, 2]));
    assert_eq!(e.field, "inspection.lines[1]");
    assert_eq!(e.problem, PlanProblem::NoSuchLine { line: 2, lines: 2 });
    assert!(e.reason().contains("0 to 1"), "{}", e.reason());
    let e = error(&share(vec![1, 0, 1]));
    assert_eq!(e.field, "inspection.lines[2]");
    assert_eq!(e.problem, PlanProblem::DuplicateLine(1));
    let e = error(&share(vec![usize::MAX]));
    assert_eq!(e.field, "inspection.lines[0]");
}

#[test]
fn a_farm_that_does_not_fit_the_area_with_its_standoff_is_rejected() {
    // Lines span north 4..14 and east -5..5; with 3 m standoff the far corner (17, 8) is 18.8 m out.
    let fits = OperatingArea::radius(frame(), 19.0).expect("area");
    assert!(validate(&farm_inspection(), &VehicleLimits::sam(), Some(&fits)).is_ok());
    let tight = OperatingArea::radius(frame(), 16.0).expect("area");
    let e = validate(&farm_inspection(), &VehicleLimits::sam(), Some(&tight)).expect_err("outside");
    assert_eq!(e.field, "inspection.farm");
}

fn finite_or_not() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0..100.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => any::<f64>(),
    ]
}

proptest! {
    #[test]
    fn any_numbers_give_a_verdict_and_accepted_plans_are_within_limits(
        depth in finite_or_not(), speed in finite_or_not(), dn in finite_or_not(), de in finite_or_not(),
    ) {
        let plan = edit(square(), |w| {
            w[1].depth_m = depth;
            w[1].speed_mps = speed;
            w[1].lat += dn * 1e-4;
            w[1].lon += de * 1e-4;
        });
        let limits = VehicleLimits::sam();
        match validate(&plan, &limits, None) {
            Ok(_) => {
                prop_assert!((0.0..=limits.max_depth_m).contains(&depth));
                prop_assert!((limits.min_speed_mps..=limits.max_speed_mps).contains(&speed));
            }
            Err(e) => {
                prop_assert!(e.field.starts_with("waypoints[1]"), "{}", e);
                prop_assert!(!e.reason().is_empty());
            }
        }
    }
}

#[test]
fn waypoints_become_legs_in_metres_with_their_depth_speed_and_sensors() {
    let plan = edit(square(), |w| {
        w[2].depth_m = 4.5;
        w[2].speed_mps = 1.4;
        w[2].sensors = vec!["camera".into()];
    });
    let valid = validate(&plan, &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    let legs = local.legs().expect("waypoint plan");
    assert_eq!(legs.len(), 4);
    assert_eq!(
        legs[0].from, None,
        "leg 0 is the transit from wherever the vehicle is"
    );
    let close =
        |p: LocalPoint, n: f64, e: f64| (p.north_m - n).abs() < 1e-6 && (p.east_m - e).abs() < 1e-6;
    assert!(close(legs[1].from.expect("from"), 0.0, 0.0));
    assert!(close(legs[2].to, 40.0, 30.0));
    assert!((legs[2].length_m() - 30.0).abs() < 1e-6);
    assert_eq!((legs[2].depth_m, legs[2].speed_mps), (4.5, 1.4));
    assert_eq!(legs[2].sensors, vec!["camera".to_string()]);
    assert!(close(legs[2].point_at(10.0), 40.0, 10.0));
    assert!(
        close(legs[2].point_at(99.0), 40.0, 30.0),
        "clamped to the leg"
    );
    assert!(local.inspection().is_none());
}

#[test]
fn the_farm_prior_becomes_its_lines_and_buoys_in_the_local_frame() {
    let valid = validate(&farm_inspection(), &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    let inspection = local.inspection().expect("inspection");
    assert_eq!(inspection.lines.len(), 2);
    // The small algae farm's buoys: (4,-5), (9,-5), (14,-5) and (4,5), (9,5), (14,5).
    let expected = [
        [(4.0, -5.0), (9.0, -5.0), (14.0, -5.0)],
        [(4.0, 5.0), (9.0, 5.0), (14.0, 5.0)],
    ];
    for (line, buoys) in inspection.lines.iter().zip(expected) {
        assert_eq!(line.buoys.len(), 3);
        for (buoy, (n, e)) in line.buoys.iter().zip(buoys) {
            assert!(
                (buoy.north_m - n).abs() < 1e-6 && (buoy.east_m - e).abs() < 1e-6,
                "{buoy:?} vs ({n}, {e})"
            );
        }
        assert!(line.heading_rad().abs() < 1e-9);
        assert!((line.length_m() - 10.0).abs() < 1e-6);
    }
    assert_eq!(
        (
            inspection.depth_m,
            inspection.standoff_m,
            inspection.rope_depth_m
        ),
        (2.0, 3.0, 2.0)
    );
    let (start, end) = inspection.lines[0].track(Side::Starboard, 3.0);
    assert!((start.east_m - -2.0).abs() < 1e-6 && (end.north_m - 14.0).abs() < 1e-6);
    let (start, _) = inspection.lines[0].track(Side::Port, 3.0);
    assert!((start.east_m - -8.0).abs() < 1e-6);
    assert!(local.legs().is_none());
}

#[test]
fn lines_are_ordered_port_to_starboard_across_the_heading() {
    let plan = edit_inspection(farm_inspection(), |i| i.farm.heading_deg = 90.0);
    let valid = validate(&plan, &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    let lines = &local.inspection().expect("inspection").lines;
    // Looking east, port is north: line 0 is the northern one.
    assert!(
        (lines[0].start.north_m - 14.0).abs() < 1e-6,
        "{:?}",
        lines[0]
    );
    assert!((lines[1].start.north_m - 4.0).abs() < 1e-6);
    assert!(
        (lines[0].start.east_m - -5.0).abs() < 1e-6 && (lines[0].end.east_m - 5.0).abs() < 1e-6
    );
}

fn executor(tolerance: ArrivalTolerance) -> WaypointExecutor {
    let valid = validate(&square(), &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    WaypointExecutor::from_plan(&local, tolerance).expect("executor")
}

fn at(north_m: f64, east_m: f64) -> NedPosition {
    NedPosition {
        north_m,
        east_m,
        depth_m: 2.0,
    }
}

#[test]
fn along_track_and_cross_track_are_measured_on_the_active_leg() {
    let ex = executor(ArrivalTolerance::default());
    let step = ex
        .step(
            &at(30.0, 4.0),
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 0.0,
            },
        )
        .expect("step");
    assert_eq!(step.leg, 1);
    assert!((step.along_m - 30.0).abs() < 1e-6);
    assert!(
        (step.cross_track_m - 4.0).abs() < 1e-6,
        "positive to starboard of a northbound leg"
    );
    assert!((step.to_go_m - 10.0f64.hypot(4.0)).abs() < 1e-6);
    assert_eq!(step.reached, None);
    assert_eq!(
        step.point,
        PlanPoint::Waypoint {
            leg: 1,
            along_m: step.along_m
        }
    );
    assert!(
        (step.progress - 30.0 / 110.0).abs() < 1e-6,
        "30 m of the 110 m after the transit"
    );
}

#[test]
fn a_waypoint_is_reached_within_the_tolerance_and_the_next_leg_becomes_active() {
    let ex = executor(ArrivalTolerance {
        horizontal_m: 2.0,
        depth_m: None,
        ..ArrivalTolerance::default()
    });
    let step = ex
        .step(
            &at(38.5, 0.5),
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 30.0,
            },
        )
        .expect("step");
    assert_eq!(step.reached, Some(1));
    assert_eq!(step.leg, 2);
    assert!(
        (step.along_m - 0.5).abs() < 1e-6,
        "measured on the new leg, east from (40, 0)"
    );
    let narrow = executor(ArrivalTolerance {
        horizontal_m: 1.0,
        depth_m: None,
        ..ArrivalTolerance::default()
    });
    assert_eq!(
        narrow
            .step(
                &at(38.5, 0.5),
                &PlanPoint::Waypoint {
                    leg: 1,
                    along_m: 30.0
                }
            )
            .expect("step")
            .reached,
        None
    );
}

#[test]
fn passing_the_end_of_a_leg_near_its_waypoint_counts_as_reaching_it() {
    let ex = executor(ArrivalTolerance::default());
    let far_off_track = ex
        .step(
            &at(41.0, -9.0),
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 30.0,
            },
        )
        .expect("step");
    assert_eq!(
        far_off_track.reached, None,
        "9 m off: turn back to the waypoint"
    );
    let step = ex
        .step(
            &at(41.0, -3.0),
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 30.0,
            },
        )
        .expect("step");
    assert_eq!(step.reached, Some(1));
    assert_eq!(step.leg, 2);
}

#[test]
fn a_depth_tolerance_holds_arrival_until_the_vehicle_is_at_depth() {
    let ex = executor(ArrivalTolerance {
        horizontal_m: 2.0,
        depth_m: Some(1.0),
        ..ArrivalTolerance::default()
    });
    let shallow = NedPosition {
        north_m: 39.5,
        east_m: 0.0,
        depth_m: 0.5,
    };
    assert_eq!(
        ex.step(
            &shallow,
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 0.0
            }
        )
        .expect("step")
        .reached,
        None
    );
    let deep = NedPosition {
        depth_m: 1.5,
        ..shallow
    };
    assert_eq!(
        ex.step(
            &deep,
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 0.0
            }
        )
        .expect("step")
        .reached,
        Some(1)
    );
}

#[test]
fn resuming_from_a_paused_leg_continues_on_that_leg_not_leg_0() {
    let ex = executor(ArrivalTolerance::default());
    // The vehicle held near the origin (waypoint 0) while paused on leg 2.
    let step = ex
        .step(
            &at(0.5, 0.5),
            &PlanPoint::Waypoint {
                leg: 2,
                along_m: 12.0,
            },
        )
        .expect("step");
    assert_eq!(step.leg, 2);
    assert_eq!(step.reached, None);
    let rejoin = ex.legs()[2].point_at(12.0);
    assert!((rejoin.north_m - 40.0).abs() < 1e-6 && (rejoin.east_m - 12.0).abs() < 1e-6);
}

#[test]
fn the_transit_leg_has_no_along_track_and_reaching_the_last_waypoint_completes() {
    let ex = executor(ArrivalTolerance::default());
    let step = ex
        .step(
            &at(-20.0, 0.0),
            &PlanPoint::Waypoint {
                leg: 0,
                along_m: 0.0,
            },
        )
        .expect("step");
    assert_eq!((step.leg, step.along_m, step.progress), (0, 0.0, 0.0));
    assert!((step.to_go_m - 20.0).abs() < 1e-6);
    let last = ex
        .step(
            &at(0.5, 30.0),
            &PlanPoint::Waypoint {
                leg: 3,
                along_m: 39.0,
            },
        )
        .expect("step");
    assert!(last.complete);
    assert_eq!(last.reached, Some(3));
    assert_eq!(last.progress, 1.0);
    assert_eq!(last.leg, 3);
}

#[test]
fn with_its_start_the_transit_leg_counts_and_a_single_waypoint_plan_shows_progress_on_the_way() {
    // One waypoint 40 m north of where the plan begins: the transit is the whole plan.
    let single = waypoints(&[(40.0, 0.0)]);
    let valid = validate(&single, &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    let ex = WaypointExecutor::from_plan(&local, ArrivalTolerance::default())
        .expect("executor")
        .with_transit_start(LocalPoint::new(0.0, 0.0));
    let leg0 = PlanPoint::Waypoint {
        leg: 0,
        along_m: 0.0,
    };
    let mut last = 0.0;
    for north in [0.0, 10.0, 20.0, 30.0] {
        let step = ex.step(&at(north, 1.0), &leg0).expect("step");
        assert!(!step.complete);
        assert!(
            (step.along_m - north).abs() < 0.1,
            "{north} m on the way: along {}",
            step.along_m
        );
        assert!(step.progress >= last, "progress never goes back");
        assert_eq!(step.cross_track_m, 0.0, "the transit keeps no track");
        last = step.progress;
    }
    assert!((last - 0.75).abs() < 0.01, "30 of 40 m: {last}");
    // Legs after the transit count after its length.
    let ex = executor(ArrivalTolerance::default()).with_transit_start(LocalPoint::new(-20.0, 0.0));
    let on_leg1 = ex
        .step(
            &at(10.0, 0.0),
            &PlanPoint::Waypoint {
                leg: 1,
                along_m: 0.0,
            },
        )
        .expect("step");
    assert!(
        (on_leg1.progress - 30.0 / 130.0).abs() < 1e-6,
        "20 m of transit and 10 m of leg 1 of 130 m: {}",
        on_leg1.progress
    );
}

#[test]
fn executor_inputs_that_do_not_fit_are_errors() {
    let ex = executor(ArrivalTolerance::default());
    assert_eq!(
        ex.step(
            &at(0.0, 0.0),
            &PlanPoint::Waypoint {
                leg: 4,
                along_m: 0.0
            }
        ),
        Err(ExecutorError::LegOutOfRange { leg: 4, legs: 4 })
    );
    assert_eq!(
        ex.step(
            &at(0.0, 0.0),
            &PlanPoint::Phase {
                name: "transit".into()
            }
        ),
        Err(ExecutorError::NotWaypointPoint)
    );
    assert_eq!(
        ex.step(
            &at(f64::NAN, 0.0),
            &PlanPoint::Waypoint {
                leg: 0,
                along_m: 0.0
            }
        ),
        Err(ExecutorError::BadPosition)
    );
    let valid = validate(&square(), &VehicleLimits::sam(), None).expect("valid");
    let local = LocalPlan::new(&valid, &frame());
    let bad = ArrivalTolerance {
        horizontal_m: 0.0,
        depth_m: None,
        ..ArrivalTolerance::default()
    };
    assert_eq!(
        WaypointExecutor::from_plan(&local, bad),
        Err(ExecutorError::BadTolerance(0.0))
    );
    let valid = validate(&farm_inspection(), &VehicleLimits::sam(), None).expect("valid");
    let inspection = LocalPlan::new(&valid, &frame());
    assert_eq!(
        WaypointExecutor::from_plan(&inspection, ArrivalTolerance::default()),
        Err(ExecutorError::NotWaypointPlan)
    );
    assert!(matches!(
        LocalPlan::new(
            &validate(&square(), &VehicleLimits::sam(), None).expect("valid"),
            &frame()
        ),
        LocalPlan::Waypoints(_)
    ));
}

#[test]
fn a_pause_mid_plan_then_resume_finishes_every_leg_in_order_with_rising_progress() {
    for drift_east_mps in [0.0, 0.05, -0.1] {
        let mut manager = support::manager(frame());
        assert!(manager.put_plan(square(), "put", 0.0).accepted);
        assert!(
            manager
                .command(protocol::CommandKind::Start, "start", 0.0)
                .accepted
        );
        let local = manager.local_plan().expect("plan").clone();
        let ex = WaypointExecutor::from_plan(
            &local,
            ArrivalTolerance {
                horizontal_m: 1.5,
                depth_m: None,
                ..ArrivalTolerance::default()
            },
        )
        .expect("ex");
        let mut position = at(-10.0, -10.0);
        let mut reached = Vec::new();
        let mut last_progress = 0.0;
        let mut paused_point = None;
        let dt_s = 0.1;
        for tick in 0..3000 {
            let t_s = tick as f64 * dt_s;
            if tick == 600 {
                assert!(
                    manager
                        .command(protocol::CommandKind::Pause, "pause", t_s)
                        .accepted
                );
                paused_point = manager.paused_at().cloned();
            }
            if tick == 700 {
                assert!(
                    manager
                        .command(protocol::CommandKind::Resume, "resume", t_s)
                        .accepted
                );
                assert_eq!(manager.current().cloned(), paused_point);
            }
            if !manager.is_running() {
                continue;
            }
            let current = manager.current().cloned().expect("current");
            let step = ex.step(&position, &current).expect("step");
            reached.extend(step.reached);
            assert!(
                step.progress + 1e-9 >= last_progress,
                "progress never goes back"
            );
            last_progress = step.progress;
            if step.complete {
                manager.complete(t_s).expect("running");
                break;
            }
            manager
                .report_progress(0.0, step.point.clone(), step.progress)
                .expect("report");
            let leg = &ex.legs()[step.leg];
            support::move_toward(&mut position, leg.to, leg.speed_mps, dt_s);
            position.east_m += drift_east_mps * dt_s;
        }
        assert_eq!(reached, vec![0, 1, 2, 3], "drift {drift_east_mps}");
        assert_eq!(manager.state(), protocol::MissionState::Completed);
        assert!(
            matches!(paused_point, Some(PlanPoint::Waypoint { leg, .. }) if leg > 0),
            "{paused_point:?}"
        );
    }
}
