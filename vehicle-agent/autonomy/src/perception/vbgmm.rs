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
/// Most Lloyd iterations of one trimmed k-means start (the VB iterations refine after it).
const LLOYD_MAX_ITER: usize = 5;
/// A Lloyd iteration lowering the trimmed cost by less than this fraction ends the start.
const LLOYD_REL_TOL: f64 = 1e-4;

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
    /// Convergence: largest change of a component mean between iterations, m (the default 1 mm is
    /// far below a buoy's position uncertainty; tighter only adds iterations).
    pub tol_m: f64,
    /// Trimmed k-means restarts for the initialisation; the lowest cost wins.
    pub n_init: usize,
    /// At most this many points (a seeded sample) seed the initialisation (500 is 60 per buoy
    /// of an 8-buoy farm; the variational iterations then use every point).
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
            tol_m: 1e-3,
            n_init: 3,
            init_sample: 500,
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

/// Sufficient statistics over the responsibilities, flat: n, sum x, sum y, sum xx, sum xy, sum yy.
type Stats = [f64; 6];

/// What the E-step needs of one component: its mean, its expected precision (upper triangle) and
/// the constant part of its log responsibility.
#[derive(Debug, Clone, Copy)]
struct Gauss {
    mean: [f64; 2],
    prec: [f64; 3],
    log_const: f64,
}

impl Gauss {
    fn log_rho(&self, x: &[f64; 2]) -> f64 {
        let (dx, dy) = (x[0] - self.mean[0], x[1] - self.mean[1]);
        self.log_const
            - 0.5 * (self.prec[0] * dx * dx + 2.0 * self.prec[1] * dx * dy + self.prec[2] * dy * dy)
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
        .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
    let centre = [centre[0] / n as f64, centre[1] / n as f64];
    let xs: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [p[0] - centre[0], p[1] - centre[1]])
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for x in &xs {
        for d in 0..2 {
            lo[d] = lo[d].min(x[d]);
            hi[d] = hi[d].max(x[d]);
        }
    }
    let log_area = ((hi[0] - lo[0]).max(1.0) * (hi[1] - lo[1]).max(1.0)).ln();

    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    let centres = init_centres(&xs, k_max, config, &mut rng);

    // Hard initial responsibilities: nearest centre, the farthest trim_fraction to the background.
    let mut stats = vec![[0.0; 6]; centres.len()];
    let mut bg_count = 0.0;
    {
        let d2: Vec<(usize, f64)> = xs.iter().map(|x| nearest(&centres, x)).collect();
        let mut scratch: Vec<f64> = d2.iter().map(|d| d.1).collect();
        let thr = trim_threshold(&mut scratch, config.trim_fraction);
        for (x, &(k, d)) in xs.iter().zip(&d2) {
            if config.outlier_component && d > thr {
                bg_count += 1.0;
            } else {
                add_stats(&mut stats[k], 1.0, x);
            }
        }
    }
    let alpha0 = config
        .weight_concentration_prior
        .unwrap_or(1.0 / max_components as f64);
    let psi0 = Matrix2::identity()
        * (config.degrees_of_freedom_prior * config.covariance_prior_std_m.powi(2));
    let m_step = |s: &Stats| -> Params {
        let nk = s[0] + COUNT_EPS;
        let xbar = Vector2::new(s[1], s[2]) / nk;
        let s2 = Matrix2::new(s[3], s[4], s[4], s[5]);
        let sk = s2 / nk - xbar * xbar.transpose() + Matrix2::identity() * config.reg_covar_m2;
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
    let mut log_rho = vec![0.0; k_max];
    let mut gauss: Vec<Gauss> = Vec::with_capacity(k_max);
    let mut acc: Vec<Stats> = Vec::with_capacity(k_max);
    loop {
        // One E-step (responsibilities folded straight into the statistics) and one M-step.
        let bg_const = expectations(&params, bg_alpha, log_area, config, &mut gauss);
        acc.clear();
        acc.resize(params.len(), [0.0; 6]);
        let bg_acc = e_step(&xs, &gauss, bg_const, &mut log_rho, &mut acc);
        let mut shift: f64 = 0.0;
        for (p, s) in params.iter_mut().zip(&acc) {
            let new = m_step(s);
            shift = shift.max((new.mean - p.mean).norm());
            *p = new;
        }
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
    let bg_const = expectations(&params, bg_alpha, log_area, config, &mut gauss);
    let (labels, outliers) = xs
        .iter()
        .map(|x| {
            let mut best = (f64::NEG_INFINITY, None);
            for (j, g) in gauss.iter().enumerate() {
                let l = g.log_rho(x);
                if l > best.0 {
                    best = (l, Some(j));
                }
            }
            (best.1, bg_const > best.0)
        })
        .unzip();
    let total_alpha: f64 = params.iter().map(|p| p.alpha).sum::<f64>()
        + if config.outlier_component {
            bg_alpha
        } else {
            0.0
        };
    let components = params
        .iter()
        .map(|p| Component {
            mean: [p.mean.x + centre[0], p.mean.y + centre[1]],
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

fn add_stats(s: &mut Stats, r: f64, x: &[f64; 2]) {
    let (rx, ry) = (r * x[0], r * x[1]);
    s[0] += r;
    s[1] += rx;
    s[2] += ry;
    s[3] += rx * x[0];
    s[4] += rx * x[1];
    s[5] += ry * x[1];
}

/// Per-component E-step constants into `out`; returns the background's log responsibility
/// (minus infinity without a background).
fn expectations(
    params: &[Params],
    bg_alpha: f64,
    log_area: f64,
    config: &VbgmmConfig,
    out: &mut Vec<Gauss>,
) -> f64 {
    let sum_alpha: f64 = params.iter().map(|p| p.alpha).sum::<f64>()
        + if config.outlier_component {
            bg_alpha
        } else {
            0.0
        };
    let psi_sum = digamma(sum_alpha.max(f64::MIN_POSITIVE));
    out.clear();
    out.extend(params.iter().map(|p| {
        let det = p.cov.determinant().max(f64::MIN_POSITIVE);
        let inv = p.cov.try_inverse().unwrap_or_else(Matrix2::identity);
        let e_log_det = digamma(0.5 * p.nu) + digamma(0.5 * (p.nu - 1.0)) + 2.0 * 2f64.ln()
            - 2.0 * p.nu.ln()
            - det.ln();
        Gauss {
            mean: [p.mean.x, p.mean.y],
            prec: [inv[(0, 0)], inv[(0, 1)], inv[(1, 1)]],
            log_const: digamma(p.alpha) - psi_sum + 0.5 * e_log_det
                - (2.0 * std::f64::consts::PI).ln()
                - 1.0 / p.beta,
        }
    }));
    if config.outlier_component {
        digamma(bg_alpha) - psi_sum - log_area
    } else {
        f64::NEG_INFINITY
    }
}

/// Responsibilities of every point, accumulated straight into `acc` (one entry per component);
/// returns the background's total responsibility. `log_rho` is scratch of at least `gauss.len()`.
fn e_step(
    xs: &[[f64; 2]],
    gauss: &[Gauss],
    bg_const: f64,
    log_rho: &mut [f64],
    acc: &mut [Stats],
) -> f64 {
    let k = gauss.len();
    let log_rho = &mut log_rho[..k];
    let acc = &mut acc[..k];
    let mut bg_acc = 0.0;
    for x in xs {
        let mut best = bg_const;
        for (l, g) in log_rho.iter_mut().zip(gauss) {
            *l = g.log_rho(x);
            best = fmax(best, *l);
        }
        let floor = best - LOG_RESP_CUTOFF;
        let mut total = 0.0;
        for l in log_rho.iter_mut() {
            *l = if *l > floor { (*l - best).exp() } else { 0.0 };
            total += *l;
        }
        let bg = if bg_const > floor {
            (bg_const - best).exp()
        } else {
            0.0
        };
        total += bg;
        let inv_total = 1.0 / total;
        for (r, a) in log_rho.iter().zip(acc.iter_mut()) {
            if *r > 0.0 {
                add_stats(a, r * inv_total, x);
            }
        }
        bg_acc += bg * inv_total;
    }
    bg_acc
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
    if !(c.tol_m > 0.0 && c.tol_m.is_finite()) {
        return bad("tol_m", c.tol_m, "must be positive");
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

/// Minimum and maximum of numbers known not to be NaN (the inputs are checked finite), without
/// `f64::min`'s NaN handling in the hot loops.
fn fmin(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

fn fmax(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

fn nearest(centres: &[[f64; 2]], x: &[f64; 2]) -> (usize, f64) {
    centres
        .iter()
        .enumerate()
        .fold((0, f64::INFINITY), |b, (j, c)| {
            let d = dist2(x, c);
            if d < b.1 {
                (j, d)
            } else {
                b
            }
        })
}

/// The squared distance beyond which the farthest `trim` fraction lies (reorders `d2`).
fn trim_threshold(d2: &mut [f64], trim: f64) -> f64 {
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
    xs: &[[f64; 2]],
    k: usize,
    config: &VbgmmConfig,
    rng: &mut ChaCha8Rng,
) -> Vec<[f64; 2]> {
    let sample: Vec<[f64; 2]> = if xs.len() > config.init_sample.max(k) {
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
    let mut assign: Vec<(usize, f64)> = Vec::with_capacity(sample.len());
    let mut scratch: Vec<f64> = Vec::with_capacity(sample.len());
    let mut sums = vec![([0.0; 2], 0usize); k];
    let mut best: Option<(f64, Vec<[f64; 2]>)> = None;
    for _ in 0..config.n_init.max(1) {
        let mut c = kmeans_pp(&sample, k, rng);
        let mut cost = f64::INFINITY;
        for _ in 0..LLOYD_MAX_ITER {
            assign.clear();
            assign.extend(sample.iter().map(|x| nearest(&c, x)));
            scratch.clear();
            scratch.extend(assign.iter().map(|a| a.1));
            let thr = trim_threshold(&mut scratch, config.trim_fraction);
            sums.iter_mut().for_each(|s| *s = ([0.0; 2], 0));
            let mut new_cost = 0.0;
            for (x, &(j, d)) in sample.iter().zip(&assign) {
                if d <= thr {
                    sums[j].0[0] += x[0];
                    sums[j].0[1] += x[1];
                    sums[j].1 += 1;
                    new_cost += d;
                }
            }
            for (cj, (s, m)) in c.iter_mut().zip(&sums) {
                if *m > 0 {
                    *cj = [s[0] / *m as f64, s[1] / *m as f64];
                }
            }
            let done = new_cost >= cost * (1.0 - LLOYD_REL_TOL);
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
fn kmeans_pp(xs: &[[f64; 2]], k: usize, rng: &mut ChaCha8Rng) -> Vec<[f64; 2]> {
    let mut centres = vec![xs[rng.random_range(0..xs.len())]];
    let mut d2: Vec<f64> = xs.iter().map(|x| dist2(x, &centres[0])).collect();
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
            let c = xs[pick];
            let pot: f64 = xs
                .iter()
                .zip(&d2)
                .map(|(x, d)| fmin(*d, dist2(x, &c)))
                .sum();
            if best.is_none_or(|b| pot < b.0) {
                best = Some((pot, pick));
            }
        }
        let Some((_, pick)) = best else { break };
        let c = xs[pick];
        for (x, d) in xs.iter().zip(d2.iter_mut()) {
            *d = fmin(*d, dist2(x, &c));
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
