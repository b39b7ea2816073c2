//! Plane geometry the fusion and the report share when they lay one set of buoys on another:
//! turning a point, the least-squares turn between paired points, and the nearest point within
//! a distance. North/east axes; a positive turn is clockwise seen from above (north to east).

use nalgebra::Vector2;

/// `p` turned clockwise by `angle_rad` about the origin.
pub(crate) fn turned(p: Vector2<f64>, angle_rad: f64) -> Vector2<f64> {
    let (s, c) = angle_rad.sin_cos();
    Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y)
}

/// The turn that best lays the `from` points on their `to` points, each set about its mean
/// (least squares), and those means; `None` without pairs.
pub(crate) fn turn_between(
    pairs: impl Iterator<Item = (Vector2<f64>, Vector2<f64>)> + Clone,
) -> Option<(f64, Vector2<f64>, Vector2<f64>)> {
    let (mut sum_from, mut sum_to, mut n) = (Vector2::zeros(), Vector2::zeros(), 0usize);
    for (from, to) in pairs.clone() {
        sum_from += from;
        sum_to += to;
        n += 1;
    }
    if n == 0 {
        return None;
    }
    let (mean_from, mean_to) = (sum_from / n as f64, sum_to / n as f64);
    let (mut dot, mut cross) = (0.0, 0.0);
    for (from, to) in pairs {
        let (a, b) = (from - mean_from, to - mean_to);
        dot += a.dot(&b);
        cross += a.x * b.y - a.y * b.x;
    }
    Some((cross.atan2(dot), mean_from, mean_to))
}

/// Points binned in cells of the search distance, for the nearest within it: each turn and
/// shift a search tries is judged on every point of one set against the other.
pub(crate) struct NearIndex {
    points: Vec<Vector2<f64>>,
    within_m: f64,
    /// Each point's cell and index, sorted by cell.
    cells: Vec<((i64, i64), usize)>,
}

impl NearIndex {
    pub(crate) fn new(points: &[Vector2<f64>], within_m: f64) -> Self {
        let mut index = Self {
            points: points.to_vec(),
            within_m,
            cells: Vec::with_capacity(points.len()),
        };
        index.cells = points
            .iter()
            .enumerate()
            .map(|(i, p)| (index.cell(*p), i))
            .collect();
        index.cells.sort_unstable();
        index
    }

    pub(crate) fn points(&self) -> &[Vector2<f64>] {
        &self.points
    }

    fn cell(&self, p: Vector2<f64>) -> (i64, i64) {
        (
            (p.x / self.within_m).floor() as i64,
            (p.y / self.within_m).floor() as i64,
        )
    }

    /// The points binned in `cell`.
    fn in_cell(&self, cell: (i64, i64)) -> impl Iterator<Item = usize> + '_ {
        let from = self.cells.partition_point(|(c, _)| *c < cell);
        self.cells[from..]
            .iter()
            .take_while(move |(c, _)| *c == cell)
            .map(|(_, i)| *i)
    }

    /// From `q` to the nearest point within the search distance.
    pub(crate) fn nearest_within(&self, q: Vector2<f64>) -> Option<Vector2<f64>> {
        let (cn, ce) = self.cell(q);
        (-1..=1)
            .flat_map(|dn| (-1..=1).map(move |de| (cn + dn, ce + de)))
            .flat_map(|c| self.in_cell(c))
            .map(|i| self.points[i] - q)
            .filter(|d| d.norm() <= self.within_m)
            .min_by(|a, b| a.norm().total_cmp(&b.norm()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_turn_between_a_set_and_itself_turned_is_that_turn() {
        let from: Vec<Vector2<f64>> = [(0.0, 0.0), (10.0, 0.0), (0.0, 5.0), (7.0, 3.0)]
            .iter()
            .map(|&(n, e)| Vector2::new(n, e))
            .collect();
        let to: Vec<Vector2<f64>> = from
            .iter()
            .map(|p| turned(*p, 0.1) + Vector2::new(2.0, -1.0))
            .collect();
        let (angle, mean_from, mean_to) =
            turn_between(from.iter().copied().zip(to.iter().copied())).expect("pairs");
        assert!((angle - 0.1).abs() < 1e-12);
        assert!((mean_to - turned(mean_from, angle) - Vector2::new(2.0, -1.0)).norm() < 1e-9);
        assert!(turn_between(std::iter::empty()).is_none());
    }

    #[test]
    fn the_nearest_point_is_found_across_cells_and_none_beyond_the_distance() {
        let index = NearIndex::new(&[Vector2::new(0.9, 0.9), Vector2::new(3.0, 3.0)], 1.0);
        let d = index.nearest_within(Vector2::new(1.1, 1.2)).expect("near");
        assert!((d - Vector2::new(-0.2, -0.3)).norm() < 1e-12);
        assert!(index.nearest_within(Vector2::new(2.0, 1.0)).is_none());
    }
}
