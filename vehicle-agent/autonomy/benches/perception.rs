//! Criterion benchmarks of the perception hot paths: change points per ping, the full two-pass
//! detector, the waterfall tracker against the per-ping detector on real pings (SAM's last 256
//! pings, both sides, testdata/sidescan/sam-algae-farm/pings-last256.csv), buoy clustering and
//! rope RANSAC. Ratios against the Python peers come from
//! `cargo run --release -p vehicle-agent -- sss bench` (same inputs, one run).

use autonomy::perception::rope::fit_rope_line;
use autonomy::perception::synth::{buoy_set, rope_set, sidescan_ping};
use autonomy::perception::{
    fit_vbgmm, ChangepointWorkspace, SidescanDetector, SidescanTracker, VbgmmConfig,
};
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

/// SAM's last 256 real pings as side pings, index 0 at nadir (port columns reversed).
fn real_pings() -> Vec<SonarPing> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../testdata/sidescan/sam-algae-farm/pings-last256.csv"
    );
    let text = std::fs::read_to_string(path).expect("the vendored real pings");
    let mut out = Vec::new();
    // Rows are newest first: feed them oldest first, as the vehicle would have.
    for line in text.lines().rev().filter(|l| !l.trim().is_empty()) {
        let v: Vec<f32> = line
            .split(',')
            .map(|s| s.trim().parse().expect("a grey level"))
            .collect();
        let (port, stbd) = v.split_at(v.len() / 2);
        out.push(SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples: port.iter().rev().copied().collect(),
        });
        out.push(SonarPing {
            side: Side::Starboard,
            range_m: 50.0,
            samples: stbd.to_vec(),
        });
    }
    out
}

/// Per side-ping cost on real pings: the per-ping detector (before) and the waterfall tracker
/// (now on board), each over the same 512 side-pings per iteration.
fn real(c: &mut Criterion) {
    let pings = real_pings();
    let mut g = c.benchmark_group("real_sam_512_side_pings");
    g.sample_size(10);
    let mut det = SidescanDetector::default();
    g.bench_function("per_ping_detector", |b| {
        b.iter(|| {
            for p in &pings {
                let _ = black_box(det.detect(black_box(p)));
            }
        })
    });
    let mut tracker = SidescanTracker::default();
    let mut out = Vec::new();
    g.bench_function("waterfall_tracker", |b| {
        b.iter(|| {
            for p in &pings {
                out.clear();
                let _ = black_box(tracker.push(black_box(p), &mut out));
            }
        })
    });
    g.finish();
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

criterion_group!(benches, changepoints, detector, real, clustering, ransac);
criterion_main!(benches);
