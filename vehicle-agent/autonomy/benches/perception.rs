//! Criterion benchmarks of the perception hot paths: change points per ping, the full two-pass
//! detector, buoy clustering and rope RANSAC. Ratios against the Python peers come from
//! `cargo run --release -p vehicle-agent -- sss bench` (same inputs, one run).

use autonomy::perception::rope::fit_rope_line;
use autonomy::perception::synth::{buoy_set, rope_set, sidescan_ping};
use autonomy::perception::{fit_vbgmm, ChangepointWorkspace, SidescanDetector, VbgmmConfig};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hardware::{Side, SonarPing};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn changepoints(c: &mut Criterion) {
    let mut g = c.benchmark_group("changepoint_w100_j1");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for len in [1000usize, 2000, 8000] {
        let ping = sidescan_ping(&mut rng, len, 0);
        let mut ws = ChangepointWorkspace::default();
        g.bench_with_input(BenchmarkId::from_parameter(len), &ping, |b, p| {
            b.iter(|| ws.changepoint(black_box(p), 100, 1))
        });
    }
    g.finish();
}

fn detector(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let samples: Vec<f32> = sidescan_ping(&mut rng, 1000, 0)
        .iter()
        .map(|&v| v as f32)
        .collect();
    let ping = SonarPing {
        side: Side::Port,
        range_m: 50.0,
        samples,
    };
    let mut det = SidescanDetector::default();
    c.bench_function("detector_1000_samples", |b| {
        b.iter(|| det.detect(black_box(&ping)))
    });
}

fn clustering(c: &mut Criterion) {
    let mut g = c.benchmark_group("vbgmm_8_buoys");
    g.sample_size(20);
    let cfg = VbgmmConfig::default();
    for n in [200usize, 1000, 5000] {
        let set = buoy_set(100, n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &set.points, |b, p| {
            b.iter(|| fit_vbgmm(black_box(p), 8, &cfg))
        });
    }
    g.finish();
}

fn ransac(c: &mut Criterion) {
    let mut g = c.benchmark_group("ransac");
    for n in [50usize, 1000] {
        let set = rope_set(500, n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &set.points, |b, p| {
            b.iter(|| fit_rope_line(black_box(p)))
        });
    }
    g.finish();
}

criterion_group!(benches, changepoints, detector, clustering, ransac);
criterion_main!(benches);
