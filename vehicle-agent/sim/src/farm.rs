//! The true farm: wavy ropes with kelp hanging below them, surface buoys on the ropes and anchors
//! on the seabed, built from a scenario and a seed; plus the geometry questions asked of it.
//!
//! This is ground truth: only the simulator and the evaluation harness may read it, never the
//! autonomy stack.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::environment::Environment;
use super::scenario::FarmSpec;
use super::spatial::FarmIndex;

/// Distance between the points of a rope polyline.
pub const ROPE_POINT_SPACING_M: f64 = 0.5;
/// Sag of a rope between two buoys (assumed; a taut farm rope with floats).
pub const ROPE_SAG_M: f64 = 0.15;
/// Random wave components making up a rope's along-line waviness.
const WAVE_COMPONENTS: usize = 3;
/// Wavelengths of the waviness, m (assumed: a few metres, much shorter than a line).
const WAVELENGTH_RANGE_M: (f64, f64) = (4.0, 15.0);
/// Length of the kelp patches along a rope (assumed).
const KELP_PATCH_WAVELENGTH_M: (f64, f64) = (2.0, 9.0);
/// An anchor sits this many water depths beyond each line end (a 45-degree mooring leg).
const ANCHOR_SCOPE: f64 = 1.0;
/// Segments per chunk of a rope's bounding boxes (`TrueRope::offset` skips whole chunks).
const OFFSET_CHUNK_SEGMENTS: usize = 16;

/// One point of a rope, local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopePoint {
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
    /// Arc length from the line's first point, horizontal, m.
    pub along_m: f64,
    /// Kelp cover hanging below this point, 0-1.
    pub kelp: f32,
}

/// A rope between a line's buoys, as a polyline from the first buoy to the last.
#[derive(Debug, Clone, PartialEq)]
pub struct TrueRope {
    /// Line index (0 is the line farthest to port when looking along the farm's heading).
    pub line: usize,
    pub points: Vec<RopePoint>,
    /// Where the rope has parted, m along it (rope_broken fault).
    pub break_along_m: Option<f64>,
    /// Horizontal bounding box (min n, min e, max n, max e), for quick culling.
    pub bbox: [f64; 4],
    /// Counts the times the rope moved, so readers can tell a cached shape is stale.
    pub revision: u64,
    /// Bounding boxes of consecutive runs of `OFFSET_CHUNK_SEGMENTS` segments (same layout as
    /// `bbox`), so `offset` looks only at the segments that can be nearest.
    chunks: Vec<[f64; 4]>,
}

/// A surface buoy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrueBuoy {
    /// Global index: line x buoys_per_line + index along the line.
    pub id: usize,
    pub line: usize,
    pub north_m: f64,
    pub east_m: f64,
    /// False if missing from the water (prior.missing_buoys or a buoy_missing fault).
    pub present: bool,
}

/// An anchor block on the seabed beyond a line's end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    pub line: usize,
    pub north_m: f64,
    pub east_m: f64,
    pub depth_m: f64,
}

/// The whole true farm.
#[derive(Debug, Clone, PartialEq)]
pub struct Farm {
    pub ropes: Vec<TrueRope>,
    pub buoys: Vec<TrueBuoy>,
    pub anchors: Vec<Anchor>,
    /// Direction of the lines (first buoy to last), clockwise from north, rad.
    pub heading_rad: f64,
    pub buoys_per_line: usize,
    pub buoy_radius_m: f64,
    /// How far the kelp hangs below the ropes.
    pub kelp_length_m: f64,
    /// Where the rope segments, buoys and anchors are (for the sonar); rebuilt by every method
    /// that moves them, and by [`Farm::reindex`] after editing the fields directly.
    index: FarmIndex,
}

/// A sum of a few sinusoids with random wavelengths and phases, peak amplitude <= `amplitude`.
struct Waves {
    parts: Vec<(f64, f64, f64)>,
}

impl Waves {
    fn new(rng: &mut ChaCha8Rng, amplitude: f64, wavelengths_m: (f64, f64)) -> Self {
        let parts = (0..WAVE_COMPONENTS)
            .map(|_| {
                let wavelength = rng.random_range(wavelengths_m.0..wavelengths_m.1);
                let phase = rng.random_range(0.0..std::f64::consts::TAU);
                (
                    amplitude / WAVE_COMPONENTS as f64,
                    std::f64::consts::TAU / wavelength,
                    phase,
                )
            })
            .collect();
        Waves { parts }
    }

    fn at(&self, s: f64) -> f64 {
        self.parts
            .iter()
            .map(|(a, k, p)| a * (k * s + p).sin())
            .sum()
    }
}

impl Farm {
    /// The true farm of a scenario; `spec.seed`, else `seed`, picks the waviness and kelp patches. Buoys listed in
    /// `missing_buoys` are marked not present; `spec.moved_buoys` are moved (their ropes with
    /// them).
    pub fn new(spec: &FarmSpec, env: &Environment, missing_buoys: &[usize], seed: u64) -> Farm {
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed.unwrap_or(seed) ^ 0xFA_12_3F);
        let heading = spec.heading_deg.to_radians();
        let (dn, de) = (heading.cos(), heading.sin());
        let (pn, pe) = (-heading.sin(), heading.cos());
        let len = spec.line_length_m;
        let buoy_gap = len / (spec.buoys_per_line - 1) as f64;
        // Whole segments between buoys, so every buoy sits on a polyline vertex.
        let per_gap = (buoy_gap / ROPE_POINT_SPACING_M).ceil().max(1.0) as usize;
        let segments = per_gap * (spec.buoys_per_line - 1);
        let mut ropes = Vec::with_capacity(spec.lines);
        let mut buoys = Vec::new();
        let mut anchors = Vec::new();
        for line in 0..spec.lines {
            let offset = (line as f64 - (spec.lines as f64 - 1.0) / 2.0) * spec.spacing_m;
            let bow_sign = if line % 2 == 0 { 1.0 } else { -1.0 };
            let waves = Waves::new(&mut rng, spec.waviness_m, WAVELENGTH_RANGE_M);
            let kelp_waves = Waves::new(&mut rng, 1.0, KELP_PATCH_WAVELENGTH_M);
            let lateral_at = |s: f64| {
                offset
                    + bow_sign * spec.bow_m * (std::f64::consts::PI * s / len).sin()
                    + waves.at(s)
            };
            let position = |s: f64| {
                let lat = lateral_at(s);
                (
                    spec.center_n_m + lat * pn + (s - len / 2.0) * dn,
                    spec.center_e_m + lat * pe + (s - len / 2.0) * de,
                )
            };
            let mut points = Vec::with_capacity(segments + 1);
            for i in 0..=segments {
                let s = len * i as f64 / segments as f64;
                let (n, e) = position(s);
                let between = (s / buoy_gap).fract();
                let depth = spec.rope_depth_m + ROPE_SAG_M * (std::f64::consts::PI * between).sin();
                let kelp =
                    (spec.kelp_density * (1.0 + 0.6 * kelp_waves.at(s))).clamp(0.0, 1.0) as f32;
                points.push(RopePoint {
                    north_m: n,
                    east_m: e,
                    depth_m: depth,
                    along_m: 0.0,
                    kelp,
                });
            }
            let mut rope = TrueRope {
                line,
                points,
                break_along_m: None,
                bbox: [0.0; 4],
                revision: 0,
                chunks: Vec::new(),
            };
            rope.refresh();
            for k in 0..spec.buoys_per_line {
                let vertex = rope.points[(k * per_gap).min(segments)];
                let (n, e) = (vertex.north_m, vertex.east_m);
                let id = line * spec.buoys_per_line + k;
                buoys.push(TrueBuoy {
                    id,
                    line,
                    north_m: n,
                    east_m: e,
                    present: !missing_buoys.contains(&id),
                });
            }
            for (end, sign) in [(0.0, -1.0), (len, 1.0)] {
                let (n, e) = rope.point_at(end);
                let reach = ANCHOR_SCOPE * (env.seabed_depth_m(n, e) - spec.rope_depth_m);
                let (an, ae) = (n + sign * reach * dn, e + sign * reach * de);
                anchors.push(Anchor {
                    line,
                    north_m: an,
                    east_m: ae,
                    depth_m: env.seabed_depth_m(an, ae),
                });
            }
            ropes.push(rope);
        }
        let mut farm = Farm {
            ropes,
            buoys,
            anchors,
            heading_rad: heading,
            buoys_per_line: spec.buoys_per_line,
            buoy_radius_m: spec.buoy_diameter_m / 2.0,
            kelp_length_m: spec.kelp_length_m,
            index: FarmIndex::default(),
        };
        for m in &spec.moved_buoys {
            farm.drift_buoy(m.buoy, m.north_m, m.east_m);
        }
        farm.reindex();
        farm
    }

    /// Rebuild the spatial index after ropes, buoys or anchors moved (the methods that move them
    /// do it themselves).
    pub fn reindex(&mut self) {
        let ropes: Vec<Vec<(f64, f64)>> = self
            .ropes
            .iter()
            .map(|r| r.points.iter().map(|p| (p.north_m, p.east_m)).collect())
            .collect();
        let buoys: Vec<(f64, f64)> = self.buoys.iter().map(|b| (b.north_m, b.east_m)).collect();
        let anchors: Vec<(f64, f64)> = self.anchors.iter().map(|a| (a.north_m, a.east_m)).collect();
        self.index = FarmIndex::new(&ropes, &buoys, &anchors);
    }

    /// The spatial index of rope segments, buoys and anchors.
    pub fn index(&self) -> &FarmIndex {
        &self.index
    }

    /// The rope of a line, if the line exists.
    pub fn rope(&self, line: usize) -> Option<&TrueRope> {
        self.ropes.iter().find(|r| r.line == line)
    }

    /// Position of a point relative to a line's true rope: (metres along the rope from its first
    /// buoy, signed horizontal offset, positive to the right looking along the line). Beyond the
    /// ends the end segments are extended. `None` if there is no such line.
    pub fn rope_offset(&self, line: usize, north_m: f64, east_m: f64) -> Option<(f64, f64)> {
        self.rope(line).map(|r| r.offset(north_m, east_m))
    }

    /// Remove a buoy from the water.
    pub fn remove_buoy(&mut self, id: usize) {
        if let Some(b) = self.buoys.iter_mut().find(|b| b.id == id) {
            b.present = false;
        }
    }

    /// Move a buoy by (dn, de), dragging its rope with it: the displacement fades linearly to zero
    /// at the neighbouring buoys.
    pub fn drift_buoy(&mut self, id: usize, dn_m: f64, de_m: f64) {
        let Some(buoy) = self.buoys.iter_mut().find(|b| b.id == id) else {
            return;
        };
        buoy.north_m += dn_m;
        buoy.east_m += de_m;
        let (line, k) = (buoy.line, id % self.buoys_per_line.max(1));
        let Some(rope) = self.ropes.iter_mut().find(|r| r.line == line) else {
            return;
        };
        let len = rope.length_m();
        let gap = len / (self.buoys_per_line.max(2) - 1) as f64;
        let s_buoy = k as f64 * gap;
        for p in &mut rope.points {
            let w = (1.0 - (p.along_m - s_buoy).abs() / gap).max(0.0);
            p.north_m += w * dn_m;
            p.east_m += w * de_m;
        }
        rope.refresh();
        self.reindex();
    }

    /// Part a line's rope at a fraction of its length: the loose ends sink toward the seabed,
    /// deepest at the break and back at rope depth at the nearest buoys.
    pub fn break_rope(&mut self, line: usize, at_fraction: f64, env: &Environment) {
        let bpl = self.buoys_per_line.max(2);
        let Some(rope) = self.ropes.iter_mut().find(|r| r.line == line) else {
            return;
        };
        let len = rope.length_m();
        let gap = len / (bpl - 1) as f64;
        let s_break = at_fraction.clamp(0.0, 1.0) * len;
        let before = (s_break / gap).floor() * gap;
        let after = (before + gap).min(len);
        for p in &mut rope.points {
            if p.along_m <= before || p.along_m >= after {
                continue;
            }
            let (from, span) = if p.along_m < s_break {
                (before, s_break - before)
            } else {
                (after, after - s_break)
            };
            let weight = if span > 0.0 {
                1.0 - (s_break - p.along_m).abs() / span
            } else {
                0.0
            };
            let bottom = env.seabed_depth_m(p.north_m, p.east_m);
            // A hanging end reaches at most its own length below the buoy and never below the seabed.
            let hang = (s_break - from)
                .abs()
                .min(bottom - p.depth_m - 0.2)
                .max(0.0);
            p.depth_m += weight.clamp(0.0, 1.0) * hang;
        }
        rope.break_along_m = Some(s_break);
    }
}

impl TrueRope {
    /// Recompute arc lengths and the bounding box after the points moved.
    fn refresh(&mut self) {
        self.revision += 1;
        let mut along = 0.0;
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for i in 0..self.points.len() {
            if i > 0 {
                let (a, b) = (self.points[i - 1], self.points[i]);
                along += (b.north_m - a.north_m).hypot(b.east_m - a.east_m);
            }
            let p = &mut self.points[i];
            p.along_m = along;
            bbox = [
                bbox[0].min(p.north_m),
                bbox[1].min(p.east_m),
                bbox[2].max(p.north_m),
                bbox[3].max(p.east_m),
            ];
        }
        self.bbox = bbox;
        let segments = self.points.len().saturating_sub(1);
        self.chunks = (0..segments.div_ceil(OFFSET_CHUNK_SEGMENTS))
            .map(|c| {
                let from = c * OFFSET_CHUNK_SEGMENTS;
                let to = (from + OFFSET_CHUNK_SEGMENTS).min(segments);
                self.points[from..=to].iter().fold(
                    [
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ],
                    |b, p| {
                        [
                            b[0].min(p.north_m),
                            b[1].min(p.east_m),
                            b[2].max(p.north_m),
                            b[3].max(p.east_m),
                        ]
                    },
                )
            })
            .collect();
    }

    /// Horizontal length of the rope, m.
    pub fn length_m(&self) -> f64 {
        self.points.last().map(|p| p.along_m).unwrap_or(0.0)
    }

    /// Horizontal position at an arc length (clamped to the rope).
    pub fn point_at(&self, along_m: f64) -> (f64, f64) {
        let pts = &self.points;
        if pts.is_empty() {
            return (0.0, 0.0);
        }
        // Points are ordered by arc length.
        match pts.partition_point(|p| p.along_m < along_m) {
            0 => (pts[0].north_m, pts[0].east_m),
            i if i == pts.len() => {
                let p = pts[pts.len() - 1];
                (p.north_m, p.east_m)
            }
            i => {
                let (a, b) = (pts[i - 1], pts[i]);
                let span = b.along_m - a.along_m;
                let t = if span > 0.0 {
                    (along_m - a.along_m) / span
                } else {
                    0.0
                };
                (
                    a.north_m + t * (b.north_m - a.north_m),
                    a.east_m + t * (b.east_m - a.east_m),
                )
            }
        }
    }

    /// Whether a point is within `margin_m` of the rope's bounding box (a cheap cull before
    /// [`TrueRope::offset`]).
    pub fn near(&self, north_m: f64, east_m: f64, margin_m: f64) -> bool {
        north_m >= self.bbox[0] - margin_m
            && east_m >= self.bbox[1] - margin_m
            && north_m <= self.bbox[2] + margin_m
            && east_m <= self.bbox[3] + margin_m
    }

    /// (along, signed lateral) of a point: see [`Farm::rope_offset`].
    ///
    /// Exactly what a visit of every segment in order gives (the first of equally near segments
    /// wins), but only the segments of chunks whose bounding box is no farther than the best
    /// segment found in the nearest chunk are visited; the two end segments, extended without
    /// bound, are always visited.
    pub fn offset(&self, north_m: f64, east_m: f64) -> (f64, f64) {
        let pts = &self.points;
        if pts.len() < 2 {
            return (0.0, 0.0);
        }
        let last = pts.len() - 2;
        let box_dist2 = |b: &[f64; 4]| {
            let dn = (b[0] - north_m).max(north_m - b[2]).max(0.0);
            let de = (b[1] - east_m).max(east_m - b[3]).max(0.0);
            dn * dn + de * de
        };
        let chunk_range = |c: usize| {
            let from = c * OFFSET_CHUNK_SEGMENTS;
            from..(from + OFFSET_CHUNK_SEGMENTS).min(last + 1)
        };
        let chunks = self.chunks.len();
        if chunks != (last + 1).div_ceil(OFFSET_CHUNK_SEGMENTS) {
            // Points edited without a refresh: visit everything.
            return self.offset_over(north_m, east_m, std::iter::once(0..last + 1));
        }
        // An upper bound on the nearest squared distance: the best of the nearest chunk's
        // segments and of the end segments.
        let (mut nearest, mut nearest_d2) = (0, f64::INFINITY);
        for (c, b) in self.chunks.iter().enumerate() {
            let d2 = box_dist2(b);
            if d2 < nearest_d2 {
                (nearest, nearest_d2) = (c, d2);
            }
        }
        let bound = chunk_range(nearest)
            .chain([0, last])
            .filter_map(|i| self.segment_dist2(i, north_m, east_m))
            .map(|(d2, _, _)| d2)
            .fold(f64::INFINITY, f64::min);
        // A hair of slack: a chunk is skipped only when clearly farther.
        let limit = bound * (1.0 + 1e-9) + 1e-12;
        let ranges = (0..chunks).flat_map(|c| {
            let range = chunk_range(c);
            if box_dist2(&self.chunks[c]) <= limit {
                [range, 0..0]
            } else {
                // Skipped, but for an end segment it holds.
                let first = if c == 0 { 0..1 } else { 0..0 };
                let end = if c + 1 == chunks && last > 0 {
                    last..last + 1
                } else {
                    0..0
                };
                [first, end]
            }
        });
        self.offset_over(north_m, east_m, ranges)
    }

    /// For segment `i`: (squared distance, raw and clamped parameter along it) of the point, the
    /// end segments extended without bound; `None` for a zero-length segment.
    fn segment_dist2(&self, i: usize, north_m: f64, east_m: f64) -> Option<(f64, f64, f64)> {
        let pts = &self.points;
        let last = pts.len() - 2;
        let (a, b) = (pts[i], pts[i + 1]);
        let (sn, se) = (b.north_m - a.north_m, b.east_m - a.east_m);
        let seg2 = sn * sn + se * se;
        if seg2 <= 0.0 {
            return None;
        }
        let (wn, we) = (north_m - a.north_m, east_m - a.east_m);
        let raw_t = (wn * sn + we * se) / seg2;
        let lo = if i == 0 { f64::NEG_INFINITY } else { 0.0 };
        let hi = if i == last { f64::INFINITY } else { 1.0 };
        let t = raw_t.clamp(lo, hi);
        let (cn, ce) = (a.north_m + t * sn, a.east_m + t * se);
        // Squared distances to compare (hypot is slow and this runs per sample and step).
        let dist2 = (north_m - cn).powi(2) + (east_m - ce).powi(2);
        Some((dist2, raw_t, t))
    }

    /// (along, lateral) of the point against segment `i`, from [`TrueRope::segment_dist2`]'s
    /// answer.
    fn segment_offset(
        &self,
        i: usize,
        north_m: f64,
        east_m: f64,
        near: (f64, f64, f64),
    ) -> (f64, f64) {
        let pts = &self.points;
        let last = pts.len() - 2;
        let (dist2, raw_t, t) = near;
        let (a, b) = (pts[i], pts[i + 1]);
        let (sn, se) = (b.north_m - a.north_m, b.east_m - a.east_m);
        let (wn, we) = (north_m - a.north_m, east_m - a.east_m);
        let seg = (sn * sn + se * se).sqrt();
        let lateral = (sn * we - se * wn) / seg;
        let lateral = if (0.0..=1.0).contains(&raw_t) || i == 0 || i == last {
            lateral
        } else {
            dist2.sqrt() * lateral.signum()
        };
        (a.along_m + t * seg, lateral)
    }

    /// The nearest of the segments in `ranges` (ascending, disjoint): the first of equally near.
    fn offset_over(
        &self,
        north_m: f64,
        east_m: f64,
        ranges: impl Iterator<Item = std::ops::Range<usize>>,
    ) -> (f64, f64) {
        let mut best: Option<(usize, (f64, f64, f64))> = None;
        for i in ranges.flatten() {
            if let Some(near) = self.segment_dist2(i, north_m, east_m) {
                if best.is_none_or(|(_, b)| near.0 < b.0) {
                    best = Some((i, near));
                }
            }
        }
        best.map_or((0.0, 0.0), |(i, near)| {
            self.segment_offset(i, north_m, east_m, near)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn farm_of(name: &str, seed: u64) -> (Scenario, Farm) {
        let s = Scenario::builtin(name).unwrap();
        let env = Environment::new(&s.environment, s.farm.center_n_m, s.farm.center_e_m);
        let farm = Farm::new(&s.farm, &env, &s.prior.missing_buoys, seed);
        (s, farm)
    }

    #[test]
    fn buoys_sit_on_their_ropes_at_both_ends() {
        let (s, farm) = farm_of("kristineberg", 1);
        assert_eq!(farm.buoys.len(), s.farm.lines * s.farm.buoys_per_line);
        for b in &farm.buoys {
            let (along, lateral) = farm.rope_offset(b.line, b.north_m, b.east_m).unwrap();
            assert!(lateral.abs() < 1e-6, "{lateral}");
            assert!(along > -1e-6 && along < farm.ropes[b.line].length_m() + 1e-6);
        }
    }

    #[test]
    fn ropes_bow_and_wave_but_stay_near_the_nominal_line() {
        let (s, farm) = farm_of("commercial", 3);
        let h = s.farm.heading_deg.to_radians();
        for rope in &farm.ropes {
            let nominal = (rope.line as f64 - 3.5) * s.farm.spacing_m;
            let lats: Vec<f64> = rope
                .points
                .iter()
                .map(|p| {
                    -(p.north_m - s.farm.center_n_m) * h.sin()
                        + (p.east_m - s.farm.center_e_m) * h.cos()
                        - nominal
                })
                .collect();
            let max = lats.iter().fold(0f64, |m, v| m.max(v.abs()));
            assert!(
                max <= s.farm.bow_m + s.farm.waviness_m + 1e-9 && max > 0.5 * s.farm.bow_m,
                "{max}"
            );
        }
    }

    #[test]
    fn rope_offset_signs_starboard_positive_and_measures_along() {
        let (_, farm) = farm_of("small-farm", 0);
        // Lines run north; a point 3 m east of line 0's middle is to its right.
        let mid = farm.ropes[0].point_at(5.0);
        let (along, lateral) = farm.rope_offset(0, mid.0, mid.1 + 3.0).unwrap();
        assert!((along - 5.0).abs() < 0.3, "{along}");
        assert!((lateral - 3.0).abs() < 0.1, "{lateral}");
        let (_, lateral) = farm.rope_offset(0, mid.0, mid.1 - 2.0).unwrap();
        assert!((lateral + 2.0).abs() < 0.1, "{lateral}");
        let (along, _) = farm.rope_offset(0, mid.0 - 20.0, mid.1).unwrap();
        assert!(along < -10.0, "{along}");
        assert!(farm.rope_offset(7, 0.0, 0.0).is_none());
    }

    #[test]
    fn a_moved_buoy_of_the_scenario_lies_where_it_was_moved_with_its_rope() {
        let mut s = Scenario::builtin("commercial").unwrap();
        let env = Environment::new(&s.environment, s.farm.center_n_m, s.farm.center_e_m);
        let laid = Farm::new(&s.farm, &env, &s.prior.missing_buoys, 1);
        s.farm.moved_buoys = vec![crate::scenario::MovedBuoy {
            buoy: 27,
            north_m: 3.0,
            east_m: 0.0,
        }];
        let moved = Farm::new(&s.farm, &env, &s.prior.missing_buoys, 1);
        let (a, b) = (&laid.buoys[27], &moved.buoys[27]);
        assert!((b.north_m - a.north_m - 3.0).abs() < 1e-9);
        assert!((b.east_m - a.east_m).abs() < 1e-9);
        // The rope passes through the moved buoy; the other buoys stay.
        let (_, lateral) = moved.rope_offset(b.line, b.north_m, b.east_m).unwrap();
        assert!(lateral.abs() < 0.2, "{lateral}");
        assert_eq!(laid.buoys[26].north_m, moved.buoys[26].north_m);
    }

    #[test]
    fn missing_buoys_of_the_prior_are_not_in_the_water() {
        let (s, farm) = farm_of("commercial", 0);
        for b in &farm.buoys {
            assert_eq!(b.present, !s.prior.missing_buoys.contains(&b.id));
        }
    }

    #[test]
    fn a_broken_rope_sinks_at_the_break_but_not_at_the_buoys() {
        let (s, mut farm) = farm_of("kristineberg", 0);
        let env = Environment::new(&s.environment, s.farm.center_n_m, s.farm.center_e_m);
        farm.break_rope(0, 0.25, &env);
        let rope = &farm.ropes[0];
        let at = |along: f64| {
            rope.points
                .iter()
                .min_by(|a, b| {
                    (a.along_m - along)
                        .abs()
                        .total_cmp(&(b.along_m - along).abs())
                })
                .unwrap()
        };
        assert!(at(7.0).depth_m > s.farm.rope_depth_m + 3.0);
        assert!(at(0.0).depth_m < s.farm.rope_depth_m + 0.01);
        assert!(at(14.0).depth_m < s.farm.rope_depth_m + 0.01);
        assert!(rope
            .points
            .iter()
            .all(|p| p.depth_m < s.environment.seabed_depth_m));
    }

    #[test]
    fn a_drifted_buoy_drags_its_rope() {
        let (_, mut farm) = farm_of("kristineberg", 0);
        let before = farm.buoys[1];
        farm.drift_buoy(1, 2.0, 1.0);
        let after = farm.buoys[1];
        assert!((after.north_m - before.north_m - 2.0).abs() < 1e-12);
        let (_, lateral) = farm.rope_offset(0, after.north_m, after.east_m).unwrap();
        assert!(lateral.abs() < 0.05, "{lateral}");
    }

    #[test]
    fn offset_by_chunks_is_exactly_the_visit_of_every_segment() {
        use rand::{Rng, SeedableRng};
        let (s, mut farm) = farm_of("commercial", 2);
        farm.drift_buoy(3, -2.0, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for rope in &farm.ropes {
            let all = 0..rope.points.len() - 1;
            for _ in 0..2000 {
                let n = s.farm.center_n_m + rng.random_range(-160.0..160.0);
                let e = s.farm.center_e_m + rng.random_range(-160.0..160.0);
                assert_eq!(
                    rope.offset(n, e),
                    rope.offset_over(n, e, std::iter::once(all.clone()))
                );
            }
            // On the rope's own points, where segments tie.
            for p in rope.points.iter().step_by(7) {
                assert_eq!(
                    rope.offset(p.north_m, p.east_m),
                    rope.offset_over(p.north_m, p.east_m, std::iter::once(all.clone()))
                );
            }
        }
    }
}
