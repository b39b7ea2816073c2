//! Speckle of the water column and the seabed: the distribution of grey levels (moments,
//! percentiles, gamma shape), the same after each value is divided by its block's mean (the
//! speckle alone), and the correlation of neighbouring samples and pings.
//!
//! As `tests/peers/sidescan_stats.py` measures them; pure functions of the image and the masks.

use serde::Serialize;

use super::image::SideImage;
use super::numeric::{gamma_shape, mean, percentile_sorted, skewness, sort, std, Pearson};

/// The water column starts here (the ring-down before it), samples from nadir.
pub const WATER_FROM: usize = 45;
/// ... and ends this many samples before the seabed.
pub const WATER_BEFORE_SEABED: usize = 15;
/// A ping's water column counts only with at least this many samples.
pub const WATER_MIN_SAMPLES: usize = 60;
/// The seabed region: from the first return + 10 to + 110.
pub const SEABED_FROM: usize = 10;
pub const SEABED_TO: usize = 110;
/// Masked around a rope, samples each side (and the rope's own sample).
pub const ROPE_MASK: usize = 6;
/// Masked around a buoy: pings and samples each side.
pub const BUOY_MASK_PINGS: usize = 15;
pub const BUOY_MASK_SAMPLES: usize = 20;
/// Block of the normalisation: pings x samples.
const BLOCK_PINGS: usize = 5;
const BLOCK_SAMPLES: usize = 25;

/// The shape of a sample of grey levels.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Distribution {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub std_over_mean: f64,
    pub skewness: f64,
    pub zero_fraction: f64,
    pub p05_p50_p95: [f64; 3],
    /// Gamma shape by maximum likelihood (location 0).
    pub gamma_shape: Option<f64>,
    /// <I^2>/<I>^2 with I = value^2 (2 for single-look Rayleigh amplitude).
    pub intensity_second_moment_ratio: f64,
}

impl Distribution {
    pub fn of(values: &[f64]) -> Distribution {
        let m = mean(values);
        let s = std(values);
        let mut sorted = values.to_vec();
        sort(&mut sorted);
        let (i2, i4) = values.iter().fold((0.0, 0.0), |(a, b), v| {
            let i = v * v;
            (a + i, b + i * i)
        });
        let n = values.len().max(1) as f64;
        Distribution {
            n: values.len(),
            mean: m,
            std: s,
            std_over_mean: if m > 0.0 { s / m } else { 0.0 },
            skewness: skewness(values),
            zero_fraction: values.iter().filter(|v| **v == 0.0).count() as f64 / n,
            p05_p50_p95: [5.0, 50.0, 95.0].map(|q| percentile_sorted(&sorted, q)),
            gamma_shape: gamma_shape(values),
            intensity_second_moment_ratio: if i2 > 0.0 {
                (i4 / n) / (i2 / n).powi(2)
            } else {
                0.0
            },
        }
    }
}

/// Correlation of the speckle (values minus their ping's mean over the region).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Correlation {
    pub range_lag_1: f64,
    pub range_lag_2: f64,
    pub range_lag_5: f64,
    /// Between the same samples of neighbouring pings.
    pub track_lag_1: f64,
}

/// A region of an image: per ping, the samples `from..to`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Region {
    pub rows: Vec<(usize, usize, usize)>,
}

/// Which samples of a side are ropes or buoys (masked out of the water column's distribution).
pub fn target_mask(
    img: &SideImage,
    rope: &[Option<u32>],
    buoys: impl Iterator<Item = (usize, usize)>,
) -> Vec<bool> {
    let (n, w) = (img.pings(), img.samples());
    let mut mask = vec![false; n * w];
    for (p, s) in rope.iter().enumerate() {
        if let (Some(s), true) = (s, p < n) {
            let s = *s as usize;
            for i in s.saturating_sub(ROPE_MASK)..(s + ROPE_MASK + 1).min(w) {
                mask[p * w + i] = true;
            }
        }
    }
    for (p, s) in buoys {
        for q in p.saturating_sub(BUOY_MASK_PINGS)..(p + BUOY_MASK_PINGS + 1).min(n) {
            for i in s.saturating_sub(BUOY_MASK_SAMPLES)..(s + BUOY_MASK_SAMPLES + 1).min(w) {
                mask[q * w + i] = true;
            }
        }
    }
    mask
}

/// The water-column values (masked) and region, and the seabed values and region, of the pings
/// with a seabed reference (see the module's constants).
pub fn regions(
    img: &SideImage,
    reference: &[Option<usize>],
    mask: &[bool],
) -> ((Vec<f64>, Region), (Vec<f64>, Region)) {
    let w = img.samples();
    let (mut water, mut seabed) = (Vec::new(), Vec::new());
    let (mut rw, mut rs) = (Region::default(), Region::default());
    for (p, r) in reference.iter().enumerate() {
        let Some(sb) = *r else { continue };
        let row = img.row(p);
        if sb >= WATER_FROM + WATER_BEFORE_SEABED + WATER_MIN_SAMPLES {
            let hi = sb - WATER_BEFORE_SEABED;
            for (i, v) in row.iter().enumerate().take(hi).skip(WATER_FROM) {
                if !mask[p * w + i] {
                    water.push(*v as f64);
                }
            }
            rw.rows.push((p, WATER_FROM, hi));
        }
        if sb + SEABED_TO <= w {
            seabed.extend(
                row[sb + SEABED_FROM..sb + SEABED_TO]
                    .iter()
                    .map(|v| *v as f64),
            );
            rs.rows.push((p, sb + SEABED_FROM, sb + SEABED_TO));
        }
    }
    ((water, rw), (seabed, rs))
}

/// Every value of a region over the mean of its block (5 pings around it x 25 samples).
pub fn block_normalised(img: &SideImage, region: &Region) -> Vec<f64> {
    let n = img.pings();
    let mut out = Vec::new();
    for &(p, lo, hi) in &region.rows {
        let (a, b) = (
            p.saturating_sub(BLOCK_PINGS / 2),
            (p + BLOCK_PINGS / 2 + 1).min(n),
        );
        let mut s0 = lo;
        while s0 + BLOCK_SAMPLES <= hi {
            let mut sum = 0.0;
            for q in a..b {
                sum += img.row(q)[s0..s0 + BLOCK_SAMPLES]
                    .iter()
                    .map(|v| *v as f64)
                    .sum::<f64>();
            }
            let mu = sum / ((b - a) * BLOCK_SAMPLES) as f64;
            if mu > 0.0 {
                out.extend(
                    img.row(p)[s0..s0 + BLOCK_SAMPLES]
                        .iter()
                        .map(|v| *v as f64 / mu),
                );
            }
            s0 += BLOCK_SAMPLES;
        }
    }
    out
}

/// Range and track correlation over a region; `same_run(p)` says whether pings p and p + 1
/// are consecutive pings of one pass.
pub fn correlation(
    img: &SideImage,
    region: &Region,
    same_run: impl Fn(usize) -> bool,
) -> Correlation {
    let centred = |p: usize, lo: usize, hi: usize| {
        let row: Vec<f64> = img.row(p)[lo..hi].iter().map(|v| *v as f64).collect();
        let m = mean(&row);
        row.into_iter().map(move |v| v - m)
    };
    let lag = |k: usize| {
        let mut acc = Pearson::default();
        for &(p, lo, hi) in &region.rows {
            let row: Vec<f64> = centred(p, lo, hi).collect();
            for i in k..row.len() {
                acc.add(row[i - k], row[i]);
            }
        }
        acc.value()
    };
    let mut track = Pearson::default();
    for pair in region.rows.windows(2) {
        let ((p, lo0, hi0), (q, lo1, hi1)) = (pair[0], pair[1]);
        if q != p + 1 || !same_run(p) {
            continue;
        }
        let (x0, x1) = (lo0.max(lo1), hi0.min(hi1));
        if x1 > x0 + 10 {
            for (u, v) in centred(p, x0, x1).zip(centred(q, x0, x1)) {
                track.add(u, v);
            }
        }
    }
    Correlation {
        range_lag_1: lag(1),
        range_lag_2: lag(2),
        range_lag_5: lag(5),
        track_lag_1: track.value(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_is_uncorrelated_and_a_repeated_ping_is_correlated_along_track() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let row: Vec<f32> = (0..500).map(|_| rng.random_range(30.0..60.0)).collect();
        let mut data = Vec::new();
        for _ in 0..20 {
            data.extend_from_slice(&row);
        }
        let img = SideImage::new(20, 500, data).unwrap();
        let region = Region {
            rows: (0..20).map(|p| (p, 45, 400)).collect(),
        };
        let c = correlation(&img, &region, |_| true);
        assert!(c.range_lag_1.abs() < 0.1, "{c:?}");
        assert!((c.track_lag_1 - 1.0).abs() < 1e-9, "{c:?}");
        let c = correlation(&img, &region, |_| false);
        assert_eq!(c.track_lag_1, 0.0);
    }

    #[test]
    fn the_mask_covers_ropes_and_buoys_and_regions_skip_them() {
        let img = SideImage::new(40, 1000, vec![50.0; 40_000]).unwrap();
        let mut rope = vec![None; 40];
        rope[3] = Some(100);
        let mask = target_mask(&img, &rope, [(30usize, 200usize)].into_iter());
        assert!(mask[3 * 1000 + 94] && mask[3 * 1000 + 106] && !mask[3 * 1000 + 107]);
        assert!(mask[15 * 1000 + 180] && !mask[14 * 1000 + 180]);
        let reference = vec![Some(400); 40];
        let ((water, rw), (seabed, rs)) = regions(&img, &reference, &mask);
        assert_eq!(rw.rows.len(), 40);
        assert_eq!(water.len(), 40 * (385 - 45) - 13 - 25 * 41);
        assert_eq!(seabed.len(), 40 * 100);
        assert_eq!(rs.rows[0], (0, 410, 510));
        let d = Distribution::of(&water);
        assert_eq!((d.mean, d.std), (50.0, 0.0));
    }
}
