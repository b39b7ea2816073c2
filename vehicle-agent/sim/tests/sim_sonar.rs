//! Synthesized sidescan pings checked against the geometry that made them, and against the kind of
//! detector the perception module runs (window change points as in SAM's cpd_detector).

use hardware::{ActuatorCommand, Hardware, SensorReading, Side, SonarPing};
use sim::{Scenario, SimWorld};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// The window-l2 discrepancy curve's argmax over `ping[from..to]` with half-width `t`:
/// d(k) = (L - R)^2 / (2t), L and R the sums of the t samples before and after k.
fn change_point(ping: &[f32], from: usize, to: usize, t: usize) -> usize {
    let mut prefix = vec![0.0f64; ping.len() + 1];
    for (i, v) in ping.iter().enumerate() {
        prefix[i + 1] = prefix[i] + *v as f64;
    }
    let (lo, hi) = ((from + t).max(t), to.min(ping.len()).saturating_sub(t));
    let mut best = (lo, f64::MIN);
    for k in lo..hi.max(lo) {
        let l = prefix[k] - prefix[k - t];
        let r = prefix[k + t] - prefix[k];
        let d = (l - r) * (l - r) / (2 * t) as f64;
        if d > best.1 {
            best = (k, d);
        }
    }
    best.0
}

fn mean(s: &[f32]) -> f64 {
    s.iter().map(|v| *v as f64).sum::<f64>() / s.len().max(1) as f64
}

/// A world with the vehicle beside line 0's middle, `offset_m` to the right of it, heading along
/// the line at `depth_m`.
fn beside_line(offset_m: f64, depth_m: f64, along_m: f64, seed: u64) -> SimWorld {
    let mut s = Scenario::builtin("kristineberg").unwrap();
    let probe = SimWorld::new(&s, seed);
    let rope = &probe.truth().ropes()[0];
    let (a, b) = (rope.points[0], rope.points[rope.points.len() - 1]);
    let h = (b.east_m - a.east_m).atan2(b.north_m - a.north_m);
    let (n, e) = rope.point_at(along_m);
    s.vehicle.start_n_m = n - offset_m * h.sin();
    s.vehicle.start_e_m = e + offset_m * h.cos();
    s.vehicle.start_depth_m = depth_m;
    s.vehicle.start_heading_deg = h.to_degrees();
    SimWorld::new(&s, seed)
}

/// One ping pair from a world (sonar on, propeller turning for `warmup_s` first).
fn ping_pair(world: &mut SimWorld, rpm: f64, warmup_s: f64) -> (SonarPing, SonarPing) {
    world.actuate(&ActuatorCommand {
        rpm,
        ..ActuatorCommand::IDLE
    });
    world.step(warmup_s);
    world.actuate(&ActuatorCommand {
        rpm,
        sonar_on: true,
        ..ActuatorCommand::IDLE
    });
    let mut out = Vec::new();
    world.poll(&mut out);
    out.clear();
    let (mut port, mut starboard) = (None, None);
    while port.is_none() || starboard.is_none() {
        world.step(0.01);
        world.poll(&mut out);
        for r in out.drain(..) {
            if let SensorReading::Sonar(p) = r.reading {
                match p.side {
                    Side::Port => port = Some(p),
                    Side::Starboard => starboard = Some(p),
                }
            }
        }
    }
    (port.unwrap(), starboard.unwrap())
}

/// The rope's true slant range from the sonar, in the vertical plane across the vehicle.
fn true_rope_slant_m(world: &SimWorld) -> f64 {
    let t = world.truth();
    let p = t.pose;
    let (_, lateral) = t.rope_offset(0, p.north_m, p.east_m).unwrap();
    let rope = &t.ropes()[0];
    let nearest = rope
        .points
        .iter()
        .min_by(|a, b| {
            (a.north_m - p.north_m)
                .hypot(a.east_m - p.east_m)
                .total_cmp(&(b.north_m - p.north_m).hypot(b.east_m - p.east_m))
        })
        .unwrap();
    lateral.hypot(nearest.depth_m - p.depth_m)
}

#[test]
fn default_ping_is_1000_samples_over_40_m() {
    let mut w = beside_line(5.0, 1.5, 7.0, 1);
    let (port, starboard) = ping_pair(&mut w, 0.0, 0.0);
    for p in [&port, &starboard] {
        assert_eq!(p.samples.len(), 1000);
        assert_eq!(p.range_m, 40.0);
        assert!((p.resolution_m() - 0.04).abs() < 1e-12);
        assert!(p.samples.iter().all(|v| (0.0..=1.0).contains(v)));
    }
}

#[test]
fn rope_return_sits_at_its_slant_range_and_passes_the_detector() {
    for seed in SEEDS {
        // Left of line 0 (the farm's port-most line): the rope is on the starboard side and
        // nothing is to port; line 1 is farther than the nadir (outside the rope search).
        for (offset, depth) in [(-5.0, 1.5), (-3.0, 4.0), (-8.0, 1.0)] {
            let mut w = beside_line(offset, depth, 7.0, seed);
            let (other, rope_side) = ping_pair(&mut w, 600.0, 1.0);
            let expected_m = true_rope_slant_m(&w);
            let res = rope_side.resolution_m();
            let expected = (expected_m / res) as usize;
            let altitude = w.truth().altitude_m();
            let nadir = (altitude / res) as usize;
            let peak = (40..nadir)
                .max_by(|a, b| rope_side.samples[*a].total_cmp(&rope_side.samples[*b]))
                .unwrap();
            assert!(
                peak.abs_diff(expected) <= 2,
                "seed {seed} offset {offset}: peak {peak} expected {expected}"
            );
            // SAM's rope detector: width-4 window, region +-1, ratio >= 1.55 against 50 samples each side.
            let k = change_point(&rope_side.samples, 40, nadir, 2);
            assert!(
                k.abs_diff(expected) <= 3,
                "seed {seed} offset {offset}: change point {k} expected {expected}"
            );
            let region = mean(&rope_side.samples[k - 1..=k + 1]);
            let around = mean(
                &[
                    &rope_side.samples[k - 51..k - 1],
                    &rope_side.samples[k + 2..k + 52],
                ]
                .concat(),
            );
            assert!(
                region / around >= 1.55,
                "seed {seed} offset {offset}: ratio {}",
                region / around
            );
            // Nothing like it on the other side, which has no rope.
            let other_peak = (40..nadir).map(|i| other.samples[i]).fold(0f32, f32::max);
            assert!(
                other_peak < 0.5 * rope_side.samples[peak],
                "seed {seed}: other side {other_peak}"
            );
        }
    }
}

#[test]
fn nadir_is_a_clear_step_at_the_altitude() {
    for seed in SEEDS {
        for depth in [1.0, 3.0, 6.0] {
            let mut w = beside_line(5.0, depth, 7.0, seed);
            let (port, starboard) = ping_pair(&mut w, 600.0, 1.0);
            let expected = (w.truth().altitude_m() / port.resolution_m()) as usize;
            for p in [&port, &starboard] {
                // SAM's nadir detector: search ping[100:], width 100.
                let k = change_point(&p.samples, 100, p.samples.len(), 50);
                assert!(
                    k.abs_diff(expected) <= 8,
                    "seed {seed} depth {depth}: nadir {k} expected {expected}"
                );
                let before = mean(&p.samples[expected - 100..expected - 5]);
                let after = mean(&p.samples[expected + 5..expected + 100]);
                assert!(after > 3.0 * before, "seed {seed}: {before} -> {after}");
            }
        }
    }
}

#[test]
fn buoy_return_is_about_19_samples_wide() {
    for seed in SEEDS {
        let mut w = beside_line(5.0, 1.5, 0.0, seed);
        let buoy = w.truth().buoys()[0];
        let p = w.truth().pose;
        let (port, _) = ping_pair(&mut w, 0.0, 0.0);
        let res = port.resolution_m();
        let slant = (buoy.north_m - p.north_m)
            .hypot(buoy.east_m - p.east_m)
            .hypot(p.depth_m);
        let start = ((slant - w.truth().farm.buoy_radius_m) / res) as usize;
        let level = mean(&port.samples[start..start + 19]);
        let around = mean(
            &[
                &port.samples[start - 50..start],
                &port.samples[start + 19..start + 69],
            ]
            .concat(),
        );
        assert!(
            level / around >= 1.55,
            "seed {seed}: buoy ratio {}",
            level / around
        );
        // Width: the run of strong samples (above half the buoy's level) is 0.5x-2x of 19.
        let strong: Vec<usize> = (start.saturating_sub(10)..start + 40)
            .filter(|&i| port.samples[i] as f64 > 0.5 * level)
            .collect();
        let width = strong.last().unwrap() - strong.first().unwrap() + 1;
        assert!((10..=38).contains(&width), "seed {seed}: width {width}");
    }
}

#[test]
fn motor_interference_grows_with_rpm() {
    let spread = |rpm: f64| {
        let mut total = 0.0;
        for seed in SEEDS {
            let mut w = beside_line(30.0, 1.5, 7.0, seed);
            let (_, sb) = ping_pair(&mut w, rpm, 2.0);
            let water = &sb.samples[40..200];
            let m = mean(water);
            total += (water.iter().map(|v| (*v as f64 - m).powi(2)).sum::<f64>()
                / water.len() as f64)
                .sqrt();
        }
        total
    };
    assert!(spread(1800.0) > 1.5 * spread(0.0));
}

#[test]
fn kelp_hangs_behind_the_rope_return() {
    let mut more = 0;
    for seed in SEEDS {
        let mut w = beside_line(-5.0, 1.5, 7.0, seed);
        let (_, rope_side) = ping_pair(&mut w, 300.0, 0.0);
        let expected = (true_rope_slant_m(&w) / 0.04) as usize;
        // Kelp hangs 4 m below a rope 5 m away: backscatter over the next ~1.5 m of slant range.
        let behind = mean(&rope_side.samples[expected + 5..expected + 30]);
        let before = mean(&rope_side.samples[expected - 30..expected - 5]);
        if behind > 1.5 * before {
            more += 1;
        }
    }
    assert!(more >= 4, "kelp visible in {more} of 5");
}
