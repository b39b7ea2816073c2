//! Sidescan cost: one ping pair (port + starboard, 1000 samples each) over the middle of the
//! Kristineberg farm (2 lines) and of the commercial farm (8 lines), with each intensity model.
//! The cost must not grow with the farm, and the calibrated model must not cost more than the
//! ideal one.
//!
//! Run: `cargo bench -p sim --bench sonar`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hardware::Side;
use sim::environment::Environment;
use sim::farm::Farm;
use sim::scenario::SonarModel;
use sim::sonar::{PingGeometry, Sidescan, SonarParams};
use sim::Scenario;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sonar_ping_pair");
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(5));
    for name in ["kristineberg", "commercial"] {
        let mut s = Scenario::builtin(name).expect("built-in scenario");
        let env = Environment::new(&s.environment, s.farm.center_n_m, s.farm.center_e_m);
        let farm = Farm::new(&s.farm, &env, &s.prior.missing_buoys, 1);
        // Beside the first line's rope, halfway along it, heading along it.
        let rope = &farm.ropes[0];
        let (n, e) = rope.point_at(0.5 * rope.length_m());
        let heading = s.farm.heading_deg.to_radians();
        for model in [SonarModel::Ideal, SonarModel::Calibrated] {
            s.sonar.model = model;
            let mut sonar = Sidescan::new(&s.sonar, SonarParams::default(), 1);
            let mut step = 0u32;
            group.bench_function(BenchmarkId::new(model.to_string(), name), |b| {
                b.iter(|| {
                    // Move along the line so the pings are not all alike.
                    step = (step + 1) % 200;
                    let along = 0.1 * step as f64;
                    let g = PingGeometry {
                        north_m: n + along * heading.cos() - 3.0 * heading.sin(),
                        east_m: e + along * heading.sin() + 3.0 * heading.cos(),
                        depth_m: 1.5,
                        heading_rad: heading,
                        seabed_depth_m: env.seabed_depth_m(n, e),
                        seabed_gradient: env.seabed_gradient(),
                        rpm: 800.0,
                        farm: &farm,
                    };
                    let port = sonar.ping(&g, Side::Port);
                    let starboard = sonar.ping(&g, Side::Starboard);
                    (port.samples[500], starboard.samples[500])
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
