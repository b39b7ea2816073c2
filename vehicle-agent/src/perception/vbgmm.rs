//! Buoy clustering: a variational Bayesian Gaussian mixture (Dirichlet prior on the weights,
//! Gauss-Wishart on the components) in the plane, with a uniform background component that
//! absorbs outlier detections, and pruning of components the data do not support.
//!
//! Written on nalgebra's fixed 2x2 types; deterministic for a given seed. Must never allocate per
//! point inside an iteration or read truth.

use super::error::{check_points, PerceptionError};
use nalgebra::{Matrix2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Responsibilities below exp(-36) relative to a point's best component are dropped as zero.
const LOG_RESP_CUTOFF: f64 = 36.0;
/// scikit-learn's guard against empty components (10 * float eps).
const COUNT_EPS: f64 = 10.0 * f64::EPSILON;

/// Priors and stopping rules. Defaults are Kelpie's: a weak mean prior (scikit-learn's default 1
/// pulls means toward the data centroid when detections are few) and a covariance prior at the
/// expected spread of one buoy's detections instead of the whole data set's.
#[derive(Debug, Clone, PartialEq)]
pub struct VbgmmConfig {
    /// Dirichlet concentration per Gaussian component; `None` = 1 / max_components (sparse).
    pub weight_concentration_prior: Option<f64>,
    /// beta_0, precision of the prior on component means (relative to the component precision).
    pub mean_precision_prior: f64,
    /// Expected one-sigma spread of one buoy's detections, m (sets the Wishart prior).
    pub covariance_prior_std_m: f64,
    /// nu_0, Wishart degrees of freedom (>= 2 in the plane).
    pub degrees_of_freedom_prior: f64,
    /// Whether a uniform background component models outliers.
    pub outlier_component: bool,
    /// Dirichlet concentration of the background component.
    pub outlier_concentration_prior: f64,
    /// Components expecting fewer points than this are pruned.
    pub min_points: f64,
    /// Components whose means are closer than this are merged (the smaller is dropped), m.
    pub merge_distance_m: f64,
    /// Added to the diagonal of every covariance, m^2 (scikit-learn's reg_covar).
    pub reg_covar_m2: f64,
    pub max_iter: usize,
    /// Convergence: largest change of a component mean between iterations, m.
    pub tol_m: f64,
    /// Trimmed k-means restarts for the initialisation; the lowest cost wins.
    pub n_init: usize,
    /// At most this many points (a seeded sample) seed the initialisation.
    pub init_sample: usize,
    /// Fraction of farthest points ignored by the trimmed k-means.
    pub trim_fraction: f64,
    pub seed: u64,
}

impl Default for VbgmmConfig {
    fn default() -> Self {
        VbgmmConfig {
            weight_concentration_prior: None,
            mean_precision_prior: 1e-3,
            covariance_prior_std_m: 0.5,
            degrees_of_freedom_prior: 2.0,
            outlier_component: true,
            outlier_concentration_prior: 1.0,
            min_points: 3.0,
            merge_distance_m: 1.0,
            reg_covar_m2: 1e-6,
            max_iter: 200,
            tol_m: 1e-5,
            n_init: 3,
            init_sample: 1000,
            trim_fraction: 0.15,
            seed: 0,
        }
    }
}

/// One Gaussian component: a buoy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    /// (north_m, east_m).
    pub mean: [f64; 2],
    /// Spread of the detections, m^2.
    pub covariance: [[f64; 2]; 2],
    /// Expected mixture weight.
    pub weight: f64,
    /// Expected number of detections it explains.
    pub count: f64,
}

impl Component {
    /// Covariance of the mean itself (spread / count), m^2: the buoy position's uncertainty.
    pub fn mean_covariance(&self) -> [[f64; 2]; 2] {
        let c = self.count.max(1.0);
        let s = self.covariance;
        [[s[0][0] / c, s[0][1] / c], [s[1][0] / c, s[1][1] / c]]
    }
}

/// The fitted mixture.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mixture {
    pub components: Vec<Component>,
    /// Expected weight of the background (outlier) component.
    pub outlier_weight: f64,
    /// Per input point: its most responsible Gaussian component (`None` only without components).
    pub labels: Vec<Option<usize>>,
    /// Per input point: whether the background explains it better than any buoy (an outlier).
    pub outliers: Vec<bool>,
    pub iterations: usize,
    pub converged: bool,
}

/// A clusterer with its configuration; see [`fit_vbgmm`].
#[derive(Debug, Clone, Default)]
pub struct BuoyClusterer {
    pub config: VbgmmConfig,
    /// The prior's buoy count: the most components the fit may use.
    pub max_components: usize,
}

impl BuoyClusterer {
    pub fn fit(&self, points: &[[f64; 2]]) -> Result<Mixture, PerceptionError> {
        fit_vbgmm(points, self.max_components, &self.config)
    }
}

/// Digamma function for x > 0 (recurrence to x >= 10, then the asymptotic series; error < 1e-14).
pub fn digamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let f = 1.0 / (x * x);
    acc + x.ln()
        - 0.5 / x
        - f * (1.0 / 12.0
            - f * (1.0 / 120.0 - f * (1.0 / 252.0 - f * (1.0 / 240.0 - f * (1.0 / 132.0)))))
}

/// Variational parameters of one Gaussian component (data centred).
#[derive(Debug, Clone, Copy)]
struct Params {
    alpha: f64,
    beta: f64,
    nu: f64,
    mean: Vector2<f64>,
    cov: Matrix2<f64>,
    count: f64,
}

/// Sufficient statistics accumulated over the responsibilities.
#[derive(Debug, Clone, Copy)]
struct Stats {
    n: f64,
    s1: Vector2<f64>,
    s2: Matrix2<f64>,
}

impl Stats {
    const ZERO: Stats = Stats {
        n: 0.0,
        s1: Vector2::new(0.0, 0.0),
        s2: Matrix2::new(0.0, 0.0, 0.0, 0.0),
    };
    fn add(&mut self, r: f64, x: &Vector2<f64>) {
        self.n += r;
        self.s1 += x * r;
        self.s2 += x * x.transpose() * r;
    }
}

/// Fit the mixture to `points` with at most `max_components` Gaussians. An empty input gives an
/// empty mixture; fewer points than components lowers the component count to the point count.
pub fn fit_vbgmm(
    points: &[[f64; 2]],
    max_components: usize,
    config: &VbgmmConfig,
) -> Result<Mixture, PerceptionError> {
    if max_components == 0 {
        return Err(PerceptionError::NoComponents);
    }
    check_points(points)?;
    validate(config)?;
    if points.is_empty() {
        return Ok(Mixture {
            converged: true,
            ..Mixture::default()
        });
    }
    let n = points.len();
    let k_max = max_components.min(n);
    // Centre the data so second moments do not cancel.
    let centre = points
        .iter()
        .fold(Vector2::zeros(), |a, p| a + Vector2::new(p[0], p[1]))
        / n as f64;
    let xs: Vec<Vector2<f64>> = points
        .iter()
        .map(|p| Vector2::new(p[0], p[1]) - centre)
        .collect();
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for x in &xs {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    let extent = hi - lo;
    let log_area = (extent.x.max(1.0) * extent.y.max(1.0)).ln();

    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let centres = init_centres(&xs, k_max, config, &mut rng);

    // Hard initial responsibilities: nearest centre, the farthest trim_fraction to the background.
    let mut stats = vec![Stats::ZERO; centres.len()];
    let mut bg_count = 0.0;
    {
        let d2: Vec<(usize, f64)> = xs.iter().map(|x| nearest(&centres, x)).collect();
        let thr = trim_threshold(d2.iter().map(|d| d.1).collect(), config.trim_fraction);
        for (x, &(k, d)) in xs.iter().zip(&d2) {
            if config.outlier_component && d > thr {
                bg_count += 1.0;
            } else {
                stats[k].add(1.0, x);
            }
        }
    }
    let alpha0 = config
        .weight_concentration_prior
        .unwrap_or(1.0 / max_components as f64);
    let psi0 = Matrix2::identity()
        * (config.degrees_of_freedom_prior * config.covariance_prior_std_m.powi(2));
    let m_step = |s: &Stats| -> Params {
        let nk = s.n + COUNT_EPS;
        let xbar = s.s1 / nk;
        let sk = s.s2 / nk - xbar * xbar.transpose() + Matrix2::identity() * config.reg_covar_m2;
        let beta = config.mean_precision_prior + nk;
        let nu = config.degrees_of_freedom_prior + nk;
        // Prior mean m0 = data mean = 0 after centring.
        let cov =
            (psi0 + sk * nk + xbar * xbar.transpose() * (nk * config.mean_precision_prior / beta))
                / nu;
        Params {
            alpha: alpha0 + nk,
            beta,
            nu,
            mean: xbar * (nk / beta),
            cov,
            count: nk,
        }
    };
    let mut params: Vec<Params> = stats.iter().map(m_step).collect();
    let mut bg_alpha = config.outlier_concentration_prior + bg_count;

    let mut iterations = 0;
    let converged;
    let mut log_rho = vec![0.0; k_max + 1];
    loop {
        // One E-step (responsibilities folded straight into the statistics) and one M-step.
        let k = params.len();
        let sum_alpha: f64 = params.iter().map(|p| p.alpha).sum::<f64>()
            + if config.outlier_component {
                bg_alpha
            } else {
                0.0
            };
        let psi_sum = digamma(sum_alpha);
        let consts: Vec<(f64, Matrix2<f64>)> = params
            .iter()
            .map(|p| {
                let det = p.cov.determinant().max(f64::MIN_POSITIVE);
                let inv = p.cov.try_inverse().unwrap_or_else(Matrix2::identity);
                let e_log_det = digamma(0.5 * p.nu) + digamma(0.5 * (p.nu - 1.0)) + 2.0 * 2f64.ln()
                    - 2.0 * p.nu.ln()
                    - det.ln();
                let c = digamma(p.alpha) - psi_sum + 0.5 * e_log_det
                    - (2.0 * std::f64::consts::PI).ln()
                    - 1.0 / p.beta;
                (c, inv)
            })
            .collect();
        let bg_const = if config.outlier_component {
            digamma(bg_alpha) - psi_sum - log_area
        } else {
            f64::NEG_INFINITY
        };
        let mut acc = vec![Stats::ZERO; k];
        let mut bg_acc = 0.0;
        for x in &xs {
            let mut best = bg_const;
            for (j, (c, inv)) in consts.iter().enumerate() {
                let d = x - params[j].mean;
                let q = inv[(0, 0)] * d.x * d.x
                    + 2.0 * inv[(0, 1)] * d.x * d.y
                    + inv[(1, 1)] * d.y * d.y;
                let l = c - 0.5 * q;
                log_rho[j] = l;
                best = best.max(l);
            }
            let mut total = 0.0;
            for l in log_rho.iter_mut().take(k) {
                *l = if *l > best - LOG_RESP_CUTOFF {
                    (*l - best).exp()
                } else {
                    0.0
                };
                total += *l;
            }
            let bg = if bg_const > best - LOG_RESP_CUTOFF {
                (bg_const - best).exp()
            } else {
                0.0
            };
            total += bg;
            for (j, r) in log_rho.iter().take(k).enumerate() {
                if *r > 0.0 {
                    acc[j].add(r / total, x);
                }
            }
            bg_acc += bg / total;
        }
        let new: Vec<Params> = acc.iter().map(m_step).collect();
        let shift = new
            .iter()
            .zip(&params)
            .map(|(a, b)| (a.mean - b.mean).norm())
            .fold(0.0, f64::max);
        params = new;
        bg_alpha = config.outlier_concentration_prior + bg_acc;
        iterations += 1;
        let settled = shift < config.tol_m;
        if settled || iterations >= config.max_iter {
            // Prune what the data do not support, then let the rest settle again.
            let before = params.len();
            prune(&mut params, config);
            if params.len() == before || params.is_empty() {
                converged = settled;
                break;
            }
        }
    }

    // Labels from the final parameters.
    let (labels, outliers) = label(&xs, &params, bg_alpha, log_area, config);
    let total_alpha: f64 = params.iter().map(|p| p.alpha).sum::<f64>()
        + if config.outlier_component {
            bg_alpha
        } else {
            0.0
        };
    let components = params
        .iter()
        .map(|p| Component {
            mean: [p.mean.x + centre.x, p.mean.y + centre.y],
            covariance: [
                [p.cov[(0, 0)], p.cov[(0, 1)]],
                [p.cov[(1, 0)], p.cov[(1, 1)]],
            ],
            weight: p.alpha / total_alpha,
            count: p.count,
        })
        .collect();
    let outlier_weight = if config.outlier_component {
        bg_alpha / total_alpha
    } else {
        0.0
    };
    Ok(Mixture {
        components,
        outlier_weight,
        labels,
        outliers,
        iterations,
        converged,
    })
}

fn validate(c: &VbgmmConfig) -> Result<(), PerceptionError> {
    let bad = |name, value: f64, why| Err(PerceptionError::BadConfig { name, value, why });
    if !(c.mean_precision_prior > 0.0 && c.mean_precision_prior.is_finite()) {
        return bad(
            "mean_precision_prior",
            c.mean_precision_prior,
            "must be positive",
        );
    }
    if !(c.covariance_prior_std_m > 0.0 && c.covariance_prior_std_m.is_finite()) {
        return bad(
            "covariance_prior_std_m",
            c.covariance_prior_std_m,
            "must be positive",
        );
    }
    if !(c.degrees_of_freedom_prior > 1.0 && c.degrees_of_freedom_prior.is_finite()) {
        return bad(
            "degrees_of_freedom_prior",
            c.degrees_of_freedom_prior,
            "must exceed 1 (the plane's dimension - 1)",
        );
    }
    if let Some(a) = c.weight_concentration_prior {
        if !(a > 0.0 && a.is_finite()) {
            return bad("weight_concentration_prior", a, "must be positive");
        }
    }
    if !(c.outlier_concentration_prior > 0.0 && c.outlier_concentration_prior.is_finite()) {
        return bad(
            "outlier_concentration_prior",
            c.outlier_concentration_prior,
            "must be positive",
        );
    }
    if !(0.0..1.0).contains(&c.trim_fraction) {
        return bad("trim_fraction", c.trim_fraction, "must be in [0, 1)");
    }
    Ok(())
}

/// Drop components expecting fewer than `min_points`, then the smaller of any pair closer than
/// `merge_distance_m`.
fn prune(params: &mut Vec<Params>, config: &VbgmmConfig) {
    params.retain(|p| p.count >= config.min_points);
    params.sort_by(|a, b| b.count.total_cmp(&a.count));
    let mut kept: Vec<Params> = Vec::with_capacity(params.len());
    for p in params.drain(..) {
        if kept
            .iter()
            .all(|q| (q.mean - p.mean).norm() >= config.merge_distance_m)
        {
            kept.push(p);
        }
    }
    *params = kept;
}

/// Most responsible Gaussian per point, and whether the background beats it.
fn label(
    xs: &[Vector2<f64>],
    params: &[Params],
    bg_alpha: f64,
    log_area: f64,
    config: &VbgmmConfig,
) -> (Vec<Option<usize>>, Vec<bool>) {
    let sum_alpha: f64 = params.iter().map(|p| p.alpha).sum::<f64>()
        + if config.outlier_component {
            bg_alpha
        } else {
            0.0
        };
    let psi_sum = digamma(sum_alpha.max(f64::MIN_POSITIVE));
    let consts: Vec<(f64, Matrix2<f64>)> = params
        .iter()
        .map(|p| {
            let det = p.cov.determinant().max(f64::MIN_POSITIVE);
            let e_log_det = digamma(0.5 * p.nu) + digamma(0.5 * (p.nu - 1.0)) + 2.0 * 2f64.ln()
                - 2.0 * p.nu.ln()
                - det.ln();
            let c = digamma(p.alpha) - psi_sum + 0.5 * e_log_det
                - (2.0 * std::f64::consts::PI).ln()
                - 1.0 / p.beta;
            (c, p.cov.try_inverse().unwrap_or_else(Matrix2::identity))
        })
        .collect();
    let bg = if config.outlier_component {
        digamma(bg_alpha) - psi_sum - log_area
    } else {
        f64::NEG_INFINITY
    };
    xs.iter()
        .map(|x| {
            let mut best = (f64::NEG_INFINITY, None);
            for (j, (c, inv)) in consts.iter().enumerate() {
                let d = x - params[j].mean;
                let l = c - 0.5 * (d.transpose() * inv * d)[(0, 0)];
                if l > best.0 {
                    best = (l, Some(j));
                }
            }
            (best.1, bg > best.0)
        })
        .unzip()
}

fn nearest(centres: &[Vector2<f64>], x: &Vector2<f64>) -> (usize, f64) {
    centres
        .iter()
        .enumerate()
        .fold((0, f64::INFINITY), |b, (j, c)| {
            let d = (x - c).norm_squared();
            if d < b.1 {
                (j, d)
            } else {
                b
            }
        })
}

/// The squared distance beyond which the farthest `trim` fraction lies.
fn trim_threshold(mut d2: Vec<f64>, trim: f64) -> f64 {
    if d2.is_empty() || trim <= 0.0 {
        return f64::INFINITY;
    }
    let keep = ((d2.len() as f64) * (1.0 - trim)).ceil() as usize;
    let idx = keep.clamp(1, d2.len()) - 1;
    let (_, v, _) = d2.select_nth_unstable_by(idx, f64::total_cmp);
    *v
}

/// Trimmed k-means with greedy k-means++ seeding on a seeded sample; best of `n_init`.
fn init_centres(
    xs: &[Vector2<f64>],
    k: usize,
    config: &VbgmmConfig,
    rng: &mut ChaCha8Rng,
) -> Vec<Vector2<f64>> {
    let sample: Vec<Vector2<f64>> = if xs.len() > config.init_sample.max(k) {
        let mut idx: Vec<usize> = (0..xs.len()).collect();
        let m = config.init_sample.max(k);
        for i in 0..m {
            let j = rng.random_range(i..idx.len());
            idx.swap(i, j);
        }
        idx[..m].iter().map(|&i| xs[i]).collect()
    } else {
        xs.to_vec()
    };
    let mut best: Option<(f64, Vec<Vector2<f64>>)> = None;
    for _ in 0..config.n_init.max(1) {
        let mut c = kmeans_pp(&sample, k, rng);
        let mut cost = f64::INFINITY;
        for _ in 0..30 {
            let assign: Vec<(usize, f64)> = sample.iter().map(|x| nearest(&c, x)).collect();
            let thr = trim_threshold(assign.iter().map(|a| a.1).collect(), config.trim_fraction);
            let mut sums = vec![(Vector2::zeros(), 0usize); k];
            let mut new_cost = 0.0;
            for (x, &(j, d)) in sample.iter().zip(&assign) {
                if d <= thr {
                    sums[j].0 += x;
                    sums[j].1 += 1;
                    new_cost += d;
                }
            }
            for (cj, (s, m)) in c.iter_mut().zip(&sums) {
                if *m > 0 {
                    *cj = s / *m as f64;
                }
            }
            let done = new_cost >= cost * (1.0 - 1e-9);
            cost = new_cost;
            if done {
                break;
            }
        }
        if best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, c));
        }
    }
    best.map(|b| b.1).unwrap_or_default()
}

/// Greedy k-means++ (2 + ln k candidates per step, as scikit-learn).
fn kmeans_pp(xs: &[Vector2<f64>], k: usize, rng: &mut ChaCha8Rng) -> Vec<Vector2<f64>> {
    let mut centres = vec![xs[rng.random_range(0..xs.len())]];
    let mut d2: Vec<f64> = xs.iter().map(|x| (x - centres[0]).norm_squared()).collect();
    let trials = 2 + (k as f64).ln() as usize;
    while centres.len() < k {
        let total: f64 = d2.iter().sum();
        let mut best: Option<(f64, usize)> = None;
        for _ in 0..trials {
            let pick = if total > 0.0 {
                let mut r = rng.random::<f64>() * total;
                let mut idx = xs.len() - 1;
                for (i, d) in d2.iter().enumerate() {
                    r -= d;
                    if r <= 0.0 {
                        idx = i;
                        break;
                    }
                }
                idx
            } else {
                rng.random_range(0..xs.len())
            };
            let pot: f64 = xs
                .iter()
                .zip(&d2)
                .map(|(x, d)| d.min((x - xs[pick]).norm_squared()))
                .sum();
            if best.is_none_or(|b| pot < b.0) {
                best = Some((pot, pick));
            }
        }
        let Some((_, pick)) = best else { break };
        let c = xs[pick];
        for (x, d) in xs.iter().zip(d2.iter_mut()) {
            *d = d.min((x - c).norm_squared());
        }
        centres.push(c);
    }
    centres
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    /// Points, their true buoy (None = outlier), the buoys.
    type Truthed = (Vec<[f64; 2]>, Vec<Option<usize>>, Vec<[f64; 2]>);

    /// 8 buoys on two lines, `n` detections, 10 % uniform outliers. Returns points and truth labels.
    fn buoy_set(seed: u64, n: usize) -> Truthed {
        let buoys: Vec<[f64; 2]> = (0..8)
            .map(|i| [(i % 4) as f64 * 10.0, (i / 4) as f64 * 8.0])
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.4).unwrap();
        let mut pts = Vec::new();
        let mut truth = Vec::new();
        for i in 0..n {
            if i % 10 == 9 {
                pts.push([rng.random_range(-5.0..35.0), rng.random_range(-5.0..13.0)]);
                truth.push(None);
            } else {
                let b = rng.random_range(0..8);
                pts.push([
                    buoys[b][0] + noise.sample(&mut rng),
                    buoys[b][1] + noise.sample(&mut rng),
                ]);
                truth.push(Some(b));
            }
        }
        (pts, truth, buoys)
    }

    #[test]
    fn digamma_matches_known_values() {
        assert!((digamma(1.0) + 0.5772156649015329).abs() < 1e-12);
        assert!((digamma(0.5) + 1.9635100260214235).abs() < 1e-12);
        assert!((digamma(10.0) - 2.251752589066721).abs() < 1e-12);
    }

    #[test]
    fn finds_eight_buoys_through_outliers() {
        for seed in 0..5 {
            let (pts, truth, buoys) = buoy_set(seed, 400);
            let mix = fit_vbgmm(&pts, 8, &VbgmmConfig::default()).unwrap();
            assert_eq!(mix.components.len(), 8, "seed {seed}");
            for b in &buoys {
                let d = mix
                    .components
                    .iter()
                    .map(|c| (c.mean[0] - b[0]).hypot(c.mean[1] - b[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 0.3, "seed {seed}: buoy {b:?} off by {d}");
            }
            let flagged = truth
                .iter()
                .zip(&mix.outliers)
                .filter(|(t, o)| t.is_none() && **o)
                .count();
            let wrongly = truth
                .iter()
                .zip(&mix.outliers)
                .filter(|(t, o)| t.is_some() && **o)
                .count();
            assert!(
                wrongly <= 10,
                "seed {seed}: {wrongly} of 360 inliers flagged as outliers"
            );
            assert!(
                flagged >= 25,
                "seed {seed}: only {flagged} of 40 outliers flagged"
            );
        }
    }

    #[test]
    fn unsupported_components_are_pruned() {
        let (pts, _, _) = buoy_set(3, 300);
        let mix = fit_vbgmm(&pts, 12, &VbgmmConfig::default()).unwrap();
        assert_eq!(mix.components.len(), 8);
    }

    #[test]
    fn degenerate_inputs_are_handled() {
        let c = VbgmmConfig::default();
        assert_eq!(fit_vbgmm(&[], 8, &c).unwrap().components.len(), 0);
        assert_eq!(
            fit_vbgmm(&[[0.0, 0.0]], 0, &c),
            Err(PerceptionError::NoComponents)
        );
        assert!(fit_vbgmm(&[[0.0, f64::NAN]], 2, &c).is_err());
        let few = fit_vbgmm(&[[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]], 8, &c).unwrap();
        assert!(few.components.len() <= 1);
        assert_eq!(few.labels.len(), 3);
        let same = fit_vbgmm(&[[1.0, 1.0]; 20], 3, &c).unwrap();
        assert_eq!(same.components.len(), 1);
        assert!((same.components[0].mean[0] - 1.0).abs() < 1e-9);
    }
}
