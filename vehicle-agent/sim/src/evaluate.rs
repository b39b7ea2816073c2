//! Scoring a run against the simulator's truth: inspected fraction of each line within the
//! standoff band on each side, cross-track error against the true rope's offset path while following, depth
//! error on the lines, buoy map error and navigation error. Reads truth; never steers.

use hardware::pose::PoseEstimate;
use protocol::{FarmMap, PlanPoint};
use serde::{Deserialize, Serialize};

use crate::farm::TrueRope;
use crate::Truth;

/// One farm line's score.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineReport {
    pub id: usize,
    pub length_m: f64,
    /// Share of the rope's length passed within the standoff band on both sides.
    pub inspected_fraction: f64,
    /// Share passed within the band to port / to starboard of the rope (looking along the line).
    pub port_fraction: f64,
    pub starboard_fraction: f64,
    /// Stretches of at least a metre not passed within the band, (from, to) m along the rope:
    /// what a re-run would have to cover.
    #[serde(default)]
    pub port_gaps_m: Vec<(f64, f64)>,
    #[serde(default)]
    pub starboard_gaps_m: Vec<(f64, f64)>,
    /// Cross-track error against the true rope's offset path while following it, m.
    pub xtrack_rms_m: Option<f64>,
}

/// A pass counts when the true lateral distance to the rope is within the standoff +- this, m.
pub const STANDOFF_BAND_M: f64 = 1.0;
/// Coverage is kept in bins of this length along each rope, m.
pub const COVERAGE_BIN_M: f64 = 0.25;
/// The vehicle is abeam of a rope bin within this distance along the rope, m (a step of the
/// harness moves it centimetres).
const ABEAM_M: f64 = 0.5;
/// A rope's direction at a bin is taken over this distance either side, m (the polyline's
/// vertices are 0.5 m apart).
const TANGENT_BASE_M: f64 = 1.0;
/// Uncovered stretches shorter than this are not listed, m.
const MIN_GAP_M: f64 = 1.0;
/// A mapped buoy matches a true one within this distance, m.
pub const BUOY_MATCH_M: f64 = 3.0;
/// The estimate counts as initialised once its position sigma is below this, m.
pub const NAV_READY_STD_M: f64 = 3.0;
/// A line counts as inspected when this share of it was passed within the band on both of its
/// sides (the issue: 90 %).
pub const INSPECTED_FRACTION: f64 = 0.9;

#[derive(Debug, Clone, Default)]
struct LineScore {
    length_m: f64,
    /// Bins passed within the band, to port and to starboard of the rope.
    bins: [Vec<bool>; 2],
    /// Where each bin sits on the rope, for the rope's `revision`.
    frames: Vec<BinFrame>,
    frames_revision: Option<u64>,
    xtrack_sq: f64,
    xtrack_n: u64,
}

/// A coverage bin's centre on the rope and the rope's unit direction there.
#[derive(Debug, Clone, Copy, Default)]
struct BinFrame {
    at: [f64; 2],
    along: [f64; 2],
}

impl LineScore {
    /// Each bin's centre and direction on `rope`, recomputed when the rope has moved.
    fn frames(&mut self, rope: &TrueRope) -> &[BinFrame] {
        if self.frames_revision != Some(rope.revision) {
            self.frames_revision = Some(rope.revision);
            self.frames = (0..self.bins[0].len())
                .map(|bin| {
                    let s = (bin as f64 + 0.5) * COVERAGE_BIN_M;
                    let p = rope.point_at(s);
                    let (a, b) = (
                        rope.point_at(s - TANGENT_BASE_M),
                        rope.point_at(s + TANGENT_BASE_M),
                    );
                    let (tn, te) = (b.0 - a.0, b.1 - a.1);
                    let norm = tn.hypot(te).max(1e-9);
                    BinFrame {
                        at: [p.0, p.1],
                        along: [tn / norm, te / norm],
                    }
                })
                .collect();
        }
        &self.frames
    }

    /// Marks the bins of `rope` that a vehicle at `at` is abeam of within the standoff band:
    /// a bin counts once the vehicle crosses the normal through it at the standoff. (The
    /// nearest point of a wavy rope jumps over the troughs facing the vehicle, though the
    /// vehicle passes them within the band.)
    fn cover(
        &mut self,
        rope: &TrueRope,
        nearest_along_m: f64,
        at: [f64; 2],
        standoff_m: f64,
        reach_m: f64,
    ) {
        let first = ((nearest_along_m - reach_m) / COVERAGE_BIN_M)
            .floor()
            .max(0.0) as usize;
        let end = ((nearest_along_m + reach_m) / COVERAGE_BIN_M)
            .ceil()
            .max(0.0) as usize;
        let frames = self.frames(rope);
        let mut hits = Vec::new();
        for (bin, f) in frames.iter().enumerate().take(end + 1).skip(first) {
            let (dn, de) = (at[0] - f.at[0], at[1] - f.at[1]);
            if (dn * f.along[0] + de * f.along[1]).abs() > ABEAM_M {
                continue;
            }
            // Positive to the right looking along the rope.
            let lateral = de * f.along[0] - dn * f.along[1];
            if (lateral.abs() - standoff_m).abs() <= STANDOFF_BAND_M {
                hits.push((usize::from(lateral > 0.0), bin));
            }
        }
        for (side, bin) in hits {
            self.bins[side][bin] = true;
        }
    }
}

/// Running scores of one mission.
#[derive(Debug, Clone)]
pub struct Evaluator {
    standoff_m: f64,
    line_depth_m: f64,
    lines: Vec<LineScore>,
    depth_sq: f64,
    depth_n: u64,
    pub nav_error_max_m: f64,
    pub nav_error_final_m: f64,
    pub rope_following_s: f64,
    nav_ready: bool,
}

impl Evaluator {
    /// Scores for the farm in `truth`, for a vehicle keeping `standoff_m` at `line_depth_m`.
    pub fn new(truth: &Truth, standoff_m: f64, line_depth_m: f64) -> Self {
        let lines = truth
            .ropes()
            .iter()
            .map(|r| {
                let length_m = r.length_m();
                LineScore {
                    length_m,
                    bins: std::array::from_fn(|_| {
                        vec![false; (length_m / COVERAGE_BIN_M).ceil().max(1.0) as usize]
                    }),
                    ..LineScore::default()
                }
            })
            .collect();
        Self {
            standoff_m,
            line_depth_m,
            lines,
            depth_sq: 0.0,
            depth_n: 0,
            nav_error_max_m: 0.0,
            nav_error_final_m: 0.0,
            rope_following_s: 0.0,
            nav_ready: false,
        }
    }

    /// Score one control step of `dt_s`.
    pub fn observe(
        &mut self,
        truth: &Truth,
        estimate: &PoseEstimate,
        point: Option<&PlanPoint>,
        following: bool,
        dt_s: f64,
    ) {
        let (n, e) = (truth.pose.north_m, truth.pose.east_m);
        // Navigation is scored from its first good fix on (before it the filter knows nothing).
        self.nav_ready |= estimate.position_std_m() <= NAV_READY_STD_M;
        let nav = if self.nav_ready {
            (estimate.north_m - n).hypot(estimate.east_m - e)
        } else {
            0.0
        };
        self.nav_error_max_m = self.nav_error_max_m.max(nav);
        self.nav_error_final_m = nav;
        let reach_m = self.standoff_m + STANDOFF_BAND_M + 1.0;
        for (i, score) in self.lines.iter_mut().enumerate() {
            let Some(rope) = truth.ropes().get(i).filter(|r| r.near(n, e, reach_m)) else {
                continue;
            };
            let (along, _) = rope.offset(n, e);
            score.cover(rope, along, [n, e], self.standoff_m, reach_m);
        }
        if let Some(PlanPoint::Line { line, .. }) = point {
            self.depth_sq += (truth.pose.depth_m - self.line_depth_m).powi(2);
            self.depth_n += 1;
            if following {
                self.rope_following_s += dt_s;
                if let (Some(score), Some((along, lateral))) =
                    (self.lines.get_mut(*line), truth.rope_offset(*line, n, e))
                {
                    if (0.0..=score.length_m).contains(&along) {
                        score.xtrack_sq += (lateral.abs() - self.standoff_m).powi(2);
                        score.xtrack_n += 1;
                    }
                }
            }
        }
    }

    /// Per-line reports.
    pub fn lines(&self) -> Vec<LineReport> {
        self.lines
            .iter()
            .enumerate()
            .map(|(id, s)| {
                let fraction =
                    |bins: &[bool]| bins.iter().filter(|b| **b).count() as f64 / bins.len() as f64;
                let both: Vec<bool> = s.bins[0]
                    .iter()
                    .zip(&s.bins[1])
                    .map(|(p, q)| *p && *q)
                    .collect();
                LineReport {
                    id,
                    length_m: s.length_m,
                    inspected_fraction: fraction(&both),
                    port_fraction: fraction(&s.bins[0]),
                    starboard_fraction: fraction(&s.bins[1]),
                    port_gaps_m: gaps(&s.bins[0]),
                    starboard_gaps_m: gaps(&s.bins[1]),
                    xtrack_rms_m: (s.xtrack_n > 0)
                        .then(|| (s.xtrack_sq / s.xtrack_n as f64).sqrt()),
                }
            })
            .collect()
    }

    /// Cross-track RMS over every line while following.
    pub fn xtrack_rms_m(&self) -> Option<f64> {
        let (sq, n) = self
            .lines
            .iter()
            .fold((0.0, 0u64), |(sq, n), s| (sq + s.xtrack_sq, n + s.xtrack_n));
        (n > 0).then(|| (sq / n as f64).sqrt())
    }

    /// Depth RMS against the line depth while on the lines.
    pub fn depth_rms_m(&self) -> Option<f64> {
        (self.depth_n > 0).then(|| (self.depth_sq / self.depth_n as f64).sqrt())
    }
}

/// The uncovered stretches of at least [`MIN_GAP_M`] in `bins`, (from, to) m.
fn gaps(bins: &[bool]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, covered) in bins.iter().chain(std::iter::once(&true)).enumerate() {
        match (covered, start) {
            (false, None) => start = Some(i),
            (true, Some(from)) => {
                let (a, b) = (from as f64 * COVERAGE_BIN_M, i as f64 * COVERAGE_BIN_M);
                if b - a >= MIN_GAP_M {
                    out.push((a, b));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// (buoys present, buoys matched, RMSE of the matched) of a map against the truth: each true
/// buoy matched to its nearest mapped one within [`BUOY_MATCH_M`].
pub fn score_buoys(truth: &Truth, map: Option<&FarmMap>) -> (usize, usize, Option<f64>) {
    let present = present_buoys(truth);
    let mapped = mapped_buoys(map);
    let pairs = nearest_pairs(&present, &mapped, [0.0, 0.0], BUOY_MATCH_M);
    (present.len(), pairs.len(), rmse(&pairs, [0.0, 0.0]))
}

/// The map's shape against the truth: the translation that best lays the mapped buoys on the
/// true ones (the navigation offset the whole map shares, mostly the GPS error at the dive),
/// and (buoys matched, RMSE) after removing it. `None` when nothing matches.
pub fn score_buoys_aligned(truth: &Truth, map: Option<&FarmMap>) -> Option<AlignedBuoys> {
    let present = present_buoys(truth);
    let mapped = mapped_buoys(map);
    // Translation-only ICP with a shrinking match radius.
    let mut shift = [0.0, 0.0];
    for radius in ALIGN_RADII_M {
        let pairs = nearest_pairs(&present, &mapped, shift, radius);
        if pairs.is_empty() {
            continue;
        }
        let n = pairs.len() as f64;
        shift = [
            pairs.iter().map(|(t, m)| t[0] - m[0]).sum::<f64>() / n,
            pairs.iter().map(|(t, m)| t[1] - m[1]).sum::<f64>() / n,
        ];
    }
    let pairs = nearest_pairs(&present, &mapped, shift, BUOY_MATCH_M);
    Some(AlignedBuoys {
        matched: pairs.len(),
        rmse_m: rmse(&pairs, shift)?,
        offset_m: shift[0].hypot(shift[1]),
    })
}

/// The true buoys still in the water.
fn present_buoys(truth: &Truth) -> Vec<[f64; 2]> {
    truth
        .buoys()
        .iter()
        .filter(|b| b.present)
        .map(|b| [b.north_m, b.east_m])
        .collect()
}

/// The map's buoys (none without a map).
fn mapped_buoys(map: Option<&FarmMap>) -> Vec<[f64; 2]> {
    map.iter()
        .flat_map(|m| m.buoys.iter().map(|b| [b.north_m, b.east_m]))
        .collect()
}

/// RMS distance of (true, mapped) pairs with the map moved by `shift`; `None` without pairs.
fn rmse(pairs: &[([f64; 2], [f64; 2])], shift: [f64; 2]) -> Option<f64> {
    (!pairs.is_empty()).then(|| {
        let sq: f64 = pairs
            .iter()
            .map(|(t, m)| (t[0] - m[0] - shift[0]).powi(2) + (t[1] - m[1] - shift[1]).powi(2))
            .sum();
        (sq / pairs.len() as f64).sqrt()
    })
}

/// Match radii of the alignment, coarse to fine, m.
const ALIGN_RADII_M: [f64; 4] = [10.0, 5.0, 3.0, 1.5];

/// The map's shape error once its common offset is removed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlignedBuoys {
    pub matched: usize,
    pub rmse_m: f64,
    /// Length of the removed offset, m.
    pub offset_m: f64,
}

/// (true, mapped) pairs: each true buoy with its nearest mapped one within `radius_m` after
/// moving the map by `shift`.
fn nearest_pairs(
    truth: &[[f64; 2]],
    mapped: &[[f64; 2]],
    shift: [f64; 2],
    radius_m: f64,
) -> Vec<([f64; 2], [f64; 2])> {
    truth
        .iter()
        .filter_map(|t| {
            mapped
                .iter()
                .map(|m| (m, (m[0] + shift[0] - t[0]).hypot(m[1] + shift[1] - t[1])))
                .filter(|(_, d)| *d <= radius_m)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(m, _)| (*t, *m))
        })
        .collect()
}
