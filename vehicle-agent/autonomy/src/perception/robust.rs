//! Small robust statistics over one ping's samples, shared by the waterfall trackers: prefix sums
//! for window means, the centred 3-sample mean, a sliding minimum (erosion), median and MAD.
//!
//! Pure functions into caller-owned buffers (a ping stream runs without allocation); never any
//! state, IO or clock.

/// MAD to the standard deviation of a normal distribution (1 / Phi^-1(3/4)).
pub const MAD_TO_SIGMA: f64 = 1.4826;

/// `out[k]` = sum of `x[..k]`, so a window's sum is two lookups.
pub fn prefix_sums(x: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.reserve(x.len() + 1);
    out.push(0.0);
    let mut acc = 0.0;
    for &v in x {
        acc += v;
        out.push(acc);
    }
}

/// Sum of `x[a..b]` from its prefix sums (`a <= b <= len`).
pub fn window_sum(prefix: &[f64], a: usize, b: usize) -> f64 {
    prefix[b] - prefix[a]
}

/// Mean of `x[a..b]` from its prefix sums (`a < b <= len`); 0 for an empty window.
pub fn window_mean(prefix: &[f64], a: usize, b: usize) -> f64 {
    if b <= a {
        0.0
    } else {
        (prefix[b] - prefix[a]) / (b - a) as f64
    }
}

/// The centred 3-sample mean (a rope is about 3 samples wide at half height on SAM's sidescan);
/// the two end samples average what exists.
pub fn mean3(x: &[f64], out: &mut Vec<f64>) {
    out.clear();
    let n = x.len();
    if n < 3 {
        out.extend((0..n).map(|j| clipped_mean3(x, j)));
        return;
    }
    out.push(clipped_mean3(x, 0));
    out.extend(x.windows(3).map(|w| (w[0] + w[1] + w[2]) / 3.0));
    out.push(clipped_mean3(x, n - 1));
}

/// The mean of the samples of `x[j - 1..=j + 1]` that exist.
fn clipped_mean3(x: &[f64], j: usize) -> f64 {
    let (a, b) = (j.saturating_sub(1), (j + 2).min(x.len()));
    x[a..b].iter().sum::<f64>() / (b - a) as f64
}

/// Erosion: `out[j]` = min of `x` over the `width` samples starting `width / 2` before `j`
/// (clipped at the ends). A return narrower than `width` disappears; a wider one keeps its level.
///
/// A pass per offset in the window over all samples: the widths used are a few samples (6
/// removes a 3-sample rope), where these branch-free loops beat a monotonic queue.
pub fn sliding_min(x: &[f64], width: usize, out: &mut Vec<f64>) {
    out.clear();
    out.extend_from_slice(x);
    let n = x.len();
    let width = width.max(1);
    let before = width / 2;
    let after = width - before; // the window is [j - before, j + after)
    for o in 1..after.min(n) {
        for (v, &y) in out[..n - o].iter_mut().zip(&x[o..]) {
            *v = v.min(y);
        }
    }
    for o in 1..=before.min(n.saturating_sub(1)) {
        for (v, &y) in out[o..].iter_mut().zip(&x[..n - o]) {
            *v = v.min(y);
        }
    }
}

/// The median of `values`, reordering them; `None` when empty.
pub fn median_in_place(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// The median and the median absolute deviation of `values` (copied into `scratch`).
pub fn median_mad(values: &[f64], scratch: &mut Vec<f64>) -> Option<(f64, f64)> {
    scratch.clear();
    scratch.extend_from_slice(values);
    let m = median_in_place(scratch)?;
    scratch.iter_mut().for_each(|v| *v = (*v - m).abs());
    let mad = median_in_place(scratch)?;
    Some((m, mad))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_means_come_from_prefix_sums() {
        let mut p = Vec::new();
        prefix_sums(&[1.0, 2.0, 3.0, 4.0], &mut p);
        assert_eq!(p, vec![0.0, 1.0, 3.0, 6.0, 10.0]);
        assert_eq!(window_mean(&p, 1, 3), 2.5);
        assert_eq!(window_mean(&p, 2, 2), 0.0);
    }

    #[test]
    fn mean3_averages_neighbours_and_what_exists_at_the_ends() {
        let mut out = Vec::new();
        mean3(&[3.0, 0.0, 3.0, 6.0], &mut out);
        assert_eq!(out, vec![1.5, 2.0, 3.0, 4.5]);
    }

    #[test]
    fn sliding_min_equals_the_brute_force_minimum() {
        let x: Vec<f64> = (0..50).map(|i| ((i * 37 % 11) as f64).sin()).collect();
        let mut out = Vec::new();
        for width in [1usize, 2, 5, 6, 9] {
            sliding_min(&x, width, &mut out);
            for (j, &v) in out.iter().enumerate() {
                let lo = j.saturating_sub(width / 2);
                let hi = (j + width - width / 2).min(x.len());
                let m = x[lo..hi].iter().cloned().fold(f64::INFINITY, f64::min);
                assert_eq!(v, m, "width {width} at {j}");
            }
        }
    }

    #[test]
    fn erosion_removes_a_narrow_return_and_keeps_a_wide_one() {
        let mut x = vec![1.0; 40];
        x[10..13].iter_mut().for_each(|v| *v = 5.0); // 3 wide: a rope
        x[25..35].iter_mut().for_each(|v| *v = 4.0); // 10 wide: a buoy
        let mut out = Vec::new();
        sliding_min(&x, 6, &mut out);
        assert!(out[8..16].iter().all(|&v| v == 1.0));
        assert!(out[28..32].iter().all(|&v| v == 4.0));
    }

    #[test]
    fn median_and_mad_of_a_small_set() {
        let mut s = Vec::new();
        assert_eq!(
            median_mad(&[1.0, 2.0, 3.0, 4.0, 100.0], &mut s),
            Some((3.0, 1.0))
        );
        assert_eq!(median_mad(&[], &mut s), None);
    }
}
