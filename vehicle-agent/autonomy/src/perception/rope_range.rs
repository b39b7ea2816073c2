//! A rope's return as a score per sample of one ping, for the waterfall tracker: how far each
//! sample's 3-sample peak stands above its flanks, in robust standard deviations of this ping's
//! own water column, so the threshold follows each ping's speckle and gain.
//!
//! A pure function of one ping and where its seabed is; never state, IO or a clock.

use super::fixed_lag::{AbsentCosts, LagTrackConfig};
use super::robust::{median_mad, window_mean, MAD_TO_SIGMA};

/// How a rope is scored and followed. The defaults were calibrated on SAM's real sidescan
/// (testdata/sidescan: the rope 3 samples wide at half height, 1.48-1.77x its surroundings; its
/// range moving at most 2 samples a ping; always 127 samples or more before the seabed) and
/// checked on the simulated sonar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeRangeConfig {
    /// First sample searched (the ring-down's steep part, 4.5x to 2x the water, lies before).
    pub search_start: usize,
    /// Samples before the tracked seabed not searched: the first return's foot rises over up to
    /// 24 samples (p90 of the measured 10-90 % rise) and would look like a line.
    pub seabed_margin: usize,
    /// The flanks a peak is compared with: from `flank_inner` to `flank_outer` samples away on
    /// each side (clear of a 3-sample rope, close enough that the ring-down's slope cancels).
    pub flank_inner: usize,
    pub flank_outer: usize,
    /// Subtracted from each sample's z-score: only samples above this many robust standard
    /// deviations speak for a rope.
    pub z_bias: f64,
    /// Largest z-score counted, so one very bright ping cannot carry a track alone.
    pub z_cap: f64,
    /// A ping with fewer searchable samples than this is not searched.
    pub min_search: usize,
    /// Score of a sample outside the searched range (a track may not stay there).
    pub outside_cost: f64,
    /// Largest step of the rope from one ping to the next, samples (measured: at most 2).
    pub max_step: usize,
    /// Cost per sample of step, in z units.
    pub step_cost: f64,
    /// Cost of starting a track, in z units (a few pings of evidence).
    pub birth_cost: f64,
    /// Cost of ending one, in z units (a rope fading for a few pings is bridged).
    pub death_cost: f64,
}

impl Default for RopeRangeConfig {
    fn default() -> Self {
        RopeRangeConfig {
            search_start: 12,
            seabed_margin: 30,
            flank_inner: 5,
            flank_outer: 20,
            z_bias: 1.5,
            z_cap: 6.0,
            min_search: 20,
            outside_cost: 3.0,
            max_step: 2,
            step_cost: 0.3,
            birth_cost: 10.0,
            death_cost: 4.0,
        }
    }
}

impl RopeRangeConfig {
    /// The track this configuration follows, decided `lag_pings` late.
    pub fn track(&self, lag_pings: usize) -> LagTrackConfig {
        LagTrackConfig {
            lag_pings,
            max_step: self.max_step,
            step_cost: self.step_cost,
            jump_cost: None,
            absent: Some(AbsentCosts {
                birth_cost: self.birth_cost,
                death_cost: self.death_cost,
            }),
        }
    }

    /// The searched samples `[start, end)` of a ping of `n` samples with its seabed at `seabed`.
    pub fn search_range(&self, n: usize, seabed: Option<usize>) -> Option<(usize, usize)> {
        let end = seabed.map_or(n, |s| s.saturating_sub(self.seabed_margin).min(n));
        (end >= self.search_start + self.min_search).then_some((self.search_start, end))
    }
}

/// Peak over flanks at sample `j`: the 3-sample mean `peak` over the mean of the flank means
/// that exist (see [`RopeRangeConfig`]); `prefix` holds the ping's prefix sums.
pub fn peak_ratio(prefix: &[f64], peak: f64, j: usize, cfg: &RopeRangeConfig) -> f64 {
    let n = prefix.len().saturating_sub(1);
    let (inner, outer) = (cfg.flank_inner, cfg.flank_outer.max(cfg.flank_inner));
    let mut sum = 0.0;
    let mut count = 0;
    if j >= inner {
        let (a, b) = (j.saturating_sub(outer), j + 1 - inner);
        sum += window_mean(prefix, a, b);
        count += 1;
    }
    if j + inner < n {
        let (a, b) = (j + inner, (j + outer + 1).min(n));
        sum += window_mean(prefix, a, b);
        count += 1;
    }
    let bg = if count > 0 { sum / count as f64 } else { 0.0 };
    if bg > 0.0 {
        peak / bg
    } else {
        1.0
    }
}

/// Score every sample of one ping as the rope: `min(z, z_cap) - z_bias`, with z the sample's
/// peak ratio in robust standard deviations (median and MAD over the searched range) of this
/// ping; `-outside_cost` outside it. `mean3` is the ping's centred 3-sample mean, `prefix` its
/// prefix sums. `ratios` and `scratch` are buffers.
pub fn rope_emission(
    prefix: &[f64],
    mean3: &[f64],
    seabed: Option<usize>,
    cfg: &RopeRangeConfig,
    ratios: &mut Vec<f64>,
    scratch: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    let n = mean3.len();
    out.clear();
    out.resize(n, -cfg.outside_cost);
    let Some((start, end)) = cfg.search_range(n, seabed) else {
        return;
    };
    ratios.clear();
    ratios.extend((start..end).map(|j| peak_ratio(prefix, mean3[j], j, cfg)));
    let Some((med, mad)) = median_mad(ratios, scratch) else {
        return;
    };
    // A ping without speckle (constant samples) has no spread to measure a rope against.
    let sigma = MAD_TO_SIGMA * mad;
    if sigma.is_nan() || sigma <= 1e-9 * med.abs().max(1e-12) {
        return;
    }
    for (e, &r) in out[start..end].iter_mut().zip(ratios.iter()) {
        *e = ((r - med) / sigma).min(cfg.z_cap) - cfg.z_bias;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::robust::{mean3, prefix_sums};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_faint_rope_stands_out_of_its_pings_own_speckle() {
        // Water ~44 with 19 % speckle, a 3-sample rope at 1.7x at sample 60, seabed at 300.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut x: Vec<f64> = (0..600)
            .map(|_| 44.0 * (1.0 + 0.19 * (rng.random::<f64>() - 0.5) * 3.4))
            .collect();
        x[59..62].iter_mut().for_each(|v| *v *= 1.7);
        let (mut p, mut m3, mut r, mut s, mut e) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        mean3(&x, &mut m3);
        let cfg = RopeRangeConfig::default();
        rope_emission(&p, &m3, Some(300), &cfg, &mut r, &mut s, &mut e);
        let best = (0..e.len()).fold(0, |b, j| if e[j] > e[b] { j } else { b });
        assert_eq!(best, 60);
        assert!(e[60] > 2.0, "{}", e[60]);
        assert!(e[280..].iter().all(|&v| v == -cfg.outside_cost));
        assert!(e[..12].iter().all(|&v| v == -cfg.outside_cost));
    }

    #[test]
    fn a_ping_whose_seabed_is_too_near_is_not_searched() {
        let x = vec![1.0; 100];
        let (mut p, mut m3, mut r, mut s, mut e) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        mean3(&x, &mut m3);
        let cfg = RopeRangeConfig::default();
        rope_emission(&p, &m3, Some(50), &cfg, &mut r, &mut s, &mut e);
        assert!(e.iter().all(|&v| v == -cfg.outside_cost));
        // Constant samples: searched, but nothing stands out.
        rope_emission(&p, &m3, None, &cfg, &mut r, &mut s, &mut e);
        assert!(e.iter().all(|&v| v < 0.0));
    }
}
