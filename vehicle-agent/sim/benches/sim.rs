//! Simulator speed: simulated seconds per wall second on one core, for dynamics + every sensor +
//! the sidescan at 10 Hz x 2 sides x 1000 samples (kristineberg, vehicle following a line).
//!
//! Run: `cargo bench -p vehicle-agent --bench sim`. The ratio is printed as "real-time factor",
//! per wall second and per on-CPU second (the machine may be shared); criterion's own figure is
//! the wall time of one 60 s simulated run.

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use hardware::{ActuatorCommand, Hardware};
use sim::{Scenario, SimWorld};

/// Simulated length of one benchmark run, s.
const RUN_S: f64 = 60.0;

fn run_once(scenario: &Scenario, seed: u64) -> usize {
    let mut world = SimWorld::new(scenario, seed);
    let cmd = ActuatorCommand {
        rpm: 800.0,
        thrust_yaw_rad: 0.02,
        thrust_pitch_rad: 0.01,
        vbs_fraction: 0.5,
        sonar_on: true,
    };
    world.actuate(&cmd);
    let mut out = Vec::new();
    let mut readings = 0;
    // The autonomy polls at 10 Hz.
    for _ in 0..(RUN_S * 10.0) as usize {
        world.step(0.1);
        world.poll(&mut out);
        readings += out.len();
        out.clear();
    }
    readings
}

fn bench(c: &mut Criterion) {
    let mut scenario = Scenario::builtin("kristineberg").expect("built-in scenario");
    scenario.vehicle.start_n_m = 105.0;
    scenario.vehicle.start_e_m = 245.0;
    scenario.vehicle.start_depth_m = 1.5;
    scenario.vehicle.start_heading_deg = 6.0;
    let mut group = c.benchmark_group("sim");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("kristineberg_60s_sonar_10hz_2x1000", |b| {
        b.iter(|| run_once(&scenario, 1))
    });
    group.finish();

    // The headline figure, measured directly over a few runs: per wall second, and per second
    // this thread actually ran on a core (the machine may be shared).
    let runs = 10;
    let (start, cpu_start) = (Instant::now(), thread_cpu_s());
    let mut readings = 0;
    for seed in 0..runs {
        readings += run_once(&scenario, seed);
    }
    let wall = start.elapsed().as_secs_f64();
    let simulated = runs as f64 * RUN_S;
    println!(
        "sim real-time factor: {:.0}x per wall second ({runs} x {RUN_S} s simulated in {wall:.3} s, {readings} readings)",
        simulated / wall
    );
    if let (Some(a), Some(b)) = (cpu_start, thread_cpu_s()) {
        println!(
            "sim real-time factor: {:.0}x per on-CPU second of one core ({:.3} s on CPU)",
            simulated / (b - a),
            b - a
        );
    }
}

/// Time this thread has spent running on a CPU, s (Linux schedstat), if available.
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

criterion_group!(benches, bench);
criterion_main!(benches);
