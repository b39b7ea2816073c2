//! `vehicle-agent sss bench` and the Python-peer plumbing the cross-check tests share: write inputs
//! to a temp dir, run ruptures / scikit-learn on them, time Kelpie in-process on the same inputs.
//!
//! Shell code (processes, files, wall-clock timing); the algorithms it times never do any of that.

use anyhow::{bail, Context};
use autonomy::perception::changepoint::{window_changepoint, ChangepointWorkspace};
use autonomy::perception::metrics::{
    adjusted_rand_index, line_angle_error_rad, mean_nearest_distance_m,
};
use autonomy::perception::synth::{buoy_set, rope_set, sidescan_ping, to_csv, BuoySet, RopeSet};
use autonomy::perception::vbgmm::{fit_vbgmm, Mixture, VbgmmConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Minimum wall time over which an in-process Kelpie measurement is averaged, s.
const MIN_TIMING_S: f64 = 0.3;

/// Where the peer scripts live.
pub fn peer_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peer")
}

/// A fresh temp dir for peer inputs.
pub fn temp_dir(tag: &str) -> anyhow::Result<PathBuf> {
    let d = std::env::temp_dir().join(format!("kelpie-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    Ok(d)
}

fn run_peer<T: for<'de> Deserialize<'de>>(python: &Path, args: &[&str]) -> anyhow::Result<T> {
    let out = Command::new(python).args(args).output().with_context(|| {
        format!(
            "running {} (the Python peers; set KELPIE_PYTHON)",
            python.display()
        )
    })?;
    if !out.status.success() {
        bail!(
            "peer {:?} failed: {}",
            args,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    serde_json::from_slice(&out.stdout)
        .with_context(|| format!("peer {args:?} printed unexpected output"))
}

/// ruptures' output: indices and per-signal seconds.
#[derive(Debug, Deserialize)]
pub struct RupturesOut {
    pub indices: Vec<usize>,
    pub seconds: Vec<f64>,
}

/// Run ruptures' Window on every line of `csv`.
pub fn ruptures_peer(
    python: &Path,
    csv: &Path,
    width: usize,
    jump: usize,
) -> anyhow::Result<RupturesOut> {
    let script = peer_dir().join("perception_ruptures.py");
    run_peer(
        python,
        &[
            &script.to_string_lossy(),
            &csv.to_string_lossy(),
            &width.to_string(),
            &jump.to_string(),
        ],
    )
}

/// One scikit-learn BayesianGaussianMixture fit.
#[derive(Debug, Deserialize)]
pub struct GmmOut {
    pub labels: Vec<usize>,
    pub means: Vec<[f64; 2]>,
    pub weights: Vec<f64>,
    pub seconds: f64,
}

#[derive(Debug, Deserialize)]
struct GmmResults {
    results: Vec<GmmOut>,
}

/// Fit scikit-learn's BayesianGaussianMixture(n_components=8, random_state=0) to each file;
/// `mean_precision_prior` None keeps scikit-learn's default.
pub fn sklearn_gmm_peer(
    python: &Path,
    files: &[PathBuf],
    mean_precision_prior: Option<f64>,
) -> anyhow::Result<Vec<GmmOut>> {
    let script = peer_dir()
        .join("perception_sklearn.py")
        .to_string_lossy()
        .into_owned();
    let mpp = mean_precision_prior.map_or("default".to_string(), |v| format!("{v:?}"));
    let mut args = vec![script, "gmm".into(), mpp];
    args.extend(files.iter().map(|f| f.to_string_lossy().into_owned()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    Ok(run_peer::<GmmResults>(python, &refs)?.results)
}

/// scikit-learn RANSACRegressor lines: [point_n, point_e, dir_n, dir_e] and seconds per set.
#[derive(Debug, Deserialize)]
pub struct RansacOut {
    pub lines: Vec<[f64; 4]>,
    pub seconds: Vec<f64>,
}

pub fn sklearn_ransac_peer(python: &Path, csv: &Path) -> anyhow::Result<RansacOut> {
    let script = peer_dir().join("perception_sklearn.py");
    run_peer(
        python,
        &[&script.to_string_lossy(), "ransac", &csv.to_string_lossy()],
    )
}

/// Accuracy of a clustering: mean distance of each true buoy to the nearest estimate, and the
/// adjusted Rand index on the true inliers.
#[derive(Debug, Clone, Copy)]
pub struct ClusterScore {
    pub mean_error_m: f64,
    pub inlier_ari: f64,
}

/// Score labels and means against a buoy set's truth.
pub fn score_clustering(set: &BuoySet, labels: &[usize], means: &[[f64; 2]]) -> ClusterScore {
    let (mut t, mut l) = (Vec::new(), Vec::new());
    for (truth, &lab) in set.truth.iter().zip(labels) {
        if let Some(b) = truth {
            t.push(*b);
            l.push(lab);
        }
    }
    ClusterScore {
        mean_error_m: mean_nearest_distance_m(&set.buoys, means),
        inlier_ari: adjusted_rand_index(&t, &l),
    }
}

/// Kelpie's mixture as labels and means for [`score_clustering`].
pub fn mixture_labels_means(m: &Mixture) -> (Vec<usize>, Vec<[f64; 2]>) {
    (
        m.labels.iter().map(|l| l.unwrap_or(usize::MAX)).collect(),
        m.components.iter().map(|c| c.mean).collect(),
    )
}

/// Angle error (rad) and offset error (m: distance of the true centre from the fitted line).
pub fn score_line(set: &RopeSet, point: [f64; 2], dir: [f64; 2]) -> (f64, f64) {
    let angle = line_angle_error_rad(dir[1].atan2(dir[0]), set.heading_rad);
    let norm = dir[0].hypot(dir[1]).max(f64::MIN_POSITIVE);
    let offset =
        (-(set.centre[0] - point[0]) * dir[1] + (set.centre[1] - point[1]) * dir[0]).abs() / norm;
    (angle, offset)
}

pub use autonomy::perception::rope::fit_rope_line as kelpie_ransac;

/// Mean seconds per call of `f` over `items`, repeated until `MIN_TIMING_S` has passed.
fn time_per_item<T>(items: &[T], mut f: impl FnMut(&T)) -> f64 {
    let start = Instant::now();
    let mut calls = 0usize;
    loop {
        for it in items {
            f(it);
        }
        calls += items.len();
        let el = start.elapsed().as_secs_f64();
        if el >= MIN_TIMING_S {
            return el / calls as f64;
        }
    }
}

fn fmt_s(s: f64) -> String {
    if s >= 1e-3 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{:.2} us", s * 1e6)
    }
}

/// The bench: change points, clustering, RANSAC; Kelpie vs the peers, side by side in one run.
pub fn run(python: &Path, quick: bool) -> anyhow::Result<()> {
    let dir = temp_dir("sss-bench")?;
    if cfg!(debug_assertions) {
        println!("note: debug build; run with `cargo run --release -p vehicle-agent -- sss bench` for figures");
    }
    println!(
        "{:<22} {:>6} {:>11} {:>11} {:>9}  accuracy (kelpie | peer)",
        "stage", "size", "kelpie", "peer", "ratio"
    );
    // 1. Change points, width 100, jump 1 and 5.
    let lens: &[usize] = if quick { &[1000] } else { &[1000, 2000, 8000] };
    let pings_per = if quick { 3 } else { 10 };
    let mut rng = ChaCha8Rng::seed_from_u64(2022);
    for &jump in &[1usize, 5] {
        for &len in lens {
            let pings: Vec<Vec<f64>> = (0..pings_per)
                .map(|_| sidescan_ping(&mut rng, len, 0))
                .collect();
            let csv = dir.join(format!("cp_{len}_{jump}.csv"));
            std::fs::write(&csv, to_csv(&pings))?;
            let peer = ruptures_peer(python, &csv, 100, jump)?;
            let mut ours = Vec::new();
            for p in &pings {
                ours.push(window_changepoint(p, 100, jump)?.unwrap_or(p.len()));
            }
            // Per ping as the detector runs it: one workspace reused along the ping stream.
            let mut ws = ChangepointWorkspace::default();
            let t = time_per_item(&pings, |p| {
                std::hint::black_box(ws.changepoint(std::hint::black_box(p), 100, jump).ok());
            });
            let tp = peer.seconds.iter().sum::<f64>() / peer.seconds.len().max(1) as f64;
            let equal = ours
                .iter()
                .zip(&peer.indices)
                .filter(|(a, b)| a == b)
                .count();
            println!(
                "{:<22} {:>6} {:>11} {:>11} {:>8.0}x  equal index {equal}/{} ({:.1} ns/sample)",
                format!("changepoint w100 j{jump}"),
                len,
                fmt_s(t),
                fmt_s(tp),
                tp / t,
                pings.len(),
                t / len as f64 * 1e9
            );
        }
    }
    // 2. Buoy clustering, 8 buoys, 10 % outliers.
    let sizes: &[usize] = if quick { &[200] } else { &[200, 1000, 5000] };
    let seeds: u64 = if quick { 1 } else { 3 };
    for &n in sizes {
        let sets: Vec<BuoySet> = (0..seeds).map(|s| buoy_set(100 + s, n)).collect();
        let files: Vec<PathBuf> = sets
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let f = dir.join(format!("buoys_{n}_{i}.csv"));
                std::fs::write(
                    &f,
                    to_csv(&s.points.iter().map(|p| p.to_vec()).collect::<Vec<_>>()),
                )
                .map(|_| f)
            })
            .collect::<Result<_, _>>()?;
        let peer = sklearn_gmm_peer(python, &files, None)?;
        let peer_tight = sklearn_gmm_peer(python, &files, Some(1e-3))?;
        let cfg = VbgmmConfig::default();
        let t = time_per_item(&sets, |s| {
            std::hint::black_box(fit_vbgmm(&s.points, 8, &cfg).ok());
        });
        let mut acc = [[0.0; 2]; 3];
        let mut tp = [0.0; 2];
        for (i, s) in sets.iter().enumerate() {
            let m = fit_vbgmm(&s.points, 8, &cfg)?;
            let (l, mm) = mixture_labels_means(&m);
            let scores = [
                score_clustering(s, &l, &mm),
                score_clustering(s, &peer[i].labels, &peer[i].means),
                score_clustering(s, &peer_tight[i].labels, &peer_tight[i].means),
            ];
            for (a, sc) in acc.iter_mut().zip(scores) {
                a[0] += sc.mean_error_m / sets.len() as f64;
                a[1] += sc.inlier_ari / sets.len() as f64;
            }
            tp[0] += peer[i].seconds / sets.len() as f64;
            tp[1] += peer_tight[i].seconds / sets.len() as f64;
        }
        println!(
            "{:<22} {:>6} {:>11} {:>11} {:>8.0}x  err {:.3} m ARI {:.3} | err {:.3} m ARI {:.3} (mpp=1e-3: err {:.3} m ARI {:.3}, {})",
            "vbgmm 8 buoys",
            n,
            fmt_s(t),
            fmt_s(tp[0]),
            tp[0] / t,
            acc[0][0],
            acc[0][1],
            acc[1][0],
            acc[1][1],
            acc[2][0],
            acc[2][1],
            fmt_s(tp[1])
        );
    }
    // 3. RANSAC, 20 % outliers.
    let sizes: &[usize] = if quick { &[50] } else { &[50, 200, 1000] };
    let sets_per = if quick { 5 } else { 20 };
    for &n in sizes {
        let sets: Vec<RopeSet> = (0..sets_per).map(|s| rope_set(500 + s, n)).collect();
        let csv = dir.join(format!("rope_{n}.csv"));
        let rows: Vec<Vec<f64>> = sets
            .iter()
            .map(|s| s.points.iter().flat_map(|p| p.to_vec()).collect())
            .collect();
        std::fs::write(&csv, to_csv(&rows))?;
        let peer = sklearn_ransac_peer(python, &csv)?;
        let t = time_per_item(&sets, |s| {
            std::hint::black_box(kelpie_ransac(&s.points));
        });
        let (mut ours, mut theirs) = ([0.0; 2], [0.0; 2]);
        for (s, l) in sets.iter().zip(&peer.lines) {
            let f = kelpie_ransac(&s.points).context("kelpie RANSAC found no line")?;
            let a = score_line(s, f.point, f.direction);
            let b = score_line(s, [l[0], l[1]], [l[2], l[3]]);
            ours[0] += a.0.to_degrees() / sets.len() as f64;
            ours[1] += a.1 / sets.len() as f64;
            theirs[0] += b.0.to_degrees() / sets.len() as f64;
            theirs[1] += b.1 / sets.len() as f64;
        }
        let tp = peer.seconds.iter().sum::<f64>() / peer.seconds.len().max(1) as f64;
        println!(
            "{:<22} {:>6} {:>11} {:>11} {:>8.0}x  angle {:.3} deg off {:.3} m | angle {:.3} deg off {:.3} m",
            "ransac 20% outliers",
            n,
            fmt_s(t),
            fmt_s(tp),
            tp / t,
            ours[0],
            ours[1],
            theirs[0],
            theirs[1]
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
