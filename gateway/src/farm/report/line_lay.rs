//! Each prior line laid on the map on its own, after the whole prior is: a grower's straight line
//! is bowed by the current (2 m on the commercial farm) and moved by storms, and a fleet's map
//! carries each vehicle's own navigation error, so one rigid turn and shift leaves some buoys
//! outside the gate though they are in the water.

use nalgebra::{Matrix3, Vector2, Vector3};

/// Where a prior buoy sits: its line and its place along it.
#[derive(Debug, Clone, Copy)]
pub(super) struct BuoySlot {
    pub line: usize,
    /// -1 at the line's first buoy, 1 at its last.
    pub along: f64,
}

/// The corrections (north, east) to add to each laid prior buoy: along each line, the median of
/// its matched buoys' offsets; across it, a bow (a quadratic in the buoy's place) fitted to
/// them, a straight tilt with two or three matched, a shift with one. Each correction is kept
/// within `limit_m`: farther, the buoy would be laid nearer the next line's or the next buoy's.
pub(super) fn line_corrections(
    slots: &[BuoySlot],
    laid: &[Vector2<f64>],
    mapped: &[Vector2<f64>],
    pairs: &[(usize, usize)],
    limit_m: f64,
) -> Vec<Vector2<f64>> {
    let mut corrections = vec![Vector2::zeros(); laid.len()];
    let lines = slots.iter().map(|s| s.line + 1).max().unwrap_or(0);
    for line in 0..lines {
        let members: Vec<usize> = (0..slots.len())
            .filter(|&i| slots[i].line == line)
            .collect();
        let (Some(&first), Some(&last)) = (members.first(), members.last()) else {
            continue;
        };
        let Some(along) = (laid[last] - laid[first]).try_normalize(1e-9) else {
            continue;
        };
        let across = Vector2::new(-along.y, along.x);
        let matched: Vec<(f64, f64, f64)> = pairs
            .iter()
            .filter(|(i, _)| slots[*i].line == line)
            .map(|&(i, j)| {
                let r = mapped[j] - laid[i];
                (slots[i].along, r.dot(&along), r.dot(&across))
            })
            .collect();
        if matched.is_empty() {
            continue;
        }
        let mut along_offsets: Vec<f64> = matched.iter().map(|m| m.1).collect();
        along_offsets.sort_by(f64::total_cmp);
        let along_m = along_offsets[along_offsets.len() / 2].clamp(-limit_m, limit_m);
        let bow = Bow::fit(&matched.iter().map(|m| (m.0, m.2)).collect::<Vec<_>>());
        for &i in &members {
            let across_m = bow.at(slots[i].along).clamp(-limit_m, limit_m);
            corrections[i] = along * along_m + across * across_m;
        }
    }
    corrections
}

/// Across-line offset as `c0 + c1 t + c2 t^2` of the place `t` along the line.
struct Bow([f64; 3]);

impl Bow {
    /// Least squares over (place, offset): a quadratic with four or more distinct places, a
    /// straight line with two or three, the mean with one.
    fn fit(samples: &[(f64, f64)]) -> Self {
        let mean = samples.iter().map(|s| s.1).sum::<f64>() / samples.len().max(1) as f64;
        let terms = match samples.len() {
            0 | 1 => return Self([mean, 0.0, 0.0]),
            2 | 3 => 2,
            _ => 3,
        };
        let mut normal = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for &(t, y) in samples {
            let basis = Vector3::new(1.0, t, if terms == 3 { t * t } else { 0.0 });
            normal += basis * basis.transpose();
            rhs += basis * y;
        }
        if terms == 2 {
            normal[(2, 2)] = 1.0;
        }
        match normal.try_inverse() {
            Some(inverse) => {
                let c = inverse * rhs;
                Self([c[0], c[1], c[2]])
            }
            None => Self([mean, 0.0, 0.0]),
        }
    }

    fn at(&self, t: f64) -> f64 {
        self.0[0] + self.0[1] * t + self.0[2] * t * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bow_is_recovered_from_four_places_and_a_tilt_from_two() {
        let bowed: Vec<(f64, f64)> = [-1.0, -0.4, 0.2, 1.0]
            .iter()
            .map(|&t| (t, 0.5 + 2.0 * (1.0 - t * t)))
            .collect();
        let bow = Bow::fit(&bowed);
        assert!((bow.at(0.0) - 2.5).abs() < 1e-9 && (bow.at(0.6) - 1.78).abs() < 1e-9);
        let tilt = Bow::fit(&[(-1.0, 1.0), (1.0, 3.0)]);
        assert!((tilt.at(0.0) - 2.0).abs() < 1e-9);
        assert!((Bow::fit(&[(0.3, 1.5)]).at(-1.0) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn each_line_moves_by_its_own_buoys_and_no_farther_than_the_limit() {
        // Two east-running lines of three buoys, 10 m apart; line 0's buoys lie 1 m north of
        // where laid, line 1's 9 m south (beyond a 4 m limit).
        let slots: Vec<BuoySlot> = (0..6)
            .map(|i| BuoySlot {
                line: i / 3,
                along: (i % 3) as f64 - 1.0,
            })
            .collect();
        let laid: Vec<Vector2<f64>> = (0..6)
            .map(|i| Vector2::new(10.0 * (i / 3) as f64, 20.0 * (i % 3) as f64))
            .collect();
        let mapped: Vec<Vector2<f64>> = (0..6)
            .map(|i| laid[i] + Vector2::new(if i < 3 { 1.0 } else { -9.0 }, 0.0))
            .collect();
        let pairs: Vec<(usize, usize)> = (0..6).map(|i| (i, i)).collect();
        let c = line_corrections(&slots, &laid, &mapped, &pairs, 4.0);
        for (i, c) in c.iter().enumerate() {
            let expected = if i < 3 { 1.0 } else { -4.0 };
            assert!(
                (c.x - expected).abs() < 1e-9 && c.y.abs() < 1e-9,
                "{i}: {c:?}"
            );
        }
    }
}
