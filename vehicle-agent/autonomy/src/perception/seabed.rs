//! The seabed's first return as a score per sample of one ping, for the waterfall tracker: the
//! log ratio of a lasting rise over the water before it, so the seabed is followed from ping to
//! ping instead of being re-found in each.
//!
//! Scale-free (log ratios), so raw counts, 8-bit greys and simulated intensities score alike. A
//! pure function of one ping; never state, IO or a clock.

use super::fixed_lag::{LagTrackConfig, FORBIDDEN};
use super::robust::{window_mean, window_sum};

/// How the first return is scored and followed. The defaults were measured on SAM's real
/// sidescan (testdata/sidescan/README.md, "Seabed first return"): the mean profile rises from the
/// water's level to its peak within 5 samples and stays above the water for 50 more; the ring-down
/// is under 2x the water beyond sample 8.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeabedConfig {
    /// First sample that may be the seabed (the ring-down before it is brighter than water).
    pub search_start: usize,
    /// The rise must last: every one of this many blocks after the edge is above the water.
    pub after_blocks: usize,
    /// Samples per block after the edge (4 x 10: the 40 samples the first return stays bright).
    pub after_block_len: usize,
    /// Blocks before the edge; the brightest of them is the level the rise is measured from, so
    /// a bright stretch before an edge (seabed seen earlier) makes that edge no first return.
    pub before_blocks: usize,
    /// Samples per block before the edge.
    pub before_block_len: usize,
    /// Largest step of the seabed from one ping to the next, samples.
    pub max_step: usize,
    /// Cost per sample of step, in log-ratio units.
    pub step_cost: f64,
    /// Cost of jumping anywhere (the seabed lost and found again), in log-ratio units.
    pub jump_cost: f64,
}

impl Default for SeabedConfig {
    fn default() -> Self {
        SeabedConfig {
            search_start: 20,
            after_blocks: 4,
            after_block_len: 10,
            before_blocks: 4,
            before_block_len: 15,
            max_step: 4,
            step_cost: 0.02,
            jump_cost: 2.0,
        }
    }
}

impl SeabedConfig {
    /// The track this configuration follows, decided `lag_pings` late.
    pub fn track(&self, lag_pings: usize) -> LagTrackConfig {
        LagTrackConfig {
            lag_pings,
            max_step: self.max_step,
            step_cost: self.step_cost,
            jump_cost: Some(self.jump_cost),
            absent: None,
        }
    }

    /// Samples after the edge the score looks at.
    fn after_len(&self) -> usize {
        self.after_blocks * self.after_block_len
    }
}

/// Weight of the level floor, relative to the ping's mean: keeps the logs finite where samples
/// are 0 (quantised water) without changing real ratios.
const LEVEL_FLOOR_OF_MEAN: f64 = 1e-3;

/// Score every sample of one ping as the seabed's first return: ln(after / before), where after
/// is the dimmest of the blocks after the sample and before the brightest of the blocks before
/// it. `prefix` holds the ping's prefix sums; `before` is a buffer. Samples that cannot be scored
/// get [`FORBIDDEN`].
pub fn seabed_emission(
    prefix: &[f64],
    cfg: &SeabedConfig,
    before: &mut Vec<f64>,
    out: &mut Vec<f64>,
) {
    let n = prefix.len().saturating_sub(1);
    out.clear();
    out.resize(n, FORBIDDEN);
    let floor = level_floor(prefix);
    let (al, bl) = (cfg.after_block_len, cfg.before_block_len);
    let start = cfg.search_start.max(bl);
    let after = cfg.after_len();
    if n < after || al == 0 || bl == 0 || start > n - after {
        return;
    }
    // The scored samples, j in start..=n - after; `out` holds their after-sums first.
    let scored = &mut out[start..=n - after];
    dimmest_after(prefix, cfg, start, scored);
    brightest_before(prefix, cfg, start, scored.len(), before);
    for (e, &b) in scored.iter_mut().zip(before.iter()) {
        *e = block_ratio(*e, b, cfg, floor).ln();
    }
}

/// `out[i]`: the smallest sum of the after-blocks of sample `first + i` (all of which fit).
///
/// A block's mean is its sum over the blocks' one length, and rounding a quotient by a positive
/// constant is monotonic, so the dimmest block is the one of smallest sum: divided once, later.
/// A pass per block over all samples, each sample seeing the blocks in order.
fn dimmest_after(prefix: &[f64], cfg: &SeabedConfig, first: usize, out: &mut [f64]) {
    let al = cfg.after_block_len;
    out.fill(f64::INFINITY);
    for k in 0..cfg.after_blocks {
        let a = first + k * al;
        let (lo, hi) = (
            &prefix[a..a + out.len()],
            &prefix[a + al..a + al + out.len()],
        );
        for ((v, l), h) in out.iter_mut().zip(lo).zip(hi) {
            *v = v.min(h - l);
        }
    }
}

/// `out[i]`: the largest sum of the before-blocks of sample `first + i` that fit before the
/// ping's start (at least one: `first >= before_block_len`), in `len` samples.
fn brightest_before(
    prefix: &[f64],
    cfg: &SeabedConfig,
    first: usize,
    len: usize,
    out: &mut Vec<f64>,
) {
    let bl = cfg.before_block_len;
    out.clear();
    out.resize(len, f64::NEG_INFINITY);
    for k in 1..=cfg.before_blocks {
        // Block k of sample j is x[j - k * bl..j - (k - 1) * bl]: it fits from j = k * bl.
        let skip = (k * bl).saturating_sub(first);
        if skip >= len {
            break; // and every later block fits later still
        }
        let a = first + skip - k * bl;
        let m = len - skip;
        let (lo, hi) = (&prefix[a..a + m], &prefix[a + bl..a + bl + m]);
        for ((v, l), h) in out[skip..].iter_mut().zip(lo).zip(hi) {
            *v = v.max(h - l);
        }
    }
}

/// The score's ratio from the dimmest after-block's sum and the brightest before-block's sum:
/// (after + floor) / (before + floor) of their means, a before-level below 0 counted as 0.
fn block_ratio(after_sum: f64, before_sum: f64, cfg: &SeabedConfig, floor: f64) -> f64 {
    let after = after_sum / cfg.after_block_len as f64;
    let before = (before_sum / cfg.before_block_len as f64).max(0.0);
    (after + floor) / (before + floor)
}

/// The level floor of one ping (see [`LEVEL_FLOOR_OF_MEAN`]) from its prefix sums.
fn level_floor(prefix: &[f64]) -> f64 {
    let n = prefix.len().saturating_sub(1);
    LEVEL_FLOOR_OF_MEAN * window_mean(prefix, 0, n).max(f64::MIN_POSITIVE)
}

/// after / before at sample `j` (see [`seabed_emission`]); `None` where the blocks do not fit or
/// have no samples.
fn step_ratio(prefix: &[f64], cfg: &SeabedConfig, j: usize, floor: f64) -> Option<f64> {
    let n = prefix.len().saturating_sub(1);
    let (al, bl) = (cfg.after_block_len, cfg.before_block_len);
    if al == 0 || bl == 0 || j + cfg.after_len() > n || j < bl {
        return None;
    }
    let after_sum = (0..cfg.after_blocks)
        .map(|k| window_sum(prefix, j + k * al, j + (k + 1) * al))
        .fold(f64::INFINITY, f64::min);
    let before_sum = (1..=cfg.before_blocks.min(j / bl))
        .map(|k| window_sum(prefix, j - k * bl, j - (k - 1) * bl))
        .fold(f64::NEG_INFINITY, f64::max);
    Some(block_ratio(after_sum, before_sum, cfg, floor))
}

/// The lasting rise at sample `j` of a ping (its prefix sums), for reporting a decided seabed.
pub fn seabed_ratio(prefix: &[f64], cfg: &SeabedConfig, j: usize) -> Option<f64> {
    step_ratio(prefix, cfg, j, level_floor(prefix))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::robust::prefix_sums;

    fn argmax(e: &[f64]) -> usize {
        (0..e.len()).fold(0, |b, j| if e[j] > e[b] { j } else { b })
    }

    #[test]
    fn the_first_lasting_rise_scores_highest() {
        // Water at 44, a 15-sample buoy at 2.2x at 80, the seabed at 63-77 from 250, a shadow
        // and a brighter patch beyond it.
        let mut x = vec![44.0; 600];
        x[80..95].iter_mut().for_each(|v| *v = 97.0);
        x[250..260].iter_mut().for_each(|v| *v = 77.0);
        x[260..400].iter_mut().for_each(|v| *v = 63.0);
        x[400..430].iter_mut().for_each(|v| *v = 40.0);
        x[430..].iter_mut().for_each(|v| *v = 85.0);
        let (mut p, mut b, mut e) = (Vec::new(), Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut b, &mut e);
        // The first return's brighter head makes a plateau: the score is the dimmest block after
        // the edge, so up to 4 samples before it (4 x 44 + 6 x 77 over 10 is still above 63)
        // score as the edge itself.
        assert!((246..=250).contains(&argmax(&e)), "{}", argmax(&e));
        assert!((e[246] - e[250]).abs() < 1e-9);
        assert!(e[85] < 0.1, "a buoy does not last: {}", e[85]);
        let r = seabed_ratio(&p, &SeabedConfig::default(), 250).unwrap();
        assert!((r - 63.0 / 44.0).abs() < 1e-3, "{r}");
    }

    #[test]
    fn zeros_in_the_water_column_keep_the_scores_finite() {
        let mut x = vec![0.0; 300];
        x[150..].iter_mut().for_each(|v| *v = 0.5);
        let (mut p, mut b, mut e) = (Vec::new(), Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut b, &mut e);
        assert!(e.iter().all(|v| v.is_finite()));
        assert_eq!(argmax(&e), 150);
    }

    #[test]
    fn a_ping_too_short_to_score_is_all_forbidden() {
        let (mut p, mut b, mut e) = (Vec::new(), Vec::new(), Vec::new());
        prefix_sums(&[1.0; 30], &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut b, &mut e);
        assert_eq!(e.len(), 30);
        assert!(e.iter().all(|&v| v == FORBIDDEN));
    }
}
