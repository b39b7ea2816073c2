//! A uniform grid over the farm's rope segments, buoys and anchors, so that a sonar ping visits
//! only what lies near its beam and its cost does not grow with the farm.
//!
//! Exact, not approximate: a query returns every item that can lie within the asked distance of a
//! line (and some that do not), as sortable keys in the order the farm lists them; it never
//! decides what a ping sees.

use std::fmt;

/// Grid cell side, m (a tenth of the default 40 m sonar range: a beam line crosses about ten).
pub const CELL_M: f64 = 4.0;
/// The grid never has more cells than this; a larger farm gets larger cells.
const MAX_CELLS: usize = 1 << 22;
/// Segments are entered in every cell their bounding box, grown by this, touches, m (covers
/// rounding where a crossing point lies on a cell boundary).
const SEGMENT_MARGIN_M: f64 = 0.05;

/// What a key names.
const KIND_SHIFT: u32 = 60;
const KIND_SEGMENT: u64 = 0;
const KIND_BUOY: u64 = 1;
const KIND_ANCHOR: u64 = 2;
const ROPE_SHIFT: u32 = 32;
const LOW_MASK: u64 = (1 << ROPE_SHIFT) - 1;

/// One indexed item: rope segments sort by (rope, segment), before buoys, before anchors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// Segment `segment` (points `segment` to `segment + 1`) of `ropes[rope]`.
    Segment {
        rope: usize,
        segment: usize,
    },
    Buoy(usize),
    Anchor(usize),
}

impl Item {
    /// The item's sortable key.
    pub fn key(self) -> u64 {
        match self {
            Item::Segment { rope, segment } => {
                (KIND_SEGMENT << KIND_SHIFT) | ((rope as u64) << ROPE_SHIFT) | segment as u64
            }
            Item::Buoy(i) => (KIND_BUOY << KIND_SHIFT) | i as u64,
            Item::Anchor(i) => (KIND_ANCHOR << KIND_SHIFT) | i as u64,
        }
    }

    /// The item a key names.
    pub fn from_key(key: u64) -> Item {
        let low = (key & LOW_MASK) as usize;
        match key >> KIND_SHIFT {
            KIND_SEGMENT => Item::Segment {
                rope: ((key >> ROPE_SHIFT) & ((1 << (KIND_SHIFT - ROPE_SHIFT)) - 1)) as usize,
                segment: low,
            },
            KIND_BUOY => Item::Buoy(low),
            _ => Item::Anchor(low),
        }
    }
}

/// The grid: cells in rows of north, columns of east, each listing item keys (CSR layout).
#[derive(Clone, PartialEq, Default)]
pub struct FarmIndex {
    min_n_m: f64,
    min_e_m: f64,
    cell_m: f64,
    rows: usize,
    cols: usize,
    /// Cell c's keys are `keys[starts[c]..starts[c + 1]]`.
    starts: Vec<u32>,
    keys: Vec<u64>,
}

impl fmt::Debug for FarmIndex {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "FarmIndex {{ {} x {} cells of {} m, {} entries }}",
            self.rows,
            self.cols,
            self.cell_m,
            self.keys.len()
        )
    }
}

/// A horizontal box: (min n, min e, max n, max e).
type Bounds = [f64; 4];

impl FarmIndex {
    /// An index of polylines (one per rope, as (north, east) points), buoys and anchors.
    pub fn new(ropes: &[Vec<(f64, f64)>], buoys: &[(f64, f64)], anchors: &[(f64, f64)]) -> Self {
        let mut entries: Vec<(Bounds, u64)> = Vec::new();
        for (r, points) in ropes.iter().enumerate() {
            for (s, w) in points.windows(2).enumerate() {
                let b = [
                    w[0].0.min(w[1].0) - SEGMENT_MARGIN_M,
                    w[0].1.min(w[1].1) - SEGMENT_MARGIN_M,
                    w[0].0.max(w[1].0) + SEGMENT_MARGIN_M,
                    w[0].1.max(w[1].1) + SEGMENT_MARGIN_M,
                ];
                entries.push((
                    b,
                    Item::Segment {
                        rope: r,
                        segment: s,
                    }
                    .key(),
                ));
            }
        }
        let point = |p: &(f64, f64)| [p.0, p.1, p.0, p.1];
        entries.extend(
            buoys
                .iter()
                .enumerate()
                .map(|(i, p)| (point(p), Item::Buoy(i).key())),
        );
        entries.extend(
            anchors
                .iter()
                .enumerate()
                .map(|(i, p)| (point(p), Item::Anchor(i).key())),
        );
        let finite = entries
            .iter()
            .filter(|(b, _)| b.iter().all(|v| v.is_finite()));
        let Some(all) = finite.clone().map(|(b, _)| *b).reduce(|a, b| {
            [
                a[0].min(b[0]),
                a[1].min(b[1]),
                a[2].max(b[2]),
                a[3].max(b[3]),
            ]
        }) else {
            return FarmIndex {
                cell_m: CELL_M,
                starts: vec![0],
                ..FarmIndex::default()
            };
        };
        let (span_n, span_e) = (all[2] - all[0], all[3] - all[1]);
        let mut cell_m = CELL_M;
        while ((span_n / cell_m).floor() + 1.0) * ((span_e / cell_m).floor() + 1.0)
            > MAX_CELLS as f64
        {
            cell_m *= 2.0;
        }
        let rows = (span_n / cell_m).floor() as usize + 1;
        let cols = (span_e / cell_m).floor() as usize + 1;
        let mut index = FarmIndex {
            min_n_m: all[0],
            min_e_m: all[1],
            cell_m,
            rows,
            cols,
            starts: vec![0; rows * cols + 1],
            keys: Vec::new(),
        };
        // Two passes: count the entries of every cell, then fill them in order.
        let mut counts = vec![0u32; rows * cols];
        for (b, _) in finite.clone() {
            let (r0, r1, c0, c1) = index.cell_range(b);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    counts[r * cols + c] += 1;
                }
            }
        }
        let mut total = 0u32;
        for (c, n) in counts.iter().enumerate() {
            index.starts[c] = total;
            total += n;
        }
        index.starts[rows * cols] = total;
        index.keys = vec![0; total as usize];
        let mut fill: Vec<u32> = index.starts[..rows * cols].to_vec();
        for (b, key) in finite {
            let (r0, r1, c0, c1) = index.cell_range(b);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let slot = &mut fill[r * cols + c];
                    index.keys[*slot as usize] = *key;
                    *slot += 1;
                }
            }
        }
        index
    }

    /// Rows and columns (inclusive) of the cells a box touches, clamped to the grid.
    fn cell_range(&self, b: &Bounds) -> (usize, usize, usize, usize) {
        let row = |n: f64| self.clamp_cell((n - self.min_n_m) / self.cell_m, self.rows);
        let col = |e: f64| self.clamp_cell((e - self.min_e_m) / self.cell_m, self.cols);
        (row(b[0]), row(b[2]), col(b[1]), col(b[3]))
    }

    fn clamp_cell(&self, x: f64, n: usize) -> usize {
        if x.is_nan() || x <= 0.0 {
            0
        } else {
            (x.floor() as usize).min(n.saturating_sub(1))
        }
    }

    /// Append to `out` the key of every item that may lie within `reach_m` of the segment from
    /// (n0, e0) to (n1, e1) (duplicates included; unsorted).
    pub fn near_segment(&self, from: (f64, f64), to: (f64, f64), reach_m: f64, out: &mut Vec<u64>) {
        if self.keys.is_empty() {
            return;
        }
        let reach = reach_m.max(0.0);
        let (n0, e0) = from;
        let (dn, de) = (to.0 - from.0, to.1 - from.1);
        let grid_n1 = self.min_n_m + self.rows as f64 * self.cell_m;
        let grid_e1 = self.min_e_m + self.cols as f64 * self.cell_m;
        let e_lo = e0.min(to.1) - reach;
        let e_hi = e0.max(to.1) + reach;
        if e_hi < self.min_e_m || e_lo > grid_e1 {
            return;
        }
        let (c0, c1) = (
            self.clamp_cell((e_lo - self.min_e_m) / self.cell_m, self.cols),
            self.clamp_cell((e_hi - self.min_e_m) / self.cell_m, self.cols),
        );
        for c in c0..=c1 {
            // The part of the line whose east lies within reach of this column.
            let xa = self.min_e_m + c as f64 * self.cell_m - reach;
            let xb = xa + self.cell_m + 2.0 * reach;
            let (t0, t1) = if de.abs() < 1e-12 {
                if e0 < xa || e0 > xb {
                    continue;
                }
                (0.0, 1.0)
            } else {
                let (ta, tb) = ((xa - e0) / de, (xb - e0) / de);
                (ta.min(tb).max(0.0), ta.max(tb).min(1.0))
            };
            if t0 > t1 {
                continue;
            }
            let (na, nb) = (n0 + t0 * dn, n0 + t1 * dn);
            let (n_lo, n_hi) = (na.min(nb) - reach, na.max(nb) + reach);
            if n_hi < self.min_n_m || n_lo > grid_n1 {
                continue;
            }
            let r0 = self.clamp_cell((n_lo - self.min_n_m) / self.cell_m, self.rows);
            let r1 = self.clamp_cell((n_hi - self.min_n_m) / self.cell_m, self.rows);
            for r in r0..=r1 {
                let cell = r * self.cols + c;
                out.extend_from_slice(
                    &self.keys[self.starts[cell] as usize..self.starts[cell + 1] as usize],
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Distance from a point to the segment a-b.
    fn to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let (dn, de) = (b.0 - a.0, b.1 - a.1);
        let len2 = dn * dn + de * de;
        let t = if len2 > 0.0 {
            (((p.0 - a.0) * dn + (p.1 - a.1) * de) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - a.0 - t * dn).hypot(p.1 - a.1 - t * de)
    }

    /// Whether two segments come within `d` of each other (sampled finely; for the test only).
    fn segments_within(a: (f64, f64), b: (f64, f64), c: (f64, f64), e: (f64, f64), d: f64) -> bool {
        (0..=200).any(|k| {
            let t = k as f64 / 200.0;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            to_segment(p, c, e) < d
        })
    }

    #[test]
    fn a_query_finds_everything_within_reach_of_its_line() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let ropes: Vec<Vec<(f64, f64)>> = (0..5)
            .map(|k| {
                (0..120)
                    .map(|i| {
                        (
                            i as f64 * 0.5 + rng.random_range(-0.2..0.2),
                            k as f64 * 8.0 + rng.random_range(-0.3..0.3),
                        )
                    })
                    .collect()
            })
            .collect();
        let buoys: Vec<(f64, f64)> = (0..20)
            .map(|_| (rng.random_range(0.0..60.0), rng.random_range(-2.0..34.0)))
            .collect();
        let anchors: Vec<(f64, f64)> = (0..6)
            .map(|_| (rng.random_range(-10.0..70.0), rng.random_range(-5.0..40.0)))
            .collect();
        let index = FarmIndex::new(&ropes, &buoys, &anchors);
        let mut found = Vec::new();
        for _ in 0..300 {
            let from = (rng.random_range(-20.0..80.0), rng.random_range(-20.0..50.0));
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let to = (from.0 + 40.0 * angle.cos(), from.1 + 40.0 * angle.sin());
            let reach = rng.random_range(0.0..1.5);
            found.clear();
            index.near_segment(from, to, reach, &mut found);
            for (r, points) in ropes.iter().enumerate() {
                for (s, w) in points.windows(2).enumerate() {
                    if segments_within(w[0], w[1], from, to, reach.max(0.01)) {
                        let key = Item::Segment {
                            rope: r,
                            segment: s,
                        }
                        .key();
                        assert!(found.contains(&key), "segment {r}/{s} missed");
                    }
                }
            }
            for (i, b) in buoys.iter().enumerate() {
                if to_segment(*b, from, to) <= reach {
                    assert!(found.contains(&Item::Buoy(i).key()), "buoy {i} missed");
                }
            }
            for (i, a) in anchors.iter().enumerate() {
                if to_segment(*a, from, to) <= reach {
                    assert!(found.contains(&Item::Anchor(i).key()), "anchor {i} missed");
                }
            }
        }
    }

    #[test]
    fn keys_sort_segments_by_rope_then_buoys_then_anchors() {
        let mut keys = vec![
            Item::Anchor(0).key(),
            Item::Buoy(3).key(),
            Item::Segment {
                rope: 1,
                segment: 0,
            }
            .key(),
            Item::Segment {
                rope: 0,
                segment: 900,
            }
            .key(),
        ];
        keys.sort_unstable();
        let items: Vec<Item> = keys.into_iter().map(Item::from_key).collect();
        assert_eq!(
            items,
            vec![
                Item::Segment {
                    rope: 0,
                    segment: 900
                },
                Item::Segment {
                    rope: 1,
                    segment: 0
                },
                Item::Buoy(3),
                Item::Anchor(0)
            ]
        );
    }

    #[test]
    fn an_empty_farm_answers_nothing() {
        let index = FarmIndex::new(&[], &[], &[]);
        let mut out = Vec::new();
        index.near_segment((0.0, 0.0), (10.0, 0.0), 5.0, &mut out);
        assert!(out.is_empty());
    }
}
