//! Accuracy measures for evaluating perception offline (benchmarks, cross-checks, the harness).
//!
//! Pure functions of estimates and a truth the caller supplies; the vehicle's own code must never
//! call these with simulator truth at run time.

use std::collections::HashMap;

/// Adjusted Rand index of two labelings of the same items (1 = identical partitions).
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> f64 {
    let n = a.len().min(b.len());
    if n < 2 {
        return 1.0;
    }
    let mut table: HashMap<(usize, usize), u64> = HashMap::new();
    let mut ra: HashMap<usize, u64> = HashMap::new();
    let mut rb: HashMap<usize, u64> = HashMap::new();
    for i in 0..n {
        *table.entry((a[i], b[i])).or_default() += 1;
        *ra.entry(a[i]).or_default() += 1;
        *rb.entry(b[i]).or_default() += 1;
    }
    let c2 = |x: u64| (x * x.saturating_sub(1) / 2) as f64;
    let index: f64 = table.values().map(|&v| c2(v)).sum();
    let sa: f64 = ra.values().map(|&v| c2(v)).sum();
    let sb: f64 = rb.values().map(|&v| c2(v)).sum();
    let expected = sa * sb / c2(n as u64);
    let max = 0.5 * (sa + sb);
    if (max - expected).abs() < f64::EPSILON {
        return 1.0;
    }
    (index - expected) / (max - expected)
}

/// Mean over the true positions of the distance to the nearest estimate, m (infinite if there
/// are no estimates).
pub fn mean_nearest_distance_m(truth: &[[f64; 2]], estimates: &[[f64; 2]]) -> f64 {
    if truth.is_empty() {
        return 0.0;
    }
    truth
        .iter()
        .map(|t| {
            estimates
                .iter()
                .map(|e| (e[0] - t[0]).hypot(e[1] - t[1]))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / truth.len() as f64
}

/// Angle between two undirected lines given by direction angles, rad in [0, pi/2].
pub fn line_angle_error_rad(a_rad: f64, b_rad: f64) -> f64 {
    let d = (a_rad - b_rad).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ari_is_one_for_relabelled_partitions_and_near_zero_for_noise() {
        assert_eq!(adjusted_rand_index(&[0, 0, 1, 1, 2], &[5, 5, 3, 3, 9]), 1.0);
        let x = adjusted_rand_index(&[0, 0, 0, 1, 1, 1], &[0, 1, 2, 0, 1, 2]);
        assert!(x < 0.0);
        // Value checked against sklearn.metrics.adjusted_rand_score([0,0,1,1],[0,0,1,2]) = 0.5714...
        assert!(
            (adjusted_rand_index(&[0, 0, 1, 1], &[0, 0, 1, 2]) - 0.5714285714285715).abs() < 1e-12
        );
    }

    #[test]
    fn angle_error_is_undirected() {
        assert!(line_angle_error_rad(0.1, 0.1 + std::f64::consts::PI).abs() < 1e-12);
        assert!((line_angle_error_rad(0.0, 3.0) - (std::f64::consts::PI - 3.0)).abs() < 1e-12);
    }
}
