//! The plan preview: the inspection state machine and the waypoint run flown by the ideal
//! follower, from where the vehicle is, with the plan checks of an upload.

use autonomy::brain::config::InspectionTuning;
use autonomy::brain::preview::Planner;
use autonomy::mission::MissionConfig;
use hardware::pose::PoseEstimate;
use protocol::geo::LocalFrame;
use protocol::mission::{OperatingArea, VehicleLimits};
use protocol::{
    FarmPrior, InspectionPlan, MissionPlan, PathSegmentKind, PlanBody, RefusalKind, Side,
    StationHold, Waypoint,
};

fn frame() -> LocalFrame {
    LocalFrame::new(58.249721, 11.44624)
}

/// A vehicle 100 m north and 250 m east of the origin, as `gateway --sim` starts `sim-1`.
fn planner() -> Planner {
    Planner {
        mission: MissionConfig {
            limits: VehicleLimits::sam(),
            area: OperatingArea::radius(frame(), 2000.0).ok(),
            frame: frame(),
        },
        tuning: InspectionTuning::default(),
        tick_s: 0.1,
        start: PoseEstimate {
            north_m: 100.0,
            east_m: 250.0,
            heading_rad: 1.0,
            ..Default::default()
        },
    }
}

/// The Kristineberg farm of the README's inspection.
fn inspection(lines: usize) -> MissionPlan {
    MissionPlan {
        plan_id: "inspect".into(),
        body: PlanBody::Inspection(InspectionPlan {
            farm: FarmPrior {
                center_lat: 58.250798,
                center_lon: 11.450549,
                heading_deg: 6.0,
                lines,
                line_length_m: 28.0,
                spacing_m: 10.0,
                buoys_per_line: 3,
                rope_depth_m: 2.0,
            },
            depth_m: 1.0,
            speed_mps: 1.0,
            standoff_m: 3.0,
            lines: None,
            transit_depth_m: None,
        }),
    }
}

fn local(lat: f64, lon: f64) -> (f64, f64) {
    frame().to_local(lat, lon)
}

#[test]
fn an_inspection_previews_its_phases_in_order_with_a_pass_on_each_side_of_each_line() {
    for lines in [1, 2, 3] {
        let plan = inspection(lines);
        let preview = planner()
            .preview(&plan)
            .expect("a valid inspection previews");
        assert_eq!(preview.hash, plan.content_hash());
        let kinds: Vec<PathSegmentKind> = preview.pieces.iter().map(|p| p.segment).collect();
        let first = |k| kinds.iter().position(|x| *x == k).unwrap_or(usize::MAX);
        let order = [
            PathSegmentKind::Transit,
            PathSegmentKind::Survey,
            PathSegmentKind::Line,
            PathSegmentKind::Return,
        ];
        let at: Vec<usize> = order.iter().map(|k| first(*k)).collect();
        assert!(
            at.windows(2).all(|w| w[0] < w[1]),
            "{lines} lines: {kinds:?}"
        );
        let passes: Vec<(usize, Side)> = preview
            .pieces
            .iter()
            .filter(|p| p.segment == PathSegmentKind::Line)
            .map(|p| (p.line.expect("a line"), p.side.expect("a side")))
            .collect();
        assert_eq!(passes.len(), 2 * lines, "{passes:?}");
        for line in 0..lines {
            for side in [Side::Port, Side::Starboard] {
                assert!(
                    passes.contains(&(line, side)),
                    "line {line} {side:?}: {passes:?}"
                );
            }
        }
        let turns = kinds
            .iter()
            .filter(|k| **k == PathSegmentKind::Turn)
            .count();
        assert_eq!(turns, 2 * lines - 1, "{kinds:?}");
        let names: Vec<&str> = preview.fixes.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["home fix", "fix by the farm"]);
        // From 270 m away, round the farm and along every line twice: several hundred metres, at
        // 1 m/s with a standing fix of 20 s at home (the fix by the farm is under way).
        assert!(preview.length_m > 500.0, "{}", preview.length_m);
        assert!(
            preview.estimated_duration_s > preview.length_m + 20.0,
            "{} s for {} m",
            preview.estimated_duration_s,
            preview.length_m
        );
    }
}

fn line_passes(plan: &MissionPlan) -> Vec<(usize, Side)> {
    planner()
        .preview(plan)
        .expect("previews")
        .pieces
        .iter()
        .filter(|p| p.segment == PathSegmentKind::Line)
        .map(|p| (p.line.expect("a line"), p.side.expect("a side")))
        .collect()
}

fn share(lines: usize, share: &[usize]) -> MissionPlan {
    let mut plan = inspection(lines);
    if let PlanBody::Inspection(i) = &mut plan.body {
        i.lines = Some(share.to_vec());
    }
    plan
}

#[test]
fn a_share_of_the_lines_flies_only_those_lines_on_both_sides_swept_from_the_near_end() {
    // The circuit ends by line 0's start: a share is swept towards starboard from its lowest
    // line, each line's port side first, whatever order the plan lists it in.
    assert_eq!(
        line_passes(&share(4, &[3, 1])),
        [
            (1, Side::Port),
            (1, Side::Starboard),
            (3, Side::Port),
            (3, Side::Starboard)
        ]
    );
    assert_eq!(
        line_passes(&share(3, &[2])),
        [(2, Side::Port), (2, Side::Starboard)]
    );
    // Every line named is the whole farm, flown as a plan without a share flies it.
    assert_eq!(
        line_passes(&share(3, &[2, 0, 1])),
        line_passes(&inspection(3))
    );
}

#[test]
fn a_share_of_the_lines_is_shorter_than_the_whole_farm() {
    let whole = planner().preview(&inspection(4)).expect("previews");
    let part = planner().preview(&share(4, &[0])).expect("previews");
    assert!(
        part.length_m < whole.length_m - 3.0 * 28.0,
        "{} m of {} m",
        part.length_m,
        whole.length_m
    );
}

#[test]
fn with_nothing_detected_the_passes_run_along_the_priors_lines_at_the_standoff() {
    let plan = inspection(2);
    let preview = planner().preview(&plan).expect("previews");
    let (cn, ce) = local(58.250798, 11.450549);
    let h = 6f64.to_radians();
    for piece in preview
        .pieces
        .iter()
        .filter(|p| p.segment == PathSegmentKind::Line)
    {
        let line = piece.line.expect("line") as f64;
        let side = if piece.side == Some(Side::Starboard) {
            1.0
        } else {
            -1.0
        };
        // Across the farm (positive to starboard of its heading), where the pass should run.
        let expected = (line - 0.5) * 10.0 + side * 3.0;
        // Where the pass crosses the farm's middle (along 0), between two of its points.
        let at: Vec<(f64, f64)> = piece
            .points
            .iter()
            .map(|p| {
                let (n, e) = local(p.lat, p.lon);
                let along = (n - cn) * h.cos() + (e - ce) * h.sin();
                (along, -(n - cn) * h.sin() + (e - ce) * h.cos())
            })
            .collect();
        let crossing = at
            .windows(2)
            .find(|w| w[0].0.signum() != w[1].0.signum())
            .expect("the pass crosses the farm's middle");
        let (a, b) = (crossing[0], crossing[1]);
        let across = a.1 + (b.1 - a.1) * (0.0 - a.0) / (b.0 - a.0);
        assert!(
            (across - expected).abs() < 1.0,
            "line {line} {:?}: {across:.2} m across, expected {expected}",
            piece.side
        );
    }
}

fn waypoint(north_m: f64, east_m: f64, hold: Option<StationHold>) -> Waypoint {
    let (lat, lon) = frame().to_geo(north_m, east_m);
    Waypoint {
        lat,
        lon,
        depth_m: 2.0,
        speed_mps: 1.0,
        sensors: vec!["sidescan".into()],
        hold,
    }
}

#[test]
fn a_waypoint_plan_previews_its_legs_from_the_vehicle_and_an_endless_hold_ends_it() {
    let plan = MissionPlan {
        plan_id: "square".into(),
        body: PlanBody::Waypoints(vec![
            waypoint(100.0, 300.0, None),
            waypoint(150.0, 300.0, None),
            waypoint(150.0, 250.0, None),
        ]),
    };
    let preview = planner().preview(&plan).expect("previews");
    let legs: Vec<usize> = preview.pieces.iter().filter_map(|p| p.leg).collect();
    assert_eq!(legs, [0, 1, 2]);
    assert_eq!(preview.fixes[0].name, "home fix");
    // 50 m to the first waypoint, then 50 and 50, less the 5 m arrival circles, plus turns.
    assert!(
        (120.0..175.0).contains(&preview.length_m),
        "{}",
        preview.length_m
    );
    let mut held = plan.clone();
    if let PlanBody::Waypoints(w) = &mut held.body {
        w[1].hold = Some(StationHold {
            duration_s: None,
            radius_m: 10.0,
        });
    }
    let until_hold = planner().preview(&held).expect("previews");
    let legs: Vec<usize> = until_hold.pieces.iter().filter_map(|p| p.leg).collect();
    assert_eq!(legs, [0, 1], "the path stops at the endless hold");
    let mut timed = held.clone();
    if let PlanBody::Waypoints(w) = &mut timed.body {
        w[1].hold = Some(StationHold {
            duration_s: Some(60.0),
            radius_m: 10.0,
        });
    }
    let with_hold = planner().preview(&timed).expect("previews");
    assert!(
        with_hold.estimated_duration_s >= preview.estimated_duration_s + 55.0,
        "{} vs {}",
        with_hold.estimated_duration_s,
        preview.estimated_duration_s
    );
}

#[test]
fn a_plan_the_vehicle_would_refuse_is_refused_naming_the_field() {
    let mut plan = inspection(2);
    if let PlanBody::Inspection(i) = &mut plan.body {
        i.depth_m = 25.0;
    }
    let refusal = planner().preview(&plan).expect_err("too deep");
    assert_eq!(refusal.kind, RefusalKind::Invalid);
    assert_eq!(refusal.field.as_deref(), Some("inspection.depth_m"));
    assert!(refusal.reason.contains("25"), "{}", refusal.reason);
    let far = MissionPlan {
        plan_id: "far".into(),
        body: PlanBody::Waypoints(vec![waypoint(5000.0, 0.0, None)]),
    };
    let refusal = planner().preview(&far).expect_err("outside the area");
    assert_eq!(refusal.field.as_deref(), Some("waypoints[0]"));
}

#[test]
fn the_preview_is_the_same_every_time() {
    let a = planner().preview(&inspection(2)).expect("previews");
    let b = planner().preview(&inspection(2)).expect("previews");
    assert_eq!(a, b);
}

/// What a hand-stepped flight of inspection `plan` needs: the inspection as `planner` would run
/// it, a sidescan pipeline fed no pings, and the ideal follower of its steering.
fn inspection_flight(
    planner: &Planner,
    plan: &MissionPlan,
) -> (
    autonomy::brain::inspection::Inspection,
    autonomy::brain::perceive::Sidescan,
    autonomy::brain::preview::IdealFollower,
) {
    use autonomy::mission::LocalPlan;

    let valid =
        protocol::mission::validate(plan, &planner.mission.limits, planner.mission.area.as_ref())
            .expect("a valid inspection");
    let LocalPlan::Inspection(local) = LocalPlan::new(&valid, &frame()) else {
        panic!("an inspection plan");
    };
    (
        autonomy::brain::inspection::Inspection::new(local, planner.tuning),
        autonomy::brain::perceive::Sidescan::new(),
        autonomy::brain::preview::IdealFollower {
            min_turn_radius_m: planner.tuning.min_turn_radius_m,
        },
    )
}

/// GPS gone once the vehicle left home: the fix by the farm is waited out shuttling at the
/// surface between the fix's point and the circuit's first corner, never run on past the first
/// leg (the circuit would then skip that leg and map the farm from its far side only).
#[test]
fn a_farm_fix_that_never_comes_is_waited_out_before_the_first_corner() {
    let planner = planner();
    let tuning = planner.tuning;
    let (mut run, mut sss, follower) = inspection_flight(&planner, &inspection(2));
    // Dead reckoning only from the dive on: 30 m (1 sigma) is no fix.
    let lost = [[900.0, 0.0], [0.0, 900.0]];
    let mut pose = planner.start;
    let mut left_home = false;
    let mut fix_began: Option<(f64, [f64; 2])> = None;
    let mut farthest_m: f64 = 0.0;
    let mut notes = Vec::new();
    let mut t_s = 0.0;
    while t_s < 3600.0 {
        let step = run.step(t_s, &pose, &mut sss);
        notes.extend(run.take_notes());
        match run.segment() {
            PathSegmentKind::Transit => left_home = true,
            PathSegmentKind::GpsFix if left_home => {
                let (_, at) = *fix_began.get_or_insert((t_s, [pose.north_m, pose.east_m]));
                farthest_m = farthest_m.max((pose.north_m - at[0]).hypot(pose.east_m - at[1]));
            }
            PathSegmentKind::Survey => break,
            _ => {}
        }
        pose = follower.advance(&pose, step.steer, 0.1);
        if left_home {
            pose.cov_ne_m2 = lost;
        }
        t_s += 0.1;
    }
    let (began_s, _) = fix_began.expect("the vehicle came up for the fix by the farm");
    assert_eq!(run.segment(), PathSegmentKind::Survey, "the circuit began");
    assert!(
        t_s - began_s >= tuning.gps_wait_s,
        "the fix was waited out: {:.0} s of {} s",
        t_s - began_s,
        tuning.gps_wait_s
    );
    // The old straight run covered 1 m/s x 120 s; the shuttle stays within its run and a turn.
    let bound_m = tuning.farm_fix_run_m + 2.0 * tuning.min_turn_radius_m + tuning.arrival_m;
    assert!(
        farthest_m <= bound_m,
        "the wait carried the vehicle {farthest_m:.1} m from the fix's point (at most {bound_m:.1})"
    );
    assert!(
        notes.iter().any(|n| n.starts_with("farm fix: no GPS fix")),
        "the wait is told: {notes:?}"
    );
}

/// The depth set-points of each segment of a whole inspection flown by the ideal follower from
/// the frame's origin (about 270 m south-west of the farm; `planner`'s start is by the farm,
/// inside the circuit), in order: the transit before the circuit, the circuit, the way home.
fn depths_by_segment(plan: &MissionPlan) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut planner = planner();
    planner.start = PoseEstimate {
        heading_rad: 1.0,
        ..Default::default()
    };
    let (mut run, mut sss, follower) = inspection_flight(&planner, plan);
    let (mut way_in, mut survey, mut way_home) = (Vec::new(), Vec::new(), Vec::new());
    let mut pose = planner.start;
    let mut t_s = 0.0;
    while t_s < 7200.0 {
        let step = run.step(t_s, &pose, &mut sss);
        if step.complete {
            break;
        }
        let depth = step.steer.setpoints().0;
        match (run.segment(), depth) {
            (PathSegmentKind::Transit, Some(d)) if survey.is_empty() => way_in.push(d),
            (PathSegmentKind::Survey, Some(d)) => survey.push(d),
            (PathSegmentKind::Return, Some(d)) => way_home.push(d),
            _ => {}
        }
        pose = follower.advance(&pose, step.steer, 0.1);
        t_s += 0.1;
    }
    (way_in, survey, way_home)
}

/// A fleet inspection's transit depth is flown to the farm and home, outside the circuit round
/// the farm; the circuit keeps the survey depth, and a plan without one transits at it too.
#[test]
fn a_plan_with_a_transit_depth_flies_to_the_farm_and_home_at_that_depth() {
    let survey_depth = InspectionTuning::default().survey_depth_m;
    let mut deep = inspection(2);
    if let PlanBody::Inspection(i) = &mut deep.body {
        i.transit_depth_m = Some(3.0);
    }
    let (way_in, survey, way_home) = depths_by_segment(&deep);
    assert!(!way_in.is_empty() && !survey.is_empty() && !way_home.is_empty());
    assert!(way_in.iter().all(|d| *d == 3.0), "{way_in:?}");
    assert!(survey.iter().all(|d| *d == survey_depth), "{survey:?}");
    // Home leaves from inside the circuit, at the survey depth until it is out of it.
    assert!(
        way_home.iter().all(|d| *d == 3.0 || *d == survey_depth),
        "{way_home:?}"
    );
    let deep_ticks = way_home.iter().filter(|d| **d == 3.0).count();
    assert!(
        deep_ticks * 2 > way_home.len(),
        "{deep_ticks} of {}",
        way_home.len()
    );
    assert_eq!(way_home.last(), Some(&3.0));

    let (way_in, _, way_home) = depths_by_segment(&inspection(2));
    assert!(
        way_in.iter().chain(&way_home).all(|d| *d == survey_depth),
        "{way_in:?} {way_home:?}"
    );
}
