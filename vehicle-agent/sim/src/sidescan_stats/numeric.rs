//! The small numerical tools the waterfall statistics are built from: moments, percentiles as
//! numpy computes them, Pearson correlation, the gamma shape by maximum likelihood.
//!
//! Pure functions on slices; never reads or writes anything else.

use serde::Serialize;

/// Median and the 10th and 90th percentiles of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Spread {
    pub median: f64,
    pub p10: f64,
    pub p90: f64,
}

impl Spread {
    /// The spread of `values` (reordered in place); all zero when empty.
    pub fn of(values: &mut [f64]) -> Spread {
        sort(values);
        Spread {
            median: percentile_sorted(values, 50.0),
            p10: percentile_sorted(values, 10.0),
            p90: percentile_sorted(values, 90.0),
        }
    }
}

/// Sort ascending (NaN last).
pub fn sort(values: &mut [f64]) {
    values.sort_unstable_by(|a, b| a.total_cmp(b));
}

/// The `q`-th percentile of sorted values with numpy's default (linear) interpolation; 0 if empty.
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => 0.0,
        1 => sorted[0],
        n => {
            let pos = (q / 100.0).clamp(0.0, 1.0) * (n - 1) as f64;
            let lo = pos.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            let frac = pos - lo as f64;
            sorted[lo] + frac * (sorted[hi] - sorted[lo])
        }
    }
}

/// Median of `values` (reordered in place); 0 if empty.
pub fn median(values: &mut [f64]) -> f64 {
    sort(values);
    percentile_sorted(values, 50.0)
}

/// Arithmetic mean; 0 if empty.
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// Mean of f32 values, accumulated in f64; 0 if empty.
pub fn mean32(values: &[f32]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().map(|v| *v as f64).sum::<f64>() / values.len() as f64
    }
}

/// Population standard deviation; 0 if empty.
pub fn std(values: &[f64]) -> f64 {
    let m = mean(values);
    (values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / values.len().max(1) as f64).sqrt()
}

/// Sample skewness without bias correction (m3 / m2^1.5, as scipy.stats.skew).
pub fn skewness(values: &[f64]) -> f64 {
    let m = mean(values);
    let n = values.len().max(1) as f64;
    let m2 = values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
    let m3 = values.iter().map(|v| (v - m).powi(3)).sum::<f64>() / n;
    if m2 > 0.0 {
        m3 / m2.powf(1.5)
    } else {
        0.0
    }
}

/// Pearson correlation of pairs, accumulated one pair at a time.
#[derive(Debug, Clone, Copy, Default)]
pub struct Pearson {
    n: f64,
    sx: f64,
    sy: f64,
    sxx: f64,
    syy: f64,
    sxy: f64,
}

impl Pearson {
    pub fn add(&mut self, x: f64, y: f64) {
        self.n += 1.0;
        self.sx += x;
        self.sy += y;
        self.sxx += x * x;
        self.syy += y * y;
        self.sxy += x * y;
    }

    /// The correlation coefficient; 0 with fewer than two pairs or no variance.
    pub fn value(&self) -> f64 {
        if self.n < 2.0 {
            return 0.0;
        }
        let cov = self.sxy - self.sx * self.sy / self.n;
        let vx = self.sxx - self.sx * self.sx / self.n;
        let vy = self.syy - self.sy * self.sy / self.n;
        if vx > 0.0 && vy > 0.0 {
            cov / (vx * vy).sqrt()
        } else {
            0.0
        }
    }
}

/// Shape of the gamma distribution (location 0) fitted by maximum likelihood to the positive
/// values, as scipy.stats.gamma.fit(v, floc=0): solves ln k - digamma(k) = ln mean - mean ln.
pub fn gamma_shape(values: &[f64]) -> Option<f64> {
    let positive: Vec<f64> = values.iter().copied().filter(|v| *v > 0.0).collect();
    if positive.len() < 2 {
        return None;
    }
    let m = mean(&positive);
    let mean_ln = positive.iter().map(|v| v.ln()).sum::<f64>() / positive.len() as f64;
    let s = m.ln() - mean_ln;
    if s <= 0.0 || !s.is_finite() {
        return None;
    }
    // Minka's starting point, then Newton on f(k) = ln k - digamma(k) - s.
    let mut k = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    for _ in 0..50 {
        let f = k.ln() - digamma(k) - s;
        let df = 1.0 / k - trigamma(k);
        let next = k - f / df;
        let next = if next > 0.0 { next } else { k / 2.0 };
        if (next - k).abs() < 1e-10 * k {
            return Some(next);
        }
        k = next;
    }
    Some(k)
}

/// The digamma function for x > 0 (recurrence to x >= 6, then the asymptotic series).
fn digamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 6.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let f = 1.0 / (x * x);
    acc + x.ln() - 0.5 / x - f * (1.0 / 12.0 - f * (1.0 / 120.0 - f * (1.0 / 252.0)))
}

/// The trigamma function for x > 0.
fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 6.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let f = 1.0 / (x * x);
    acc + 1.0 / x + f / 2.0 + f / x * (1.0 / 6.0 - f * (1.0 / 30.0 - f / 42.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_as_numpy() {
        let mut v = vec![4.0, 1.0, 3.0, 2.0];
        sort(&mut v);
        assert_eq!(percentile_sorted(&v, 50.0), 2.5);
        assert!((percentile_sorted(&v, 10.0) - 1.3).abs() < 1e-12);
        assert_eq!(percentile_sorted(&v, 100.0), 4.0);
        assert_eq!(percentile_sorted(&[], 50.0), 0.0);
    }

    #[test]
    fn pearson_of_a_line_is_one_and_of_its_mirror_minus_one() {
        let (mut up, mut down) = (Pearson::default(), Pearson::default());
        for i in 0..10 {
            up.add(i as f64, 2.0 * i as f64 + 1.0);
            down.add(i as f64, -(i as f64));
        }
        assert!((up.value() - 1.0).abs() < 1e-12);
        assert!((down.value() + 1.0).abs() < 1e-12);
        assert_eq!(Pearson::default().value(), 0.0);
    }

    #[test]
    fn gamma_shape_recovers_a_known_shape() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Gamma};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for shape in [2.0, 15.0, 30.0] {
            let g = Gamma::new(shape, 2.0).unwrap();
            let v: Vec<f64> = (0..200_000).map(|_| g.sample(&mut rng)).collect();
            let k = gamma_shape(&v).unwrap();
            assert!((k / shape - 1.0).abs() < 0.03, "{shape}: {k}");
        }
        assert!(gamma_shape(&[1.0]).is_none());
        assert!(gamma_shape(&[2.0, 2.0, 2.0]).is_none());
    }

    #[test]
    fn skewness_of_a_symmetric_sample_is_zero() {
        assert!(skewness(&[1.0, 2.0, 3.0, 4.0, 5.0]).abs() < 1e-12);
        assert!(skewness(&[0.0, 0.0, 0.0, 10.0]) > 1.0);
    }
}
