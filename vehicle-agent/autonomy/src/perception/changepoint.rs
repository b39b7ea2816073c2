//! Window change-point detection with ruptures' `Window(model="l2")` semantics, in O(T) per signal.
//!
//! The discrepancy d(k) = c(s[k-t..k+t]) - c(s[k-t..k]) - c(s[k..k+t]) (c = sum of squared deviations
//! from the mean) equals (L - R)^2 / (2t) with L, R the sums of the t samples before and after k, so
//! one prefix sum gives the whole curve. ruptures evaluates the costs with numpy in floating point;
//! where two candidates are too close to rank from the fast curve, the exact numpy arithmetic
//! (pairwise summation) is replayed for just those candidates, so the index matches ruptures on
//! every input, ties and plateaus included. Must never allocate per candidate or do any IO.

use super::error::{check_finite, PerceptionError};

/// ruptures `Window`'s default `min_size`, which sets the peak-search order.
pub const RUPTURES_WINDOW_MIN_SIZE: usize = 2;
/// ruptures `Window`'s default `jump`.
pub const RUPTURES_DEFAULT_JUMP: usize = 5;
/// numpy's pairwise-summation block size (`PW_BLOCKSIZE` in numpy's loops_utils.h).
const NUMPY_PW_BLOCKSIZE: usize = 128;
/// Safety factor applied to the rounding-error bound before trusting the fast curve's ranking.
const BOUND_SAFETY: f64 = 2.0;

/// Index of the single change point ruptures' `Window(width, model="l2", jump).fit(signal)
/// .predict(n_bkps=1)[0]` returns, or `None` where ruptures returns `len` (no peak in the curve).
///
/// `width` is ruptures' full window 2t (odd widths are rounded down, as ruptures does).
pub fn window_changepoint(
    signal: &[f64],
    width: usize,
    jump: usize,
) -> Result<Option<usize>, PerceptionError> {
    ChangepointWorkspace::default().changepoint(signal, width, jump)
}

/// The first `n_bkps` breakpoints ruptures' Window would return (sorted, without the final `len`);
/// fewer when the curve has fewer peaks.
pub fn window_breakpoints(
    signal: &[f64],
    width: usize,
    jump: usize,
    n_bkps: usize,
) -> Result<Vec<usize>, PerceptionError> {
    ChangepointWorkspace::default().breakpoints(signal, width, jump, n_bkps)
}

/// The l2 cost of a segment exactly as ruptures' `CostL2.error` computes it with numpy:
/// `segment.var() * len`, numpy's pairwise summation included.
pub fn ruptures_l2_cost(segment: &[f64]) -> f64 {
    let mut scratch = Vec::with_capacity(segment.len());
    l2_cost_with(segment, &mut scratch)
}

/// Reusable buffers for change-point detection, so a detector running on a ping stream does not
/// allocate per ping.
#[derive(Debug, Default, Clone)]
pub struct ChangepointWorkspace {
    prefix: Vec<f64>,
    fast: Vec<f64>,
    exact: Vec<f64>,
    scratch: Vec<f64>,
    peaks: Vec<usize>,
    /// Highest fast score, its candidate, and the second highest (from the last `fast_scores`).
    best: (usize, f64, f64),
    /// Whether `fast` holds the last `fast_scores` run's scores (filled on demand).
    fast_ready: bool,
}

/// Validated parameters of one run.
#[derive(Debug, Clone, Copy)]
struct Plan {
    half: usize,
    jump: usize,
    first: usize,
    count: usize,
    order: usize,
}

fn plan(signal: &[f64], width: usize, jump: usize, n_bkps: usize) -> Result<Plan, PerceptionError> {
    if signal.is_empty() {
        return Err(PerceptionError::EmptySignal);
    }
    if jump == 0 {
        return Err(PerceptionError::ZeroJump);
    }
    let half = width / 2;
    if half == 0 {
        return Err(PerceptionError::WidthTooSmall { width });
    }
    let len = signal.len();
    // ruptures.utils.sanity_check(n_samples, n_bkps, jump, min_size)
    let needed = n_bkps * RUPTURES_WINDOW_MIN_SIZE.div_ceil(jump) * jump + RUPTURES_WINDOW_MIN_SIZE;
    if n_bkps > len / jump || needed > len {
        // A bad sample is the more useful report (the fast path checks them on its one pass).
        check_finite(signal)?;
        return Err(PerceptionError::SignalTooShort {
            len,
            n_bkps,
            jump,
            needed: needed.max(n_bkps * jump),
        });
    }
    // Candidates: multiples of jump in [half, len - half).
    let first = half.div_ceil(jump) * jump;
    let count = if len >= half && first < len - half {
        (len - half - first).div_ceil(jump)
    } else {
        0
    };
    let order = ((2 * half).max(2 * RUPTURES_WINDOW_MIN_SIZE) / (2 * jump)).max(1);
    Ok(Plan {
        half,
        jump,
        first,
        count,
        order,
    })
}

impl ChangepointWorkspace {
    /// As [`window_changepoint`], reusing this workspace's buffers.
    pub fn changepoint(
        &mut self,
        signal: &[f64],
        width: usize,
        jump: usize,
    ) -> Result<Option<usize>, PerceptionError> {
        let plan = plan(signal, width, jump, 1)?;
        let tol = self.fast_scores(signal, &plan)?;
        let m = plan.count;
        if m == 0 || plan.order >= m {
            // argrelmax(mode="wrap") compares a point with itself: no peak at all.
            return Ok(None);
        }
        // Fast path: a global maximum clear of every other candidate by more than the error bound
        // is the unique maximum of ruptures' curve too, hence its highest peak.
        let (best, best_v, second_v) = self.best;
        if best_v - second_v > 2.0 * tol {
            return Ok(Some(plan.first + best * plan.jump));
        }
        Ok(self.select(signal, &plan, tol, 1).first().copied())
    }

    /// The candidate of highest discrepancy (ties to the smallest index), `None` when the curve is
    /// zero everywhere. Unlike ruptures it needs no strict local peak, so exact plateaus in
    /// noiseless data still give an answer.
    pub fn argmax_discrepancy(
        &mut self,
        signal: &[f64],
        width: usize,
        jump: usize,
    ) -> Result<Option<usize>, PerceptionError> {
        let plan = plan(signal, width, jump, 1)?;
        self.fast_scores(signal, &plan)?;
        self.ensure_fast(&plan);
        let (mut best, mut best_v) = (None, 0.0);
        for (i, &v) in self.fast.iter().enumerate() {
            if v > best_v {
                best_v = v;
                best = Some(plan.first + i * plan.jump);
            }
        }
        Ok(best)
    }

    /// The candidate where the mean rises most from the `width / 2` samples before it to those
    /// after (ties to the smallest index), `None` when it never rises. ruptures' l2 score is
    /// symmetric; this tells a step up (the seabed's first return) from a step down (a shadow).
    pub fn strongest_rise(
        &mut self,
        signal: &[f64],
        width: usize,
        jump: usize,
    ) -> Result<Option<usize>, PerceptionError> {
        let plan = plan(signal, width, jump, 1)?;
        self.fast_scores(signal, &plan)?;
        let p = &self.prefix;
        let (mut best, mut best_v) = (None, 0.0);
        for i in 0..plan.count {
            let k = plan.first + i * plan.jump;
            let rise = (p[k + plan.half] - p[k]) - (p[k] - p[k - plan.half]);
            if rise > best_v {
                best_v = rise;
                best = Some(k);
            }
        }
        Ok(best)
    }

    /// As [`window_breakpoints`], reusing this workspace's buffers.
    pub fn breakpoints(
        &mut self,
        signal: &[f64],
        width: usize,
        jump: usize,
        n_bkps: usize,
    ) -> Result<Vec<usize>, PerceptionError> {
        let plan = plan(signal, width, jump, n_bkps.max(1))?;
        let tol = self.fast_scores(signal, &plan)?;
        if plan.count == 0 || plan.order >= plan.count {
            return Ok(Vec::new());
        }
        let mut bkps = self.select(signal, &plan, tol, n_bkps);
        bkps.sort_unstable();
        Ok(bkps)
    }

    /// Score every candidate (L-R)^2/(2t) and put the two highest in `best`; return a bound on
    /// |fast score - ruptures' score|. Checks the samples are finite on the way (one pass).
    fn fast_scores(&mut self, signal: &[f64], plan: &Plan) -> Result<f64, PerceptionError> {
        let (half, jump, first, m) = (plan.half, plan.jump, plan.first, plan.count);
        self.fast.clear();
        // The exact-score cache is filled lazily, only when two candidates need exact ranking.
        self.exact.clear();
        self.best = (0, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let n = signal.len();
        let (mut acc, mut abs_sum, mut abs_max) = (0.0, 0.0f64, 0.0f64);
        let (mut best, mut best_v, mut second_v) = (0usize, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let inv = 1.0 / (2 * half) as f64;
        if jump == 1 && m > 0 {
            // One pass: prefix sums, and each candidate's score as soon as the sum `half` samples
            // past it is known (candidate k = q - half when the prefix reaches q). The scores are
            // only stored if two candidates need ranking (`ensure_fast`).
            self.fast_ready = false;
            self.prefix.clear();
            self.prefix.resize(n + 1, 0.0);
            let p = &mut self.prefix[..];
            let w = 2 * half;
            for q in 1..w {
                let x = signal[q - 1];
                acc += x;
                abs_sum += x.abs();
                abs_max = if x.abs() > abs_max { x.abs() } else { abs_max };
                p[q] = acc;
            }
            for q in w..=n {
                let x = signal[q - 1];
                acc += x;
                abs_sum += x.abs();
                abs_max = if x.abs() > abs_max { x.abs() } else { abs_max };
                p[q] = acc;
                if q < n {
                    let (a, b) = (p[q - w], p[q - half]);
                    let d = (b - a) - (acc - b);
                    let v = d * d * inv;
                    if v > second_v {
                        if v > best_v {
                            second_v = best_v;
                            best_v = v;
                            best = q - w;
                        } else {
                            second_v = v;
                        }
                    }
                }
            }
            if !abs_sum.is_finite() {
                check_finite(signal)?;
            }
        } else {
            self.prefix.clear();
            self.prefix.reserve(n + 1);
            self.prefix.push(0.0);
            self.prefix.extend(signal.iter().map(|&x| {
                acc += x;
                abs_sum += x.abs();
                abs_max = abs_max.max(x.abs());
                acc
            }));
            if !abs_sum.is_finite() {
                // A NaN or infinity (or an overflowing sum, which the exact check lets through).
                check_finite(signal)?;
            }
            if m == 0 {
                return Ok(0.0);
            }
            let p = &self.prefix;
            self.fast.reserve(m);
            self.fast.extend((0..m).map(|i| {
                let k = first + i * jump;
                let d = (p[k] - p[k - half]) - (p[k + half] - p[k]);
                d * d * inv
            }));
            self.fast_ready = true;
            for (i, &v) in self.fast.iter().enumerate() {
                if v > second_v {
                    if v > best_v {
                        second_v = best_v;
                        best_v = v;
                        best = i;
                    } else {
                        second_v = v;
                    }
                }
            }
        }
        self.best = (best, best_v, second_v);
        // Scores are squares: the highest is the largest magnitude.
        let fmax = best_v.max(0.0);
        // Rounding-error bound (first order, generous): recursive prefix sums err by at most
        // len*u*sum|x| each; numpy's two-pass variance errs by about (w+5)*w*u*(2A)^2 per window.
        let u = f64::EPSILON / 2.0;
        let n = signal.len() as f64;
        let t = half as f64;
        let w = 2.0 * t;
        let delta_d = (4.0 * n + 8.0) * u * abs_sum * 1.01;
        let e_fast = (4.0 * t * abs_max + delta_d) * delta_d / w + 2.0 * u * fmax;
        let e_numpy = 8.0 * (w + 6.0) * (w + 6.0) * u * abs_max * abs_max;
        let tol = BOUND_SAFETY * (e_fast + e_numpy);
        Ok(if tol.is_finite() { tol } else { f64::INFINITY })
    }

    /// Store every candidate's fast score in `fast` (the fused pass only keeps the best two).
    fn ensure_fast(&mut self, plan: &Plan) {
        if self.fast_ready {
            return;
        }
        let (half, jump, first, m) = (plan.half, plan.jump, plan.first, plan.count);
        let p = &self.prefix;
        let inv = 1.0 / (2 * half) as f64;
        self.fast.clear();
        self.fast.extend((0..m).map(|i| {
            let k = first + i * jump;
            let d = (p[k] - p[k - half]) - (p[k + half] - p[k]);
            d * d * inv
        }));
        self.fast_ready = true;
    }

    /// ruptures' score of candidate `i`, replaying numpy's arithmetic (cached).
    fn exact(&mut self, signal: &[f64], plan: &Plan, i: usize) -> f64 {
        if self.exact.len() != plan.count {
            self.exact.clear();
            self.exact.resize(plan.count, f64::NAN);
        }
        let cached = self.exact[i];
        if !cached.is_nan() {
            return cached;
        }
        let k = plan.first + i * plan.jump;
        let (a, b) = (k - plan.half, k + plan.half);
        let full = l2_cost_with(&signal[a..b], &mut self.scratch);
        let left = l2_cost_with(&signal[a..k], &mut self.scratch);
        let right = l2_cost_with(&signal[k..b], &mut self.scratch);
        let v = full - (left + right);
        self.exact[i] = v;
        v
    }

    /// Whether ruptures' score of `i` is strictly greater than that of `j`.
    fn greater(&mut self, signal: &[f64], plan: &Plan, tol: f64, i: usize, j: usize) -> bool {
        let diff = self.fast[i] - self.fast[j];
        if diff > 2.0 * tol {
            true
        } else if -diff >= 2.0 * tol {
            false
        } else {
            self.exact(signal, plan, i) > self.exact(signal, plan, j)
        }
    }

    /// scipy `argrelmax(score, order, mode="wrap")`, then ruptures' pick of the highest peaks
    /// (ties to the larger index), `n_bkps` of them.
    fn select(&mut self, signal: &[f64], plan: &Plan, tol: f64, n_bkps: usize) -> Vec<usize> {
        let m = plan.count;
        self.ensure_fast(plan);
        self.peaks.clear();
        if m == 0 {
            return Vec::new();
        }
        for i in 0..m {
            let mut is_peak = true;
            for s in 1..=plan.order {
                let plus = (i + s) % m;
                let minus = (i + m - (s % m)) % m;
                if !self.greater(signal, plan, tol, i, plus)
                    || !self.greater(signal, plan, tol, i, minus)
                {
                    is_peak = false;
                    break;
                }
            }
            if is_peak {
                self.peaks.push(i);
            }
        }
        let mut peaks = std::mem::take(&mut self.peaks);
        let mut chosen = Vec::with_capacity(n_bkps);
        while chosen.len() < n_bkps && !peaks.is_empty() {
            let mut best_pos = 0;
            for pos in 1..peaks.len() {
                let (a, b) = (peaks[pos], peaks[best_pos]);
                let better = self.greater(signal, plan, tol, a, b)
                    || (!self.greater(signal, plan, tol, b, a) && a > b);
                if better {
                    best_pos = pos;
                }
            }
            chosen.push(plan.first + peaks.swap_remove(best_pos) * plan.jump);
        }
        peaks.clear();
        self.peaks = peaks;
        chosen
    }
}

/// numpy's pairwise summation of a contiguous float64 array (`DOUBLE_pairwise_sum`).
fn numpy_pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        let mut res = -0.0;
        for &v in a {
            res += v;
        }
        res
    } else if n <= NUMPY_PW_BLOCKSIZE {
        let mut r = [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]];
        let mut i = 8;
        while i < n - n % 8 {
            for (j, rj) in r.iter_mut().enumerate() {
                *rj += a[i + j];
            }
            i += 8;
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        while i < n {
            res += a[i];
            i += 1;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        numpy_pairwise_sum(&a[..n2]) + numpy_pairwise_sum(&a[n2..])
    }
}

/// `segment.var() * len` as numpy evaluates it (sum, divide, subtract, square, sum, divide).
fn l2_cost_with(segment: &[f64], scratch: &mut Vec<f64>) -> f64 {
    let n = segment.len() as f64;
    let mean = (0.0 + numpy_pairwise_sum(segment)) / n;
    scratch.clear();
    scratch.extend(segment.iter().map(|&x| {
        let d = x - mean;
        d * d
    }));
    ((0.0 + numpy_pairwise_sum(scratch)) / n) * n
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The definition, evaluated the slow way: every candidate's exact numpy score, then the peak
    /// search. The fast path must agree with it everywhere.
    fn reference(signal: &[f64], width: usize, jump: usize, n_bkps: usize) -> Vec<usize> {
        let p = plan(signal, width, jump, n_bkps).unwrap();
        let mut ws = ChangepointWorkspace::default();
        ws.fast_scores(signal, &p).unwrap();
        let scores: Vec<f64> = (0..p.count).map(|i| ws.exact(signal, &p, i)).collect();
        let m = scores.len();
        let mut peaks: Vec<(f64, usize)> = Vec::new();
        for i in 0..m {
            let ok = (1..=p.order).all(|s| {
                scores[i] > scores[(i + s) % m] && scores[i] > scores[(i + m - s % m) % m]
            });
            if ok {
                peaks.push((scores[i], p.first + i * p.jump));
            }
        }
        peaks.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let mut out: Vec<usize> = peaks.iter().rev().take(n_bkps).map(|x| x.1).collect();
        out.sort_unstable();
        out
    }

    #[test]
    fn a_clean_step_is_found_at_its_edge() {
        let mut s = vec![0.0; 50];
        s.extend(vec![5.0; 50]);
        assert_eq!(window_changepoint(&s, 10, 1).unwrap(), Some(50));
    }

    #[test]
    fn strongest_rise_prefers_a_step_up_to_a_larger_step_down() {
        // Up by 1 at 40, down by 2 at 80: ruptures' symmetric score prefers the fall.
        let mut s = vec![0.0; 40];
        s.extend(vec![1.0; 40]);
        s.extend(vec![-1.0; 40]);
        let mut ws = ChangepointWorkspace::default();
        assert_eq!(ws.strongest_rise(&s, 20, 1).unwrap(), Some(40));
        assert_eq!(window_changepoint(&s, 20, 1).unwrap(), Some(80));
        let falling: Vec<f64> = (0..50).map(|i| -(i as f64)).collect();
        assert_eq!(ws.strongest_rise(&falling, 10, 1).unwrap(), None);
    }

    #[test]
    fn a_constant_signal_has_no_change_point() {
        assert_eq!(window_changepoint(&[3.0; 40], 8, 1).unwrap(), None);
        assert_eq!(window_changepoint(&[0.0; 40], 8, 1).unwrap(), None);
    }

    #[test]
    fn fast_path_agrees_with_the_slow_definition() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for trial in 0..400 {
            let n = rng.random_range(4..300);
            let kind = trial % 4;
            let s: Vec<f64> = (0..n)
                .map(|i| match kind {
                    0 => rng.random::<f64>(),
                    1 => (rng.random_range(0..4) as f64) * 0.1,
                    2 => {
                        if i % 7 == 0 {
                            1.0
                        } else {
                            0.0
                        }
                    }
                    _ => {
                        if i > n / 2 {
                            0.3
                        } else {
                            0.1
                        }
                    }
                })
                .collect();
            let width = rng.random_range(2..40);
            let jump = rng.random_range(1..6);
            let (Ok(one), Ok(two)) = (
                window_changepoint(&s, width, jump),
                window_breakpoints(&s, width, jump, 2),
            ) else {
                continue;
            };
            assert_eq!(
                one.map(|k| vec![k]).unwrap_or_default(),
                reference(&s, width, jump, 1),
                "trial {trial}"
            );
            assert_eq!(two, reference(&s, width, jump, 2), "trial {trial}");
        }
    }

    #[test]
    fn bad_inputs_are_errors_not_panics() {
        assert_eq!(
            window_changepoint(&[], 4, 1),
            Err(PerceptionError::EmptySignal)
        );
        assert_eq!(
            window_changepoint(&[1.0; 10], 1, 1),
            Err(PerceptionError::WidthTooSmall { width: 1 })
        );
        assert_eq!(
            window_changepoint(&[1.0; 10], 4, 0),
            Err(PerceptionError::ZeroJump)
        );
        assert!(matches!(
            window_changepoint(&[1.0, f64::NAN, 2.0, 3.0], 2, 1),
            Err(PerceptionError::NonFiniteSample { index: 1, .. })
        ));
        assert!(matches!(
            window_changepoint(&[1.0; 3], 2, 1),
            Err(PerceptionError::SignalTooShort { .. })
        ));
        // Shorter than the window: ruptures finds no candidate and returns len.
        assert_eq!(window_changepoint(&[1.0, 2.0, 3.0, 4.0], 10, 1), Ok(None));
    }

    #[test]
    fn numpy_cost_of_a_small_segment_matches_hand_arithmetic() {
        assert_eq!(ruptures_l2_cost(&[1.0, 2.0, 3.0]), 2.0);
        assert_eq!(ruptures_l2_cost(&[4.0]), 0.0);
    }
}
