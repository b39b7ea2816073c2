//! Levels along the ping and from ping to ping: the transmit ring-down near nadir (the mean of
//! the first 60 samples over every ping) and each ping's mean level (its steps from ping to ping,
//! its ratio to the running median, weak and bright runs, port over starboard).
//!
//! As `tests/peers/sidescan_stats.py` measures them; pure functions of the images.

use serde::Serialize;

use super::image::SideImage;
use super::numeric::{median, percentile_sorted, sort, std, Spread};

/// Samples of the ring-down profile.
pub const RING_DOWN_SAMPLES: usize = 60;
/// A ping's level is the mean of its samples from here on (past the ring-down).
pub const LEVEL_FROM: usize = 45;
/// Half-width of the running median a ping's level is compared with, pings.
const RUNNING_HALF: usize = 50;
/// A ping is weak below this ratio to its running median, bright above the other.
pub const WEAK_RATIO: f64 = 0.9;
pub const BRIGHT_RATIO: f64 = 1.1;

/// One side's ring-down.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RingDown {
    /// Mean of samples 0, 2, ..., 58 over every ping.
    pub mean_samples_0_59_every_2: Vec<f64>,
    pub first_below_2x_water: Option<usize>,
    pub first_below_1_2x_water: Option<usize>,
    pub sample_0_over_water: f64,
    pub sample_8_over_water: f64,
    pub sample_20_over_water: f64,
    pub sample_40_over_water: f64,
}

/// The ring-down of one side, against its water column's mean level.
pub fn ring_down(img: &SideImage, water_level: f64) -> RingDown {
    let k = RING_DOWN_SAMPLES.min(img.samples());
    let mut mean = vec![0.0f64; k];
    for p in 0..img.pings() {
        for (m, v) in mean.iter_mut().zip(img.row(p)) {
            *m += *v as f64;
        }
    }
    mean.iter_mut()
        .for_each(|m| *m /= img.pings().max(1) as f64);
    let over = |i: usize| mean.get(i).map_or(0.0, |m| m / water_level);
    RingDown {
        mean_samples_0_59_every_2: mean.iter().step_by(2).copied().collect(),
        first_below_2x_water: (0..k).find(|&i| mean[i] < 2.0 * water_level),
        first_below_1_2x_water: (0..k).find(|&i| mean[i] < 1.2 * water_level),
        sample_0_over_water: over(0),
        sample_8_over_water: over(8),
        sample_20_over_water: over(20),
        sample_40_over_water: over(40),
    }
}

/// A run of consecutive weak or bright pings: first, last, and the extreme ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LevelRun {
    pub first: usize,
    pub last: usize,
    pub extreme: f64,
}

/// Ping-to-ping level of both sides together.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Gain {
    pub pings: usize,
    pub ping_mean_level_median: f64,
    pub ping_mean_level_p05: f64,
    pub ping_mean_level_p95: f64,
    pub ping_to_ping_log_step_std: f64,
    pub ping_to_ping_step_abs_median_pct: f64,
    pub ping_to_ping_step_over_5pct_share: f64,
    pub ratio_to_running_median_p01: f64,
    pub ratio_to_running_median_p99: f64,
    pub weak_runs_below_0_9: Vec<LevelRun>,
    pub bright_runs_above_1_1: Vec<LevelRun>,
    /// Share of pings in weak or in bright runs.
    pub weak_share: f64,
    pub bright_share: f64,
    /// Pings whose level is under a tenth of their running median (a missing ping).
    pub missing: usize,
    pub port_over_starboard_level: Spread,
}

/// The gain figures; `same_run(p)` says whether pings p and p + 1 are consecutive pings of one
/// pass (steps across passes are not counted).
pub fn gain(port: &SideImage, starboard: &SideImage, same_run: impl Fn(usize) -> bool) -> Gain {
    let n = port.pings().min(starboard.pings());
    let side_level = |img: &SideImage, p: usize| {
        let row = &img.row(p)[LEVEL_FROM.min(img.samples())..];
        (row.iter().map(|v| *v as f64).sum::<f64>(), row.len())
    };
    let (mut level, mut ratio_ps) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for p in 0..n {
        let ((sp, np), (ss, ns)) = (side_level(port, p), side_level(starboard, p));
        level.push((sp + ss) / (np + ns).max(1) as f64);
        let (lp, ls) = (sp / np.max(1) as f64, ss / ns.max(1) as f64);
        if ls > 0.0 {
            ratio_ps.push(lp / ls);
        }
    }
    let steps: Vec<f64> = (1..n)
        .filter(|&p| same_run(p - 1))
        .map(|p| level[p].max(1.0).ln() - level[p - 1].max(1.0).ln())
        .collect();
    let rel: Vec<f64> = (0..n)
        .map(|i| {
            let mut window =
                level[i.saturating_sub(RUNNING_HALF)..(i + RUNNING_HALF + 1).min(n)].to_vec();
            level[i] / median(&mut window).max(1.0)
        })
        .collect();
    let runs = |pred: &dyn Fn(f64) -> bool| {
        let mut out: Vec<LevelRun> = Vec::new();
        for (i, r) in rel.iter().enumerate() {
            if !pred(*r) {
                continue;
            }
            match out.last_mut() {
                Some(run) if run.last + 1 == i => {
                    run.last = i;
                    run.extreme = if *r < 1.0 {
                        run.extreme.min(*r)
                    } else {
                        run.extreme.max(*r)
                    };
                }
                _ => out.push(LevelRun {
                    first: i,
                    last: i,
                    extreme: *r,
                }),
            }
        }
        out
    };
    let weak = runs(&|r| r < WEAK_RATIO);
    let bright = runs(&|r| r > BRIGHT_RATIO);
    let share = |runs: &[LevelRun]| {
        runs.iter().map(|r| r.last - r.first + 1).sum::<usize>() as f64 / n.max(1) as f64
    };
    let mut sorted_level = level.clone();
    sort(&mut sorted_level);
    let mut sorted_rel = rel.clone();
    sort(&mut sorted_rel);
    let mut abs_pct: Vec<f64> = steps.iter().map(|s| 100.0 * s.exp_m1().abs()).collect();
    Gain {
        pings: n,
        ping_mean_level_median: percentile_sorted(&sorted_level, 50.0),
        ping_mean_level_p05: percentile_sorted(&sorted_level, 5.0),
        ping_mean_level_p95: percentile_sorted(&sorted_level, 95.0),
        ping_to_ping_log_step_std: std(&steps),
        ping_to_ping_step_over_5pct_share: abs_pct.iter().filter(|v| **v > 5.0).count() as f64
            / abs_pct.len().max(1) as f64,
        ping_to_ping_step_abs_median_pct: median(&mut abs_pct),
        ratio_to_running_median_p01: percentile_sorted(&sorted_rel, 1.0),
        ratio_to_running_median_p99: percentile_sorted(&sorted_rel, 99.0),
        weak_share: share(&weak),
        bright_share: share(&bright),
        missing: rel.iter().filter(|r| **r < 0.1).count(),
        weak_runs_below_0_9: weak,
        bright_runs_above_1_1: bright,
        port_over_starboard_level: Spread::of(&mut ratio_ps),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bright_run_and_a_missing_ping_are_found() {
        let (n, w) = (300, 200);
        let mut data = vec![40.0f32; n * w];
        for p in 100..110 {
            data[p * w..(p + 1) * w].iter_mut().for_each(|v| *v = 53.0);
        }
        data[200 * w..201 * w].iter_mut().for_each(|v| *v = 0.0);
        let img = SideImage::new(n, w, data).unwrap();
        let g = gain(&img, &img, |_| true);
        assert_eq!(g.bright_runs_above_1_1.len(), 1);
        assert_eq!(
            (
                g.bright_runs_above_1_1[0].first,
                g.bright_runs_above_1_1[0].last
            ),
            (100, 109)
        );
        assert_eq!(g.missing, 1);
        assert_eq!(g.weak_runs_below_0_9.len(), 1);
        assert!((g.port_over_starboard_level.median - 1.0).abs() < 1e-12);
        assert_eq!(g.ping_to_ping_step_abs_median_pct, 0.0);
    }

    #[test]
    fn the_ring_down_is_measured_against_the_water() {
        let (n, w) = (10, 100);
        let data: Vec<f32> = (0..n * w)
            .map(|k| if k % w == 0 { 200.0 } else { 40.0 })
            .collect();
        let img = SideImage::new(n, w, data).unwrap();
        let r = ring_down(&img, 40.0);
        assert_eq!(r.sample_0_over_water, 5.0);
        assert_eq!(r.first_below_2x_water, Some(1));
        assert_eq!(r.first_below_1_2x_water, Some(1));
    }
}
