//! The simulated world through the `Hardware` trait, as the autonomy and the harness see it:
//! determinism, physical checks, sensor rates and faults.

use hardware::{ActuatorCommand, Hardware, SensorKind, SensorReading, Stamped};
use sim::harness::HarnessAutopilot;
use sim::scenario::{FaultKind, FaultSpec};
use sim::{Scenario, SimWorld};

const SEEDS: [u64; 4] = [1, 2, 3, 42];

fn kristineberg() -> Scenario {
    Scenario::builtin("kristineberg").unwrap()
}

/// Run with a fixed command for `seconds`, collecting every reading.
fn run_fixed(
    world: &mut SimWorld,
    cmd: &ActuatorCommand,
    seconds: f64,
) -> Vec<Stamped<SensorReading>> {
    let mut out = Vec::new();
    world.actuate(cmd);
    let steps = (seconds / 0.1).round() as usize;
    for _ in 0..steps {
        world.step(0.1);
        world.poll(&mut out);
    }
    out
}

/// Follow line 0 with the truth harness for `seconds`, collecting every reading.
fn run_harness(world: &mut SimWorld, seconds: f64) -> Vec<Stamped<SensorReading>> {
    let pilot = HarnessAutopilot::new(0, 5.0);
    let mut out = Vec::new();
    for _ in 0..(seconds / 0.05).round() as usize {
        if let Some(cmd) = pilot.command(world.truth()) {
            world.actuate(&cmd);
        }
        world.step(0.05);
        world.poll(&mut out);
    }
    out
}

fn count(readings: &[Stamped<SensorReading>], kind: SensorKind) -> usize {
    readings
        .iter()
        .filter(|r| r.reading.sensor() == kind)
        .count()
}

#[test]
fn same_scenario_and_seed_give_a_bit_identical_run() {
    let mut s = kristineberg();
    s.faults.push(FaultSpec {
        at_s: 5.0,
        kind: FaultKind::Dropout(SensorKind::Dvl),
        duration_s: 3.0,
        ..FaultSpec::default()
    });
    for seed in SEEDS {
        let (mut a, mut b) = (SimWorld::new(&s, seed), SimWorld::new(&s, seed));
        let (ra, rb) = (run_harness(&mut a, 20.0), run_harness(&mut b, 20.0));
        assert!(ra.len() > 1000);
        assert!(ra == rb, "seed {seed}: sensor streams differ");
        assert_eq!(a.truth(), b.truth());
        let bits = |w: &SimWorld| {
            (
                w.truth().pose.north_m.to_bits(),
                w.truth().pose.east_m.to_bits(),
            )
        };
        assert_eq!(bits(&a), bits(&b));
    }
    let (mut a, mut b) = (SimWorld::new(&s, 1), SimWorld::new(&s, 2));
    assert!(
        run_harness(&mut a, 5.0) != run_harness(&mut b, 5.0),
        "different seeds, different noise"
    );
}

#[test]
fn results_do_not_depend_on_the_callers_step() {
    let s = kristineberg();
    let cmd = ActuatorCommand {
        rpm: 800.0,
        thrust_yaw_rad: 0.05,
        thrust_pitch_rad: 0.02,
        vbs_fraction: 0.5,
        sonar_on: true,
    };
    let mut fine = SimWorld::new(&s, 7);
    let mut coarse = SimWorld::new(&s, 7);
    fine.actuate(&cmd);
    coarse.actuate(&cmd);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for _ in 0..1000 {
        fine.step(0.01);
        fine.poll(&mut a);
    }
    for _ in 0..27 {
        coarse.step(0.37);
    }
    coarse.step(0.01);
    coarse.poll(&mut b);
    assert!(
        (fine.now_s() - 10.0).abs() < 1e-9 && (coarse.now_s() - 10.0).abs() < 1e-9,
        "{} {}",
        fine.now_s(),
        coarse.now_s()
    );
    assert!(a == b);
}

#[test]
fn sensors_deliver_at_their_own_rates() {
    let mut s = kristineberg();
    s.vehicle.start_depth_m = 3.0;
    let mut w = SimWorld::new(&s, 1);
    let cmd = ActuatorCommand {
        rpm: 600.0,
        sonar_on: true,
        ..ActuatorCommand::IDLE
    };
    let out = run_fixed(&mut w, &cmd, 20.0);
    let rate = |k| count(&out, k) as f64 / 20.0;
    assert!((rate(SensorKind::Imu) - 50.0).abs() < 1.0);
    assert!((rate(SensorKind::Compass) - 10.0).abs() < 0.5);
    assert!((rate(SensorKind::Depth) - 5.0).abs() < 0.5);
    assert!((rate(SensorKind::Leak) - 1.0).abs() < 0.2);
    assert!((rate(SensorKind::Battery) - 1.0).abs() < 0.2);
    // Two pings (port and starboard) per sonar cycle.
    assert!((rate(SensorKind::Sonar) - 20.0).abs() < 0.5);
    // DVL: 5 Hz under water within range, minus random dropouts.
    assert!(
        rate(SensorKind::Dvl) > 3.5 && rate(SensorKind::Dvl) <= 5.0,
        "{}",
        rate(SensorKind::Dvl)
    );
    assert!(out.windows(2).all(|p| p[0].t_s <= p[1].t_s), "oldest first");
}

#[test]
fn gps_is_silent_under_water_and_speaks_at_the_surface() {
    for seed in SEEDS {
        let mut w = SimWorld::new(&kristineberg(), seed);
        // Floating at the start: fixes at about 1 Hz, metres of noise.
        let surface = run_fixed(&mut w, &ActuatorCommand::SURFACE, 30.0);
        let fixes: Vec<_> = surface
            .iter()
            .filter_map(|r| match r.reading {
                SensorReading::Gps(fix) => Some(fix),
                _ => None,
            })
            .collect();
        assert!(
            fixes.len() >= 25,
            "{} fixes, truth {:?}",
            fixes.len(),
            w.truth().vehicle
        );
        let frame = w.frame();
        let truth = w.truth().pose;
        let mean_err = fixes
            .iter()
            .map(|f| {
                let (n, e) = frame.to_local(f.lat, f.lon);
                (n - truth.north_m).hypot(e - truth.east_m)
            })
            .sum::<f64>()
            / fixes.len() as f64;
        assert!(mean_err > 0.3 && mean_err < 8.0, "GPS error {mean_err}");
        // Dive and stay under: not a single fix.
        let dive = ActuatorCommand {
            rpm: 900.0,
            thrust_pitch_rad: 0.1,
            vbs_fraction: 0.6,
            ..ActuatorCommand::IDLE
        };
        let mut out = Vec::new();
        w.actuate(&dive);
        for _ in 0..600 {
            w.step(0.1);
            let submerged = !w.truth().at_surface;
            let before = out.len();
            w.poll(&mut out);
            if submerged {
                assert!(
                    out[before..]
                        .iter()
                        .all(|r| r.reading.sensor() != SensorKind::Gps),
                    "GPS fix under water"
                );
            }
        }
        assert!(w.truth().pose.depth_m > 2.0, "{}", w.truth().pose.depth_m);
    }
}

#[test]
fn a_current_drifts_an_unpowered_vehicle_at_the_current_speed() {
    for (seed, (cn, ce)) in SEEDS
        .iter()
        .zip([(0.3, 0.0), (0.0, -0.2), (0.15, 0.25), (-0.4, 0.1)])
    {
        let mut s = kristineberg();
        s.environment.current_n_mps = cn;
        s.environment.current_e_mps = ce;
        s.environment.current_variation_mps = 0.0;
        s.vehicle.start_depth_m = 5.0;
        let mut w = SimWorld::new(&s, *seed);
        run_fixed(&mut w, &ActuatorCommand::IDLE, 5.0);
        let a = w.truth().pose;
        run_fixed(&mut w, &ActuatorCommand::IDLE, 100.0);
        let b = w.truth().pose;
        let (vn, ve) = (
            (b.north_m - a.north_m) / 100.0,
            (b.east_m - a.east_m) / 100.0,
        );
        assert!(
            (vn - cn).abs() < 1e-3 && (ve - ce).abs() < 1e-3,
            "seed {seed}: drift ({vn}, {ve}) vs ({cn}, {ce})"
        );
        assert!((b.depth_m - 5.0).abs() < 0.01);
    }
}

#[test]
fn emergency_surfacing_from_20_m_takes_under_30_s() {
    for seed in SEEDS {
        let mut s = kristineberg();
        s.environment.seabed_depth_m = 30.0;
        s.vehicle.start_depth_m = 20.0;
        let mut w = SimWorld::new(&s, seed);
        let mut depth_readings = Vec::new();
        w.actuate(&ActuatorCommand::SURFACE);
        let mut surfaced = None;
        for i in 0..400 {
            w.step(0.1);
            w.poll(&mut depth_readings);
            if w.truth().at_surface && surfaced.is_none() {
                surfaced = Some(i as f64 * 0.1);
            }
        }
        let t = surfaced.expect("never surfaced");
        assert!(t < 30.0, "seed {seed}: {t} s");
    }
}

#[test]
fn dvl_has_no_bottom_lock_out_of_range() {
    let mut s = kristineberg();
    s.environment.seabed_depth_m = 120.0;
    s.vehicle.start_depth_m = 5.0;
    let mut w = SimWorld::new(&s, 1);
    let out = run_fixed(&mut w, &ActuatorCommand::IDLE, 10.0);
    assert_eq!(
        count(&out, SensorKind::Dvl),
        0,
        "115 m altitude is beyond the DVL's 81 m"
    );
    assert!(count(&out, SensorKind::Depth) > 40);
}

#[test]
fn faults_hit_on_time() {
    let mut s = kristineberg();
    s.vehicle.start_depth_m = 4.0;
    s.faults = vec![
        FaultSpec {
            at_s: 10.0,
            kind: FaultKind::Leak,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 5.0,
            kind: FaultKind::Dropout(SensorKind::Compass),
            duration_s: 5.0,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 5.0,
            kind: FaultKind::Stuck(SensorKind::Depth),
            duration_s: 0.0,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 3.0,
            kind: FaultKind::CommsLoss,
            duration_s: 4.0,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 1.0,
            kind: FaultKind::Dropout(SensorKind::Sonar),
            duration_s: 2.0,
            ..FaultSpec::default()
        },
    ];
    let mut w = SimWorld::new(&s, 3);
    let cmd = ActuatorCommand {
        rpm: 800.0,
        thrust_pitch_rad: 0.08,
        sonar_on: true,
        ..ActuatorCommand::IDLE
    };
    w.actuate(&cmd);
    let mut out = Vec::new();
    let mut link = Vec::new();
    for _ in 0..150 {
        w.step(0.1);
        w.poll(&mut out);
        link.push((w.now_s(), w.link_up()));
    }
    for (t, up) in link {
        assert_eq!(up, !(3.0..7.0).contains(&t), "link at {t}");
    }
    for r in &out {
        match &r.reading {
            SensorReading::Leak(l) => assert_eq!(l.leak, r.t_s >= 10.0, "leak at {}", r.t_s),
            SensorReading::Compass(_) => {
                assert!(!(5.0..10.0).contains(&r.t_s), "compass during dropout")
            }
            SensorReading::Sonar(_) => {
                assert!(!(1.0..3.0).contains(&r.t_s), "sonar during dropout")
            }
            _ => {}
        }
    }
    let stuck: Vec<f64> = out
        .iter()
        .filter(|r| r.t_s >= 5.0)
        .filter_map(|r| match r.reading {
            SensorReading::Depth(d) => Some(d.depth_m),
            _ => None,
        })
        .collect();
    assert!(
        stuck.len() > 40 && stuck.iter().all(|d| *d == stuck[0]),
        "depth stuck at one value"
    );
    assert!(
        (w.truth().pose.depth_m - stuck[0]).abs() > 0.5,
        "while the vehicle kept diving"
    );
}

#[test]
fn degraded_thruster_slows_the_vehicle() {
    let mut s = kristineberg();
    s.vehicle.start_depth_m = 3.0;
    s.faults = vec![FaultSpec {
        at_s: 0.0,
        kind: FaultKind::ThrusterDegraded,
        severity: 0.5,
        ..FaultSpec::default()
    }];
    let cmd = ActuatorCommand {
        rpm: 1000.0,
        ..ActuatorCommand::IDLE
    };
    let mut healthy = SimWorld::new(&kristineberg(), 1);
    let mut weak = SimWorld::new(&s, 1);
    run_fixed(&mut healthy, &cmd, 30.0);
    run_fixed(&mut weak, &cmd, 30.0);
    let ratio = weak.truth().vehicle.u_mps / healthy.truth().vehicle.u_mps;
    assert!((ratio - 0.5f64.sqrt()).abs() < 0.05, "{ratio}");
}

#[test]
fn farm_faults_change_the_truth_when_they_strike() {
    let mut s = kristineberg();
    s.faults = vec![
        FaultSpec {
            at_s: 2.0,
            kind: FaultKind::BuoyMissing,
            buoy: 4,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 3.0,
            kind: FaultKind::RopeBroken,
            line: 0,
            at_fraction: 0.3,
            duration_s: 0.0,
            ..FaultSpec::default()
        },
        FaultSpec {
            at_s: 1.0,
            kind: FaultKind::BuoyDrifted,
            buoy: 2,
            drift_n_m: 3.0,
            duration_s: 1.0,
            ..FaultSpec::default()
        },
    ];
    let mut w = SimWorld::new(&s, 1);
    let b2 = w.truth().buoys()[2];
    w.step(1.5);
    assert!(
        (w.truth().buoys()[2].north_m - b2.north_m - 3.0).abs() < 1e-9,
        "drifted"
    );
    w.step(1.0);
    assert!(
        (w.truth().buoys()[2].north_m - b2.north_m).abs() < 1e-9,
        "back after its duration"
    );
    assert!(!w.truth().buoys()[4].present);
    assert!(w.truth().ropes()[0].break_along_m.is_none());
    w.step(1.0);
    assert!(w.truth().ropes()[0].break_along_m.is_some());
}

#[test]
fn truth_rope_offset_answers_for_the_harness() {
    let w = SimWorld::new(&kristineberg(), 1);
    let t = w.truth();
    let b = t.buoys()[1];
    let (along, lateral) = t.rope_offset(0, b.north_m, b.east_m).unwrap();
    assert!((along - t.ropes()[0].length_m() / 2.0).abs() < 0.5 && lateral.abs() < 1e-6);
    assert!(t.rope_offset(9, 0.0, 0.0).is_none());
    let h = t.farm.heading_rad;
    let d = t
        .distance_to_rope_m(0, b.north_m - h.sin(), b.east_m + h.cos())
        .unwrap();
    assert!((d - 1.0).abs() < 0.05, "{d}");
    let (_, lateral) = t
        .rope_offset(0, b.north_m - h.sin(), b.east_m + h.cos())
        .unwrap();
    assert!(lateral > 0.95, "right of the line is positive: {lateral}");
}

#[test]
fn harness_follows_the_line_at_its_offset() {
    for seed in SEEDS {
        let mut s = kristineberg();
        s.vehicle.start_n_m = 100.0;
        s.vehicle.start_e_m = 251.0;
        s.vehicle.start_depth_m = 1.0;
        let mut w = SimWorld::new(&s, seed);
        run_harness(&mut w, 30.0);
        let p = w.truth().pose;
        let (_, lateral) = w.truth().rope_offset(0, p.north_m, p.east_m).unwrap();
        assert!(
            (lateral - 5.0).abs() < 1.0,
            "seed {seed}: lateral {lateral}"
        );
        assert!(
            (p.depth_m - 1.5).abs() < 0.5,
            "seed {seed}: depth {}",
            p.depth_m
        );
    }
}
