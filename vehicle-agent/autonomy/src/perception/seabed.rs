//! The seabed's first return as a score per sample of one ping, for the waterfall tracker: the
//! log ratio of a lasting rise over the water before it, so the seabed is followed from ping to
//! ping instead of being re-found in each.
//!
//! Scale-free (log ratios), so raw counts, 8-bit greys and simulated intensities score alike. A
//! pure function of one ping; never state, IO or a clock.

use super::fixed_lag::{LagTrackConfig, FORBIDDEN};
use super::robust::window_mean;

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
/// it. `prefix` holds the ping's prefix sums. Samples that cannot be scored get [`FORBIDDEN`].
pub fn seabed_emission(prefix: &[f64], cfg: &SeabedConfig, out: &mut Vec<f64>) {
    let n = prefix.len().saturating_sub(1);
    out.clear();
    out.resize(n, FORBIDDEN);
    let floor = LEVEL_FLOOR_OF_MEAN * window_mean(prefix, 0, n).max(f64::MIN_POSITIVE);
    let start = cfg.search_start.max(cfg.before_block_len);
    let after = cfg.after_len();
    if n < after || cfg.after_block_len == 0 || cfg.before_block_len == 0 {
        return;
    }
    for (j, e) in out.iter_mut().enumerate().take(n + 1 - after).skip(start) {
        if let Some(r) = step_ratio(prefix, cfg, j, floor) {
            *e = r.ln();
        }
    }
}

/// after / before at sample `j` (see [`seabed_emission`]); `None` where the blocks do not fit.
fn step_ratio(prefix: &[f64], cfg: &SeabedConfig, j: usize, floor: f64) -> Option<f64> {
    let n = prefix.len().saturating_sub(1);
    let (al, bl) = (cfg.after_block_len, cfg.before_block_len);
    if j + cfg.after_len() > n || j < bl {
        return None;
    }
    let after = (0..cfg.after_blocks)
        .map(|k| window_mean(prefix, j + k * al, j + (k + 1) * al))
        .fold(f64::INFINITY, f64::min);
    let before = (1..=cfg.before_blocks)
        .take_while(|k| j >= k * bl)
        .map(|k| window_mean(prefix, j - k * bl, j - (k - 1) * bl))
        .fold(0.0, f64::max);
    Some((after + floor) / (before + floor))
}

/// The lasting rise at sample `j` of a ping (its prefix sums), for reporting a decided seabed.
pub fn seabed_ratio(prefix: &[f64], cfg: &SeabedConfig, j: usize) -> Option<f64> {
    let n = prefix.len().saturating_sub(1);
    let floor = LEVEL_FLOOR_OF_MEAN * window_mean(prefix, 0, n).max(f64::MIN_POSITIVE);
    step_ratio(prefix, cfg, j, floor)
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
        let (mut p, mut e) = (Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut e);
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
        let (mut p, mut e) = (Vec::new(), Vec::new());
        prefix_sums(&x, &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut e);
        assert!(e.iter().all(|v| v.is_finite()));
        assert_eq!(argmax(&e), 150);
    }

    #[test]
    fn a_ping_too_short_to_score_is_all_forbidden() {
        let (mut p, mut e) = (Vec::new(), Vec::new());
        prefix_sums(&[1.0; 30], &mut p);
        seabed_emission(&p, &SeabedConfig::default(), &mut e);
        assert_eq!(e.len(), 30);
        assert!(e.iter().all(|&v| v == FORBIDDEN));
    }
}
