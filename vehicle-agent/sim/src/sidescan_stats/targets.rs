//! Ropes and buoys against their surroundings: the rope's peak over the median of the samples
//! 6-30 away, SAM's own region ratio at the rope, its width at half height, its range wander
//! along a stretch; each buoy's 5 x 5 peak over its neighbourhood's median and its extent.
//!
//! As `tests/peers/sidescan_stats.py` measures them, at the positions the annotations give (by
//! hand on the real recording, from the geometry on a simulated one); never searches for targets.

use serde::Serialize;

use super::image::{box_smooth, SideImage};
use super::numeric::{mean32, median, Spread};

/// The rope's peak is searched this many samples either side of its annotated sample.
const ROPE_PEAK_SEARCH: usize = 2;
/// The rope's surroundings: samples from 6 to 30 away from its peak.
const ROPE_NEAR: usize = 6;
const ROPE_FAR: usize = 30;
/// SAM's ratio compares its 2-sample region with the 50 samples on either side.
const SAM_SIDE_SAMPLES: usize = 50;
/// SAM's rope threshold (cpd_detector: region over its surroundings at least 1.55).
pub const SAM_ROPE_RATIO: f64 = 1.55;

/// One side's rope contrast.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RopeContrast {
    pub pings: usize,
    pub peak_over_local_median: Spread,
    pub sam_region_ratio_at_rope: Spread,
    /// Share of pings where SAM's ratio reaches [`SAM_ROPE_RATIO`].
    pub share_at_least_1_55: f64,
}

/// Rope contrast of one side, and the widths at half height (samples) of every annotated ping.
pub fn rope_contrast(img: &SideImage, rope: &[Option<u32>]) -> (RopeContrast, Vec<f64>) {
    let (mut peak, mut sam, mut widths) = (Vec::new(), Vec::new(), Vec::new());
    for (p, s) in rope.iter().enumerate() {
        let Some(s) = s.map(|s| s as usize) else {
            continue;
        };
        let row = img.row(p);
        let w = row.len();
        if s + ROPE_FAR + 2 > w || s < 2 {
            continue;
        }
        let a = s.saturating_sub(ROPE_PEAK_SEARCH);
        let b = s + ROPE_PEAK_SEARCH + 1;
        let i = (a..b).fold(a, |best, k| if row[k] > row[best] { k } else { best });
        let mut around: Vec<f64> = row[i.saturating_sub(ROPE_FAR)..i.saturating_sub(ROPE_NEAR)]
            .iter()
            .chain(&row[(i + ROPE_NEAR + 1).min(w)..(i + ROPE_FAR + 1).min(w)])
            .map(|v| *v as f64)
            .collect();
        let bg = median(&mut around);
        if bg <= 0.0 || i == 0 {
            continue;
        }
        let top = row[i] as f64;
        peak.push(top / bg);
        // SAM's 2-sample region [j - 1, j + 1) on the peak, against 50 samples each side.
        let j = if row[i + 1] < row[i - 1] { i } else { i + 1 };
        let region = mean32(&row[j - 1..j + 1]);
        let before = mean32(&row[(j - 1).saturating_sub(SAM_SIDE_SAMPLES)..j - 1]);
        let after = mean32(&row[(j + 2).min(w)..(j + 1 + SAM_SIDE_SAMPLES).min(w)]);
        sam.push(region / ((before + after) / 2.0));
        let half = bg + (top - bg) / 2.0;
        let (mut lo, mut hi) = (i, i);
        while lo > 0 && row[lo - 1] as f64 >= half {
            lo -= 1;
        }
        while hi + 1 < w && row[hi + 1] as f64 >= half {
            hi += 1;
        }
        widths.push((hi - lo + 1) as f64);
    }
    let share =
        sam.iter().filter(|v| **v >= SAM_ROPE_RATIO).count() as f64 / sam.len().max(1) as f64;
    (
        RopeContrast {
            pings: peak.len(),
            peak_over_local_median: Spread::of(&mut peak),
            sam_region_ratio_at_rope: Spread::of(&mut sam),
            share_at_least_1_55: share,
        },
        widths,
    )
}

/// One buoy's figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct BuoyFigures {
    pub ping: usize,
    pub sample: usize,
    pub peak_5x5: f64,
    pub raw_max: f64,
    pub background_median: f64,
    pub peak_over_background: f64,
    pub extent_pings: usize,
    pub extent_samples: usize,
}

/// Neighbourhood of a buoy: pings and samples each side; the buoy's own box left out of it.
const BUOY_AROUND: usize = 40;
const BUOY_OWN: usize = 12;
/// The buoy's extent is looked for this far from its peak.
const BUOY_EXTENT: usize = 20;

/// Figures of the buoys at (ping, sample) on one side; `smooth` is the side's 5 x 5 box mean.
pub fn buoy_figures(img: &SideImage, smooth: &[f64], buoys: &[(usize, usize)]) -> Vec<BuoyFigures> {
    let (n, w) = (img.pings(), img.samples());
    buoys
        .iter()
        .filter(|(p, s)| *p < n && *s < w)
        .map(|&(p, s)| {
            let mut around = Vec::new();
            for q in p.saturating_sub(BUOY_AROUND)..(p + BUOY_AROUND + 1).min(n) {
                for i in s.saturating_sub(BUOY_AROUND)..(s + BUOY_AROUND + 1).min(w) {
                    if q.abs_diff(p) > BUOY_OWN || i.abs_diff(s) > BUOY_OWN {
                        around.push(img.at(q, i) as f64);
                    }
                }
            }
            let bg = median(&mut around);
            let peak = smooth[p * w + s];
            let half = bg + (peak - bg) / 2.0;
            let (mut rows, mut cols) = (
                vec![false; 2 * BUOY_EXTENT + 1],
                vec![false; 2 * BUOY_EXTENT + 1],
            );
            for q in p.saturating_sub(BUOY_EXTENT)..(p + BUOY_EXTENT + 1).min(n) {
                for i in s.saturating_sub(BUOY_EXTENT)..(s + BUOY_EXTENT + 1).min(w) {
                    if smooth[q * w + i] >= half {
                        rows[q + BUOY_EXTENT - p] = true;
                        cols[i + BUOY_EXTENT - s] = true;
                    }
                }
            }
            let mut raw_max = 0f64;
            for q in p.saturating_sub(2)..(p + 3).min(n) {
                for i in s.saturating_sub(2)..(s + 3).min(w) {
                    raw_max = raw_max.max(img.at(q, i) as f64);
                }
            }
            BuoyFigures {
                ping: p,
                sample: s,
                peak_5x5: peak,
                raw_max,
                background_median: bg,
                peak_over_background: if bg > 0.0 { peak / bg } else { 0.0 },
                extent_pings: rows.iter().filter(|v| **v).count(),
                extent_samples: cols.iter().filter(|v| **v).count(),
            }
        })
        .collect()
}

/// The 5 x 5 box mean a buoy's peak is read from.
pub fn buoy_smooth(img: &SideImage) -> Vec<f64> {
    box_smooth(img, 5, 5)
}

/// The brightest point of the 5 x 5 box mean within 20 pings and 25 samples of (ping, sample):
/// where `buoys-checked.csv` puts a buoy, found the same way on simulated pings.
pub fn brightest_near(
    smooth: &[f64],
    pings: usize,
    samples: usize,
    ping: usize,
    sample: usize,
) -> (usize, usize) {
    let mut best = (
        ping.min(pings.saturating_sub(1)),
        sample.min(samples.saturating_sub(1)),
    );
    let mut top = f64::NEG_INFINITY;
    for q in ping.saturating_sub(20)..(ping + 21).min(pings) {
        for i in sample.saturating_sub(25)..(sample + 26).min(samples) {
            if smooth[q * samples + i] > top {
                top = smooth[q * samples + i];
                best = (q, i);
            }
        }
    }
    best
}

/// The rope's range along one visible stretch.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RopeRange {
    pub pings: usize,
    pub min_max: [f64; 2],
    pub std: f64,
    pub std_about_line: f64,
    pub step_abs_mean: f64,
    pub steps_over_2_share: f64,
    /// Standard deviation about its moving mean (101 pings, fewer on a short stretch).
    pub waviness_std_about_moving_mean: f64,
    pub moving_mean_window: usize,
}

/// Longest moving mean of the rope's range, pings.
const ROPE_TREND_PINGS: usize = 101;

/// The range figures of the rope's samples along one stretch (in ping order).
pub fn rope_range(pos: &[f64]) -> RopeRange {
    let n = pos.len();
    if n < 2 {
        return RopeRange {
            pings: n,
            ..RopeRange::default()
        };
    }
    let steps: Vec<f64> = pos.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let k = if n >= 5 {
        ROPE_TREND_PINGS.min(n / 2 * 2 - 1)
    } else {
        1
    };
    let h = k / 2;
    let padded = |i: isize| pos[i.clamp(0, n as isize - 1) as usize];
    let wav: Vec<f64> = (0..n as isize)
        .map(|i| {
            let trend = (i - h as isize..=i + h as isize).map(padded).sum::<f64>() / k as f64;
            pos[i as usize] - trend
        })
        .collect();
    // Least-squares line over the ping index.
    let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let (mx, my) = (super::numeric::mean(&xs), super::numeric::mean(pos));
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let sxy: f64 = xs.iter().zip(pos).map(|(x, y)| (x - mx) * (y - my)).sum();
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let about: Vec<f64> = xs
        .iter()
        .zip(pos)
        .map(|(x, y)| y - (my + slope * (x - mx)))
        .collect();
    RopeRange {
        pings: n,
        min_max: [
            pos.iter().copied().fold(f64::INFINITY, f64::min),
            pos.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        std: super::numeric::std(pos),
        std_about_line: super::numeric::std(&about),
        step_abs_mean: super::numeric::mean(&steps),
        steps_over_2_share: steps.iter().filter(|s| **s > 2.0).count() as f64 / steps.len() as f64,
        waviness_std_about_moving_mean: super::numeric::std(&wav),
        moving_mean_window: k,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rope_twice_its_surroundings_and_three_samples_wide() {
        let mut data = vec![40.0f32; 10 * 300];
        for p in 0..10 {
            for (k, v) in [(99, 60.0), (100, 80.0), (101, 60.0)] {
                data[p * 300 + k] = v;
            }
        }
        let img = SideImage::new(10, 300, data).unwrap();
        let rope = vec![Some(101); 10];
        let (c, widths) = rope_contrast(&img, &rope);
        assert_eq!(c.pings, 10);
        assert!((c.peak_over_local_median.median - 2.0).abs() < 1e-9);
        assert!(widths.iter().all(|w| *w == 3.0), "{widths:?}");
        // SAM's region is (80 + 60) / 2 = 70 over about 40.
        assert!(c.sam_region_ratio_at_rope.median > 1.7 && c.share_at_least_1_55 == 1.0);
    }

    #[test]
    fn a_buoy_blob_has_its_contrast_and_extent() {
        let (n, w) = (100, 200);
        let mut data = vec![40.0f32; n * w];
        for p in 45..55 {
            for s in 95..105 {
                data[p * w + s] = 100.0;
            }
        }
        let img = SideImage::new(n, w, data).unwrap();
        let smooth = buoy_smooth(&img);
        let at = brightest_near(&smooth, n, w, 60, 90);
        assert!(at.0.abs_diff(50) <= 3 && at.1.abs_diff(100) <= 3, "{at:?}");
        let b = &buoy_figures(&img, &smooth, &[at])[0];
        assert!((b.peak_over_background - 2.5).abs() < 1e-9, "{b:?}");
        assert!((9..=13).contains(&b.extent_pings) && (9..=13).contains(&b.extent_samples));
    }

    #[test]
    fn a_straight_rope_does_not_wave() {
        let pos: Vec<f64> = (0..200).map(|i| 50.0 + 0.1 * i as f64).collect();
        let r = rope_range(&pos);
        assert!(r.std_about_line < 1e-9 && r.waviness_std_about_moving_mean < 1.0);
        assert!((r.step_abs_mean - 0.1).abs() < 1e-9);
    }
}
