//! The seabed's first return: traced through a waterfall (the path that maximises the rise from
//! the 15 samples before an index to the 40 after it, moving at most 4 samples a ping), kept where
//! the rise is clear, and its edge measured (aligned mean profile, 10-90 % rise, contrast).
//!
//! The same tracer as `tests/peers/sss_data.py` (`seabed_trace`, `seabed_reference`); it never
//! uses where the seabed truly is, so real and simulated pings are traced alike.

use serde::Serialize;

use super::image::{box_smooth, SideImage};
use super::numeric::{mean32, Spread};

/// First index the trace may take (the ring-down before it).
const TRACE_FROM: usize = 40;
/// One past the last index the trace may take, for 1000-sample pings; shorter pings stop
/// `TRACE_AFTER` earlier.
const TRACE_TO: usize = 950;
/// Samples before and after an index whose means the rise compares.
const TRACE_BEFORE: usize = 15;
const TRACE_AFTER: usize = 40;
/// Most the trace moves from one ping to the next, samples.
const TRACE_STEP: usize = 4;
/// A traced index counts as the seabed only if the 40 samples after it are this much brighter
/// than the 15 before (sss_data.SEABED_MIN_RISE).
pub const SEABED_MIN_RISE: f64 = 1.3;

/// The traced first return of every ping of one run of consecutive pings (see the module).
pub fn trace(img: &SideImage) -> Vec<usize> {
    let (n, w) = (img.pings(), img.samples());
    let hi = TRACE_TO.min(w.saturating_sub(TRACE_AFTER));
    if n == 0 || hi <= TRACE_FROM {
        return vec![0; n];
    }
    let sm = box_smooth(img, 3, 5);
    let m = hi - TRACE_FROM;
    let mut edge = vec![0.0f64; n * m];
    let mut prefix = vec![0.0f64; w + 1];
    for p in 0..n {
        for s in 0..w {
            prefix[s + 1] = prefix[s] + sm[p * w + s];
        }
        for j in 0..m {
            let s = TRACE_FROM + j;
            let after = (prefix[s + TRACE_AFTER] - prefix[s]) / TRACE_AFTER as f64;
            let before = (prefix[s] - prefix[s - TRACE_BEFORE]) / TRACE_BEFORE as f64;
            edge[p * m + j] = after - before;
        }
    }
    // Dynamic programming over pings; ties go to the most negative move, as the peer's loop.
    let mut score: Vec<f64> = edge[..m].to_vec();
    let mut back = vec![0u32; n * m];
    let mut next = vec![0.0f64; m];
    let step = TRACE_STEP as isize;
    for k in 1..n {
        for j in 0..m {
            let mut best = f64::NEG_INFINITY;
            let mut arg = j;
            for d in -step..=step {
                let from = j as isize - d;
                if from < 0 || from >= m as isize {
                    continue;
                }
                let v = score[from as usize];
                if v > best {
                    best = v;
                    arg = from as usize;
                }
            }
            next[j] = best + edge[k * m + j];
            back[k * m + j] = arg as u32;
        }
        std::mem::swap(&mut score, &mut next);
    }
    let mut j = score
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |acc, (i, v)| {
            if *v > acc.1 {
                (i, *v)
            } else {
                acc
            }
        })
        .0;
    let mut path = vec![0usize; n];
    path[n - 1] = j;
    for k in (1..n).rev() {
        j = back[k * m + j] as usize;
        path[k - 1] = j;
    }
    path.iter().map(|j| j + TRACE_FROM).collect()
}

/// The seabed reference of one side: the traced index where its rise is clear and the ping is
/// not in an excluded stretch (first..=last), else `None`.
pub fn reference(
    img: &SideImage,
    path: &[usize],
    excluded: &[(usize, usize)],
) -> Vec<Option<usize>> {
    path.iter()
        .enumerate()
        .map(|(p, &s)| {
            let row = img.row(p);
            if s < TRACE_BEFORE || s + TRACE_AFTER > row.len() {
                return None;
            }
            let rise =
                mean32(&row[s..s + TRACE_AFTER]) / mean32(&row[s - TRACE_BEFORE..s]).max(1.0);
            let out = excluded.iter().any(|(a, b)| (*a..=*b).contains(&p));
            (rise >= SEABED_MIN_RISE && !out).then_some(s)
        })
        .collect()
}

/// The first return's figures on one side (pings with a reference at least 60 samples out and
/// 80 samples before the end).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct FirstReturn {
    pub pings: usize,
    /// 10-90 % rise of the aligned mean profile, samples (a lower bound: the alignment is on the
    /// edge).
    pub mean_profile_rise_10_90_samples: Option<usize>,
    pub mean_water_level: f64,
    pub mean_seabed_level: f64,
    pub mean_profile_seabed_over_water: f64,
    /// The aligned mean profile every 5 samples from 30 before the reference to 55 after.
    pub mean_profile_every_5_samples_from_minus_30: Vec<f64>,
    /// 10-90 % rise of the mean profile of 9 consecutive aligned pings.
    pub rise_10_90_samples_9_ping_groups: Spread,
    /// Per ping: mean of reference+5..+45 over mean of reference-40..-10.
    pub per_ping_seabed_over_water: Spread,
}

/// Profile samples before the reference.
const PROFILE_BEFORE: usize = 60;
/// Profile samples from the reference on.
const PROFILE_AFTER: usize = 80;

/// The first return's figures from the reference (see [`FirstReturn`]); `runs` holds the first
/// ping of each run of consecutive pings (a 9-ping group never spans two).
pub fn first_return(img: &SideImage, reference: &[Option<usize>], runs: &[usize]) -> FirstReturn {
    let w = img.samples();
    let rows: Vec<(usize, usize)> = reference
        .iter()
        .enumerate()
        .filter_map(|(p, r)| r.map(|s| (p, s)))
        .filter(|(_, s)| *s >= PROFILE_BEFORE && s + PROFILE_AFTER <= w)
        .collect();
    let len = PROFILE_BEFORE + PROFILE_AFTER;
    let profile = |p: usize, s: usize| &img.row(p)[s - PROFILE_BEFORE..s + PROFILE_AFTER];
    if rows.is_empty() {
        return FirstReturn::default();
    }
    let mut mean = vec![0.0f64; len];
    for &(p, s) in &rows {
        for (m, v) in mean.iter_mut().zip(profile(p, s)) {
            *m += *v as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= rows.len() as f64);
    let levels = |prof: &[f64]| {
        let water = prof[20..50].iter().sum::<f64>() / 30.0;
        let bed = prof[65..105].iter().sum::<f64>() / 40.0;
        (water, bed)
    };
    let (water, bed) = levels(&mean);
    let mean_rise = rise(&mean, water, bed);
    let mut contrast: Vec<f64> = rows
        .iter()
        .filter_map(|&(p, s)| {
            let row: Vec<f64> = profile(p, s).iter().map(|v| *v as f64).collect();
            let (w0, b0) = levels(&row);
            (w0 > 0.0).then(|| b0 / w0)
        })
        .collect();
    let run_of = |p: usize| runs.partition_point(|r| *r <= p);
    let mut groups = Vec::new();
    let mut g = 0;
    while g + 8 < rows.len() {
        let (first, last) = (rows[g].0, rows[g + 8].0);
        if last - first == 8 && run_of(first) == run_of(last) {
            let mut m = vec![0.0f64; len];
            for &(p, s) in &rows[g..g + 9] {
                for (acc, v) in m.iter_mut().zip(profile(p, s)) {
                    *acc += *v as f64 / 9.0;
                }
            }
            let (w0, b0) = levels(&m);
            if b0 > w0 * 1.2 {
                if let Some(x) = rise(&m, w0, b0) {
                    groups.push(x as f64);
                }
            }
        }
        g += 9;
    }
    FirstReturn {
        pings: rows.len(),
        mean_profile_rise_10_90_samples: mean_rise,
        mean_water_level: water,
        mean_seabed_level: bed,
        mean_profile_seabed_over_water: bed / water,
        mean_profile_every_5_samples_from_minus_30: mean[30..120]
            .iter()
            .step_by(5)
            .copied()
            .collect(),
        rise_10_90_samples_9_ping_groups: Spread::of(&mut groups),
        per_ping_seabed_over_water: Spread::of(&mut contrast),
    }
}

/// Samples from the first index at 10 % of the way from `water` to `bed` to the first at 90 %,
/// searched over profile indices 40..100.
fn rise(profile: &[f64], water: f64, bed: f64) -> Option<usize> {
    let (lo, hi) = (water + 0.1 * (bed - water), water + 0.9 * (bed - water));
    let i10 = (40..100).find(|&i| profile[i] >= lo)?;
    let i90 = (40..100).find(|&i| profile[i] >= hi)?;
    Some(i90.saturating_sub(i10))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A waterfall with a dark water column and a bright seabed from `edge(p)` on.
    fn steps(pings: usize, edge: impl Fn(usize) -> usize) -> SideImage {
        let mut data = Vec::new();
        for p in 0..pings {
            for s in 0..1000 {
                let speckle = ((p * 31 + s * 17) % 7) as f32;
                data.push(if s >= edge(p) { 80.0 } else { 40.0 } + speckle);
            }
        }
        SideImage::new(pings, 1000, data).unwrap()
    }

    #[test]
    fn the_trace_follows_a_moving_edge_within_its_step() {
        let img = steps(60, |p| 300 + p * 2);
        let path = trace(&img);
        for (p, s) in path.iter().enumerate() {
            assert!(s.abs_diff(300 + p * 2) <= 2, "ping {p}: {s}");
        }
        let r = reference(&img, &path, &[(10, 19)]);
        assert!(r[..10].iter().all(|v| v.is_some()) && r[10..20].iter().all(|v| v.is_none()));
    }

    #[test]
    fn a_sharp_edge_rises_in_a_sample_and_has_its_contrast() {
        let img = steps(45, |_| 400);
        let r = reference(&img, &trace(&img), &[]);
        let f = first_return(&img, &r, &[0]);
        assert_eq!(f.pings, 45);
        assert!(f.mean_profile_rise_10_90_samples.unwrap() <= 1);
        assert!((f.per_ping_seabed_over_water.median - 83.0 / 43.0).abs() < 0.05);
        assert_eq!(f.rise_10_90_samples_9_ping_groups.median, 0.0);
    }
}
