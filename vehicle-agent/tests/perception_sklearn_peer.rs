//! Cross-check: Kelpie's buoy clustering against scikit-learn's BayesianGaussianMixture and its
//! rope RANSAC against RANSACRegressor, on the same seeded data: accuracy no worse.

mod support;

use autonomy::perception::synth::{buoy_set, rope_set, to_csv};
use autonomy::perception::{fit_vbgmm, VbgmmConfig};
use std::path::PathBuf;
use vehicle_agent::cli::sss_bench::{
    kelpie_ransac, mixture_labels_means, score_clustering, score_line, sklearn_gmm_peer,
    sklearn_ransac_peer, temp_dir,
};

#[test]
fn clustering_is_no_worse_than_sklearn_bayesian_gmm() {
    let py = support::python();
    let dir = temp_dir("gmm-peer").unwrap();
    for n in [200usize, 1000, 5000] {
        let sets: Vec<_> = (0..3).map(|s| buoy_set(7000 + s + n as u64, n)).collect();
        let files: Vec<PathBuf> = sets
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let f = dir.join(format!("b{n}_{i}.csv"));
                std::fs::write(
                    &f,
                    to_csv(&s.points.iter().map(|p| p.to_vec()).collect::<Vec<_>>()),
                )
                .unwrap();
                f
            })
            .collect();
        let peer = sklearn_gmm_peer(&py, &files, None).unwrap();
        let tight = sklearn_gmm_peer(&py, &files, Some(1e-3)).unwrap();
        let (mut ours_err, mut ours_ari, mut sk_err, mut sk_ari) = (0.0, 0.0, 0.0, 0.0);
        for (i, s) in sets.iter().enumerate() {
            let m = fit_vbgmm(&s.points, 8, &VbgmmConfig::default()).unwrap();
            assert!(m.components.len() <= 8);
            let (l, means) = mixture_labels_means(&m);
            let ours = score_clustering(s, &l, &means);
            let sk = score_clustering(s, &peer[i].labels, &peer[i].means);
            let skt = score_clustering(s, &tight[i].labels, &tight[i].means);
            println!(
                "n={n} set {i}: kelpie err {:.3} m ARI {:.3} ({} comps) | sklearn err {:.3} m ARI {:.3} | sklearn mpp=1e-3 err {:.3} m ARI {:.3}",
                ours.mean_error_m, ours.inlier_ari, m.components.len(), sk.mean_error_m, sk.inlier_ari, skt.mean_error_m, skt.inlier_ari
            );
            ours_err += ours.mean_error_m;
            ours_ari += ours.inlier_ari;
            sk_err += sk.mean_error_m;
            sk_ari += sk.inlier_ari;
        }
        assert!(
            ours_err <= sk_err,
            "n={n}: mean buoy error {ours_err} vs sklearn {sk_err} (sums over 3 sets)"
        );
        assert!(
            ours_ari >= sk_ari - 1e-12,
            "n={n}: inlier ARI {ours_ari} vs sklearn {sk_ari} (sums over 3 sets)"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn ransac_is_no_worse_than_sklearn_ransac_regressor() {
    let py = support::python();
    let dir = temp_dir("ransac-peer").unwrap();
    for n in [50usize, 200, 1000] {
        let sets: Vec<_> = (0..20).map(|s| rope_set(9000 + s + n as u64, n)).collect();
        let csv = dir.join(format!("r{n}.csv"));
        let rows: Vec<Vec<f64>> = sets
            .iter()
            .map(|s| s.points.iter().flat_map(|p| p.to_vec()).collect())
            .collect();
        std::fs::write(&csv, to_csv(&rows)).unwrap();
        let peer = sklearn_ransac_peer(&py, &csv).unwrap();
        let (mut ours, mut theirs) = ([0.0f64; 2], [0.0f64; 2]);
        for (s, l) in sets.iter().zip(&peer.lines) {
            let f = kelpie_ransac(&s.points).unwrap();
            let a = score_line(s, f.point, f.direction);
            let b = score_line(s, [l[0], l[1]], [l[2], l[3]]);
            ours = [ours[0] + a.0.to_degrees(), ours[1] + a.1];
            theirs = [theirs[0] + b.0.to_degrees(), theirs[1] + b.1];
        }
        let k = sets.len() as f64;
        println!(
            "n={n}: kelpie angle {:.3} deg offset {:.3} m | sklearn angle {:.3} deg offset {:.3} m",
            ours[0] / k,
            ours[1] / k,
            theirs[0] / k,
            theirs[1] / k
        );
        assert!(
            ours[0] <= theirs[0],
            "n={n}: angle error {} vs {}",
            ours[0] / k,
            theirs[0] / k
        );
        assert!(
            ours[1] <= theirs[1],
            "n={n}: offset error {} vs {}",
            ours[1] / k,
            theirs[1] / k
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
