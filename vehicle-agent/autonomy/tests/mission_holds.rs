//! Specification of station-keeping holds: how a waypoint's `hold` is validated, and how the
//! waypoint executor flies it (go to the station, hold within the radius for the duration, go
//! back after drifting out, then move on), with a stand-in for guidance and a drifting sea.

use autonomy::mission::{
    ArrivalTolerance, ExecutorError, LocalPlan, LocalPoint, NedPosition, WaypointExecutor,
};
use proptest::prelude::*;
use protocol::mission::{validate, PlanProblem, VehicleLimits};
use protocol::{CommandKind, MissionPlan, PlanBody, PlanPoint, StationHold, Waypoint};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod support;

use support::{algae_farm as frame, move_toward};

fn waypoint(north_m: f64, east_m: f64, hold: Option<StationHold>) -> Waypoint {
    Waypoint {
        hold,
        ..support::waypoint(&frame(), north_m, east_m)
    }
}

fn hold(duration_s: Option<f64>, radius_m: f64) -> Option<StationHold> {
    Some(StationHold {
        duration_s,
        radius_m,
    })
}

/// Go 30 m north, hold there, then 30 m east.
fn plan_with_hold(station: Option<StationHold>) -> MissionPlan {
    MissionPlan {
        plan_id: "hold".into(),
        body: PlanBody::Waypoints(vec![
            waypoint(0.0, 0.0, None),
            waypoint(30.0, 0.0, station),
            waypoint(30.0, 30.0, None),
        ]),
    }
}

fn error_of(station: StationHold) -> String {
    validate(&plan_with_hold(Some(station)), &VehicleLimits::sam(), None)
        .expect_err("rejected")
        .to_string()
}

#[test]
fn a_hold_needs_a_positive_finite_duration_and_a_radius_beyond_the_arrival_tolerance() {
    let limits = VehicleLimits::sam();
    assert!(validate(&plan_with_hold(hold(Some(20.0), 10.0)), &limits, None).is_ok());
    assert!(
        validate(&plan_with_hold(hold(None, 10.0)), &limits, None).is_ok(),
        "no duration: hold until stopped"
    );
    let nan = error_of(StationHold {
        duration_s: Some(f64::NAN),
        radius_m: 10.0,
    });
    assert_eq!(nan, "waypoints[1].hold.duration_s: not a finite number");
    let negative = error_of(StationHold {
        duration_s: Some(-5.0),
        radius_m: 10.0,
    });
    assert!(
        negative.starts_with("waypoints[1].hold.duration_s: -5.0 s is not a positive duration"),
        "{negative}"
    );
    let zero = error_of(StationHold {
        duration_s: Some(0.0),
        radius_m: 10.0,
    });
    assert!(
        zero.contains("omit duration_s to hold until stopped"),
        "{zero}"
    );
    let long = error_of(StationHold {
        duration_s: Some(1e9),
        radius_m: 10.0,
    });
    assert!(long.starts_with("waypoints[1].hold.duration_s:"), "{long}");
    let tight = validate(&plan_with_hold(hold(Some(20.0), 1.0)), &limits, None)
        .expect_err("inside the arrival tolerance");
    assert_eq!(tight.field, "waypoints[1].hold.radius_m");
    assert_eq!(
        tight.problem,
        PlanProblem::BelowVehicleLimit {
            value: 1.0,
            limit: limits.min_hold_radius_m,
            unit: "m (the arrival tolerance)",
        }
    );
    assert_eq!(
        error_of(StationHold {
            duration_s: Some(20.0),
            radius_m: f64::INFINITY,
        }),
        "waypoints[1].hold.radius_m: not a finite number"
    );
}

/// What one flight of the plan showed.
#[derive(Debug, Default)]
struct Flight {
    /// Plan time the hold began (first step reporting a hold) and the plan moved on.
    hold_began_s: Option<f64>,
    hold_ended_s: Option<f64>,
    /// Farthest from the station while the hold reported the vehicle on station.
    max_on_station_m: f64,
    /// Times the vehicle drifted out and went back.
    returns: usize,
    reached: Vec<usize>,
    completed_s: Option<f64>,
}

const STATION: LocalPoint = LocalPoint {
    north_m: 30.0,
    east_m: 0.0,
};
const DT_S: f64 = 0.1;

/// Fly `plan` for at most `max_s`: guidance goes to the leg's waypoint, stops on station, and a
/// seeded current of `current_mps` (slowly turning) pushes the vehicle all the while. The plan is
/// paused over `pause` (start, end) plan time.
fn fly(
    plan: MissionPlan,
    seed: u64,
    current_mps: f64,
    pause: Option<(f64, f64)>,
    max_s: f64,
) -> Flight {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut manager = support::manager(frame());
    assert!(manager.put_plan(plan, "put", 0.0).accepted);
    assert!(manager.command(CommandKind::Start, "start", 0.0).accepted);
    let local = manager.local_plan().expect("plan").clone();
    let mut ex = WaypointExecutor::from_plan(&local, ArrivalTolerance::default())
        .expect("executor")
        .with_holds_from(manager.plan().expect("plan").plan())
        .expect("holds");
    let mut position = NedPosition {
        north_m: -5.0,
        east_m: 0.0,
        depth_m: 2.0,
    };
    let mut current_dir = rng.random_range(0.0..std::f64::consts::TAU);
    let mut flight = Flight::default();
    let mut was_returning = false;
    let ticks = (max_s / DT_S) as usize;
    for tick in 0..ticks {
        let t_s = tick as f64 * DT_S;
        current_dir += rng.random_range(-0.05..0.05);
        position.north_m += current_mps * current_dir.cos() * DT_S;
        position.east_m += current_mps * current_dir.sin() * DT_S;
        if let Some((from, to)) = pause {
            if (t_s - from).abs() < DT_S / 2.0 {
                assert!(manager.command(CommandKind::Pause, "p", t_s).accepted);
            }
            if (t_s - to).abs() < DT_S / 2.0 {
                assert!(manager.command(CommandKind::Resume, "r", t_s).accepted);
            }
        }
        if !manager.is_running() {
            continue;
        }
        let point = manager.current().cloned().expect("current");
        let step = ex.step_at(t_s, &position, &point).expect("step");
        flight.reached.extend(step.reached);
        if step.reached == Some(1) {
            flight.hold_ended_s = Some(t_s);
        }
        if step.complete {
            manager.complete(t_s).expect("running");
            flight.completed_s = Some(t_s);
            break;
        }
        manager
            .report_progress(0.0, step.point.clone(), step.progress)
            .expect("report");
        let leg = ex.legs()[step.leg].clone();
        match step.hold {
            Some(h) => {
                assert_eq!(step.leg, 1, "the station's leg stays active while holding");
                flight.hold_began_s.get_or_insert(t_s);
                let off_m = LocalPoint::new(position.north_m, position.east_m).distance_m(&STATION);
                if h.returning {
                    if !was_returning {
                        flight.returns += 1;
                    }
                    move_toward(&mut position, leg.to, leg.speed_mps, DT_S);
                } else {
                    flight.max_on_station_m = flight.max_on_station_m.max(off_m);
                }
                was_returning = h.returning;
            }
            None => move_toward(&mut position, leg.to, leg.speed_mps, DT_S),
        }
    }
    flight
}

#[test]
fn a_timed_hold_keeps_the_station_leg_active_for_its_duration_then_the_plan_goes_on() {
    for seed in [1, 2, 3, 4] {
        let f = fly(
            plan_with_hold(hold(Some(60.0), 8.0)),
            seed,
            0.2,
            None,
            400.0,
        );
        let began = f.hold_began_s.expect("the hold began");
        let ended = f.hold_ended_s.expect("the hold ended");
        assert!(
            (ended - began - 60.0).abs() <= 2.0 * DT_S,
            "seed {seed}: held {} s",
            ended - began
        );
        assert!(
            began > 30.0,
            "seed {seed}: the vehicle first travelled ~35 m"
        );
        assert_eq!(f.reached, vec![0, 1, 2], "seed {seed}");
        assert!(f.completed_s.is_some(), "seed {seed}");
        assert!(
            f.max_on_station_m <= 8.0,
            "seed {seed}: on station means within the radius ({} m)",
            f.max_on_station_m
        );
        assert!(
            f.returns >= 1,
            "seed {seed}: a 0.2 m/s current pushes it out of 8 m within 60 s"
        );
    }
}

#[test]
fn without_a_current_the_vehicle_stays_on_station_and_never_goes_back() {
    let f = fly(plan_with_hold(hold(Some(30.0), 8.0)), 7, 0.0, None, 300.0);
    assert_eq!(f.returns, 0);
    assert!(f.max_on_station_m <= ArrivalTolerance::default().horizontal_m);
    assert_eq!(f.reached, vec![0, 1, 2]);
}

#[test]
fn a_hold_without_duration_lasts_until_the_plan_is_stopped() {
    for seed in [5, 6] {
        let f = fly(plan_with_hold(hold(None, 10.0)), seed, 0.2, None, 900.0);
        assert!(f.hold_began_s.is_some());
        assert_eq!(
            f.hold_ended_s, None,
            "seed {seed}: still holding after 900 s"
        );
        assert_eq!(f.reached, vec![0], "seed {seed}");
        assert!(f.max_on_station_m <= 10.0);
        assert!(f.returns >= 2, "seed {seed}: it keeps going back");
    }
}

#[test]
fn time_paused_during_a_hold_does_not_count_toward_it() {
    let plain = fly(plan_with_hold(hold(Some(60.0), 8.0)), 9, 0.0, None, 400.0);
    let began = plain.hold_began_s.expect("hold");
    let pause = (began + 20.0, began + 120.0);
    let paused = fly(
        plan_with_hold(hold(Some(60.0), 8.0)),
        9,
        0.0,
        Some(pause),
        600.0,
    );
    assert_eq!(paused.hold_began_s, Some(began));
    let ended = paused
        .hold_ended_s
        .expect("the hold ended after the resume");
    assert!(
        (ended - began - 160.0).abs() <= 3.0 * DT_S,
        "60 s held + 100 s paused, got {}",
        ended - began
    );
}

#[test]
fn the_timeless_step_flies_a_hold_as_a_plain_waypoint() {
    let plan = plan_with_hold(hold(Some(60.0), 8.0));
    let valid = validate(&plan, &VehicleLimits::sam(), None).expect("valid");
    let ex = WaypointExecutor::from_plan(
        &LocalPlan::new(&valid, &frame()),
        ArrivalTolerance::default(),
    )
    .expect("executor")
    .with_holds_from(&plan)
    .expect("holds");
    assert_eq!(ex.holds()[1], hold(Some(60.0), 8.0));
    let at_station = NedPosition {
        north_m: 30.0,
        east_m: 0.5,
        depth_m: 2.0,
    };
    let on_leg_1 = PlanPoint::Waypoint {
        leg: 1,
        along_m: 29.0,
    };
    let step = ex.step(&at_station, &on_leg_1).expect("step");
    assert_eq!((step.reached, step.leg, step.hold), (Some(1), 2, None));
    let mut ex = ex;
    let step = ex.step_at(100.0, &at_station, &on_leg_1).expect("step");
    assert_eq!((step.reached, step.leg), (None, 1), "step_at holds there");
    let h = step.hold.expect("holding");
    assert_eq!(
        (h.held_s, h.remaining_s, h.returning),
        (0.0, Some(60.0), false)
    );
}

#[test]
fn unusable_holds_and_times_are_errors() {
    let nan_radius = plan_with_hold(hold(Some(10.0), f64::NAN));
    let legs = vec![
        autonomy::mission::Leg {
            index: 0,
            from: None,
            to: LocalPoint::new(0.0, 0.0),
            depth_m: 2.0,
            speed_mps: 1.0,
            sensors: vec![],
        },
        autonomy::mission::Leg {
            index: 1,
            from: Some(LocalPoint::new(0.0, 0.0)),
            to: STATION,
            depth_m: 2.0,
            speed_mps: 1.0,
            sensors: vec![],
        },
    ];
    let ex = WaypointExecutor::new(legs.clone(), ArrivalTolerance::default()).expect("executor");
    assert!(matches!(
        ex.clone().with_holds_from(&nan_radius),
        Err(ExecutorError::BadHold {
            leg: 1,
            what: "radius_m",
            ..
        })
    ));
    let negative = plan_with_hold(hold(Some(-1.0), 8.0));
    assert!(matches!(
        ex.clone().with_holds_from(&negative),
        Err(ExecutorError::BadHold {
            what: "duration_s",
            ..
        })
    ));
    let mut ex = ex;
    let leg_0 = PlanPoint::Waypoint {
        leg: 0,
        along_m: 0.0,
    };
    assert!(matches!(
        ex.step_at(f64::NAN, &NedPosition::default(), &leg_0),
        Err(ExecutorError::BadTime(t)) if t.is_nan()
    ));
}

fn finite_or_not() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0..2000.0f64,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => any::<f64>(),
    ]
}

proptest! {
    #[test]
    fn any_hold_numbers_give_a_verdict_and_accepted_holds_are_flown_without_error(
        duration in proptest::option::of(finite_or_not()), radius in finite_or_not(),
    ) {
        let plan = plan_with_hold(hold(duration, radius));
        let limits = VehicleLimits::sam();
        match validate(&plan, &limits, None) {
            Ok(valid) => {
                prop_assert!(duration.is_none_or(|d| d > 0.0 && d.is_finite()));
                prop_assert!(radius >= limits.min_hold_radius_m && radius.is_finite());
                let mut ex = WaypointExecutor::from_plan(&LocalPlan::new(&valid, &frame()), ArrivalTolerance::default())
                    .and_then(|e| e.with_holds_from(&plan))
                    .expect("an accepted hold builds");
                let at = NedPosition { north_m: STATION.north_m, east_m: STATION.east_m, depth_m: 2.0 };
                let step = ex.step_at(0.0, &at, &PlanPoint::Waypoint { leg: 1, along_m: 0.0 });
                prop_assert!(step.is_ok_and(|s| s.hold.is_some()));
            }
            Err(e) => {
                prop_assert!(e.field.starts_with("waypoints[1].hold."), "{}", e);
                prop_assert!(!e.reason().is_empty());
            }
        }
    }
}
