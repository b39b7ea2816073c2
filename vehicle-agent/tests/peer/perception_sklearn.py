"""Peer for Kelpie's buoy clustering and rope RANSAC: scikit-learn.

Usage:
  perception_sklearn.py gmm MEAN_PRECISION_PRIOR INPUT.csv...
      INPUT: one "north,east" point per line. BayesianGaussianMixture(n_components=8,
      random_state=0), defaults otherwise (MEAN_PRECISION_PRIOR "default" keeps sklearn's).
      Prints {"results": [{"labels": [...], "means": [[n, e], ...], "weights": [...],
      "seconds": best fit time}, ...]}, one per input file.
  perception_sklearn.py ransac INPUT.csv
      INPUT: one set per line, "n0,e0,n1,e1,...". RANSACRegressor() defaults (random_state=0 for repeatability), y on x with x the
      axis of larger spread (the favourable choice for a regression). Prints
      {"lines": [[point_n, point_e, dir_n, dir_e], ...], "seconds": [best fit time per set]}.
"""
import json
import os
import sys
import time

# One BLAS/OpenMP thread: on a small loaded machine a thread pool per call makes the peer tens of
# times slower, which would flatter Kelpie's ratio. Timings are the best of REPEATS after a warm-up.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
REPEATS = 3

import numpy as np
from sklearn.linear_model import RANSACRegressor
from sklearn.mixture import BayesianGaussianMixture


def gmm(mpp, paths):
    kw = {} if mpp == "default" else {"mean_precision_prior": float(mpp)}
    results = []
    for path in paths:
        x = np.loadtxt(path, delimiter=",", ndmin=2)
        BayesianGaussianMixture(n_components=8, random_state=0, **kw).fit(x)  # warm-up
        dt = float("inf")
        for _ in range(REPEATS):
            model = BayesianGaussianMixture(n_components=8, random_state=0, **kw)
            t0 = time.perf_counter()
            model.fit(x)
            dt = min(dt, time.perf_counter() - t0)
        labels = model.predict(x)
        results.append({"labels": labels.tolist(), "means": model.means_.tolist(),
                        "weights": model.weights_.tolist(), "seconds": dt})
    json.dump({"results": results}, sys.stdout)


def ransac(path):
    lines, seconds = [], []
    with open(path) as f:
        for row in f:
            row = row.strip()
            if not row:
                continue
            v = np.array([float(s) for s in row.split(",")]).reshape(-1, 2)
            ax = 0 if np.ptp(v[:, 0]) >= np.ptp(v[:, 1]) else 1
            xs, ys = v[:, ax].reshape(-1, 1), v[:, 1 - ax]
            RANSACRegressor(random_state=0).fit(xs, ys)  # warm-up
            dt = float("inf")
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                r = RANSACRegressor(random_state=0).fit(xs, ys)
                dt = min(dt, time.perf_counter() - t0)
            seconds.append(dt)
            a, b = float(r.estimator_.coef_[0]), float(r.estimator_.intercept_)
            x0 = float(np.mean(xs[r.inlier_mask_]))
            p = [x0, a * x0 + b]
            d = np.array([1.0, a]) / np.hypot(1.0, a)
            if ax == 1:
                p, d = p[::-1], d[::-1]
            lines.append([p[0], p[1], float(d[0]), float(d[1])])
    json.dump({"lines": lines, "seconds": seconds}, sys.stdout)


if __name__ == "__main__":
    if sys.argv[1] == "gmm":
        gmm(sys.argv[2], sys.argv[3:])
    else:
        ransac(sys.argv[2])
