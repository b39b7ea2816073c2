//! Seeded synthetic inputs for tests, cross-checks and benchmarks: sidescan-like pings, buoy
//! detection sets and rope detections with their truth.
//!
//! Offline tooling only: the vehicle's run-time code must never call this (it carries truth).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Simulated sonar noise (smarc_stonefish_sims): multiplicative 0.02, additive 0.04.
const SONAR_MULT_NOISE: f64 = 0.02;
const SONAR_ADD_NOISE: f64 = 0.04;

/// A sidescan-like ping of `len` samples: dark speckled water column, a 1-2 sample rope spike, a
/// step up at the nadir, brighter speckled seabed. `kind` picks variants that stress tie handling:
/// 0 realistic float speckle, 1 8-bit quantised, 2 plateaus and exact ties, 3 uniform noise.
pub fn sidescan_ping(rng: &mut ChaCha8Rng, len: usize, kind: u32) -> Vec<f64> {
    let nadir = rng.random_range(len / 4..(3 * len / 4).max(len / 4 + 1));
    let rope = rng.random_range(len / 10..nadir.max(len / 10 + 1));
    let gauss = Normal::new(0.0, 1.0).unwrap_or_else(|_| unreachable!());
    match kind {
        0 | 1 => (0..len)
            .map(|i| {
                let mut v = if i >= nadir {
                    0.5 * (1.0 + 0.3 * rng.random::<f64>())
                } else {
                    0.08
                };
                if i == rope || i == rope + 1 {
                    v += 0.5;
                }
                v = v * (1.0 + SONAR_MULT_NOISE * gauss.sample(rng))
                    + SONAR_ADD_NOISE * gauss.sample(rng).abs();
                if kind == 1 {
                    (v * 255.0).round().clamp(0.0, 255.0)
                } else {
                    v
                }
            })
            .collect(),
        2 => {
            let level = rng.random_range(1..4) as f64;
            (0..len)
                .map(|i| {
                    if i == rope || (i > nadir && (i - nadir) % 17 == 0) {
                        level + 2.0
                    } else if i >= nadir {
                        level
                    } else {
                        0.0
                    }
                })
                .collect()
        }
        _ => (0..len).map(|_| rng.random::<f64>()).collect(),
    }
}

/// Buoy detections with truth.
#[derive(Debug, Clone)]
pub struct BuoySet {
    pub points: Vec<[f64; 2]>,
    /// True buoy of each point, `None` for an outlier.
    pub truth: Vec<Option<usize>>,
    pub buoys: Vec<[f64; 2]>,
}

/// `n` detections of 8 buoys on two 30 m lines 8 m apart, one-sigma spread 0.5 m, every tenth
/// point an outlier uniform over the farm's box plus 5 m.
pub fn buoy_set(seed: u64, n: usize) -> BuoySet {
    let buoys: Vec<[f64; 2]> = (0..8)
        .map(|i| [100.0 + (i % 4) as f64 * 10.0, 240.0 + (i / 4) as f64 * 8.0])
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.5).unwrap_or_else(|_| unreachable!());
    let mut points = Vec::with_capacity(n);
    let mut truth = Vec::with_capacity(n);
    for i in 0..n {
        if i % 10 == 9 {
            points.push([
                rng.random_range(95.0..135.0),
                rng.random_range(235.0..253.0),
            ]);
            truth.push(None);
        } else {
            let b = i % 8;
            points.push([
                buoys[b][0] + noise.sample(&mut rng),
                buoys[b][1] + noise.sample(&mut rng),
            ]);
            truth.push(Some(b));
        }
    }
    // Shuffle so the order carries no information.
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        points.swap(i, j);
        truth.swap(i, j);
    }
    BuoySet {
        points,
        truth,
        buoys,
    }
}

/// Rope detections with truth.
#[derive(Debug, Clone)]
pub struct RopeSet {
    pub points: Vec<[f64; 2]>,
    /// True rope heading (undirected), rad.
    pub heading_rad: f64,
    /// A point on the true rope: the middle of the detections.
    pub centre: [f64; 2],
}

/// `n` detections along a 20 m rope with random heading, one-sigma 0.15 m, 20 % outliers within
/// 10 m of it.
pub fn rope_set(seed: u64, n: usize) -> RopeSet {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let heading: f64 = rng.random_range(0.0..std::f64::consts::PI);
    let centre = [rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0)];
    let noise = Normal::new(0.0, 0.15).unwrap_or_else(|_| unreachable!());
    let (s, c) = heading.sin_cos();
    let points = (0..n)
        .map(|i| {
            let a = -10.0 + 20.0 * i as f64 / n.max(1) as f64;
            if rng.random::<f64>() < 0.2 {
                [
                    centre[0] + a * c + rng.random_range(-10.0..10.0),
                    centre[1] + a * s + rng.random_range(-10.0..10.0),
                ]
            } else {
                let o = noise.sample(&mut rng);
                [centre[0] + a * c - o * s, centre[1] + a * s + o * c]
            }
        })
        .collect();
    RopeSet {
        points,
        heading_rad: heading,
        centre,
    }
}

/// Write rows of numbers as CSV text.
pub fn to_csv(rows: &[Vec<f64>]) -> String {
    let mut out = String::new();
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v:?}")).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}
