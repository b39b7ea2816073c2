//! The farm's lines from the rope detections of the circuit: the ropes are parallel, so a Hough
//! search over headings near the prior's finds the heading at which the detections pile up
//! into the sharpest peaks across the farm; the peaks are ropes, matched to the prior's lines
//! by its spacing. Plain geometry on points; it never reads truth and never panics on input.

use super::inspection::LineGeom;

/// Width of a bin of the across-farm histogram, m.
const BIN_M: f64 = 0.25;
/// Step of the heading search, rad (0.25 deg: 0.2 m across at 45 m along).
const HEADING_STEP_RAD: f64 = 0.25 * std::f64::consts::PI / 180.0;
/// Spread of the density the heading search sharpens, m: about one rope's detections across
/// (waves of +-0.3 m and the projection's error).
const SHARPNESS_SIGMA_M: f64 = 0.5;
/// Detections within this of a rope's position count as that rope's, m.
const ROPE_HALF_WIDTH_M: f64 = 0.6;
/// Rounds of growing a rope's detections along its bow, and how far past the stretch fitted
/// so far the bow is extrapolated each round, m.
const BOW_ITERATIONS: usize = 4;
const BOW_REACH_M: f64 = 30.0;
/// A rope needs this many detections ...
pub const MIN_ROPE_POINTS: usize = 15;
/// ... spread over at least this much of its length, m.
pub const MIN_ROPE_SPAN_M: f64 = 5.0;
/// Widest gap inside one rope's detections, as a share of the line's length and at least
/// `MIN_MAX_GAP_M` (detections thin out where kelp hides the rope, and the waterfall tracker on
/// the calibrated sonar leaves gaps of 10-24 m along a 200 m rope seen from the circuit; with a
/// tenth, 20 m, two seeds in ten still made every line 350 m long).
const MAX_GAP_FRACTION: f64 = 0.15;
const MIN_MAX_GAP_M: f64 = 3.0;
/// Margin added beyond ends that were seen, m (the last detections are not the rope's end).
const END_MARGIN_M: f64 = 1.0;
/// Unseen ends are moved out by this share of the prior's length (a prior's error along the
/// lines is as likely as across them).
const UNSEEN_END_MARGIN: f64 = 0.25;
/// A rope seen over this share of the prior's length shows where the line ends.
const ENDS_SEEN_FRACTION: f64 = 0.7;

/// What the survey tells of the farm.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyedFarm {
    /// Every line, ordered from port to starboard looking along `heading_rad`.
    pub lines: Vec<LineGeom>,
    pub heading_rad: f64,
    /// Which lines were seen (the rest are placed by the spacing).
    pub seen: Vec<bool>,
}

/// What the prior says, in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PriorShape {
    pub center: [f64; 2],
    pub heading_rad: f64,
    pub lines: usize,
    pub spacing_m: f64,
    pub line_length_m: f64,
    /// How far the true heading may be from the prior's, rad.
    pub heading_tolerance_rad: f64,
}

/// The lines through `points` (rope detections, north/east), or `None` when no rope stands out.
pub fn lines_from_ropes(points: &[[f64; 2]], prior: &PriorShape) -> Option<SurveyedFarm> {
    let points: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    if points.len() < MIN_ROPE_POINTS
        || prior.lines == 0
        || !(prior.spacing_m.is_finite() && prior.spacing_m > 0.0)
        || !(prior.line_length_m.is_finite() && prior.line_length_m > 0.0)
        || !prior.heading_rad.is_finite()
    {
        return None;
    }
    let tolerance = prior.heading_tolerance_rad.abs().min(0.5);
    let steps = (tolerance / HEADING_STEP_RAD).ceil() as i64;
    let mut best: Option<(f64, f64)> = None;
    for k in -steps..=steps {
        let heading = prior.heading_rad + k as f64 * HEADING_STEP_RAD;
        let score = sharpness(&points, heading, prior.center);
        if best.is_none_or(|(_, s)| score > s) {
            best = Some((heading, score));
        }
    }
    let (heading, _) = best?;
    let frame = Frame::new(prior.center, heading);
    let ropes = ropes_across(&points, &frame, prior.line_length_m);
    if ropes.is_empty() {
        return None;
    }
    // Line k sits at offset + k * spacing; choose the offset that explains the most detections,
    // then the one that makes the outermost rope seen on each half of the farm that half's
    // outer line (the circuit runs outside the farm, so the nearest rope it sees on the port
    // side is line 0), then the one nearest the prior.
    let half_width = (prior.lines as f64 - 1.0) * prior.spacing_m / 2.0;
    let port_outer = ropes
        .iter()
        .filter(|r| r.across_m < 0.0)
        .min_by(|a, b| a.across_m.total_cmp(&b.across_m));
    let starboard_outer = ropes
        .iter()
        .filter(|r| r.across_m > 0.0)
        .max_by(|a, b| a.across_m.total_cmp(&b.across_m));
    let mut best_offset: Option<(f64, (usize, usize))> = None;
    for rope in &ropes {
        for k in 0..prior.lines {
            let offset = rope.across_m - (k as f64 * prior.spacing_m - half_width);
            let explained: usize = ropes
                .iter()
                .filter(|r| line_of(r.across_m, offset, prior).is_some())
                .map(|r| r.count)
                .sum();
            let outer = usize::from(
                port_outer.is_some_and(|r| line_of(r.across_m, offset, prior) == Some(0)),
            ) + usize::from(
                starboard_outer
                    .is_some_and(|r| line_of(r.across_m, offset, prior) == Some(prior.lines - 1)),
            );
            let key = (explained, outer);
            let better = match best_offset {
                None => true,
                Some((o, k)) => key > k || (key == k && offset.abs() < o.abs()),
            };
            if better {
                best_offset = Some((offset, key));
            }
        }
    }
    let (offset, _) = best_offset?;
    let mut across: Vec<f64> = (0..prior.lines)
        .map(|k| offset + k as f64 * prior.spacing_m - half_width)
        .collect();
    let mut extent: Vec<Option<(f64, f64)>> = vec![None; prior.lines];
    let mut seen = vec![false; prior.lines];
    for rope in &ropes {
        if let Some(k) = line_of(rope.across_m, offset, prior) {
            if !seen[k] || extent[k].is_some_and(|(a, b)| rope.along.1 - rope.along.0 > b - a) {
                across[k] = rope.across_m;
                extent[k] = Some(rope.along);
                seen[k] = true;
            }
        }
    }
    // Ends: a rope seen over most of the prior's length shows them; else the prior's length
    // centred where the seen ropes are centred (or where the prior is).
    let full = extent
        .iter()
        .flatten()
        .filter(|(a, b)| b - a >= ENDS_SEEN_FRACTION * prior.line_length_m)
        .max_by(|x, y| (x.1 - x.0).total_cmp(&(y.1 - y.0)))
        .copied();
    let centre_along = full
        .map(|(a, b)| (a + b) / 2.0)
        .or_else(|| {
            let seen: Vec<f64> = extent
                .iter()
                .flatten()
                .map(|(a, b)| (a + b) / 2.0)
                .collect();
            (!seen.is_empty()).then(|| seen.iter().sum::<f64>() / seen.len() as f64)
        })
        .unwrap_or(0.0);
    // Seen ends are kept with a margin; a partly seen rope may lie anywhere along the prior's
    // line, so the lines then cover both what was seen and the prior's length (coverage first).
    let (from, to) = match full {
        Some((a, b)) => (a - END_MARGIN_M, b + END_MARGIN_M),
        None => {
            let half = prior.line_length_m / 2.0;
            let (mut a, mut b) = (centre_along - half, centre_along + half);
            for (lo, hi) in extent.iter().flatten() {
                a = a.min(*lo);
                b = b.max(*hi);
            }
            let unsure = UNSEEN_END_MARGIN * prior.line_length_m;
            (a.min(-half) - unsure, b.max(half) + unsure)
        }
    };
    let lines = across
        .iter()
        .map(|&x| LineGeom {
            start: frame.point(from, x),
            end: frame.point(to, x),
        })
        .collect();
    Some(SurveyedFarm {
        lines,
        heading_rad: heading,
        seen,
    })
}

/// The line index a rope at `across_m` belongs to, for lines at `offset` + k spacing.
fn line_of(across_m: f64, offset: f64, prior: &PriorShape) -> Option<usize> {
    let half_width = (prior.lines as f64 - 1.0) * prior.spacing_m / 2.0;
    let k = ((across_m - offset + half_width) / prior.spacing_m).round();
    let tolerance = (0.2 * prior.spacing_m).min(2.0);
    let at = offset + k * prior.spacing_m - half_width;
    (k >= 0.0 && (k as usize) < prior.lines && (across_m - at).abs() <= tolerance)
        .then_some(k as usize)
}

/// Along/across coordinates about a centre, along a heading.
struct Frame {
    center: [f64; 2],
    along: [f64; 2],
    across: [f64; 2],
}

impl Frame {
    fn new(center: [f64; 2], heading_rad: f64) -> Self {
        let (s, c) = heading_rad.sin_cos();
        Self {
            center,
            along: [c, s],
            across: [-s, c],
        }
    }
    fn coords(&self, p: [f64; 2]) -> (f64, f64) {
        let d = [p[0] - self.center[0], p[1] - self.center[1]];
        (
            d[0] * self.along[0] + d[1] * self.along[1],
            d[0] * self.across[0] + d[1] * self.across[1],
        )
    }
    fn point(&self, along_m: f64, across_m: f64) -> [f64; 2] {
        [
            self.center[0] + along_m * self.along[0] + across_m * self.across[0],
            self.center[1] + along_m * self.along[1] + across_m * self.across[1],
        ]
    }
}

/// Histogram of the across-farm coordinates at `heading_rad`: (first bin's across, counts).
fn histogram(points: &[[f64; 2]], frame: &Frame) -> (f64, Vec<u32>) {
    let across: Vec<f64> = points.iter().map(|p| frame.coords(*p).1).collect();
    let lo = across.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = across.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bins = (((hi - lo) / BIN_M).ceil() as usize + 1).min(100_000);
    let mut counts = vec![0u32; bins];
    for x in across {
        let i = (((x - lo) / BIN_M) as usize).min(bins - 1);
        counts[i] += 1;
    }
    (lo, counts)
}

/// How sharply the detections pile up across the farm at a heading: the sum of squares of the
/// across-farm density (the histogram smoothed by a Gaussian of `SHARPNESS_SIGMA_M`). Squared
/// raw bin counts jump as points cross bin edges, and a heading that lines up only part of a
/// bowed rope can then outscore the rope's chord by a degree or more.
fn sharpness(points: &[[f64; 2]], heading_rad: f64, center: [f64; 2]) -> f64 {
    let (_, counts) = histogram(points, &Frame::new(center, heading_rad));
    let reach = (3.0 * SHARPNESS_SIGMA_M / BIN_M).ceil() as i64;
    let kernel: Vec<f64> = (-reach..=reach)
        .map(|k| (-0.5 * (k as f64 * BIN_M / SHARPNESS_SIGMA_M).powi(2)).exp())
        .collect();
    let n = counts.len() as i64;
    (-reach..n + reach)
        .map(|i| {
            let density: f64 = kernel
                .iter()
                .enumerate()
                .filter_map(|(j, w)| {
                    let src = i + j as i64 - reach;
                    (0..n)
                        .contains(&src)
                        .then(|| w * f64::from(counts[src as usize]))
                })
                .sum();
            density * density
        })
        .sum()
}

/// A rope found across the farm.
#[derive(Debug, Clone, Copy)]
struct RopeAcross {
    across_m: f64,
    count: usize,
    /// Along-farm extent of its detections (min, max), m.
    along: (f64, f64),
}

/// The ropes at `frame`'s heading: histogram peaks holding enough detections over enough length,
/// strongest first, each refined to the mean of its detections.
fn ropes_across(points: &[[f64; 2]], frame: &Frame, line_length_m: f64) -> Vec<RopeAcross> {
    let max_gap_m = (MAX_GAP_FRACTION * line_length_m).max(MIN_MAX_GAP_M);
    let coords: Vec<(f64, f64)> = points.iter().map(|p| frame.coords(*p)).collect();
    let (lo, counts) = histogram(points, frame);
    let mut taken = vec![false; counts.len()];
    let mut order: Vec<usize> = (0..counts.len()).collect();
    order.sort_by(|a, b| counts[*b].cmp(&counts[*a]));
    let reach = (ROPE_HALF_WIDTH_M / BIN_M).ceil() as usize;
    let mut ropes = Vec::new();
    for peak in order {
        if taken[peak] || counts[peak] == 0 {
            continue;
        }
        let centre = lo + (peak as f64 + 0.5) * BIN_M;
        let members: Vec<(f64, f64)> = coords
            .iter()
            .copied()
            .filter(|(_, x)| (x - centre).abs() <= ROPE_HALF_WIDTH_M)
            .collect();
        for t in taken
            .iter_mut()
            .take((peak + 2 * reach + 1).min(counts.len()))
            .skip(peak.saturating_sub(2 * reach))
        {
            *t = true;
        }
        if members.len() < MIN_ROPE_POINTS {
            continue;
        }
        let Some((a_lo, a_hi)) = longest_run(members.iter().map(|m| m.0).collect(), max_gap_m)
        else {
            continue;
        };
        if a_hi - a_lo < MIN_ROPE_SPAN_M {
            continue;
        }
        let (members, (a_lo, a_hi)) = follow_bow(&coords, members, (a_lo, a_hi), max_gap_m);
        // A bowed rope's detections pile up at its apex; the line is its chord, where the
        // rope's ends are (a pass starts there, and bows alternate between neighbours).
        let across_m = match Quadratic::fit(&members) {
            Some(q) if a_hi - a_lo >= MIN_ROPE_SPAN_M => 0.5 * (q.at(a_lo) + q.at(a_hi)),
            _ => members.iter().map(|m| m.1).sum::<f64>() / members.len() as f64,
        };
        ropes.push(RopeAcross {
            across_m,
            count: members.len(),
            along: (a_lo, a_hi),
        });
    }
    ropes
}

/// Grows a rope's members (along, across) from its histogram peak along its bow: a quadratic
/// through the members, then every detection within `ROPE_HALF_WIDTH_M` of that curve inside
/// the longest dense stretch, a few times over. Returns the members and that stretch.
fn follow_bow(
    coords: &[(f64, f64)],
    mut members: Vec<(f64, f64)>,
    mut extent: (f64, f64),
    max_gap_m: f64,
) -> (Vec<(f64, f64)>, (f64, f64)) {
    members.retain(|(a, _)| (extent.0..=extent.1).contains(a));
    for _ in 0..BOW_ITERATIONS {
        let Some(curve) = Quadratic::fit(&members) else {
            break;
        };
        // The curve is trusted a little beyond the stretch it was fitted on.
        let (lo, hi) = (extent.0 - BOW_REACH_M, extent.1 + BOW_REACH_M);
        let grown: Vec<(f64, f64)> = coords
            .iter()
            .copied()
            .filter(|(a, x)| (lo..=hi).contains(a) && (x - curve.at(*a)).abs() <= ROPE_HALF_WIDTH_M)
            .collect();
        let Some(stretch) = longest_run(grown.iter().map(|m| m.0).collect(), max_gap_m) else {
            break;
        };
        let grown: Vec<(f64, f64)> = grown
            .into_iter()
            .filter(|(a, _)| (stretch.0..=stretch.1).contains(a))
            .collect();
        if grown.len() <= members.len() {
            break;
        }
        members = grown;
        extent = stretch;
    }
    (members, extent)
}

/// A quadratic r(s) = k0 + k1 x + k2 x^2 in the centred, scaled x = (s - mean) / scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    k: [f64; 3],
    mean: f64,
    scale: f64,
}

impl Quadratic {
    /// The least-squares quadratic through `samples` (s, r); `None` with fewer than 3 samples
    /// or no spread along s.
    pub fn fit(samples: &[(f64, f64)]) -> Option<Quadratic> {
        if samples.len() < 3 {
            return None;
        }
        // Centre and scale s for a well-conditioned 3x3 normal system.
        let n = samples.len() as f64;
        let mean = samples.iter().map(|(s, _)| s).sum::<f64>() / n;
        let scale = samples
            .iter()
            .map(|(s, _)| (s - mean).abs())
            .fold(0.0, f64::max);
        if scale.is_nan() || scale <= 1e-6 {
            return None;
        }
        let mut ata = nalgebra::Matrix3::<f64>::zeros();
        let mut atb = nalgebra::Vector3::<f64>::zeros();
        for (s, r) in samples {
            let x = (s - mean) / scale;
            let row = nalgebra::Vector3::new(1.0, x, x * x);
            ata += row * row.transpose();
            atb += row * *r;
        }
        let k = ata.lu().solve(&atb)?;
        Some(Quadratic {
            k: [k[0], k[1], k[2]],
            mean,
            scale,
        })
    }

    /// The value at `s`.
    pub fn at(&self, s: f64) -> f64 {
        let x = (s - self.mean) / self.scale;
        self.k[0] + self.k[1] * x + self.k[2] * x * x
    }
}

/// The longest stretch of along-farm positions with no gap wider than `max_gap_m` (a rope's
/// detections are dense; stray ones on the rope's extension are not): (first, last).
fn longest_run(mut along: Vec<f64>, max_gap_m: f64) -> Option<(f64, f64)> {
    along.sort_by(f64::total_cmp);
    let mut best: Option<(f64, f64, usize)> = None;
    let mut start = 0;
    for i in 0..along.len() {
        let last = i + 1 == along.len() || along[i + 1] - along[i] > max_gap_m;
        if last {
            let n = i + 1 - start;
            if best.is_none_or(|(_, _, m)| n > m) {
                best = Some((along[start], along[i], n));
            }
            start = i + 1;
        }
    }
    best.map(|(a, b, _)| (a, b))
}

/// A straight line through `points` by total least squares, refitted twice without the points
/// farther than `trim_m` from it: (centroid, unit direction), or `None` for fewer than 3 points
/// or no spread.
pub fn fit_line_trimmed(points: &[[f64; 2]], trim_m: f64) -> Option<([f64; 2], [f64; 2])> {
    let mut kept: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    let mut line = None;
    for _ in 0..3 {
        if kept.len() < 3 {
            return line;
        }
        let n = kept.len() as f64;
        let c = [
            kept.iter().map(|p| p[0]).sum::<f64>() / n,
            kept.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let (mut snn, mut see, mut sne) = (0.0, 0.0, 0.0);
        for p in &kept {
            let (dn, de) = (p[0] - c[0], p[1] - c[1]);
            snn += dn * dn;
            see += de * de;
            sne += dn * de;
        }
        if snn + see <= 0.0 {
            return line;
        }
        // Principal axis of the 2x2 scatter matrix.
        let angle = 0.5 * (2.0 * sne).atan2(snn - see);
        let d = [angle.cos(), angle.sin()];
        line = Some((c, d));
        kept.retain(|p| ((p[0] - c[0]) * -d[1] + (p[1] - c[1]) * d[0]).abs() <= trim_m);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn prior() -> PriorShape {
        PriorShape {
            center: [100.0, 200.0],
            heading_rad: 30f64.to_radians(),
            lines: 3,
            spacing_m: 8.0,
            line_length_m: 40.0,
            heading_tolerance_rad: 15f64.to_radians(),
        }
    }

    /// Detections along rope `k` of a farm turned by `turn_deg` and shifted by `shift`.
    fn detections(ropes: &[usize], turn_deg: f64, shift: [f64; 2], seed: u64) -> Vec<[f64; 2]> {
        let p = prior();
        let frame = Frame::new(
            [p.center[0] + shift[0], p.center[1] + shift[1]],
            p.heading_rad + turn_deg.to_radians(),
        );
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        for &k in ropes {
            let across = k as f64 * p.spacing_m - p.spacing_m;
            for _ in 0..60 {
                let along = rng.random_range(-20.0..20.0);
                let noise = rng.random_range(-0.2..0.2);
                out.push(frame.point(along, across + noise));
            }
        }
        // Clutter over the whole area.
        for _ in 0..40 {
            out.push([
                rng.random_range(60.0..140.0),
                rng.random_range(160.0..240.0),
            ]);
        }
        out
    }

    #[test]
    fn bowed_ropes_give_the_heading_of_their_chords() {
        // A commercial farm's outer ropes seen whole from the circuit: 200 m long, bowed 2 m
        // toward the farm's inside, waves of 0.3 m. A heading that lines up one flank of a bow
        // must not beat the chord.
        let p = PriorShape {
            lines: 8,
            line_length_m: 200.0,
            ..prior()
        };
        for (seed, turn_deg) in [(1, 1.5), (2, -2.0), (3, 0.7), (4, -0.4)] {
            let heading = p.heading_rad + f64::to_radians(turn_deg);
            let frame = Frame::new(p.center, heading);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut points = Vec::new();
            for (k, bow) in [(0usize, 2.0), (7, -2.0)] {
                let across = (k as f64 - 3.5) * p.spacing_m;
                for _ in 0..1500 {
                    let s = rng.random_range(0.0..200.0);
                    let bowed = bow * (std::f64::consts::PI * s / 200.0).sin();
                    let wave = 0.3 * (s / 1.3).sin() + rng.random_range(-0.15..0.15);
                    points.push(frame.point(s - 100.0, across + bowed + wave));
                }
            }
            let farm = lines_from_ropes(&points, &p).unwrap();
            let error = (farm.heading_rad - heading).to_degrees();
            assert!(error.abs() < 0.3, "seed {seed}: heading off by {error} deg");
        }
    }

    #[test]
    fn a_rope_seen_in_stretches_with_gaps_of_24_m_still_shows_the_lines_ends() {
        // The waterfall tracker on the calibrated sonar sees an outer rope from the circuit in
        // stretches, with gaps of 10-24 m along a 200 m rope (commercial seeds 1-10). Taking
        // such a rope for a partly seen one made every line 350 m long (the prior's length
        // and a quarter of it at each unseen end), and each pass ran 75 m past each end of its
        // rope.
        let p = PriorShape {
            lines: 8,
            line_length_m: 200.0,
            ..prior()
        };
        let frame = Frame::new(p.center, p.heading_rad);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let gaps = [(30.0, 52.0), (95.0, 119.0), (150.0, 173.0)];
        let mut points = Vec::new();
        for k in [0usize, 7] {
            let across = (k as f64 - 3.5) * p.spacing_m;
            for _ in 0..600 {
                let s: f64 = rng.random_range(0.0..200.0);
                if gaps.iter().any(|(a, b)| (*a..*b).contains(&s)) {
                    continue;
                }
                points.push(frame.point(s - 100.0, across + rng.random_range(-0.2..0.2)));
            }
        }
        let farm = lines_from_ropes(&points, &p).unwrap();
        for line in &farm.lines {
            let (from, _) = frame.coords(line.start);
            let (to, _) = frame.coords(line.end);
            assert!((from + 101.0).abs() < 1.0, "start {from}");
            assert!((to - 101.0).abs() < 1.0, "end {to}");
        }
    }

    #[test]
    fn a_turned_and_shifted_farm_is_found_from_one_rope_seen() {
        let shift = [4.0, -6.0];
        let farm = lines_from_ropes(&detections(&[0], 8.0, shift, 1), &prior()).unwrap();
        assert!((farm.heading_rad - 38f64.to_radians()).abs() < 0.5f64.to_radians());
        assert_eq!(farm.lines.len(), 3);
        assert_eq!(farm.seen, vec![true, false, false]);
        // Line 0's start lies on the true rope 0.
        let truth = Frame::new([100.0 + shift[0], 200.0 + shift[1]], 38f64.to_radians());
        for (k, line) in farm.lines.iter().enumerate() {
            let (_, across) = truth.coords(line.start);
            assert!(
                (across - (k as f64 * 8.0 - 8.0)).abs() < 0.3,
                "line {k}: {across}"
            );
        }
    }

    #[test]
    fn every_rope_seen_places_every_line_on_its_rope() {
        let farm =
            lines_from_ropes(&detections(&[0, 1, 2], -5.0, [0.0, 3.0], 2), &prior()).unwrap();
        assert_eq!(farm.seen, vec![true, true, true]);
        let truth = Frame::new([100.0, 203.0], 25f64.to_radians());
        for (k, line) in farm.lines.iter().enumerate() {
            let (along_s, across) = truth.coords(line.start);
            let (along_e, _) = truth.coords(line.end);
            assert!(
                (across - (k as f64 * 8.0 - 8.0)).abs() < 0.3,
                "line {k}: {across}"
            );
            assert!(along_e - along_s > 30.0, "ends seen: {along_s}..{along_e}");
        }
    }

    #[test]
    fn a_trimmed_fit_ignores_outliers_and_bad_points() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let h = 35f64.to_radians();
        let mut pts: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let s = i as f64;
                let off = rng.random_range(-0.1..0.1);
                [s * h.cos() - off * h.sin(), s * h.sin() + off * h.cos()]
            })
            .collect();
        pts.extend((0..30).map(|_| [rng.random_range(0.0..160.0), rng.random_range(0.0..120.0)]));
        pts.push([f64::NAN, 0.0]);
        let (c, d) = fit_line_trimmed(&pts, 1.0).unwrap();
        let heading = d[1].atan2(d[0]);
        let err = hardware::pose::wrap_angle(heading - h).abs();
        assert!(
            err.min(std::f64::consts::PI - err) < 0.1f64.to_radians(),
            "{heading}"
        );
        assert!(
            (c[0] * -h.sin() + c[1] * h.cos()).abs() < 0.1,
            "centroid on the line: {c:?}"
        );
        assert_eq!(fit_line_trimmed(&[[0.0, 0.0], [1.0, 1.0]], 1.0), None);
    }

    #[test]
    fn clutter_alone_or_bad_input_finds_nothing() {
        assert_eq!(
            lines_from_ropes(&detections(&[], 0.0, [0.0, 0.0], 3), &prior()),
            None
        );
        assert_eq!(lines_from_ropes(&[], &prior()), None);
        assert_eq!(lines_from_ropes(&[[f64::NAN, 1.0]; 50], &prior()), None);
        let mut bad = prior();
        bad.spacing_m = f64::NAN;
        assert_eq!(
            lines_from_ropes(&detections(&[0], 0.0, [0.0, 0.0], 4), &bad),
            None
        );
    }
}
