//! Sidescan object detection per ping and side: the nadir (first bottom return) first, then a rope
//! and a buoy in the water column before it, each from its own change-point window and
//! signal-change ratio, each with a confidence.
//!
//! Works on one ping at a time (reusing buffers), knows nothing of poses or the map; must never
//! read ground truth or do IO.

use super::changepoint::ChangepointWorkspace;
use super::error::{check_finite, PerceptionError};
use hardware::{Side, SonarPing};
use serde::Serialize;

/// Detection parameters; the defaults are the original system's (smarc_perception cpd_detector.py,
/// sss_detector.py) except where noted.
#[derive(Debug, Clone, PartialEq)]
pub struct SidescanConfig {
    /// First sample searched for the nadir (original: ping[100:]).
    pub nadir_search_start: usize,
    /// Full change-point window for the nadir (original: 100).
    pub nadir_width: usize,
    /// Minimum mean(after)/mean(before) across the nadir edge (Kelpie: the original accepted any).
    pub nadir_min_ratio: f64,
    /// First sample searched for ropes and buoys (original: ping[40:nadir]).
    pub object_search_start: usize,
    /// Full change-point window for a rope (original: 4).
    pub rope_width: usize,
    /// Samples either side of the rope peak that make its region (original: 1).
    pub rope_half_region: usize,
    /// Full change-point window for a buoy (original: 19), also its expected length in samples.
    pub buoy_width: usize,
    /// Accepted buoy length as a factor of `buoy_width` (original: 0.5x-2x).
    pub buoy_min_len_factor: f64,
    pub buoy_max_len_factor: f64,
    /// Background samples on each side of an object's region (original: 50).
    pub background_samples: usize,
    /// Minimum region mean / background mean for a rope (Kelpie: 2.5; the original's 1.55, for
    /// ropes and buoys alike, lets water-column speckle through as ropes on about one ping-side in
    /// four, while true rope returns measure 3.5x or more on 99 % of pings in `sss evaluate`).
    pub object_min_ratio: f64,
    /// Minimum region mean / background mean for a buoy (Kelpie). A kelp curtain below a rope is
    /// a buoy-length return too, up to about 10x the water; a surface float gives 10-30x
    /// (measured with `sss evaluate` on the simulator; the original's 1.55 mapped kelp as buoys).
    pub buoy_min_ratio: f64,
    /// Change-point sub-sampling step (ruptures' default 5 misses ropes; at Rust speed 1 is free).
    pub jump: usize,
}

impl Default for SidescanConfig {
    fn default() -> Self {
        SidescanConfig {
            nadir_search_start: 100,
            nadir_width: 100,
            nadir_min_ratio: 1.5,
            object_search_start: 40,
            rope_width: 4,
            rope_half_region: 1,
            buoy_width: 19,
            buoy_min_len_factor: 0.5,
            buoy_max_len_factor: 2.0,
            background_samples: 50,
            object_min_ratio: 2.5,
            buoy_min_ratio: 10.0,
            jump: 1,
        }
    }
}

/// What a detection is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectionKind {
    Nadir,
    Rope,
    Buoy,
}

/// One object found in one ping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Detection {
    pub kind: DetectionKind,
    /// Sample index, 0 nearest the vehicle.
    pub index: usize,
    /// Slant range of that sample, m (index x the ping's own resolution).
    pub slant_range_m: f64,
    /// Signal-change ratio that admitted it (region mean / background mean).
    pub ratio: f64,
    /// 0-1, rising with the ratio: 1 - 1/ratio.
    pub confidence: f64,
}

/// Everything found in one ping of one side.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PingDetections {
    pub side: Side,
    pub nadir: Option<Detection>,
    pub rope: Option<Detection>,
    pub buoy: Option<Detection>,
}

impl PingDetections {
    /// The detections present, nadir first.
    pub fn iter(&self) -> impl Iterator<Item = &Detection> {
        self.nadir
            .iter()
            .chain(self.rope.iter())
            .chain(self.buoy.iter())
    }
}

/// Nadir candidates tried per ping before giving up (each skips one bright water-column object).
const NADIR_ATTEMPTS: usize = 4;
/// This many consecutive water-dark samples after a step mean it was an object, not the seabed
/// (0.3 m at 4 cm; speckled seabed near the nadir practically never has such a run).
const NADIR_DARK_RUN: usize = 8;

/// Start of the first run of at least `run` consecutive samples below `dark`.
fn dark_run(samples: &[f64], dark: f64, run: usize) -> Option<usize> {
    let mut len = 0;
    for (i, &v) in samples.iter().enumerate() {
        if v < dark {
            len += 1;
            if len >= run {
                return Some(i + 1 - len);
            }
        } else {
            len = 0;
        }
    }
    None
}

/// The per-ping detector; holds its buffers so a ping stream runs without allocation.
#[derive(Debug, Clone, Default)]
pub struct SidescanDetector {
    pub config: SidescanConfig,
    samples: Vec<f64>,
    workspace: ChangepointWorkspace,
    /// The nadir search region with rejected objects masked out.
    masked: Vec<f64>,
    /// Scratch for the water column's median.
    scratch: Vec<f64>,
}

/// Confidence from a signal-change ratio: 0 at no change, towards 1 for strong contrast.
fn confidence(ratio: f64) -> f64 {
    if ratio.is_finite() && ratio > 1.0 {
        1.0 - 1.0 / ratio
    } else if ratio.is_infinite() {
        1.0
    } else {
        0.0
    }
}

/// mean(a) / mean(b) for non-negative intensities; infinite over a zero background.
fn mean_ratio(a: &[f64], b_sum: f64, b_len: usize) -> f64 {
    if a.is_empty() || b_len == 0 {
        return 0.0;
    }
    let ma = a.iter().sum::<f64>() / a.len() as f64;
    let mb = b_sum / b_len as f64;
    if mb > 0.0 {
        ma / mb
    } else if ma > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

impl SidescanDetector {
    pub fn new(config: SidescanConfig) -> Self {
        SidescanDetector {
            config,
            samples: Vec::new(),
            workspace: ChangepointWorkspace::default(),
            masked: Vec::new(),
            scratch: Vec::new(),
        }
    }

    /// Detect the nadir, a rope and a buoy in one ping.
    pub fn detect(&mut self, ping: &SonarPing) -> Result<PingDetections, PerceptionError> {
        if !(ping.range_m.is_finite() && ping.range_m > 0.0) {
            return Err(PerceptionError::BadRange {
                range_m: ping.range_m,
            });
        }
        if ping.samples.is_empty() {
            return Err(PerceptionError::EmptySignal);
        }
        let mut samples = std::mem::take(&mut self.samples);
        samples.clear();
        samples.extend(ping.samples.iter().map(|&v| f64::from(v)));
        let out = check_finite(&samples)
            .map(|()| self.detect_samples(&samples, ping.side, ping.resolution_m()));
        self.samples = samples;
        out
    }

    /// Detect in samples already converted to f64 (`resolution_m` per sample).
    pub fn detect_samples(&mut self, s: &[f64], side: Side, resolution_m: f64) -> PingDetections {
        let c = self.config.clone();
        let make = |kind, index: usize, ratio: f64| Detection {
            kind,
            index,
            slant_range_m: index as f64 * resolution_m,
            ratio,
            confidence: confidence(ratio),
        };
        // Pass 1: the nadir, the strongest step up of the mean over the nadir window (a step down
        // is a shadow, never the first bottom return). A bright object in the water column (a
        // buoy, with the kelp behind it) is a step up too, but dark water follows it, while the
        // seabed's return lasts: a candidate followed within one window by a run of dark samples
        // is masked with the water level up to that run and the search repeated.
        let mut nadir = None;
        let half = c.nadir_width / 2;
        if s.len() > c.nadir_search_start {
            let mut masked = std::mem::take(&mut self.masked);
            masked.clear();
            masked.extend_from_slice(&s[c.nadir_search_start..]);
            for _ in 0..NADIR_ATTEMPTS {
                let cp = self
                    .workspace
                    .strongest_rise(&masked, c.nadir_width, c.jump);
                let Ok(Some(k)) = cp else { break };
                // Water level: the median of the water column searched so far (robust to ropes,
                // kelp and masked objects); the step's level: the mean of the window after it.
                self.scratch.clear();
                self.scratch.extend_from_slice(&masked[..k]);
                let mid = self.scratch.len() / 2;
                let (_, water, _) = self.scratch.select_nth_unstable_by(mid, f64::total_cmp);
                let water = *water;
                let level = masked[k..k + half].iter().sum::<f64>() / half as f64;
                let ratio = mean_ratio(&[level], water, 1);
                if ratio < c.nadir_min_ratio {
                    break;
                }
                // Halfway (in log intensity) between the water and the step.
                let dark = (water * level).sqrt();
                let is_dark = |v: f64| v < dark;
                // The bright region behind the step: from its first bright sample, back over
                // speckle dips shorter than a dark run (a window-wide rise can land past the true
                // edge, or before a short object lying wholly inside the window).
                let mut edge = k + masked[k..k + half]
                    .iter()
                    .position(|&v| !is_dark(v))
                    .unwrap_or(0);
                let mut run = 0;
                for i in (edge.saturating_sub(half)..edge).rev() {
                    if is_dark(masked[i]) {
                        run += 1;
                        if run >= NADIR_DARK_RUN {
                            break;
                        }
                    } else {
                        run = 0;
                        edge = i;
                    }
                }
                let stop = (edge + half).min(masked.len());
                match dark_run(&masked[edge..stop], dark, NADIR_DARK_RUN) {
                    None => {
                        let index = c.nadir_search_start + edge;
                        nadir = Some(make(DetectionKind::Nadir, index, ratio));
                        break;
                    }
                    Some(gap) => masked[edge..edge + gap.max(1)]
                        .iter_mut()
                        .for_each(|v| *v = water),
                }
            }
            self.masked = masked;
        }
        let end = nadir.map_or(s.len(), |d| d.index);
        let start = c.object_search_start;
        let mut rope = None;
        let mut buoy = None;
        if end > start {
            let region = &s[start..end];
            // Pass 2a: a buoy, a longer bright return between two change points.
            let mut span = None;
            if let Ok(bk) = self.workspace.breakpoints(region, c.buoy_width, c.jump, 2) {
                if let [a, b] = bk[..] {
                    let len = (b - a) as f64;
                    let w = c.buoy_width as f64;
                    if len >= c.buoy_min_len_factor * w && len <= c.buoy_max_len_factor * w {
                        let ratio = region_ratio(region, a, b, c.background_samples);
                        if ratio >= c.buoy_min_ratio {
                            buoy = Some(make(DetectionKind::Buoy, start + (a + b) / 2, ratio));
                            span = Some((a, b));
                        }
                    }
                }
            }
            // Pass 2b: a rope, a short bright return, searched with the buoy's return (whose
            // edges would outrank a rope's) masked with the water level.
            let mut masked = std::mem::take(&mut self.masked);
            let region = match span {
                Some((a, b)) => {
                    masked.clear();
                    masked.extend_from_slice(region);
                    let level = self.water_level(region);
                    masked[a..b].iter_mut().for_each(|v| *v = level);
                    &masked[..]
                }
                None => region,
            };
            rope = self.rope_in(region, start, &make);
            self.masked = masked;
        }
        PingDetections {
            side,
            nadir,
            rope,
            buoy,
        }
    }
}

impl SidescanDetector {
    /// The median of `region` (the water column's level).
    fn water_level(&mut self, region: &[f64]) -> f64 {
        self.scratch.clear();
        self.scratch.extend_from_slice(region);
        let mid = self.scratch.len() / 2;
        let (_, v, _) = self.scratch.select_nth_unstable_by(mid, f64::total_cmp);
        *v
    }

    /// The rope in `region` (which starts at sample `start`): the strongest short change, at its
    /// brightest sample, if it stands out from its background.
    fn rope_in(
        &mut self,
        region: &[f64],
        start: usize,
        make: &impl Fn(DetectionKind, usize, f64) -> Detection,
    ) -> Option<Detection> {
        let c = &self.config;
        // ruptures' strict peak search finds nothing when an exact tie straddles the spike
        // (noiseless data); then the highest discrepancy nearest the vehicle stands in.
        let cp = match self.workspace.changepoint(region, c.rope_width, c.jump) {
            Ok(None) => self
                .workspace
                .argmax_discrepancy(region, c.rope_width, c.jump),
            other => other,
        };
        let k = cp.ok().flatten()?;
        let h = c.rope_width / 2;
        // The change point marks an edge of the spike; the brightest sample in its window is the
        // rope (the original took the edge itself +-1, which can miss a 1-sample spike).
        let lo = k.saturating_sub(h);
        let hi = (k + h).min(region.len());
        let peak = (lo..hi).fold(k.min(region.len() - 1), |b, i| {
            if region[i] > region[b] {
                i
            } else {
                b
            }
        });
        let a = peak.saturating_sub(c.rope_half_region);
        let b = (peak + c.rope_half_region + 1).min(region.len());
        let ratio = region_ratio(region, a, b, c.background_samples);
        (ratio >= c.object_min_ratio).then(|| make(DetectionKind::Rope, start + peak, ratio))
    }
}

/// Mean of region[a..b] over the mean of up to `n` samples each side of it.
fn region_ratio(region: &[f64], a: usize, b: usize, n: usize) -> f64 {
    let left = &region[a.saturating_sub(n)..a];
    let right = &region[b..(b + n).min(region.len())];
    let bg: f64 = left.iter().sum::<f64>() + right.iter().sum::<f64>();
    mean_ratio(&region[a..b], bg, left.len() + right.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A sidescan-like ping: dark water column with speckle, a rope spike, optionally a buoy,
    /// then the seabed from `nadir`.
    pub(crate) fn ping(
        seed: u64,
        rope: Option<usize>,
        buoy: Option<usize>,
        nadir: usize,
    ) -> Vec<f32> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..1000)
            .map(|i| {
                let mut v = 0.05 + 0.02 * rng.random::<f64>();
                if i >= nadir {
                    v = 0.5 + 0.2 * rng.random::<f64>();
                }
                if rope.is_some_and(|r| i == r || i == r + 1) {
                    v += 0.6;
                }
                // A surface float returns strongly (the simulator's buoys: 10-30x the water).
                if buoy.is_some_and(|b| i >= b && i < b + 18) {
                    v += 0.8;
                }
                v as f32
            })
            .collect()
    }

    #[test]
    fn finds_nadir_rope_and_buoy_in_a_synthetic_ping() {
        for seed in 0..10 {
            let samples = ping(seed, Some(150), Some(300), 520);
            let p = SonarPing {
                side: Side::Port,
                range_m: 50.0,
                samples,
            };
            let d = SidescanDetector::default().detect(&p).unwrap();
            let nadir = d.nadir.unwrap();
            assert!((nadir.index as i64 - 520).abs() <= 2, "nadir {nadir:?}");
            assert!((nadir.slant_range_m - 26.0).abs() < 0.2);
            let rope = d.rope.unwrap();
            assert!((150..=151).contains(&rope.index), "rope {rope:?}");
            let buoy = d.buoy.unwrap();
            assert!((buoy.index as i64 - 309).abs() <= 3, "buoy {buoy:?}");
            assert!(rope.confidence > 0.5 && rope.confidence < 1.0);
        }
    }

    #[test]
    fn a_buoy_just_before_the_seabed_is_not_taken_for_the_nadir() {
        // Buoy 30 samples before the first bottom return: both are steps up, only the seabed lasts.
        for seed in 0..10 {
            let p = SonarPing {
                side: Side::Starboard,
                range_m: 40.0,
                samples: ping(seed, None, Some(302), 350),
            };
            let d = SidescanDetector::default().detect(&p).unwrap();
            let nadir = d.nadir.unwrap();
            assert!(
                (nadir.index as i64 - 350).abs() <= 2,
                "seed {seed}: {nadir:?}"
            );
            let buoy = d.buoy.unwrap();
            assert!(
                (buoy.index as i64 - 311).abs() <= 3,
                "seed {seed}: {buoy:?}"
            );
        }
    }

    #[test]
    fn a_dim_kelp_like_return_is_not_a_buoy() {
        // A buoy-length return only ~4x the water (kelp below a rope) passes the rope ratio but
        // not the buoy's.
        for seed in 0..10 {
            let mut samples = ping(seed, None, None, 600);
            for s in &mut samples[300..325] {
                *s += 0.2;
            }
            let p = SonarPing {
                side: Side::Port,
                range_m: 40.0,
                samples,
            };
            let d = SidescanDetector::default().detect(&p).unwrap();
            assert_eq!(d.buoy, None, "seed {seed}");
        }
    }

    #[test]
    fn an_empty_water_column_gives_only_the_nadir() {
        for seed in 0..10 {
            let p = SonarPing {
                side: Side::Starboard,
                range_m: 50.0,
                samples: ping(seed, None, None, 400),
            };
            let d = SidescanDetector::default().detect(&p).unwrap();
            assert!(d.nadir.is_some());
            assert_eq!(d.rope, None, "seed {seed}");
            assert_eq!(d.buoy, None, "seed {seed}");
        }
    }

    #[test]
    fn a_noiseless_symmetric_spike_is_still_found() {
        let mut samples = vec![0.05f32; 1000];
        samples[300] = 0.9;
        samples[301] = 0.9;
        for s in samples.iter_mut().skip(700) {
            *s = 0.6;
        }
        let p = SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples,
        };
        let d = SidescanDetector::default().detect(&p).unwrap();
        assert!(
            matches!(d.rope, Some(r) if r.index == 300 || r.index == 301),
            "{d:?}"
        );
        assert_eq!(d.nadir.map(|n| n.index), Some(700));
    }

    #[test]
    fn malformed_pings_are_errors() {
        let mut det = SidescanDetector::default();
        let empty = SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples: vec![],
        };
        assert_eq!(det.detect(&empty), Err(PerceptionError::EmptySignal));
        let nan = SonarPing {
            side: Side::Port,
            range_m: 50.0,
            samples: vec![0.1, f32::NAN, 0.2],
        };
        assert!(matches!(
            det.detect(&nan),
            Err(PerceptionError::NonFiniteSample { index: 1, .. })
        ));
        let bad_range = SonarPing {
            side: Side::Port,
            range_m: 0.0,
            samples: vec![0.1; 10],
        };
        assert!(matches!(
            det.detect(&bad_range),
            Err(PerceptionError::BadRange { .. })
        ));
        let short = SonarPing {
            side: Side::Port,
            range_m: 5.0,
            samples: vec![0.1; 3],
        };
        assert_eq!(det.detect(&short).unwrap().iter().count(), 0);
    }
}
