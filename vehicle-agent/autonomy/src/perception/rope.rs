//! Rope-following input: a seeded RANSAC line through the most recent rope detections, and the
//! path offset from it at a standoff on the vehicle's side.
//!
//! Holds only a bounded window of recent points; must never read truth or use a clock: the seed
//! is configuration, so a fit is a pure function of the window's contents.

use super::error::PerceptionError;
use hardware::Side;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;

/// The original follows the last 50 rope detections (sss_detection_listener.py).
pub const DEFAULT_ROPE_WINDOW: usize = 50;
/// ... once more than 15 exist.
pub const DEFAULT_ROPE_MIN_COUNT: usize = 16;
/// Offset of the followed path from the rope (smarc_missions), m.
pub const DEFAULT_STANDOFF_M: f64 = 3.0;

/// Confidence of having drawn one all-inlier sample before stopping (scikit-learn's
/// stop_probability default).
const STOP_PROBABILITY: f64 = 0.99;
/// Fewest hypotheses drawn even when the first ones look perfect.
const MIN_TRIALS: usize = 20;

/// RANSAC and window parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct RopeTrackerConfig {
    /// How many of the newest detections are kept.
    pub window: usize,
    /// Fewest detections before a line is fitted.
    pub min_count: usize,
    /// Perpendicular distance within which a point supports a line, m.
    pub inlier_threshold_m: f64,
    /// Most hypotheses drawn (scikit-learn's default max_trials is 100); fewer once the inlier
    /// ratio makes an all-inlier draw 99 % certain.
    pub max_trials: usize,
    /// Seed of the hypothesis sampler.
    pub seed: u64,
}

impl Default for RopeTrackerConfig {
    fn default() -> Self {
        RopeTrackerConfig {
            window: DEFAULT_ROPE_WINDOW,
            min_count: DEFAULT_ROPE_MIN_COUNT,
            inlier_threshold_m: 0.5,
            max_trials: 100,
            seed: 0,
        }
    }
}

/// A fitted rope line in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeLine {
    /// Centroid of the inliers (north_m, east_m).
    pub point: [f64; 2],
    /// Unit direction (north, east), pointing from the oldest towards the newest inlier.
    pub direction: [f64; 2],
    /// Extreme inliers projected on the line: oldest end first.
    pub start: [f64; 2],
    pub end: [f64; 2],
    /// Inliers / points considered.
    pub inlier_ratio: f64,
    /// Number of inliers.
    pub n: usize,
    /// RMS perpendicular residual of the inliers, m.
    pub rms_m: f64,
}

impl RopeLine {
    /// Heading of the line's direction, clockwise from north, rad.
    pub fn heading_rad(&self) -> f64 {
        self.direction[1].atan2(self.direction[0])
    }

    /// Signed perpendicular distance of a point, positive to starboard of the direction, m.
    pub fn signed_distance_m(&self, north_m: f64, east_m: f64) -> f64 {
        let (dn, de) = (north_m - self.point[0], east_m - self.point[1]);
        // Starboard normal of direction (n, e) is (-e, n).
        -dn * self.direction[1] + de * self.direction[0]
    }

    /// Which side of the rope (looking along its direction) a point is on.
    pub fn side_of(&self, north_m: f64, east_m: f64) -> Side {
        if self.signed_distance_m(north_m, east_m) >= 0.0 {
            Side::Starboard
        } else {
            Side::Port
        }
    }

    /// The same line through the same centroid, its direction drawn towards `heading_rad` (a
    /// line's direction known over a long baseline, such as the farm map's) by how short this
    /// fit is: a fit spanning `baseline_m` keeps half its own turn, a shorter one less. A rope
    /// wavers by decimetres over metres, so a few metres' fit turns by degrees from ping to
    /// ping, and a path extrapolated along it swings the vehicle across its standoff.
    pub fn steadied(&self, heading_rad: f64, baseline_m: f64) -> RopeLine {
        let span = (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1]);
        let own = self.heading_rad();
        // The prior's orientation nearer this fit's (a line has two).
        let mut turn = wrap(own - heading_rad);
        if turn.abs() > std::f64::consts::FRAC_PI_2 {
            turn = wrap(turn + std::f64::consts::PI);
        }
        let weight = if baseline_m > 0.0 {
            span * span / (span * span + baseline_m * baseline_m)
        } else {
            1.0
        };
        let h = own - turn * (1.0 - weight);
        let direction = [h.cos(), h.sin()];
        let along = |q: [f64; 2]| {
            let t = (q[0] - self.point[0]) * direction[0] + (q[1] - self.point[1]) * direction[1];
            [
                self.point[0] + t * direction[0],
                self.point[1] + t * direction[1],
            ]
        };
        RopeLine {
            direction,
            start: along(self.start),
            end: along(self.end),
            ..*self
        }
    }
}

/// An angle wrapped to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r > std::f64::consts::PI {
        r - std::f64::consts::TAU
    } else {
        r
    }
}

/// A straight path to follow: from `start` to `end`, local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffsetPath {
    pub start: [f64; 2],
    pub end: [f64; 2],
    pub heading_rad: f64,
}

/// The rope line shifted by `standoff_m` towards `vehicle_side` (the side of the rope, looking along
/// its direction, that the vehicle is on; see [`RopeLine::side_of`]).
pub fn offset_path(fit: &RopeLine, standoff_m: f64, vehicle_side: Side) -> OffsetPath {
    let sign = match vehicle_side {
        Side::Starboard => 1.0,
        Side::Port => -1.0,
    };
    let normal = [
        -fit.direction[1] * sign * standoff_m,
        fit.direction[0] * sign * standoff_m,
    ];
    OffsetPath {
        start: [fit.start[0] + normal[0], fit.start[1] + normal[1]],
        end: [fit.end[0] + normal[0], fit.end[1] + normal[1]],
        heading_rad: fit.heading_rad(),
    }
}

/// The newest rope detections and their line.
#[derive(Debug, Clone, Default)]
pub struct RopeTracker {
    pub config: RopeTrackerConfig,
    points: VecDeque<[f64; 2]>,
}

impl RopeTracker {
    pub fn new(config: RopeTrackerConfig) -> Self {
        RopeTracker {
            config,
            points: VecDeque::new(),
        }
    }

    /// Add a rope detection; non-finite points are ignored. The oldest leaves a full window.
    pub fn push(&mut self, north_m: f64, east_m: f64) {
        if !(north_m.is_finite() && east_m.is_finite()) || self.config.window == 0 {
            return;
        }
        while self.points.len() >= self.config.window {
            self.points.pop_front();
        }
        self.points.push_back([north_m, east_m]);
    }

    /// Forget all detections (a new rope).
    pub fn clear(&mut self) {
        self.points.clear();
    }

    /// Detections held.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The RANSAC line through the window, once it holds `min_count` detections.
    pub fn fit(&self) -> Option<RopeLine> {
        if self.points.len() < self.config.min_count.max(2) {
            return None;
        }
        let pts: Vec<[f64; 2]> = self.points.iter().copied().collect();
        ransac_line(
            &pts,
            self.config.inlier_threshold_m,
            self.config.max_trials,
            self.config.seed,
        )
        .ok()
        .flatten()
    }
}

/// Seeded RANSAC line (MSAC scoring, perpendicular residuals), refined by total least squares on
/// the inliers. `Ok(None)` when all points coincide.
pub fn ransac_line(
    points: &[[f64; 2]],
    inlier_threshold_m: f64,
    max_trials: usize,
    seed: u64,
) -> Result<Option<RopeLine>, PerceptionError> {
    super::error::check_points(points)?;
    if points.len() < 2 {
        return Err(PerceptionError::TooFewPoints {
            what: "RANSAC line",
            got: points.len(),
            needed: 2,
        });
    }
    if !(inlier_threshold_m.is_finite() && inlier_threshold_m > 0.0) {
        return Err(PerceptionError::BadConfig {
            name: "inlier_threshold_m",
            value: inlier_threshold_m,
            why: "must be positive",
        });
    }
    let n = points.len();
    let thr2 = inlier_threshold_m * inlier_threshold_m;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut best: Option<([f64; 2], [f64; 2], f64)> = None;
    let mut needed = max_trials.max(1);
    let mut trial = 0;
    while trial < needed {
        trial += 1;
        let i = rng.random_range(0..n);
        let mut j = rng.random_range(0..n - 1);
        if j >= i {
            j += 1;
        }
        let (p, q) = (points[i], points[j]);
        let (dn, de) = (q[0] - p[0], q[1] - p[1]);
        let len = dn.hypot(de);
        if len <= f64::EPSILON * (p[0].abs() + p[1].abs() + 1.0) {
            continue;
        }
        let dir = [dn / len, de / len];
        let cost: f64 = points
            .iter()
            .map(|r| {
                let d = -(r[0] - p[0]) * dir[1] + (r[1] - p[1]) * dir[0];
                (d * d).min(thr2)
            })
            .sum();
        if best.is_none_or(|b| cost < b.2) {
            best = Some((p, dir, cost));
            // Stop once an all-inlier sample was drawn with STOP_PROBABILITY (scikit-learn's rule).
            let inliers = points
                .iter()
                .filter(|r| {
                    let d = -(r[0] - p[0]) * dir[1] + (r[1] - p[1]) * dir[0];
                    d * d <= thr2
                })
                .count();
            let w = inliers as f64 / n as f64;
            let dynamic = ((1.0 - STOP_PROBABILITY).ln() / (1.0 - w * w).ln()).ceil();
            if dynamic.is_finite() && dynamic >= 0.0 {
                needed = needed.min((dynamic as usize).max(MIN_TRIALS));
            }
        }
    }
    let Some((mut p, mut dir, _)) = best else {
        return Ok(None);
    };
    let mut inliers: Vec<usize> = Vec::with_capacity(n);
    for _ in 0..3 {
        inliers.clear();
        inliers.extend((0..n).filter(|&k| {
            let r = points[k];
            let d = -(r[0] - p[0]) * dir[1] + (r[1] - p[1]) * dir[0];
            d * d <= thr2
        }));
        if inliers.len() < 2 {
            break;
        }
        let (c, d) = total_least_squares(points, &inliers);
        p = c;
        dir = d;
    }
    if inliers.len() < 2 {
        return Ok(None);
    }
    // Orient from the oldest inlier towards the newest.
    let (first, last) = (points[inliers[0]], points[inliers[inliers.len() - 1]]);
    if (last[0] - first[0]) * dir[0] + (last[1] - first[1]) * dir[1] < 0.0 {
        dir = [-dir[0], -dir[1]];
    }
    let along = |r: [f64; 2]| (r[0] - p[0]) * dir[0] + (r[1] - p[1]) * dir[1];
    let (mut lo, mut hi, mut ss) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
    for &k in &inliers {
        let a = along(points[k]);
        lo = lo.min(a);
        hi = hi.max(a);
        let d = -(points[k][0] - p[0]) * dir[1] + (points[k][1] - p[1]) * dir[0];
        ss += d * d;
    }
    Ok(Some(RopeLine {
        point: p,
        direction: dir,
        start: [p[0] + lo * dir[0], p[1] + lo * dir[1]],
        end: [p[0] + hi * dir[0], p[1] + hi * dir[1]],
        inlier_ratio: inliers.len() as f64 / n as f64,
        n: inliers.len(),
        rms_m: (ss / inliers.len() as f64).sqrt(),
    }))
}

/// Centroid and principal direction of the chosen points.
fn total_least_squares(points: &[[f64; 2]], idx: &[usize]) -> ([f64; 2], [f64; 2]) {
    let m = idx.len() as f64;
    let (mut cn, mut ce) = (0.0, 0.0);
    for &k in idx {
        cn += points[k][0];
        ce += points[k][1];
    }
    cn /= m;
    ce /= m;
    let (mut snn, mut see, mut sne) = (0.0, 0.0, 0.0);
    for &k in idx {
        let (a, b) = (points[k][0] - cn, points[k][1] - ce);
        snn += a * a;
        see += b * b;
        sne += a * b;
    }
    let angle = 0.5 * (2.0 * sne).atan2(snn - see);
    ([cn, ce], [angle.cos(), angle.sin()])
}

/// RANSAC over `points` with the rope tracker's own settings: the fit the tracker would make, for
/// comparisons against other implementations.
pub fn fit_rope_line(points: &[[f64; 2]]) -> Option<RopeLine> {
    let c = RopeTrackerConfig::default();
    ransac_line(points, c.inlier_threshold_m, c.max_trials, c.seed)
        .ok()
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    fn rope_points(seed: u64, heading: f64, n: usize, outlier_frac: f64) -> Vec<[f64; 2]> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.1).unwrap();
        (0..n)
            .map(|i| {
                if rng.random::<f64>() < outlier_frac {
                    [rng.random_range(-10.0..30.0), rng.random_range(-10.0..30.0)]
                } else {
                    let s = i as f64 * 0.4;
                    let off = noise.sample(&mut rng);
                    [
                        5.0 + s * heading.cos() - off * heading.sin(),
                        2.0 + s * heading.sin() + off * heading.cos(),
                    ]
                }
            })
            .collect()
    }

    #[test]
    fn recovers_a_rope_through_outliers_within_a_degree() {
        for seed in 0..8 {
            let h = 0.3 + seed as f64 * 0.7;
            let mut t = RopeTracker::default();
            for p in rope_points(seed, h, 60, 0.2) {
                t.push(p[0], p[1]);
            }
            assert_eq!(t.len(), 50);
            let f = t.fit().unwrap();
            let err = hardware::pose::wrap_angle(f.heading_rad() - h).abs();
            assert!(err < 1f64.to_radians(), "seed {seed}: {err}");
            assert!(f.signed_distance_m(5.0, 2.0).abs() < 0.1);
            assert!(f.inlier_ratio > 0.6 && f.inlier_ratio < 0.95);
        }
    }

    #[test]
    fn no_fit_before_min_count_and_repeatable_after() {
        let mut t = RopeTracker::default();
        for p in rope_points(1, 1.0, 15, 0.0) {
            t.push(p[0], p[1]);
        }
        assert!(t.fit().is_none());
        t.push(f64::NAN, 1.0);
        assert_eq!(t.len(), 15);
        for p in rope_points(2, 1.0, 10, 0.2) {
            t.push(p[0], p[1]);
        }
        assert_eq!(t.fit(), t.fit());
    }

    /// A fit from (0, 0) along `heading` over `span` m, as the tracker would give it.
    fn fit_along(heading: f64, span: f64) -> RopeLine {
        let d = [heading.cos(), heading.sin()];
        RopeLine {
            point: [0.5 * span * d[0], 0.5 * span * d[1]],
            direction: d,
            start: [0.0, 0.0],
            end: [span * d[0], span * d[1]],
            inlier_ratio: 1.0,
            n: 50,
            rms_m: 0.1,
        }
    }

    #[test]
    fn a_short_fit_keeps_little_of_its_turn_from_the_line_and_a_long_one_most() {
        let turn = 6f64.to_radians();
        let short = fit_along(turn, 5.0).steadied(0.0, 10.0);
        let long = fit_along(turn, 40.0).steadied(0.0, 10.0);
        // 5 m against a 10 m baseline keeps a fifth of the turn; 40 m keeps 16/17.
        assert!((short.heading_rad() - turn * 0.2).abs() < 1e-9);
        assert!((long.heading_rad() - turn * 16.0 / 17.0).abs() < 1e-9);
        // The centroid stays where the detections are; the ends stay on the line through it.
        assert_eq!(short.point, fit_along(turn, 5.0).point);
        assert!(short.signed_distance_m(short.end[0], short.end[1]).abs() < 1e-9);
        assert!(
            short
                .signed_distance_m(short.start[0], short.start[1])
                .abs()
                < 1e-9
        );
    }

    #[test]
    fn steadying_keeps_the_fit_s_own_direction_of_travel() {
        // The line's direction given the other way round (a pass against the farm heading).
        let fit = fit_along(std::f64::consts::PI + 0.1, 5.0);
        let steady = fit.steadied(0.0, 10.0);
        let expected = std::f64::consts::PI + 0.1 * 0.2;
        assert!(super::wrap(steady.heading_rad() - expected).abs() < 1e-9);
        assert!(steady.direction[0] < 0.0);
    }

    #[test]
    fn offset_path_lies_on_the_vehicle_side() {
        let pts = rope_points(3, 0.0, 30, 0.0);
        let f = ransac_line(&pts, 0.5, 100, 0).unwrap().unwrap();
        let vehicle = (8.0, 6.0);
        let side = f.side_of(vehicle.0, vehicle.1);
        assert_eq!(side, Side::Starboard);
        let path = offset_path(&f, 3.0, side);
        assert!((f.signed_distance_m(path.start[0], path.start[1]) - 3.0).abs() < 1e-9);
        let port = offset_path(&f, 3.0, Side::Port);
        assert!((f.signed_distance_m(port.end[0], port.end[1]) + 3.0).abs() < 1e-9);
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        assert!(ransac_line(&[[1.0, 1.0]], 0.5, 10, 0).is_err());
        assert_eq!(ransac_line(&[[1.0, 1.0]; 5], 0.5, 10, 0), Ok(None));
        assert!(ransac_line(&[[1.0, f64::NAN], [0.0, 0.0]], 0.5, 10, 0).is_err());
        assert!(ransac_line(&[[1.0, 1.0], [0.0, 0.0]], 0.0, 10, 0).is_err());
    }
}
