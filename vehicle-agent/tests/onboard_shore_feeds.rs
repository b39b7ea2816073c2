//! What the simulated vehicle tells the shore besides telemetry and status: no position it does
//! not have before its first fix, the autopilot's set-points, the sidescan's waterfall rows and
//! detections, its profile, a plan preview whose passes are the ones it then flies, and a fleet
//! inspection's share of the lines flown alone.

use protocol::{
    Command, CommandKind, DetectionKind, MissionPut, MissionState, PathSegmentKind, PlanPoint,
    Side, WATERFALL_SAMPLES,
};
use sim::Scenario;
use vehicle_agent::harness::inspection_plan;
use vehicle_agent::link::simulated_vehicle;
use vehicle_agent::onboard::Onboard;
use vehicle_agent::simulated::SimulatedVehicle;

/// The gateway keeps a position out of the track when it is known worse than this, m
/// (`gateway::fleet::TRACK_MAX_STD_M`).
const TRACK_MAX_STD_M: f64 = 20.0;

fn kristineberg() -> Scenario {
    Scenario::builtin("kristineberg").expect("built-in")
}

fn start_inspection(v: &mut SimulatedVehicle, scenario: &Scenario) {
    start_plan(v, inspection_plan(scenario));
}

fn start_plan(v: &mut SimulatedVehicle, plan: protocol::MissionPlan) {
    let put = MissionPut {
        plan,
        issued_by: "test".into(),
        request_id: "1".into(),
    };
    assert!(v.put_plan(&put).accepted);
    let ack = v.command(&Command {
        command: CommandKind::Start,
        issued_by: "test".into(),
        request_id: "2".into(),
    });
    assert!(ack.accepted, "{ack:?}");
}

#[test]
fn before_its_first_fix_the_vehicle_never_claims_a_position_it_does_not_have() {
    let scenario = kristineberg();
    for seed in 1..=3 {
        let mut v = simulated_vehicle("sim-1", &scenario, seed);
        for k in 0..=300 {
            // The first look is before any step: what the shell publishes at once.
            v.advance_to(k as f64 * 0.1);
            let t = v.telemetry();
            let truth = v.world.truth().pose;
            let off_m = (t.north_m - truth.north_m).hypot(t.east_m - truth.east_m);
            if off_m > TRACK_MAX_STD_M {
                assert!(
                    t.position_std_m > TRACK_MAX_STD_M,
                    "seed {seed} at {:.1} s: {off_m:.0} m off but sure within {:.1} m",
                    k as f64 * 0.1,
                    t.position_std_m
                );
            }
        }
        assert!(
            v.telemetry().position_std_m < 5.0,
            "seed {seed}: fixed in 30 s"
        );
    }
}

/// What the shell would have published of one inspection run until `until_s`.
#[derive(Default)]
struct Feeds {
    frames: Vec<protocol::SonarFrame>,
    detections: Vec<protocol::RawDetection>,
    depth_setpoints: usize,
    heading_setpoints: usize,
    passes: Vec<(usize, Side)>,
    state: MissionState,
    t_s: f64,
}

fn fly(v: &mut SimulatedVehicle, until_s: f64, stop: impl Fn(&Feeds) -> bool) -> Feeds {
    let mut feeds = Feeds::default();
    let mut t = 0.0;
    while t < until_s && !stop(&feeds) {
        t += 0.5;
        v.advance_to(t);
        feeds.t_s = t;
        if let Some(frame) = v.sonar_frame() {
            feeds.frames.push(frame);
        }
        if let Some(batch) = v.drain_detections(protocol::MAX_DETECTIONS_PER_BATCH) {
            assert!(batch.detections.len() <= protocol::MAX_DETECTIONS_PER_BATCH);
            feeds.detections.extend(batch.detections);
        }
        let telemetry = v.telemetry();
        feeds.depth_setpoints += usize::from(telemetry.depth_setpoint_m.is_some());
        feeds.heading_setpoints += usize::from(telemetry.heading_setpoint_deg.is_some());
        let status = v.mission_status();
        feeds.state = status.state;
        if let Some(PlanPoint::Line { line, side, .. }) = status.current {
            if feeds.passes.last() != Some(&(line, side)) {
                feeds.passes.push((line, side));
            }
        }
    }
    feeds
}

#[test]
fn under_way_the_vehicle_feeds_waterfall_rows_detections_and_setpoints() {
    let scenario = kristineberg();
    let frame = scenario.frame();
    let center = inspection_plan(&scenario);
    let protocol::PlanBody::Inspection(ins) = &center.body else {
        panic!("an inspection")
    };
    let (cn, ce) = frame.to_local(ins.farm.center_lat, ins.farm.center_lon);
    for seed in [1, 2] {
        let mut v = simulated_vehicle("sim-1", &scenario, seed);
        start_inspection(&mut v, &scenario);
        let feeds = fly(&mut v, 900.0, |f| {
            !f.passes.is_empty() && f.detections.len() > 50
        });
        assert!(
            !feeds.passes.is_empty(),
            "seed {seed}: on a line by {} s",
            feeds.t_s
        );
        assert!(
            feeds.frames.len() > 20,
            "seed {seed}: {} rows",
            feeds.frames.len()
        );
        for f in &feeds.frames {
            assert_eq!(f.port.len(), WATERFALL_SAMPLES);
            assert_eq!(f.starboard.len(), WATERFALL_SAMPLES);
            assert!(f.range_m > 0.0);
        }
        assert!(
            feeds.frames.iter().any(|f| f.port.iter().any(|s| *s > 50)),
            "seed {seed}: the rows show returns"
        );
        let marked = feeds
            .frames
            .iter()
            .filter(|f| !f.detections.is_empty())
            .count();
        assert!(marked > 0, "seed {seed}: rows carry their detections");
        for f in &feeds.frames {
            for m in &f.detections {
                assert!(m.range_m > 0.0 && m.range_m <= f.range_m * 1.01, "{m:?}");
            }
        }
        let ropes: Vec<_> = feeds
            .detections
            .iter()
            .filter(|d| d.kind == DetectionKind::Rope)
            .collect();
        assert!(
            ropes.len() > 20,
            "seed {seed}: {} rope detections",
            ropes.len()
        );
        // Ropes are placed on the farm: within its half-length and the survey margin.
        let on_farm = ropes
            .iter()
            .filter(|d| (d.north_m - cn).hypot(d.east_m - ce) < 40.0)
            .count();
        assert!(
            on_farm as f64 >= 0.9 * ropes.len() as f64,
            "seed {seed}: {on_farm} of {} ropes by the farm",
            ropes.len()
        );
        assert!(feeds
            .detections
            .windows(2)
            .all(|w| w[0].time_unix_s <= w[1].time_unix_s));
        assert!(feeds.depth_setpoints > 100, "seed {seed}");
        assert!(feeds.heading_setpoints > 100, "seed {seed}");
    }
}

#[test]
fn the_profile_is_the_vehicles_own_configuration() {
    let scenario = kristineberg();
    let v = simulated_vehicle("sim-4", &scenario, 1);
    let p = v.profile();
    assert_eq!(p.vehicle_id, "sim-4");
    assert_eq!(p.origin, scenario.frame());
    assert_eq!(p.limits, protocol::mission::VehicleLimits::sam());
    let energy = p.energy.expect("the simulated hardware has a battery");
    assert_eq!(energy.battery_capacity_wh, sim::world::BATTERY_CAPACITY_WH);
    assert_eq!(energy.sensor_power_w["sidescan"], sim::world::SONAR_POWER_W);
    // The inspection's own tuning, which the shore's fleet planning reads from here.
    let tuning = autonomy::brain::InspectionTuning::default();
    let geometry = p.inspection.expect("the full stack flies inspections");
    assert_eq!(geometry.survey_margin_m, tuning.survey_margin_m);
    assert_eq!(geometry.calibration_leg_m, tuning.calibration_leg_m);
    assert_eq!(geometry.farm_fix_run_m, tuning.farm_fix_run_m);
    assert_eq!(geometry, protocol::InspectionGeometry::SAM);
}

#[test]
fn the_preview_shows_the_passes_the_vehicle_then_flies_in_its_order_and_about_its_time() {
    let scenario = kristineberg();
    for seed in [1, 3] {
        let mut v = simulated_vehicle("sim-1", &scenario, seed);
        v.advance_to(30.0);
        let planner = v.planner().expect("the full stack previews");
        let preview = planner
            .preview(&inspection_plan(&scenario))
            .expect("the scenario's inspection previews");
        let previewed: Vec<(usize, Side)> = preview
            .pieces
            .iter()
            .filter(|p| p.segment == PathSegmentKind::Line)
            .filter_map(|p| Some((p.line?, p.side?)))
            .collect();
        start_inspection(&mut v, &scenario);
        let feeds = fly(&mut v, 3600.0, |f| f.state == MissionState::Completed);
        assert_eq!(feeds.state, MissionState::Completed, "seed {seed}");
        assert_eq!(previewed, feeds.passes, "seed {seed}");
        let flown_s = feeds.t_s - 30.0;
        let ratio = preview.estimated_duration_s / flown_s;
        assert!(
            (0.7..1.3).contains(&ratio),
            "seed {seed}: previewed {:.0} s, flew {flown_s:.0} s",
            preview.estimated_duration_s
        );
    }
}

#[test]
fn a_share_of_the_lines_is_flown_on_both_sides_and_no_other_line_is() {
    let scenario = kristineberg();
    for (seed, share) in [(1, 1), (2, 0)] {
        let mut v = simulated_vehicle("sim-1", &scenario, seed);
        let mut plan = inspection_plan(&scenario);
        if let protocol::PlanBody::Inspection(ins) = &mut plan.body {
            ins.lines = Some(vec![share]);
        }
        start_plan(&mut v, plan);
        let feeds = fly(&mut v, 3600.0, |f| f.state == MissionState::Completed);
        assert_eq!(feeds.state, MissionState::Completed, "seed {seed}");
        assert_eq!(
            feeds.passes,
            [(share, Side::Port), (share, Side::Starboard)],
            "seed {seed}: the circuit maps the farm, the lines are the share's"
        );
        let status = v.mission_status();
        assert!(status.progress >= 0.999, "seed {seed}: {}", status.progress);
    }
}
